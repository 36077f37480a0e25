// Fillet unions: blends of f_A and f_B that add material only near where the two surfaces
// meet, the answer to the bulge of the superelliptic blend (Hart 1995, §7; docs/blends.md).
// Each is a function f(a, b) of the operands' values with three properties the rest of
// asperity relies on, proved here once:
//
//   - f = min(a, b) exactly (the same bits) outside its band, so region pruning may replace
//     it by a min where the band cannot reach the box;
//   - f is non-decreasing in a and in b, with partials ∂f/∂a, ∂f/∂b in [0, 1]: its range
//     over a box is its value at the corners, and its gradient a weighted sum of ∇f_A, ∇f_B;
//   - it is C¹ (its partials are continuous), so the fillet meets each surface tangentially.
//
// Round union, radius r (a constant-radius fillet: Rossignac & Requicha, "Constant-radius
// blending in solid modelling", Computers in Mechanical Engineering 3(1), 1984, in the
// distance-field form of the rounded union, as in hg_sdf's fOpUnionRound):
//
//   where a < r and b < r:  f = r − ‖(r − a, r − b)‖,   elsewhere min(a, b).
//
//   Where the operands are distances to surfaces crossing at a right angle, its zero set is
//   the circle of radius r tangent to both: the rolling ball's fillet. The partials are
//   (r − a, r − b)/‖·‖, a unit vector of the first quadrant: |∇f| ≤ sqrt(λ_A² + λ_B²).
//
// Smooth union, width k (the quadratic polynomial smooth minimum: Quílez, "Smooth minimum",
// 2013, iquilezles.org/articles/smin; the C¹ member of the family in Barthe, Dodgson et al.,
// "Two-dimensional potential fields for advanced implicit modeling operators", CGF 2003):
//
//   h = max(k − |a − b|, 0)/k,   f = min(a, b) − h²·k/4.
//
//   It acts only where the operands are within k of each other; its partials are
//   ½ ∓ (a − b)/(2k) clamped to [0, 1] and sum to 1: ∇f is a convex combination of ∇f_A and
//   ∇f_B, so |∇f| ≤ max(λ_A, λ_B), and it is 1-Lipschitz on distances.
//
// The order of operations is part of the definition: the POV-Ray exporter writes the same
// sequence (exporters/povray/pov_writer.cpp), so POV-Ray computes the same bits.
#pragma once

#include <cmath>

#include "asperity/field/field.h"
#include "asperity/field/semantics.h"
#include "asperity/math/interval.h"

namespace asperity {

inline bool is_fillet_union(Op op) { return op == Op::RoundUnion || op == Op::SmoothUnion; }

template <class T>
T round_union(T a, T b, double r) {
  const T m = semantics::min(a, b);
  if (!(a < T(r) && b < T(r))) return m;  // beyond the band (and NaN): the plain min
  using std::sqrt;                        // and Dual's, by argument-dependent lookup
  const T u = T(r) - a, v = T(r) - b;
  return T(r) - sqrt(u * u + v * v);
}

template <class T>
T smooth_union(T a, T b, double k) {
  // The branch min(a, b) takes (a < b ? a : b), so that the distance d = |a − b| has the
  // derivative of the branch taken and the gradient is the formula's at a tie too.
  const bool a_lower = a < b;
  const T m = a_lower ? a : b;
  const T d = a_lower ? b - a : a - b;
  const T h = semantics::max(T(k) - d, T(0)) * T(1.0 / k);
  return m - h * h * T(0.25 * k);
}

template <class T>
T fillet_union(Op op, T a, T b, double radius) {
  return op == Op::RoundUnion ? round_union(a, b, radius) : smooth_union(a, b, radius);
}

// Over operand ranges a, b (outward-rounded enclosures of the computed values):
// whether f is min(a, b) throughout (the band cannot reach),
bool fillet_is_plain_min(Op op, Interval a, Interval b, double radius);
// an enclosure of every computed f,
Interval fillet_interval(Op op, Interval a, Interval b, double radius);
// enclosures of the partials ∂f/∂a and ∂f/∂b (both within [0, 1]),
struct FilletPartials {
  Interval da, db;
};
FilletPartials fillet_partials(Op op, Interval a, Interval b, double radius);
// and a proven bound of |∇f| for operands with bounds λ_A, λ_B over the box.
double fillet_lipschitz(Op op, double lambda_a, double lambda_b, Interval a, Interval b,
                        double radius);

}  // namespace asperity
