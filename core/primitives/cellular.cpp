// Cellular (Worley) noise: F1, the distance to the nearest of a set of feature points, one
// in each unit lattice cell, or F2 − F1, the gap to the second nearest (Worley 1996). F1 is
// the look of stones and scales; F2 − F1 is 0 on the cells' borders, which makes cobbles and
// mortar.
//
// The feature point of cell c (integers) is c + o(c), o's components from the lattice hash
// of core/noise/noise.h, h = P(P(P(X) + Y) + Z) with X = (c_x mod 289 + seed shift) mod 289,
// and P(h + 1), P(h + 2), mapped onto [m, 1 − m] by (h·s) + m, s = (1 − 2m)/288. Only the 27
// cells around the point's own are searched, which is exact when m ≥ 2 − √3 ≈ 0.268:
//   - any feature point outside the 3×3×3 block is at least 1 + m + δ away, δ the point's
//     distance to the nearest face of its cell along the axis it lies outside on;
//   - the own cell's point is within √3·(1 − m) (each component within 1 − m), which is
//     ≤ 1 + m for m ≥ 2 − √3;
//   - the neighbour across the face nearest to the point (at δ_min) is within
//     √((1 − m + δ_min)² + 2(1 − m)²) ≤ 1 + m + δ_min, again for m ≥ 2 − √3.
// So the two nearest points are always among the 27, F1 and F2 are the true ones of the
// point set, and both are continuous and 1-Lipschitz (a k-th smallest of 1-Lipschitz
// distances); F2 − F1 is then at most 2-Lipschitz. m = 0.27.
//
// The search runs in a fixed order (x outermost, offsets −1, 0, 1) with f2 = min(f2,
// max(f1, d)), f1 = min(f1, d) from f1 = f2 = 100, which the POV-Ray twin
// (exporters/povray/pov_primitives.cpp) repeats operation for operation.
#include <algorithm>
#include <cmath>

#include "asperity/field/primitive.h"
#include "asperity/field/semantics.h"
#include "asperity/noise/noise.h"

namespace asperity {

namespace {

using noise_detail::floor_exact;
using noise_detail::mod289;
using noise_detail::permute;

class Cellular final : public Primitive {
 public:
  enum class Kind { F1, F2MinusF1 };

  // The jitter margin m (see above) and the hash's scale s = (1 − 2m)/288.
  static constexpr double kMargin = 0.27;
  static constexpr double kScale = (1 - 2 * kMargin) / 288;
  static constexpr double kStart = 100;  // f1 and f2 before the first cell: above any distance

  Cellular(LatticeShift shift, Kind kind)
      : shift_(shift),
        kind_(kind),
        arguments_{{"shift", Vec3{double(shift.x), double(shift.y), double(shift.z)}},
                   {"kind", std::string(kind == Kind::F1 ? "f1" : "f2-f1")},
                   // for the exporters' twins
                   {"margin", kMargin},
                   {"scale", kScale},
                   {"start", kStart}} {}

  std::string_view name() const override { return "cellular"; }
  const PrimitiveArguments& arguments() const override { return arguments_; }

  double value(Vec3 p) const override {
    const Nearest n = nearest(p);
    return kind_ == Kind::F1 ? n.f1 : n.f2 - n.f1;
  }

  // The search on values; the distances to the two winning points again on duals.
  Dual gradient(const Dual& x, const Dual& y, const Dual& z) const override {
    const Nearest n = nearest({x.v, y.v, z.v});
    if (n.first < 0 || n.second < 0)
      return Dual(kind_ == Kind::F1 ? n.f1 : n.f2 - n.f1);  // NaN coordinates
    const auto distance = [&](Vec3 q) { return semantics::length(x - q.x, y - q.y, z - q.z); };
    const Dual d1 = distance(n.points[n.first]);
    return kind_ == Kind::F1 ? d1 : distance(n.points[n.second]) - d1;
  }

  // The value at the centre ± λ times the half-diagonal, within the range: F1 ≤ √3·(1 − m)
  // (the own cell's point), F2 ≤ √((1.5 − m)² + 2(1 − m)²) (the neighbour's, δ ≤ ½).
  Interval interval(const Box& box) const override {
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(box.lo[a]) || !std::isfinite(box.hi[a])) return Interval::everything();
    const Interval x{box.lo.x, box.hi.x}, y{box.lo.y, box.hi.y}, z{box.lo.z, box.hi.z};
    const double half_diagonal =
        0.5 * std::sqrt(x.width() * x.width() + y.width() * y.width() + z.width() * z.width());
    const double top =
        kind_ == Kind::F1
            ? std::sqrt(3.0) * (1 - kMargin)
            : std::sqrt((1.5 - kMargin) * (1.5 - kMargin) + 2 * (1 - kMargin) * (1 - kMargin));
    if (!std::isfinite(half_diagonal)) return {0, top};
    const double c = value({x.mid(), y.mid(), z.mid()});
    // The computed value strays from the exact one by the rounding of x − (c + o), a few
    // ulps of the coordinates, and of the squares and root after it.
    const double magnitude = std::max({x.magnitude(), y.magnitude(), z.magnitude()});
    const double rounding = 1e-14 + 16 * std::numeric_limits<double>::epsilon() * magnitude;
    const double spread = lipschitz(box) * half_diagonal + rounding;
    return {std::max(c - spread, -rounding), std::min(c + spread, top + rounding)};
  }

  double detail_wavelength() const override { return 1; }  // the unit lattice
  double lipschitz(const Box&) const override { return kind_ == Kind::F1 ? 1 : 2; }

 private:
  struct Nearest {
    double f1 = kStart, f2 = kStart;
    int first = -1, second = -1;  // which of points[] attain them
    Vec3 points[27];
  };

  // The 27 candidates in the order the twin visits them, with the running (f1, f2).
  Nearest nearest(Vec3 p) const {
    Nearest n;
    const double ix = floor_exact(p.x), iy = floor_exact(p.y), iz = floor_exact(p.z);
    int k = 0;
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int c = -1; c <= 1; ++c, ++k) {
          const double cx = ix + double(a), cy = iy + double(b), cz = iz + double(c);
          const int h = permute(
              permute(permute((mod289(cx) + shift_.x) % 289) + (mod289(cy) + shift_.y) % 289) +
              (mod289(cz) + shift_.z) % 289);
          const Vec3 q{cx + offset(h), cy + offset(permute(h + 1)), cz + offset(permute(h + 2))};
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

  static double offset(int h) { return double(h) * kScale + kMargin; }

  LatticeShift shift_;
  Kind kind_;
  PrimitiveArguments arguments_;
};

static_assert(Cellular::kMargin >= 0.2679491924311228,
              "the 27-cell search is exact only for m >= 2 - sqrt(3)");

[[maybe_unused]] const bool registered = register_scene_function(
    {"cellular",
     {{"frequency", ArgumentKind::Number, 1.0},
      {"seed", ArgumentKind::Integer, 0.0},
      {"kind", ArgumentKind::Word, std::string("f1")}},
     [](const PrimitiveArguments& a) {
       const double frequency = a.number("frequency");
       if (!(frequency > 0))
         throw ArgumentError(0, "frequency must be > 0, got " + format_number(frequency));
       const std::string& kind = a.word("kind");
       if (kind != "f1" && kind != "f2-f1")
         throw ArgumentError(2, "kind must be \"f1\" or \"f2-f1\", got \"" + kind + "\"");
       // Seeds shift the lattice hash by whole cells, as the gradient noise's do (other
       // multipliers, so that noise and cells of one seed are unrelated).
       const int seed = a.integer("seed");
       const auto shift = [&](long long k) { return int(((seed * k) % 289 + 289) % 289); };
       const Field cells = primitive_field(std::make_shared<Cellular>(
           LatticeShift{shift(53), shift(97), shift(29)},
           kind == "f1" ? Cellular::Kind::F1 : Cellular::Kind::F2MinusF1));
       return remap(cells, Field::x() * frequency, Field::y() * frequency, Field::z() * frequency);
     }});

}  // namespace

}  // namespace asperity
