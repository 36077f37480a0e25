// Forward-mode dual numbers: a value and its gradient with respect to (x, y, z).
#pragma once

#include <cmath>

#include "asperity/math/vec.h"

namespace asperity {

struct Dual {
  double v = 0;
  Vec3 d;

  Dual() = default;
  Dual(double value) : v(value) {}  // NOLINT: a number is a constant
  Dual(double value, Vec3 grad) : v(value), d(grad) {}
};

inline Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
inline Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
inline Dual operator-(Dual a) { return {-a.v, -a.d}; }
inline Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.d * b.v + b.d * a.v}; }
inline Dual operator/(Dual a, Dual b) {
  const double q = a.v / b.v;
  return {q, (a.d - b.d * q) * (1.0 / b.v)};
}
// Comparisons see values only: a branch takes the derivative of the branch taken.
inline bool operator<(Dual a, Dual b) { return a.v < b.v; }
inline bool operator>(Dual a, Dual b) { return a.v > b.v; }
inline bool operator==(Dual a, Dual b) { return a.v == b.v; }

// The value is std::abs's, so that abs(−0) is +0 as for doubles (a sign that a division can
// turn into ±∞).
inline Dual abs(Dual a) {
  const Dual r = a.v < 0 ? -a : a;
  return {std::abs(a.v), r.d};
}
inline Dual square(Dual a) { return a * a; }
inline Dual sqrt(Dual a) {
  // At 0 (a length of the zero vector, inside a box) the derivative is undefined; take 0,
  // the subgradient that keeps sums finite.
  const double s = std::sqrt(a.v);
  return {s, a.d * (s > 0 ? 0.5 / s : 0.0)};
}
inline Dual sin(Dual a) { return {std::sin(a.v), a.d * std::cos(a.v)}; }
inline Dual cos(Dual a) { return {std::cos(a.v), a.d * -std::sin(a.v)}; }
inline Dual exp(Dual a) {
  const double e = std::exp(a.v);
  return {e, a.d * e};
}
inline Dual log(Dual a) { return {std::log(a.v), a.d * (1.0 / a.v)}; }
inline Dual pow(Dual a, Dual b) {  // b constant
  const double r = std::pow(a.v, b.v);
  return {r, a.d * (b.v * std::pow(a.v, b.v - 1))};
}
inline Dual floor(Dual a) { return {std::floor(a.v)}; }
// At a tie the derivative is undefined; take the mean of the two gradients, an element of
// the (Clarke) subdifferential. The value is the same either way; the gradient of a box's
// distance exactly on its surface, where min(max(q), 0) ties, is then its normal (half its
// length), not 0 (which the tie's second operand, the constant, would give).
// Otherwise (NaN included) the values are semantics.h's: a < b ? a : b.
inline Dual min(Dual a, Dual b) {
  return a.v == b.v ? Dual(a.v, (a.d + b.d) * 0.5) : a.v < b.v ? a : b;
}
inline Dual max(Dual a, Dual b) {
  return a.v == b.v ? Dual(a.v, (a.d + b.d) * 0.5) : a.v > b.v ? a : b;
}
inline Dual atan2(Dual y, Dual x) {
  const double r2 = x.v * x.v + y.v * y.v;
  return {std::atan2(y.v, x.v), (y.d * x.v - x.d * y.v) * (1.0 / r2)};
}

}  // namespace asperity
