// The distance searches' SIMD lanes (fractal/rifs.cpp, fractal/frontier.cpp): GCC's vector
// extension, element-wise arithmetic on all lanes at once in AVX-512, AVX2 or SSE registers
// as the calling function's target allows (each lane rounds as the scalar code does). For
// functions compiled per instruction set (util/multiversion.h); the helpers are inlined
// into them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace asperity::lanes {

constexpr std::size_t kLanes = 8;
using Lanes = double __attribute__((vector_size(kLanes * sizeof(double))));
using LaneMask = long __attribute__((vector_size(kLanes * sizeof(long))));
using Bits = std::uint64_t __attribute__((vector_size(kLanes * sizeof(std::uint64_t))));

inline void load_lanes(Lanes& v, const double* p) { std::memcpy(&v, p, sizeof v); }

// The lanes that pass the searches' test ‖x − c‖ − r < best + tolerance on squares (d: the
// squared distances ‖x − c‖², reach = best + tolerance + r), as bits: reach > 0 and
// d ≤ reach²·(1 + 1e-12). On the doubles' bits, since GCC 12 splits a vector comparison of
// doubles into lanes: for doubles ≥ +0, as d and the limit are, the order is their bits'
// order as integers; reach fails where it or reach − 1 has the sign bit (≤ 0). NaNs (only
// at a NaN point, or a NaN bound) may pass or not: callers either keep them out or let
// them pass harmlessly (a NaN bound is no nearer).
[[gnu::always_inline]] inline void failing(const Lanes& d, const Lanes& reach, Bits& fail) {
  const Lanes limit = reach * reach * (1 + 1e-12);
  Bits reach_bits, d_bits, limit_bits;
  std::memcpy(&reach_bits, &reach, sizeof reach), std::memcpy(&d_bits, &d, sizeof d);
  std::memcpy(&limit_bits, &limit, sizeof limit);
  fail = reach_bits | (reach_bits - 1) | (limit_bits - d_bits);  // sign bit: fails
}
[[gnu::always_inline]] inline std::uint64_t passing_lanes(const Lanes& d, const Lanes& reach) {
  Bits fail;
  failing(d, reach, fail);
  const Bits pass = 1 ^ (fail >> 63);
  std::uint64_t bits = 0;
  for (std::size_t k = 0; k < kLanes; ++k) bits |= pass[k] << k;
  return bits;
}
// Whether any lane passes: the lanes' AND in three halvings keeps the sign bit only if every
// lane fails (shuffles stay in registers, where reading lanes one by one does not).
[[gnu::always_inline]] inline bool any_passing(const Lanes& d, const Lanes& reach) {
  static_assert(kLanes == 8);
  Bits v;
  failing(d, reach, v);
  // (__builtin_shufflevector: GCC 12's and Clang's; the fuzz build is Clang's)
  v &= __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3);
  v &= __builtin_shufflevector(v, v, 2, 3, 0, 1, 6, 7, 4, 5);
  v &= __builtin_shufflevector(v, v, 1, 0, 3, 2, 5, 4, 7, 6);
  return (v[0] >> 63) == 0;
}

}  // namespace asperity::lanes
