// Gradient noise over arrays of points, in float, at the CPU's SIMD width: the same bits as
// gradient_noise<float> (noise.h) lane by lane, only many lanes at once.
#pragma once

#include <cstddef>

#include "noise/noise.h"

namespace asperity {

// out[i] = gradient_noise<float>(x[i], y[i], z[i], shift) for i < n. `out` may alias an input.
void gradient_noise_batch(const float* x, const float* y, const float* z, float* out, std::size_t n,
                          LatticeShift shift);

namespace detail {
// The same without runtime dispatch (the baseline instruction set), for tests to compare the
// clones with.
void gradient_noise_batch_baseline(const float* x, const float* y, const float* z, float* out, std::size_t n,
                                   LatticeShift shift);
}  // namespace detail

}  // namespace asperity
