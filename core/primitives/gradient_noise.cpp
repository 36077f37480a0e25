// The gradient-noise primitive (core/noise/noise.h): Perlin's noise with the lattice hash
// that POV-Ray's function language computes to the same bits, shifted by whole cells per seed.
#include <algorithm>
#include <cmath>

#include "asperity/field/primitive.h"
#include "asperity/noise/fbm.h"
#include "asperity/noise/noise.h"
#include "asperity/noise/noise_batch.h"

namespace asperity {

namespace {

// A value interval and a derivative interval, for running the noise template over a box
// that lies inside one lattice cell (there the noise is a polynomial).
struct ValueSlope {
  Interval v, d;
  ValueSlope(double c) : v(c), d(0.0) {}  // NOLINT: a number is a constant
  ValueSlope(Interval value, Interval slope) : v(value), d(slope) {}
};
ValueSlope operator+(ValueSlope a, ValueSlope b) { return {a.v + b.v, a.d + b.d}; }
ValueSlope operator-(ValueSlope a, ValueSlope b) { return {a.v - b.v, a.d - b.d}; }
ValueSlope operator-(ValueSlope a) { return {-a.v, -a.d}; }

// The noise's fade and lerp, found by argument-dependent lookup before its templates: the
// generic interval forms suffer from dependency (t appears several times) and overestimate
// a box a quarter of a cell wide several times over; these use the functions' shape.
// fade(t) = 6t⁵ − 15t⁴ + 10t³ rises on [0, 1]; fade'(t) = 30·(t(1 − t))², largest at ½.
ValueSlope fade(ValueSlope t) {
  const auto f = [](double x) { return x * x * x * (x * (x * 6 - 15) + 10); };
  const auto u = [](double x) { return x * (1 - x); };
  const double lo = std::max(t.v.lo, 0.0), hi = std::min(t.v.hi, 1.0);
  const double u_lo = std::min(u(lo), u(hi)),
               u_hi = (lo <= 0.5 && hi >= 0.5) ? 0.25 : std::max(u(lo), u(hi));
  // The point evaluator's rounded fade need not be monotone to the last ulp: a margin of a
  // few ulps of 1 (fade ≤ 1) keeps every rounded value inside.
  const Interval value{f(lo) - 1e-15, f(hi) + 1e-15};
  const Interval slope_of_fade = widen({30 * u_lo * u_lo, 30 * u_hi * u_hi});
  return {value, t.d * slope_of_fade};
}
// lerp(t, a, b) = (1 − t)·a + t·b for t in [0, 1]: bilinear, so its extremes over the box
// are at the ends of t with the matching ends of a and b; the same for the derivative's
// (1 − t)·a' + t·b' part.
Interval convex(Interval t, Interval a, Interval b) {
  const auto at = [](double w, double x, double y) { return (1 - w) * x + w * y; };
  const double tl = std::max(t.lo, 0.0), th = std::min(t.hi, 1.0);
  // The point evaluator rounds a + t·(b − a), not (1 − t)·a + t·b: a margin of a few ulps of
  // the operands covers the difference.
  const double margin = 1e-15 * (a.magnitude() + b.magnitude());
  return {std::min(at(tl, a.lo, b.lo), at(th, a.lo, b.lo)) - margin,
          std::max(at(tl, a.hi, b.hi), at(th, a.hi, b.hi)) + margin};
}
ValueSlope lerp(ValueSlope t, ValueSlope a, ValueSlope b) {
  return {convex(t.v, a.v, b.v), t.d * (b.v - a.v) + convex(t.v, a.d, b.d)};
}

}  // namespace

namespace noise_detail {
// The lattice cell of the box (the caller makes sure there is only one).
template <>
struct ValueOf<ValueSlope> {
  using type = double;
  static double get(const ValueSlope& s) { return s.v.lo; }
};
}  // namespace noise_detail

namespace {

Interval intersect(Interval a, Interval b) { return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)}; }

class GradientNoise final : public Primitive {
 public:
  explicit GradientNoise(LatticeShift shift)
      : shift_(shift),
        arguments_{{"shift", Vec3{double(shift.x), double(shift.y), double(shift.z)}}} {}

  std::string_view name() const override { return "gradient_noise"; }
  const PrimitiveArguments& arguments() const override { return arguments_; }

  double value(Vec3 p) const override { return gradient_noise(p.x, p.y, p.z, shift_); }
  void values(const float* x, const float* y, const float* z, float* out,
              std::size_t n) const override {
    gradient_noise_batch(x, y, z, out, n, shift_);
  }
  // Some thirty float steps on values below 2, each within half an ulp of 2.
  double float_error(double magnitude) const override { return 64 * 0x1p-24 + 0x1p-24 * magnitude; }
  Dual gradient(const Dual& x, const Dual& y, const Dual& z) const override {
    return gradient_noise(x, y, z, shift_);
  }
  void gradients(const Dual* x, const Dual* y, const Dual* z, Dual* out,
                 std::size_t n) const override {
    gradient_noise_batch(x, y, z, out, n, shift_);
  }

  Interval interval(const Box& box) const override {
    // NaN at ±∞ (a point there is NaN, not in [−2, 2]).
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(box.lo[a]) || !std::isfinite(box.hi[a])) return Interval::everything();
    // The value at the centre plus the Lipschitz bound times the half-diagonal, clipped to
    // the noise's range.
    const Interval x{box.lo.x, box.hi.x}, y{box.lo.y, box.hi.y}, z{box.lo.z, box.hi.z};
    const Vec3 c{x.mid(), y.mid(), z.mid()};
    const double half_diagonal =
        0.5 * std::sqrt(x.width() * x.width() + y.width() * y.width() + z.width() * z.width());
    if (!std::isfinite(half_diagonal)) return {-kNoiseRange, kNoiseRange};
    const double v = gradient_noise(c.x, c.y, c.z, shift_);
    // The Lipschitz bound holds for the noise itself; the rounded value at a point may differ
    // from it by the rounding of its terms (each below 2 in size, some thirty operations):
    // kNoiseRounding absolute, which matters where the box is tiny and the noise near 0.
    const double spread = kNoiseLipschitz * half_diagonal + kNoiseRounding;
    const Interval r = widen({v - spread, v + spread});
    return {std::max(r.lo, -kNoiseRange), std::min(r.hi, kNoiseRange)};
  }

  // The directional derivative over a box of its coordinates: the cell polynomial's, in each
  // lattice cell the box touches (up to two along each axis; more is left to the global
  // bound), joined. The coordinates' derivatives hold over the whole box, so over each piece.
  SlopeInterval slope(const Box& box, Interval dx, Interval dy, Interval dz) const override {
    const Interval global = lipschitz_times(kNoiseLipschitz, dx, dy, dz);
    Interval pieces[3][2];
    int count[3];
    for (int a = 0; a < 3; ++a) {
      const Interval r{box.lo[a], box.hi[a]};
      if (!std::isfinite(r.lo) || !std::isfinite(r.hi)) return {interval(box), global};
      const double cell = std::floor(r.lo), top = std::floor(r.hi);
      if (top == cell) {
        pieces[a][0] = r, count[a] = 1;
      } else if (top == cell + 1) {
        // The lower piece may include the cell's top edge (its polynomial there is the upper
        // cell's at 0): a superset, without a nextafter call.
        pieces[a][0] = {r.lo, top}, pieces[a][1] = {top, r.hi}, count[a] = 2;
      } else {
        return {interval(box), global};
      }
    }
    ValueSlope joined(0.0);
    bool first = true;
    for (int i = 0; i < count[0]; ++i)
      for (int j = 0; j < count[1]; ++j)
        for (int k = 0; k < count[2]; ++k) {
          const ValueSlope n =
              gradient_noise(ValueSlope(pieces[0][i], dx), ValueSlope(pieces[1][j], dy),
                             ValueSlope(pieces[2][k], dz), shift_);
          joined = first ? n : ValueSlope(hull(joined.v, n.v), hull(joined.d, n.d));
          first = false;
        }
    // The polynomial's range bounds the exact noise; the rounded one may stray by this much.
    joined.v = {joined.v.lo - kNoiseRounding, joined.v.hi + kNoiseRounding};
    return {joined.v, std::isfinite(global.lo) ? intersect(global, joined.d) : global};
  }

  double detail_wavelength() const override { return 1; }  // the unit lattice
  double lipschitz(const Box&) const override { return kNoiseLipschitz; }

 private:
  LatticeShift shift_;
  PrimitiveArguments arguments_;
};

[[maybe_unused]] const bool registered = register_scene_function(
    {"noise",
     {{"frequency", ArgumentKind::Number, 1.0}, {"seed", ArgumentKind::Integer, 0.0}},
     [](const PrimitiveArguments& a) {
       if (!(a.number("frequency") > 0))
         throw ArgumentError(0,
                             "frequency must be > 0, got " + format_number(a.number("frequency")));
       return noise(a.number("frequency"), a.integer("seed"));
     }});

}  // namespace

Field gradient_noise_field(LatticeShift shift) {
  return primitive_field(std::make_shared<GradientNoise>(shift));
}

Field noise(double frequency, int seed) {
  // A seed shifts the lattice hash by whole cells (an unrelated-looking pattern: the hash
  // has no structure at that scale) and keeps the coordinates small.
  const auto shift = [&](long long k) { return int(((seed * k) % 289 + 289) % 289); };
  const Field n = gradient_noise_field({shift(37), shift(71), shift(13)});
  return remap(n, Field::x() * frequency, Field::y() * frequency, Field::z() * frequency);
}

}  // namespace asperity
