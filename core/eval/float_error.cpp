#include "asperity/eval/float_error.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/field/fillet.h"
#include "asperity/field/primitive.h"

namespace asperity {

namespace {

constexpr double kUlp = 0x1p-24;  // float's relative rounding (half an ulp of 1 is 2^-24)
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

double float_step_rounding(const Instr& ins, const std::vector<Interval>& r, Interval exact) {
  double rounding = 4 * kUlp * exact.magnitude() + 0x1p-126;
  if (ins.op == Op::Primitive)
    rounding += ins.primitive->float_error(exact.magnitude());  // its own formula's
  // length() squares its operands inside: below 2^-63 those squares underflow float.
  if (ins.op == Op::Length) rounding += 2 * 0x1p-63;
  // The fillets round inside at the scale of their operands and radius (r − ‖(r − a, r − b)‖
  // cancels near the surface).
  if (is_fillet_union(ins.op))
    rounding +=
        16 * kUlp * (ins.imm[0] + std::max(r[ins.in[0]].magnitude(), r[ins.in[1]].magnitude()));
  if (ins.op == Op::Blend || ins.op == Op::BlendUnion) {
    // 1 − f/r rounds to ulps of 1 + |f|/r, the norm N keeps that, and R·(1 − N) scales it by
    // R ≤ max r (R itself, a weighted mean of the radii, is only known to lie between them).
    // N's powers g^p underflow float below g = 2^(−126/p), which leaves N off by up to 2g.
    const double ra = ins.imm[0], rb = ins.imm[1], degree = ins.imm[2];
    const double f = std::max(r[ins.in[0]].magnitude(), r[ins.in[1]].magnitude());
    rounding +=
        std::max(ra, rb) * (64 * kUlp * (1 + f / std::min(ra, rb)) + 2 * std::exp2(-126 / degree));
  }
  return rounding;
}

double float_error_bound(const Tape& ssa, const Box& box) {
  PointEvaluator ranges_eval(ssa);
  const std::vector<Interval> exact_range = ranges_eval.interval_registers(box);
  // The float operands lie within their error of the exact ones: ranges widened by it.
  std::vector<double> e(ssa.registers, 0.0);
  std::vector<Interval> r(ssa.registers);
  const auto widened = [&](std::uint32_t k) {
    return sanitize({exact_range[k].lo - e[k], exact_range[k].hi + e[k]});
  };
  e[Tape::kX] = kUlp * std::max(std::abs(box.lo.x), std::abs(box.hi.x));
  e[Tape::kY] = kUlp * std::max(std::abs(box.lo.y), std::abs(box.hi.y));
  e[Tape::kZ] = kUlp * std::max(std::abs(box.lo.z), std::abs(box.hi.z));
  for (std::uint32_t k : {Tape::kX, Tape::kY, Tape::kZ}) r[k] = widened(k);
  for (const Instr& ins : ssa.code) {
    const double ea = e[ins.in[0]], eb = ins.arity > 1 ? e[ins.in[1]] : 0.0,
                 ec = ins.arity > 2 ? e[ins.in[2]] : 0.0;
    const Interval a = r[ins.in[0]], b = ins.arity > 1 ? r[ins.in[1]] : Interval{0, 0};
    double err = kInf;  // from the operands
    switch (ins.op) {
      case Op::Const: err = 0; break;
      case Op::Neg:
      case Op::Abs:
      case Op::Sin:
      case Op::Cos:
      case Op::LipschitzHint: err = ea; break;  // 1-Lipschitz (the hint: the identity)
      case Op::Add:
      case Op::Sub: err = ea + eb; break;
      case Op::Min:
      case Op::Max: err = std::max(ea, eb); break;
      case Op::Mul: err = b.magnitude() * ea + a.magnitude() * eb + ea * eb; break;
      case Op::Div: {
        const double below = b.mignitude();  // of the float divisor's range
        if (below > 0) err = (ea + (a.magnitude() / below) * eb) / below;
        break;
      }
      case Op::Square: err = 2 * a.magnitude() * ea + ea * ea; break;
      case Op::Sqrt:  // |√u − √v| ≤ √|u − v|, and ≤ |u − v|/(2√min) away from 0
        err = a.lo > 0 ? std::min(std::sqrt(ea), ea / (2 * std::sqrt(a.lo))) : std::sqrt(ea);
        break;
      case Op::Exp: err = std::exp(a.hi) * ea; break;
      case Op::Log:
        if (a.lo > 0) err = ea / a.lo;
        break;
      case Op::Floor:  // exact in float; the operand's error can move it across an integer
        err = std::floor(a.lo) == std::floor(a.hi) ? 0.0 : ea + 1;
        break;
      case Op::Atan2: {  // (1/ρ)-Lipschitz in (y, x), ρ the distance from the origin, but
                         // across its cut (y = 0, x < 0) the float result may land 2π away
        const double rho = std::hypot(a.mignitude(), b.mignitude());
        if (rho > 0) err = (ea + eb) / rho + (meets_atan2_cut(a, b) ? 2 * M_PI : 0.0);
        break;
      }
      case Op::Select: {
        const Interval cond = r[ins.in[0]], yes = r[ins.in[1]], no = r[ins.in[2]];
        if (cond.hi < 0)
          err = eb;
        else if (cond.lo >= 0)
          err = ec;
        else  // the float condition may pick the other branch
          err = std::max(eb, ec) + (yes - no).magnitude();
        break;
      }
      case Op::Length: err = ea + eb + ec; break;  // 1-Lipschitz in the vector
      case Op::Primitive: {
        const Interval c = r[ins.in[2]];
        const double lambda = ins.primitive->lipschitz({{a.lo, b.lo, c.lo}, {a.hi, b.hi, c.hi}});
        if (std::isfinite(lambda)) err = lambda * std::sqrt(ea * ea + eb * eb + ec * ec);
        break;
      }
      case Op::Blend:
      case Op::BlendUnion: {  // sup |∂/∂f_A| and sup |∂/∂f_B| over the operands' ranges
        const BlendParams params{ins.imm[0], ins.imm[1], ins.imm[2]};
        const bool union_only = ins.op == Op::BlendUnion;
        const double da = blend_lipschitz(params, 1, 0, a, b, union_only);
        const double db = blend_lipschitz(params, 0, 1, a, b, union_only);
        err = (ea > 0 ? da * ea : 0.0) + (eb > 0 ? db * eb : 0.0);
        break;
      }
      // f is 1-Lipschitz in (a, b): in the Euclidean norm for the round union (its partials
      // are a unit vector or the min's), in the maximum norm for the smooth one (they sum to 1).
      case Op::RoundUnion: err = std::hypot(ea, eb); break;
      case Op::SmoothUnion: err = std::max(ea, eb); break;
      default: break;  // X, Y, Z, Remap: not in an SSA tape's code
    }
    // The step rounds the result of float operands, which lies within err of the exact one.
    const Interval result = exact_range[ins.out];
    const double rounding = float_step_rounding(ins, r, {result.lo - err, result.hi + err});
    e[ins.out] = std::isfinite(err + rounding) ? err + rounding : kInf;
    r[ins.out] = widened(ins.out);
  }
  return e[ssa.result];
}

}  // namespace asperity
