// Interval arithmetic in double. Results of rounded operations are widened outward by one
// ulp where the operation is not monotone-exact (transcendentals, sqrt), so that every
// value the point evaluator computes inside a box lies inside the box's interval.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace asperity {

struct Interval {
  double lo = 0, hi = 0;

  Interval() = default;
  Interval(double v) : lo(v), hi(v) {}  // NOLINT: a number is a point interval
  Interval(double l, double h) : lo(l), hi(h) {}

  // "Unknown": any value, NaN included (the interpreter propagates it, see evaluator.cpp).
  static Interval everything() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    return {-inf, inf};
  }
  bool is_everything() const { return lo == -std::numeric_limits<double>::infinity() && hi == -lo; }
  double mid() const { return 0.5 * lo + 0.5 * hi; }
  double width() const { return hi - lo; }
  bool contains(double v) const { return v >= lo && v <= hi; }
  // sup |v| over the interval
  double magnitude() const { return std::max(std::abs(lo), std::abs(hi)); }
  // inf |v| over the interval
  double mignitude() const {
    return (lo <= 0 && hi >= 0) ? 0.0 : std::min(std::abs(lo), std::abs(hi));
  }
};

// Whether atan2(y, x) over these ranges may cross its cut (y = 0, x < 0), where it jumps by 2π:
// then no Lipschitz or slope bound holds, and a rounded operand may land the result 2π away.
inline bool meets_atan2_cut(Interval y, Interval x) { return x.lo < 0 && y.lo <= 0 && y.hi >= 0; }

inline Interval widen(Interval a) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {std::nextafter(a.lo, -inf), std::nextafter(a.hi, inf)};
}
inline Interval hull(Interval a, Interval b) {
  return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}
// NaN bounds (0·∞, ∞ − ∞) mean "unknown": widen them to everything.
inline Interval sanitize(Interval a) {
  if (std::isnan(a.lo) || std::isnan(a.hi)) return Interval::everything();
  return a;
}

inline Interval operator+(Interval a, Interval b) { return sanitize({a.lo + b.lo, a.hi + b.hi}); }
inline Interval operator-(Interval a, Interval b) { return sanitize({a.lo - b.hi, a.hi - b.lo}); }
inline Interval operator-(Interval a) { return {-a.hi, -a.lo}; }
inline Interval operator*(Interval a, Interval b) {
  const double p[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  for (double v : p)
    if (std::isnan(v)) return Interval::everything();
  return {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
}
inline Interval operator/(Interval a, Interval b) {
  if (b.lo <= 0 && b.hi >= 0) return Interval::everything();
  const double p[4] = {a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi};
  for (double v : p)
    if (std::isnan(v)) return Interval::everything();
  return {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
}
inline bool operator<(Interval a, Interval b) { return a.hi < b.lo; }

inline Interval abs(Interval a) {
  if (a.lo >= 0) return a;
  if (a.hi <= 0) return -a;
  return {0, std::max(-a.lo, a.hi)};
}
inline Interval square(Interval a) {
  const Interval m = abs(a);
  return {m.lo * m.lo, m.hi * m.hi};
}
// Over negative arguments point evaluation gives NaN, and NaN is not "no value": min, max
// and select turn it into their other operand (field/semantics.h), so an interval that
// dropped it would miss that operand's values downstream (the eval fuzzer found
// max(length(log(x), x), x)). A range that reaches below 0 is therefore unknown.
inline Interval sqrt(Interval a) {
  if (a.lo < 0) return Interval::everything();
  return widen({std::sqrt(a.lo), std::sqrt(a.hi)});
}
inline Interval exp(Interval a) { return widen({std::exp(a.lo), std::exp(a.hi)}); }
inline Interval log(Interval a) {
  if (a.lo < 0) return Interval::everything();
  return widen({std::log(a.lo), std::log(a.hi)});
}
inline Interval floor(Interval a) { return {std::floor(a.lo), std::floor(a.hi)}; }
inline Interval min(Interval a, Interval b) { return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)}; }
inline Interval max(Interval a, Interval b) { return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)}; }

// sin over [lo, hi]: the end values, and ±1 where a peak (π/2 + 2kπ) or trough lies inside.
inline Interval sin(Interval a) {
  if (!(a.width() < 2 * std::numbers::pi)) return {-1, 1};
  double lo = std::min(std::sin(a.lo), std::sin(a.hi)),
         hi = std::max(std::sin(a.lo), std::sin(a.hi));
  const auto contains_phase = [&](double phase) {  // some phase + 2kπ in [lo, hi]?
    const double k = std::ceil((a.lo - phase) / (2 * std::numbers::pi));
    return phase + k * 2 * std::numbers::pi <= a.hi;
  };
  if (contains_phase(std::numbers::pi / 2)) hi = 1;
  if (contains_phase(-std::numbers::pi / 2)) lo = -1;
  const Interval r = widen({lo, hi});
  return {std::max(r.lo, -1.0), std::min(r.hi, 1.0)};
}
inline Interval cos(Interval a) {
  if (!(a.width() < 2 * std::numbers::pi)) return {-1, 1};
  double lo = std::min(std::cos(a.lo), std::cos(a.hi)),
         hi = std::max(std::cos(a.lo), std::cos(a.hi));
  const auto contains_phase = [&](double phase) {
    const double k = std::ceil((a.lo - phase) / (2 * std::numbers::pi));
    return phase + k * 2 * std::numbers::pi <= a.hi;
  };
  if (contains_phase(0)) hi = 1;
  if (contains_phase(std::numbers::pi)) lo = -1;
  const Interval r = widen({lo, hi});
  return {std::max(r.lo, -1.0), std::min(r.hi, 1.0)};
}

// atan2 over a box: where the box holds the origin or crosses the branch cut (the negative
// x axis) every angle is possible; elsewhere the extremes are at the corners.
inline Interval atan2(Interval y, Interval x) {
  constexpr double pi = std::numbers::pi;
  if (x.hi >= 0 ? (y.lo <= 0 && y.hi >= 0 && x.lo <= 0) : (y.lo <= 0 && y.hi >= 0))
    return {-pi, pi};
  const double c[4] = {std::atan2(y.lo, x.lo), std::atan2(y.lo, x.hi), std::atan2(y.hi, x.lo),
                       std::atan2(y.hi, x.hi)};
  const Interval r = widen({*std::min_element(c, c + 4), *std::max_element(c, c + 4)});
  return {std::max(r.lo, -pi), std::min(r.hi, pi)};
}

}  // namespace asperity
