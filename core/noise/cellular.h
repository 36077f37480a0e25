// Cellular (Worley) noise: F1, the distance to the nearest of a set of feature points, one
// in each unit lattice cell, and F2, the distance to the second nearest (Worley 1996).
//
// The feature point of cell c (integers) is c + o(c), o's components from the lattice hash
// of noise.h, h = P(P(P(X) + Y) + Z) with X = (c_x mod 289 + seed shift) mod 289, and
// P(h + 1), P(h + 2), mapped onto [m, 1 − m] by (h·s) + m, s = (1 − 2m)/288. Only the 27
// cells around the point's own are searched, which is exact when m ≥ 2 − √3 ≈ 0.268:
//   - any feature point outside the 3×3×3 block is at least 1 + m + δ away, δ the point's
//     distance to the nearest face of its cell along the axis it lies outside on;
//   - the own cell's point is within √3·(1 − m) (each component within 1 − m), which is
//     ≤ 1 + m for m ≥ 2 − √3;
//   - the neighbour across the face nearest to the point (at δ_min) is within
//     √((1 − m + δ_min)² + 2(1 − m)²) ≤ 1 + m + δ_min, again for m ≥ 2 − √3.
// So the two nearest points are always among the 27, F1 and F2 are the true ones of the
// point set, and both are continuous and 1-Lipschitz (a k-th smallest of 1-Lipschitz
// distances). m = 0.27.
//
// The search runs in a fixed order (x outermost, offsets −1, 0, 1) with f2 = min(f2,
// max(f1, d)), f1 = min(f1, d) from f1 = f2 = 100, which the POV-Ray twin
// (exporters/povray/pov_primitives.cpp) repeats operation for operation, and the batch
// kernel (noise_batch.h) reproduces bit for bit.
#pragma once

#include <cmath>

#include "asperity/field/semantics.h"
#include "asperity/math/vec.h"
#include "asperity/noise/noise.h"

namespace asperity {

// The jitter margin m (see above) and the hash's scale s = (1 − 2m)/288.
inline constexpr double kCellularMargin = 0.27;
inline constexpr double kCellularScale = (1 - 2 * kCellularMargin) / 288;
// f1 and f2 before the first cell: above any distance.
inline constexpr double kCellularStart = 100;
static_assert(kCellularMargin >= 0.2679491924311228,
              "the 27-cell search is exact only for m >= 2 - sqrt(3)");

struct CellularNearest {
  double f1 = kCellularStart, f2 = kCellularStart;
  int first = -1, second = -1;  // which of points[] attain them
  Vec3 points[27];
};

inline double cellular_offset(int h) { return double(h) * kCellularScale + kCellularMargin; }

// The 27 candidates in the order the twin visits them, with the running (f1, f2).
inline CellularNearest cellular_nearest(Vec3 p, LatticeShift shift) {
  using noise_detail::floor_exact;
  using noise_detail::mod289;
  using noise_detail::permute;
  CellularNearest n;
  const double ix = floor_exact(p.x), iy = floor_exact(p.y), iz = floor_exact(p.z);
  int k = 0;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c, ++k) {
        const double cx = ix + double(a), cy = iy + double(b), cz = iz + double(c);
        const int h =
            permute(permute(permute((mod289(cx) + shift.x) % 289) + (mod289(cy) + shift.y) % 289) +
                    (mod289(cz) + shift.z) % 289);
        const Vec3 q{cx + cellular_offset(h), cy + cellular_offset(permute(h + 1)),
                     cz + cellular_offset(permute(h + 2))};
        n.points[k] = q;
        const double d = semantics::length(p.x - q.x, p.y - q.y, p.z - q.z);
        // f2 = min(f2, max(f1, d)), f1 = min(f1, d), tracking which point each is.
        const double high = semantics::max(n.f1, d);
        const int high_from = n.f1 > d ? n.first : k;
        if (!(n.f2 < high)) n.f2 = high, n.second = high_from;
        if (!(n.f1 < d)) n.f1 = d, n.first = k;
      }
  return n;
}

// The two distances alone (no points, no indices), f1 and f2 of cellular_nearest bit for
// bit: kept as squares (the root is monotone, so the roots of the two smallest squared
// distances, the same sums, are the two smallest distances), two roots instead of 27, the
// hash's shared prefixes computed once. The batch kernel (noise_batch_kernel.inc) is this,
// lane by lane.
struct CellularDistances {
  double f1, f2;
};
inline CellularDistances cellular_distances(Vec3 p, LatticeShift shift) {
  using noise_detail::floor_exact;
  using noise_detail::mod289;
  using noise_detail::permute;
  const double ix = floor_exact(p.x), iy = floor_exact(p.y), iz = floor_exact(p.z);
  int hx[3], hy[3], hz[3];  // the block's reduced, shifted lattice coordinates
  for (int a = 0; a < 3; ++a) {
    hx[a] = (mod289(ix + double(a - 1)) + shift.x) % 289;
    hy[a] = (mod289(iy + double(a - 1)) + shift.y) % 289;
    hz[a] = (mod289(iz + double(a - 1)) + shift.z) % 289;
  }
  double near1 = kCellularStart * kCellularStart, near2 = near1;
  for (int a = 0; a < 3; ++a) {
    const double cx = ix + double(a - 1);
    const int px = permute(hx[a]);
    for (int b = 0; b < 3; ++b) {
      const double cy = iy + double(b - 1);
      const int pxy = permute(px + hy[b]);
      for (int c = 0; c < 3; ++c) {
        const double cz = iz + double(c - 1);
        const int h = permute(pxy + hz[c]);
        const double dx = p.x - (cx + cellular_offset(h));
        const double dy = p.y - (cy + cellular_offset(permute(h + 1)));
        const double dz = p.z - (cz + cellular_offset(permute(h + 2)));
        const double d = (dx * dx + dy * dy) + dz * dz;
        const double high = semantics::max(near1, d);
        if (!(near2 < high)) near2 = high;
        if (!(near1 < d)) near1 = d;
      }
    }
  }
  return {std::sqrt(near1), std::sqrt(near2)};
}

}  // namespace asperity
