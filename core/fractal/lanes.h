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
[[gnu::always_inline]] inline std::uint64_t passing_lanes(const Lanes& d, const Lanes& reach) {
  const Lanes limit = reach * reach * (1 + 1e-12);
  Bits reach_bits, d_bits, limit_bits;
  std::memcpy(&reach_bits, &reach, sizeof reach), std::memcpy(&d_bits, &d, sizeof d);
  std::memcpy(&limit_bits, &limit, sizeof limit);
  const Bits pass = 1 ^ ((reach_bits | (reach_bits - 1) | (limit_bits - d_bits)) >> 63);
  std::uint64_t bits = 0;
  for (std::size_t k = 0; k < kLanes; ++k) bits |= pass[k] << k;
  return bits;
}

}  // namespace asperity::lanes
