// The escape-time primitive of a linear fractal (core/fractal/rifs.h, Hart 1995 §2.2): the
// discrete count of levels of the ball hierarchy, or its continuous version (Eq. 14).
#include <algorithm>
#include <cmath>

#include "asperity/field/primitive.h"
#include "asperity/field/semantics.h"
#include "asperity/fractal/fields.h"
#include "asperity/fractal/rifs.h"

namespace asperity {

namespace {

class EscapeTime final : public Primitive {
 public:
  EscapeTime(std::shared_ptr<const Rifs> system, int depth, bool continuous)
      : system_(*system),
        depth_(depth),
        continuous_(continuous),
        arguments_{{"system", std::move(system)},
                   {"depth", double(depth)},
                   {"continuous", continuous ? 1.0 : 0.0}} {}

  std::string_view name() const override { return "escape"; }
  const PrimitiveArguments& arguments() const override { return arguments_; }

  double value(Vec3 p) const override { return search(p).value; }

  // The search runs on values; the winning branch is then re-evaluated on duals.
  Dual gradient(const Dual& x, const Dual& y, const Dual& z) const override {
    const Rifs& s = system_;
    const Vec3 c = s.bound().center;
    const EscapeResult e = search({x.v, y.v, z.v});
    if (!continuous_ || e.discrete == 0 || e.exit_map < 0)
      return Dual(e.value);  // piecewise constant here
    const auto apply = [](const AffineMap& w, Dual(&v)[3]) {
      Dual r[3];
      for (int row = 0; row < 3; ++row)
        r[row] = v[0] * w.m(row, 0) + v[1] * w.m(row, 1) + v[2] * w.m(row, 2) + w.t[row];
      for (int k = 0; k < 3; ++k) v[k] = r[k];
    };
    Dual v[3] = {x, y, z};
    for (int i : e.path) apply(s.inverse(i), v);
    const Dual ry = semantics::length(v[0] - c.x, v[1] - c.y, v[2] - c.z);
    apply(s.inverse(e.exit_map), v);
    const Dual rz = semantics::length(v[0] - c.x, v[1] - c.y, v[2] - c.z);
    const Dual res = (Dual(std::log(s.bound().radius)) - log(ry)) / (log(rz) - log(ry));
    if (!(res.v > 0 && res.v < 1)) return Dual(e.value);  // clamped
    return Dual(double(e.discrete - 1)) + res;
  }

  // 0 wherever the box misses B, otherwise anything up to the cap.
  Interval interval(const Box& box) const override {
    const Ball& B = system_.bound();
    const auto gap = [](double lo, double hi, double c) { return std::max({lo - c, c - hi, 0.0}); };
    const double dx = gap(box.lo.x, box.hi.x, B.center.x), dy = gap(box.lo.y, box.hi.y, B.center.y),
                 dz = gap(box.lo.z, box.hi.z, B.center.z);
    if (std::sqrt(dx * dx + dy * dy + dz * dz) > B.radius) return {0, 0};
    return {0, depth_ + 2.0};
  }

  double lipschitz(const Box&) const override { return INFINITY; }  // it counts levels: it jumps

  // The same search with the maps that cannot be followed from the box cut.
  std::shared_ptr<const Primitive> restricted(const Box& box) const override {
    auto cuts = escape_cuts(system_, box, depth_);
    if (!cuts) return nullptr;
    auto narrow = std::make_shared<EscapeTime>(*this);
    narrow->cuts_ = std::move(cuts);
    // The box is part of its identity (fields are hash-consed by their arguments).
    narrow->arguments_.add("within_lo", box.lo);
    narrow->arguments_.add("within_hi", box.hi);
    return narrow;
  }

 private:
  EscapeResult search(Vec3 p) const {
    return escape_time(system_, p, depth_, continuous_, cuts_.get());
  }

  const Rifs& system_;  // kept alive by arguments_
  int depth_;
  bool continuous_;
  PrimitiveArguments arguments_;
  std::shared_ptr<const EscapeCuts> cuts_;  // null: every map from the root
};

[[maybe_unused]] const bool registered = register_scene_function(
    {"escape",
     {{"system", ArgumentKind::System},
      {"depth", ArgumentKind::Integer, 12.0},
      {"continuous", ArgumentKind::Integer, 1.0}},
     [](const PrimitiveArguments& a) {
       if (a.integer("depth") < 1 || a.integer("depth") > kMaxFractalDepth)
         throw ArgumentError(1, "depth must be from 1 to " + std::to_string(kMaxFractalDepth));
       if (a.integer("continuous") != 0 && a.integer("continuous") != 1)
         throw ArgumentError(2, "continuous must be 0 or 1");
       return escape_field(a.system("system"), a.integer("depth"), a.integer("continuous") == 1);
     }});

}  // namespace

Field escape_field(std::shared_ptr<const Rifs> system, int depth, bool continuous) {
  return primitive_field(std::make_shared<EscapeTime>(std::move(system), depth, continuous));
}

}  // namespace asperity
