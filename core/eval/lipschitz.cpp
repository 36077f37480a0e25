#include "asperity/eval/lipschitz.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/tape.h"

namespace asperity {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// What the analysis knows of one subexpression: a bound, and for affine subexpressions
// (coordinates, constants and their linear combinations) the exact gradient.
struct Slope {
  double lambda = 0;
  bool affine = false;
  Vec3 gradient;

  static Slope exact(Vec3 g) { return {length(g), true, g}; }
  static Slope bound(double l) { return {l, false, {}}; }
};

// A bound for the vector map p ↦ (s_1(p), …, s_k(p)) in the Euclidean norm: the exact matrix
// norm of the Jacobian when every component is affine, otherwise sqrt(Σ λ_i²).
double vector_lipschitz(std::initializer_list<Slope> components) {
  bool all_affine = true;
  for (const Slope& s : components) all_affine = all_affine && s.affine;
  if (all_affine) {
    Mat3 j;
    j.m.fill(0);
    int row = 0;
    for (const Slope& s : components) {
      j(row, 0) = s.gradient.x, j(row, 1) = s.gradient.y, j(row, 2) = s.gradient.z;
      ++row;
    }
    return spectral_norm(j);
  }
  double sum = 0;
  for (const Slope& s : components) sum += s.lambda * s.lambda;
  return std::sqrt(sum);
}

// 0 · ∞ is 0 here: a constant operand contributes nothing however large its partner's range.
double times(double a, double b) { return (a == 0 || b == 0) ? 0.0 : a * b; }

}  // namespace

double blend_lipschitz(const BlendParams& b, double lambda_a, double lambda_b, Interval fa,
                       Interval fb, bool union_only) {
  const double base = std::max(lambda_a, lambda_b);
  // The reachable range of g = 1 − f/r; a cap keeps the grid finite for unbounded operands
  // (deep inside, f_AB ≈ −R·N follows the components and the partials settle).
  const double u_max = std::min(std::max(1 - fa.lo / b.ra, 0.0), 1e3);
  const double v_max = std::min(std::max(1 - fb.lo / b.rb, 0.0), 1e3);
  if (u_max <= 0 || v_max <= 0) return base;  // the blend region lies outside the domain
  if (!union_only && b.ra != b.rb && fa.hi >= b.ra && fb.hi >= b.rb) return kInf;

  constexpr int kSteps = 400;
  double sup = 0;
  for (int i = 1; i <= kSteps; ++i) {
    const double s = double(i) / kSteps;
    const double u = u_max * s * s * s;  // dense near g = 0, where the partials change fastest
    for (int j = 1; j <= kSteps; ++j) {
      const double t = double(j) / kSteps;
      const double v = v_max * t * t * t;
      const double r = (b.ra * u + b.rb * v) / (u + v);
      const double n = std::pow(std::pow(u, b.p) + std::pow(v, b.p), 1 / b.p);
      const double f = r * (1 - n);
      if (union_only && !(f < std::min(b.ra * (1 - u), b.rb * (1 - v)))) continue;
      const double w = (u + v) * (u + v);
      const double r_u = (b.ra - b.rb) * v / w, r_v = (b.rb - b.ra) * u / w;
      const double n_u = std::pow(u / n, b.p - 1), n_v = std::pow(v / n, b.p - 1);
      const double df_dfa = std::abs(r_u * (1 - n) - r * n_u) / b.ra;
      const double df_dfb = std::abs(r_v * (1 - n) - r * n_v) / b.rb;
      sup = std::max(sup, times(df_dfa, lambda_a) + times(df_dfb, lambda_b));
    }
  }
  return std::max(base, 1.05 * sup);
}

double lipschitz_bound(const Field& f, const Box& domain) {
  const Tape ssa = compile_ssa(f);
  PointEvaluator ranges_eval(ssa);
  const std::vector<Interval> range = ranges_eval.interval_registers(domain);
  std::vector<Slope> slope(ssa.registers);
  slope[Tape::kX] = Slope::exact({1, 0, 0});
  slope[Tape::kY] = Slope::exact({0, 1, 0});
  slope[Tape::kZ] = Slope::exact({0, 0, 1});

  for (const Instr& ins : ssa.code) {
    const Slope& a = slope[ins.in[0]];
    const Slope& b = slope[ins.in[1]];
    const Interval ra = range[ins.in[0]], rb = range[ins.in[1]];
    Slope s;
    switch (ins.op) {
      case Op::Const: s = Slope::exact({0, 0, 0}); break;
      case Op::Add:
        s = (a.affine && b.affine) ? Slope::exact(a.gradient + b.gradient)
                                   : Slope::bound(a.lambda + b.lambda);
        break;
      case Op::Sub:
        s = (a.affine && b.affine) ? Slope::exact(a.gradient - b.gradient)
                                   : Slope::bound(a.lambda + b.lambda);
        break;
      case Op::Neg: s = a.affine ? Slope::exact(-a.gradient) : Slope::bound(a.lambda); break;
      case Op::Mul: {
        const bool a_const = a.affine && a.lambda == 0, b_const = b.affine && b.lambda == 0;
        if (b_const && a.affine)
          s = Slope::exact(a.gradient * rb.lo);
        else if (a_const && b.affine)
          s = Slope::exact(b.gradient * ra.lo);
        else
          s = Slope::bound(times(ra.magnitude(), b.lambda) + times(rb.magnitude(), a.lambda));
        break;
      }
      case Op::Div: {
        const double inv = 1 / rb.mignitude();
        s = Slope::bound(times(a.lambda, inv) + times(times(ra.magnitude(), b.lambda), inv * inv));
        break;
      }
      case Op::Square: s = Slope::bound(times(2 * ra.magnitude(), a.lambda)); break;
      case Op::Sqrt:
        s = Slope::bound(times(a.lambda, 0.5 / std::sqrt(std::max(ra.lo, 0.0))));
        break;
      case Op::Exp: s = Slope::bound(times(a.lambda, std::exp(ra.hi))); break;
      case Op::Log: s = Slope::bound(times(a.lambda, 1 / std::max(ra.lo, 0.0))); break;
      case Op::Sin:
      case Op::Cos:
      case Op::Abs: s = Slope::bound(a.lambda); break;
      case Op::Floor: s = Slope::bound(a.lambda == 0 ? 0 : kInf); break;
      case Op::Min:
      case Op::Max: s = Slope::bound(std::max(a.lambda, b.lambda)); break;
      case Op::Atan2: {
        // |∇atan2(y, x)| = 1/r: the vector rule over (y, x) divided by the least radius.
        const double r_min = std::sqrt(square(ra).lo + square(rb).lo);
        s = Slope::bound(times(vector_lipschitz({a, b}), 1 / r_min));
        break;
      }
      case Op::Select: {
        const Interval c = ra;
        if (c.hi < 0)
          s = Slope::bound(b.lambda);
        else if (c.lo >= 0)
          s = Slope::bound(slope[ins.in[2]].lambda);
        else
          s = Slope::bound(kInf);  // may jump where the condition changes sign
        break;
      }
      case Op::Length:
        s = Slope::bound(ins.arity == 2 ? vector_lipschitz({a, b})
                                        : vector_lipschitz({a, b, slope[ins.in[2]]}));
        break;
      case Op::Primitive: {
        // The primitive's bound in its coordinates over their ranges, times the coordinate
        // map's (a Lipschitz function of a Lipschitz map).
        const double own = ins.primitive->lipschitz(box_of(ra, rb, range[ins.in[2]]));
        s = Slope::bound(times(own, vector_lipschitz({a, b, slope[ins.in[2]]})));
        break;
      }
      case Op::Blend:
      case Op::BlendUnion:
        s = Slope::bound(blend_lipschitz({ins.imm[0], ins.imm[1], ins.imm[2]}, a.lambda, b.lambda,
                                         ra, rb, ins.op == Op::BlendUnion));
        break;
      case Op::LipschitzHint: {
        const double hinted =
            ins.imm[0] * vector_lipschitz({slope[ins.in[1]], slope[ins.in[2]], slope[ins.in[3]]});
        s = a.affine ? a : Slope::bound(std::min(a.lambda, hinted));
        break;
      }
      default: s = Slope::bound(kInf); break;
    }
    if (std::isnan(s.lambda)) s = Slope::bound(kInf);
    slope[ins.out] = s;
  }
  return slope[ssa.result].lambda;
}

}  // namespace asperity
