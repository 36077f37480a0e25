// The cellular (Worley) noise primitive (noise/cellular.h): F1, the look of stones and
// scales, or F2 − F1, which is 0 on the cells' borders and makes cobbles and mortar. F1 is
// 1-Lipschitz, F2 − F1 at most 2-Lipschitz (noise/cellular.h says why).
#include <algorithm>
#include <cmath>

#include "asperity/field/primitive.h"
#include "asperity/field/semantics.h"
#include "asperity/noise/cellular.h"
#include "asperity/noise/noise_batch.h"

namespace asperity {

namespace {

class Cellular final : public Primitive {
 public:
  enum class Kind { F1, F2MinusF1 };

  Cellular(LatticeShift shift, Kind kind)
      : shift_(shift),
        kind_(kind),
        arguments_{{"shift", Vec3{double(shift.x), double(shift.y), double(shift.z)}},
                   {"kind", std::string(kind == Kind::F1 ? "f1" : "f2-f1")},
                   // for the exporters' twins
                   {"margin", kCellularMargin},
                   {"scale", kCellularScale},
                   {"start", kCellularStart}} {}

  std::string_view name() const override { return "cellular"; }
  const PrimitiveArguments& arguments() const override { return arguments_; }

  double value(Vec3 p) const override {
    const CellularDistances d = cellular_distances(p, shift_);
    return kind_ == Kind::F1 ? d.f1 : d.f2 - d.f1;
  }

  // cellular_distances in SIMD lanes (noise_batch.h), the same values.
  void values(const float* x, const float* y, const float* z, float* out,
              std::size_t n) const override {
    cellular_batch(x, y, z, out, n, shift_, kind_ == Kind::F2MinusF1);
  }

  // The search on values; the distances to the two winning points again on duals.
  Dual gradient(const Dual& x, const Dual& y, const Dual& z) const override {
    const CellularNearest n = nearest({x.v, y.v, z.v});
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
    const double m = kCellularMargin;
    const double top = kind_ == Kind::F1 ? std::sqrt(3.0) * (1 - m)
                                         : std::sqrt((1.5 - m) * (1.5 - m) + 2 * (1 - m) * (1 - m));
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
  CellularNearest nearest(Vec3 p) const { return cellular_nearest(p, shift_); }

  LatticeShift shift_;
  Kind kind_;
  PrimitiveArguments arguments_;
};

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
