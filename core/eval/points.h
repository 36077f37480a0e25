// Many points at once, in parallel (TBB), for callers that hold the points as rows of
// (x, y, z) doubles (numpy's layout; the Python module). The exact values and gradients are
// PointEvaluator's, bit for bit; the float values the batch evaluator's (SIMD), within its
// float error bound of the exact ones.
#pragma once

#include <cstddef>

#include "asperity/eval/tape.h"
#include "asperity/math/interval.h"

namespace asperity {

// out[i] = f(points[3i], points[3i + 1], points[3i + 2]).
void exact_values(const Tape& tape, const double* points, std::size_t n, double* out);
void float_values(const Tape& tape, const double* points, std::size_t n, float* out);
// out[3i..3i+2] = ∇f at point i (forward-mode duals).
void exact_gradients(const Tape& tape, const double* points, std::size_t n, double* out);
// out[2i], out[2i + 1] = an enclosure of f over box i (lo[3i..], hi[3i..]).
void box_intervals(const Tape& tape, const double* lo, const double* hi, std::size_t n,
                   double* out);

}  // namespace asperity
