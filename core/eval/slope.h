// Local Lipschitz bounds along a ray, for segment tracing (Galin et al. 2020): over a box
// (the bounding box of a ray segment) and a unit direction d, an interval holding every
// value of f and one holding every directional derivative ∇f·d. Then for t on the segment,
// |f(t) − f(t')| ≤ λ_seg·|t − t'| with λ_seg = sup |∇f·d|, usually far below the global
// bound: the finest noise octaves count with their local gradient, not their worst one.
//
// Values come from the interval evaluator (over the SSA tape); derivatives from a second
// pass in forward mode on intervals, using those value ranges. Where a rule cannot bound the
// derivative (a select or floor that may jump, a blend region, a fractal, a box that crosses
// a noise lattice cell on a rough octave is fine: there the octave's global bound is used)
// the derivative is unknown and the tracer falls back to the global bound.
#pragma once

#include <vector>

#include "eval/evaluator.h"
#include "eval/interval.h"
#include "eval/tape.h"
#include "math/vec.h"

namespace asperity {

struct SlopeInterval {
  Interval value;  // f over the box
  Interval slope;  // ∇f·d over the box
  // sup |∇f·d| (∞ when unknown)
  double lipschitz() const { return slope.magnitude(); }
};

class SlopeEvaluator {
 public:
  explicit SlopeEvaluator(Tape ssa);  // an SSA tape (compile_ssa): every register kept
  SlopeInterval over(const Box& box, Vec3 dir);

 private:
  PointEvaluator ranges_;
  std::vector<Interval> values_, slopes_;
};

}  // namespace asperity
