// The iterative-count primitive of q(z) = z² + c (core/fractal/julia.h; Hart 1995, §1): a
// step function of (x, y), so its gradient is 0 and its Lipschitz bound infinite.
#include <cmath>

#include "asperity/field/primitive.h"
#include "asperity/fractal/fields.h"
#include "asperity/fractal/julia.h"

namespace asperity {

namespace {

class JuliaEscape final : public Primitive {
 public:
  JuliaEscape(double c_re, double c_im, double epsilon)
      : c_re_(c_re),
        c_im_(c_im),
        epsilon_(epsilon),
        arguments_{{"c_re", c_re}, {"c_im", c_im}, {"epsilon", epsilon}} {}

  std::string_view name() const override { return "julia_escape"; }
  const PrimitiveArguments& arguments() const override { return arguments_; }

  double value(Vec3 p) const override { return julia_escape(p.x, p.y, c_re_, c_im_, epsilon_); }
  Dual gradient(const Dual& x, const Dual& y, const Dual&) const override {
    return Dual(value({x.v, y.v, 0}));
  }
  Interval interval(const Box&) const override { return {0, double(kJuliaDepth)}; }
  double lipschitz(const Box&) const override { return INFINITY; }

 private:
  double c_re_, c_im_, epsilon_;
  PrimitiveArguments arguments_;
};

[[maybe_unused]] const bool registered = register_scene_function(
    {"julia_escape",
     {{"c", ArgumentKind::Vector, Vec3{}}, {"epsilon", ArgumentKind::Number, 1e-4}},
     [](const PrimitiveArguments& a) {
       if (!(a.number("epsilon") > 0 && a.number("epsilon") < 1))
         throw ArgumentError(1, "epsilon must be in (0, 1)");
       if (a.vector("c").z != 0) throw ArgumentError(0, "c is a complex number [re, im, 0]");
       return julia_escape_field(a.vector("c").x, a.vector("c").y, a.number("epsilon"));
     }});

}  // namespace

Field julia_escape_field(double c_re, double c_im, double epsilon) {
  return primitive_field(std::make_shared<JuliaEscape>(c_re, c_im, epsilon));
}

}  // namespace asperity
