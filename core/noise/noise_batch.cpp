#include "asperity/noise/noise_batch.h"

#include <cstdint>

#include "asperity/noise/cellular.h"

// The kernel's helpers pass vectors by value but are always inlined: no ABI is crossed.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace asperity {

namespace {

// Where a group of lanes holds a huge, infinite or NaN coordinate: the definition itself.
__attribute__((noinline)) float scalar_noise(float x, float y, float z, LatticeShift shift) {
  return gradient_noise(x, y, z, shift);
}
__attribute__((noinline)) Dual scalar_noise(const Dual& x, const Dual& y, const Dual& z,
                                            LatticeShift shift) {
  return gradient_noise(x, y, z, shift);
}
__attribute__((noinline)) float scalar_cellular(float x, float y, float z, LatticeShift shift,
                                                bool gap) {
  const CellularDistances d = cellular_distances({x, y, z}, shift);
  return static_cast<float>(gap ? d.f2 - d.f1 : d.f1);
}

// Vector types hold the lanes (GCC/Clang vector extensions); each copy of the kernel is
// compiled for its instruction set as a whole, helpers included, because GCC lowers a
// vector type to the instruction set of the function that uses it before inlining.
#define ASPERITY_INLINE __attribute__((always_inline)) inline

namespace baseline {  // SSE2: any x86-64
#define ASPERITY_LANES 4
#include "asperity/noise/noise_batch_kernel.inc"
#undef ASPERITY_LANES
}  // namespace baseline

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define ASPERITY_NOISE_CLONES 1
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")  // AVX2, FMA (not used: the file is built without contraction)
namespace v3 {
#define ASPERITY_LANES 8
#include "asperity/noise/noise_batch_kernel.inc"
#undef ASPERITY_LANES
}  // namespace v3
#pragma GCC pop_options
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")  // AVX-512 F, BW, DQ, VL
namespace v4 {
#define ASPERITY_LANES 16
#include "asperity/noise/noise_batch_kernel.inc"
#undef ASPERITY_LANES
}  // namespace v4
#pragma GCC pop_options
#endif

std::vector<detail::NoiseKernel> supported_kernels() {
  std::vector<detail::NoiseKernel> k{{"baseline (SSE2, 4 lanes)", baseline::noise_batch,
                                      baseline::noise_dual_batch, baseline::cellular_batch}};
#ifdef ASPERITY_NOISE_CLONES
  __builtin_cpu_init();
  if (__builtin_cpu_supports("x86-64-v3"))
    k.push_back(
        {"x86-64-v3 (AVX2, 8 lanes)", v3::noise_batch, v3::noise_dual_batch, v3::cellular_batch});
  if (__builtin_cpu_supports("x86-64-v4"))
    k.push_back({"x86-64-v4 (AVX-512, 16 lanes)", v4::noise_batch, v4::noise_dual_batch,
                 v4::cellular_batch});
#endif
  return k;
}

const detail::NoiseKernel& best_kernel() {
  static const detail::NoiseKernel best = supported_kernels().back();
  return best;
}

}  // namespace

void gradient_noise_batch(const float* x, const float* y, const float* z, float* out, std::size_t n,
                          LatticeShift shift) {
  best_kernel().run(x, y, z, out, n, shift);
}

void gradient_noise_batch(const Dual* x, const Dual* y, const Dual* z, Dual* out, std::size_t n,
                          LatticeShift shift) {
  best_kernel().run_dual(x, y, z, out, n, shift);
}

void cellular_batch(const float* x, const float* y, const float* z, float* out, std::size_t n,
                    LatticeShift shift, bool gap) {
  best_kernel().run_cellular(x, y, z, out, n, shift, gap);
}

namespace detail {
std::vector<NoiseKernel> noise_kernels() { return supported_kernels(); }
const char* noise_kernel_name() { return best_kernel().name; }
}  // namespace detail

}  // namespace asperity
