// Gradient noise that POV-Ray's function language can compute to the same bits (docs/renderers.md):
// Perlin's 2002 gradient set (12 cube-edge directions padded to 16), quintic fade, trilinear
// blend, and a lattice hash from the permutation polynomial P(a) = (34a + 1)·a mod 289 on
// integer-valued floats. Every intermediate integer stays below 2^24, so the hash is exact
// in float as well as double.
//
// The template runs on double (the exact evaluator), float (the batch evaluator) and on dual
// numbers (forward-mode gradients): the lattice part is computed on plain values, the smooth
// part on V.
#pragma once

#include <cmath>

#include "asperity/math/dual.h"

namespace asperity {

// Bound of the noise's gradient magnitude per unit of input frequency, for every choice of
// corner gradients from this set (so for any hash and seed): proved by interval branch and
// bound over the cell and the gradient's direction (bench/noise_lipschitz_proof, 92 s on
// 2026-12-17: "PROVED: |grad n| <= 3.800000"). The supremum is at least 3.7500, reached at a
// cell centre when every corner's gradient is an edge orthogonal to the gradient's direction
// with its sign chosen to match (the program's lower bound, 3.74996, approaches it). This hash
// realises only some configurations: a search of all 289³ cells found no gradient above 3.30.
inline constexpr double kNoiseLipschitz = 3.8;
// |noise| ≤ 2 everywhere: a convex combination of corner terms g·d with |g·d| ≤ |d_u| + |d_v| ≤ 2.
inline constexpr double kNoiseRange = 2.0;
// How far the double evaluation of the noise may round from the exact function: some thirty
// operations on terms below 2, each off by at most half an ulp (2^-53 · 2), with a margin.
inline constexpr double kNoiseRounding = 1e-14;

namespace noise_detail {

template <class V>
struct ValueOf {
  using type = V;
  static V get(V v) { return v; }
};
template <>
struct ValueOf<Dual> {
  using type = double;
  static double get(const Dual& v) { return v.v; }
};

// The lattice hash works on integers below 2^24, which doubles (the POV-Ray twin's
// mod() arithmetic) and int32 represent exactly, so computing it in integers gives the same
// gradient indices bit for bit, far faster than fmod.

// M(a) = mod(mod(a, 289) + 289, 289) of an integer-valued lattice coordinate.
template <class S>
int mod289(S a) {
  if (std::abs(a) < S(4e15)) {
    const long long r = static_cast<long long>(a) % 289;
    return int(r < 0 ? r + 289 : r);
  }
  // Infinite or NaN (the noise's value is NaN there anyway): any index, not a conversion of
  // NaN to int, which is undefined.
  if (!std::isfinite(double(a))) return 0;
  return int(std::fmod(std::fmod(double(a), 289.0) + 289.0, 289.0));  // huge: exact fmod
}
// P(a) = mod((34a + 1)·a, 289) for 0 ≤ a < 578 (the sum of two reduced values).
inline int permute(int a) { return ((34 * a + 1) * a) % 289; }

// floor(a), bit for bit (−0 included), without the libm call that baseline x86-64 (no
// SSE4.1 round instruction) makes for std::floor.
template <class S>
S floor_exact(S a) {
  if (!(std::abs(a) < S(4e15))) return std::floor(a);     // huge, infinite or NaN
  const S t = static_cast<S>(static_cast<long long>(a));  // truncation toward zero
  const S f = t > a ? t - S(1) : t;
  return f == S(0) ? std::copysign(S(0), a) : f;
}

// Perlin 2002's grad(): gradient h·(dx, dy, dz) for h = hash mod 16, as selects on h so
// that the POV-Ray twin is a few select() calls. Here chosen by indexing rather than by
// branches: h is a hash, so a branch on it is mispredicted half the time, which was half the
// scalar noise's cost. The same operations on the same operands, so the same bits.
template <class V>
V grad(int h, V dx, V dy, V dz) {
  // u is dx for h < 8, else dy; v is dy for h < 4, dx for h = 12 or 14, else dz.
  static constexpr int kU[16] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1};
  static constexpr int kV[16] = {1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 0, 2, 0, 2};
  const V d[3] = {dx, dy, dz};
  const V u = d[kU[h]], v = d[kV[h]];
  const V signed_u[2] = {u, -u}, signed_v[2] = {v, -v};  // h & 1, h & 2: negated
  return signed_u[h & 1] + signed_v[(h >> 1) & 1];
}

template <class V>
V fade(V t) {
  return t * t * t * (t * (t * 6 - 15) + 10);
}
template <class V>
V lerp(V t, V a, V b) {
  return a + t * (b - a);
}

}  // namespace noise_detail

// A whole-cell shift of the lattice hash: noise(p) with the pattern of noise(p + shift),
// without adding large offsets to the coordinates (which would cost float precision).
// Seeds are shifts. Components in [0, 289).
struct LatticeShift {
  int x = 0, y = 0, z = 0;
};

template <class V>
V gradient_noise(V x, V y, V z, LatticeShift shift = {}) {
  using namespace noise_detail;
  using S = typename ValueOf<V>::type;
  const S ix = floor_exact(ValueOf<V>::get(x));
  const S iy = floor_exact(ValueOf<V>::get(y));
  const S iz = floor_exact(ValueOf<V>::get(z));
  const V fx = x - ix, fy = y - iy, fz = z - iz;
  // M(i + shift) = (M(i) + shift) mod 289: the same integers the POV-Ray twin computes.
  const int x0 = (mod289(ix) + shift.x) % 289, x1 = (mod289(ix + S(1)) + shift.x) % 289;
  const int y0 = (mod289(iy) + shift.y) % 289, y1 = (mod289(iy + S(1)) + shift.y) % 289;
  const int z0 = (mod289(iz) + shift.z) % 289, z1 = (mod289(iz + S(1)) + shift.z) % 289;
  const int px0 = permute(x0), px1 = permute(x1);
  const int p00 = permute(px0 + y0), p01 = permute(px0 + y1);
  const int p10 = permute(px1 + y0), p11 = permute(px1 + y1);
  auto corner = [&](int pxy, int zc, V dx, V dy, V dz) {
    return grad(permute(pxy + zc) % 16, dx, dy, dz);
  };
  const V gx = fx - S(1), gy = fy - S(1), gz = fz - S(1);
  const V n000 = corner(p00, z0, fx, fy, fz), n100 = corner(p10, z0, gx, fy, fz);
  const V n010 = corner(p01, z0, fx, gy, fz), n110 = corner(p11, z0, gx, gy, fz);
  const V n001 = corner(p00, z1, fx, fy, gz), n101 = corner(p10, z1, gx, fy, gz);
  const V n011 = corner(p01, z1, fx, gy, gz), n111 = corner(p11, z1, gx, gy, gz);
  const V u = fade(fx), v = fade(fy), w = fade(fz);
  const V nx00 = lerp(u, n000, n100), nx10 = lerp(u, n010, n110);
  const V nx01 = lerp(u, n001, n101), nx11 = lerp(u, n011, n111);
  const V nxy0 = lerp(v, nx00, nx10), nxy1 = lerp(v, nx01, nx11);
  return lerp(w, nxy0, nxy1);
}

}  // namespace asperity
