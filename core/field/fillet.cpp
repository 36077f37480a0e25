#include "asperity/field/fillet.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace asperity {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();

double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }

// The round union's partials are (c, sqrt(1 − c²)) with c = u/‖(u, v)‖, u = max(r − a, 0),
// v = max(r − b, 0): c rises with u and falls with v. At u = v = 0 (both operands beyond the
// band, where f is the plain min) any c in [0, 1] may be taken.
Interval round_weight_range(Interval a, Interval b, double r) {
  const double u_lo = std::max(r - a.hi, 0.0), u_hi = std::max(r - a.lo, 0.0);
  const double v_lo = std::max(r - b.hi, 0.0), v_hi = std::max(r - b.lo, 0.0);
  const auto c = [](double u, double v, double at_origin) {
    return u == 0 && v == 0 ? at_origin : u / std::hypot(u, v);
  };
  const double lo = c(u_lo, v_hi, 0.0), hi = c(u_hi, v_lo, 1.0);
  // hypot and the quotient round: a few ulps either way.
  return {clamp01(lo - 8 * kEps), clamp01(hi + 8 * kEps)};
}

}  // namespace

bool fillet_is_plain_min(Op op, Interval a, Interval b, double radius) {
  if (op == Op::RoundUnion) return a.lo >= radius || b.lo >= radius;
  // The computed |a − b| is at least k wherever the real one exceeds k (k is a double and
  // rounding is monotone); b.lo − a.hi > k as computed implies it for the real difference.
  return b.lo - a.hi > radius || a.lo - b.hi > radius;
}

Interval fillet_interval(Op op, Interval a, Interval b, double radius) {
  if (fillet_is_plain_min(op, a, b, radius)) return min(a, b);
  // Non-decreasing in both operands: the corners bound the real function. The computed one
  // rounds a few times, each within an ulp of the operands' or the radius' magnitude.
  const auto margin = [&](double x, double y) {
    const double m = 16 * kEps * (std::abs(x) + std::abs(y) + radius);
    return std::isfinite(m) ? m : 0.0;  // an infinite operand gives an exact ±∞ or min
  };
  const double lo = fillet_union(op, a.lo, b.lo, radius) - margin(a.lo, b.lo);
  const double hi = fillet_union(op, a.hi, b.hi, radius) + margin(a.hi, b.hi);
  return sanitize(widen({lo, hi}));
}

FilletPartials fillet_partials(Op op, Interval a, Interval b, double radius) {
  if (op == Op::RoundUnion) {
    const Interval c = round_weight_range(a, b, radius);
    const Interval s(std::sqrt(std::max(1 - c.hi * c.hi, 0.0)),
                     std::sqrt(std::max(1 - c.lo * c.lo, 0.0)));
    return {c, {clamp01(s.lo - 8 * kEps), clamp01(s.hi + 8 * kEps)}};
  }
  // ∂f/∂a = ½ − (a − b)/(2k) clamped to [0, 1], falling in a − b; ∂f/∂b = 1 − ∂f/∂a.
  const double k = radius;
  const double d_lo = a.lo - b.hi, d_hi = a.hi - b.lo;
  const double w_lo = clamp01(0.5 - d_hi / (2 * k) - 8 * kEps);
  const double w_hi = clamp01(0.5 - d_lo / (2 * k) + 8 * kEps);
  return {{w_lo, w_hi}, {clamp01(1 - w_hi - 8 * kEps), clamp01(1 - w_lo + 8 * kEps)}};
}

double fillet_lipschitz(Op op, double lambda_a, double lambda_b, Interval a, Interval b,
                        double radius) {
  const double larger = std::max(lambda_a, lambda_b);
  // The smooth union's gradient is a convex combination of ∇f_A and ∇f_B; so is the min's.
  if (op == Op::SmoothUnion || fillet_is_plain_min(op, a, b, radius)) return larger;
  if (!std::isfinite(larger)) return kInf;
  // |c·∇f_A + s·∇f_B| ≤ c·λ_A + s·λ_B with s = sqrt(1 − c²): concave in c, largest at
  // c* = λ_A/‖(λ_A, λ_B)‖ (there sqrt(λ_A² + λ_B²)), or at the end of c's range nearest it.
  const Interval c = round_weight_range(a, b, radius);
  const double norm = std::hypot(lambda_a, lambda_b);
  if (norm == 0) return 0;
  const double best = std::clamp(lambda_a / norm, c.lo, c.hi);
  const double bound = best * lambda_a + std::sqrt(std::max(1 - best * best, 0.0)) * lambda_b;
  return std::min(bound * (1 + 16 * kEps), norm * (1 + 16 * kEps));
}

}  // namespace asperity
