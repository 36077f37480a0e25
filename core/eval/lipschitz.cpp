#include "asperity/eval/lipschitz.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/tape.h"
#include "asperity/field/fillet.h"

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
  if (!(b.p >= 1)) return kInf;  // below 1 the norm's partials grow without limit at g → 0
  if (b.ra > b.rb)
    return blend_lipschitz({b.rb, b.ra, b.p}, lambda_b, lambda_a, fb, fa, union_only);
  const double base = std::max(lambda_a, lambda_b);
  const double u_lo = std::max(1 - fa.hi / b.ra, 0.0), u_hi = std::max(1 - fa.lo / b.ra, 0.0);
  const double v_lo = std::max(1 - fb.hi / b.rb, 0.0), v_hi = std::max(1 - fb.lo / b.rb, 0.0);
  if (u_hi <= 0 || v_hi <= 0) return base;  // the blend region lies outside the domain
  const double rho_a = lambda_a / b.ra, rho_b = lambda_b / b.rb, dr = b.rb - b.ra;
  const double s_lo = u_lo + v_lo;  // s = u + v over the domain
  if (!union_only && dr > 0 && s_lo == 0) return kInf;
  auto c = [&](double t) { return std::pow(std::pow(1 - t, b.p) + std::pow(t, b.p), 1 / b.p); };
  auto n_u = [&](double t) { return std::pow((1 - t) / c(t), b.p - 1); };
  auto n_v = [&](double t) { return std::pow(t / c(t), b.p - 1); };
  auto h = [&](double t) { return (c(t) - (1 - t)) / t; };  // rising, for t > 0
  auto k = [&](double t) { return (c(t) - t) / (1 - t); };  // falling, for t < 1
  const double near_edge = s_lo > 0 ? dr / s_lo : kInf;     // dr·(1/s − c) ≤ dr/s
  constexpr int kPieces = 4096;
  double sup = 0;
  for (int i = 0; i < kPieces; ++i) {
    const double t0 = double(i) / kPieces, t1 = double(i + 1) / kPieces;
    const double first = (b.ra + dr * t1) * (n_u(t0) * rho_a + n_v(t1) * rho_b);
    double cross = 0;  // dr·|1 − N|/s·(t·ρ_A + (1 − t)·ρ_B)
    if (dr > 0) {
      const double c_hi = std::max(c(t0), c(t1));
      // dr·|1 − N|/s: inside N ≤ 1 it is dr·(1/s − c), beyond it dr·(c − 1/s).
      const double inner = union_only ? std::min(b.ra * h(t1), near_edge) : near_edge;
      const double outer = union_only ? std::min(dr * c_hi, b.rb * k(t0)) : dr * c_hi;
      const double w = std::max(t0 * rho_a + (1 - t0) * rho_b, t1 * rho_a + (1 - t1) * rho_b);
      cross = std::max(inner, outer) * w;
    }
    sup = std::max(sup, first + cross);
  }
  return std::max(base, sup * (1 + 1e-12));
}

namespace {

// The bound of every register of the SSA tape over the domain.
std::vector<Slope> register_slopes(const Tape& ssa, const Box& domain) {
  PointEvaluator ranges_eval(ssa);
  const std::vector<Interval> range = ranges_eval.interval_registers(domain);
  std::vector<Slope> slope(ssa.registers);
  slope[Tape::kX] = Slope::exact({1, 0, 0});
  slope[Tape::kY] = Slope::exact({0, 1, 0});
  slope[Tape::kZ] = Slope::exact({0, 0, 1});
  std::vector<const Instr*> producer(ssa.registers, nullptr);
  for (const Instr& ins : ssa.code) producer[ins.out] = &ins;
  // log(e^u + e^v), the soft minimum and maximum of Fidget's and MPR's models: its gradient
  // (e^u·∇u + e^v·∇v)/(e^u + e^v) averages ∇u and ∇v, so its bound is the larger of theirs —
  // which the rule for log cannot see where the sum's range nears 0 (e^u underflows).
  const auto log_sum_exp = [&](const Instr& log) -> double {
    const Instr* sum = producer[log.in[0]];
    if (!sum || sum->op != Op::Add) return kInf;
    const Instr *eu = producer[sum->in[0]], *ev = producer[sum->in[1]];
    if (!eu || !ev || eu->op != Op::Exp || ev->op != Op::Exp) return kInf;
    return std::max(slope[eu->in[0]].lambda, slope[ev->in[0]].lambda);
  };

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
      case Op::Log:
        s = Slope::bound(std::min(times(a.lambda, 1 / std::max(ra.lo, 0.0)), log_sum_exp(ins)));
        break;
      case Op::Sin:
      case Op::Cos:
      case Op::Abs: s = Slope::bound(a.lambda); break;
      case Op::Floor: s = Slope::bound(a.lambda == 0 ? 0 : kInf); break;
      case Op::Min:
      case Op::Max: s = Slope::bound(std::max(a.lambda, b.lambda)); break;
      case Op::Atan2: {
        // |∇atan2(y, x)| = 1/r: the vector rule over (y, x) divided by the least radius; but
        // across its cut (y = 0, x < 0) atan2 jumps by 2π, and no bound holds.
        const double r_min = std::sqrt(square(ra).lo + square(rb).lo);
        s = Slope::bound(meets_atan2_cut(ra, rb) ? kInf
                                                 : times(vector_lipschitz({a, b}), 1 / r_min));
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
      case Op::RoundUnion:
      case Op::SmoothUnion:
        s = Slope::bound(fillet_lipschitz(ins.op, a.lambda, b.lambda, ra, rb, ins.imm[0]));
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
  return slope;
}

}  // namespace

double lipschitz_bound(const Field& f, const Box& domain) {
  return lipschitz_bound(compile_ssa(f), domain);
}

double lipschitz_bound(const Tape& ssa, const Box& domain) {
  return register_slopes(ssa, domain)[ssa.result].lambda;
}

double detail_wavelength(const Field& f, const Box& domain) {
  const Tape ssa = compile_ssa(f);
  const std::vector<Slope> slope = register_slopes(ssa, domain);
  double shortest = kInf;
  for (const Instr& ins : ssa.code) {
    if (ins.op != Op::Primitive) continue;
    const double rate = vector_lipschitz({slope[ins.in[0]], slope[ins.in[1]], slope[ins.in[2]]});
    if (rate > 0) shortest = std::min(shortest, ins.primitive->detail_wavelength() / rate);
  }
  return shortest;
}

double resolving_step(const Field& f, const Box& domain) {
  return detail_wavelength(f, domain) / 2;
}

}  // namespace asperity
