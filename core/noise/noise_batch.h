// Gradient noise over arrays of points, in float, at the CPU's SIMD width: the same bits as
// gradient_noise<float> (noise.h) lane by lane, only many lanes at once. The kernel is built
// for several x86-64 levels and the widest the CPU has is chosen at run time, so one binary
// runs everywhere.
#pragma once

#include <cstddef>
#include <vector>

#include "asperity/noise/noise.h"

namespace asperity {

// out[i] = gradient_noise<float>(x[i], y[i], z[i], shift) for i < n. `out` may alias an input.
void gradient_noise_batch(const float* x, const float* y, const float* z, float* out, std::size_t n,
                          LatticeShift shift);

// out[i] = gradient_noise<Dual>(x[i], y[i], z[i], shift) for i < n, bit for bit: the same
// dual-number operations in the same order, in double SIMD lanes. `out` may alias an input.
void gradient_noise_batch(const Dual* x, const Dual* y, const Dual* z, Dual* out, std::size_t n,
                          LatticeShift shift);

// Cellular noise (cellular.h) at points given in float, computed in double as the scalar
// search computes it and rounded once: out[i] = float(f1), or float(f2 − f1) with `gap`, of
// cellular_nearest({x[i], y[i], z[i]}, shift) (as cellular_distances), bit for bit. `out` may alias
// an input.
void cellular_batch(const float* x, const float* y, const float* z, float* out, std::size_t n,
                    LatticeShift shift, bool gap);

namespace detail {
// The kernels this CPU can run, the baseline first and the chosen one last (for tests and
// benchmarks).
struct NoiseKernel {
  const char* name;
  void (*run)(const float* x, const float* y, const float* z, float* out, std::size_t n,
              LatticeShift shift);
  void (*run_dual)(const Dual* x, const Dual* y, const Dual* z, Dual* out, std::size_t n,
                   LatticeShift shift);
  void (*run_cellular)(const float* x, const float* y, const float* z, float* out, std::size_t n,
                       LatticeShift shift, bool gap);
};
std::vector<NoiseKernel> noise_kernels();
const char* noise_kernel_name();
}  // namespace detail

}  // namespace asperity
