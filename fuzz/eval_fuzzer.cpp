// libFuzzer target: random well-typed field graphs through every evaluator. The bytes build a
// graph (coordinates, constants, arithmetic, the unary functions, min/max/select, lengths,
// noise, cellular noise, fBm, shapes, the blend, remaps); at points the bytes choose:
//   - the gradient evaluator's value is the exact evaluator's, bit for bit;
//   - the interval over a small box around the point contains the exact value;
//   - the float batch evaluator lies in that interval, widened by float rounding of the
//     largest subexpression;
//   - segment tracing's local bounds (eval/slope.h) over that box and a direction hold the
//     value and the gradient evaluator's directional derivative;
//   - the batch lies within float_error_bound (the packet tracer's margin) of the exact value;
//   - the Lipschitz bound over the segment's box holds for the difference quotient along it;
//   - the tape pruned over a box holding the point (eval/prune.h) gives the same bits;
// and nothing crashes, hangs or trips a sanitizer.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/float_error.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/prune.h"
#include "asperity/eval/slope.h"
#include "asperity/eval/tape.h"
#include "asperity/field/blend.h"
#include "asperity/field/fillet.h"
#include "asperity/field/primitive.h"
#include "asperity/field/shapes.h"
#include "asperity/math/dual.h"
#include "asperity/noise/fbm.h"
#include "asperity/noise/noise.h"

namespace {

using namespace asperity;

struct Bytes {
  const std::uint8_t* p;
  std::size_t n;
  unsigned next() { return n ? (--n, *p++) : 0u; }
  double constant() {
    static constexpr double table[] = {0, 1, -1, 0.5, 2, -2, 3.7, -0.25, 1e-3, 10, 0.1, 100};
    return table[next() % std::size(table)];
  }
  double coordinate() { return (double(next()) - 127.5) / 64; }  // about [-2, 2]
};

Field build(Bytes& in, int depth) {
  if (depth >= 7 || in.n == 0) {
    switch (in.next() % 4) {
      case 0: return Field::x();
      case 1: return Field::y();
      case 2: return Field::z();
      default: return in.constant();
    }
  }
  auto sub = [&] { return build(in, depth + 1); };
  switch (in.next() % 30) {
    case 0: return Field::x();
    case 1: return Field::y();
    case 2: return Field::z();
    case 3: return in.constant();
    case 4: return sub() + sub();
    case 5: return sub() - sub();
    case 6: return sub() * sub();
    case 7: return sub() / sub();
    case 8: return -sub();
    case 9: return abs(sub());
    case 10: return sqrt(sub());
    case 11: return square(sub());
    case 12: return sin(sub());
    case 13: return cos(sub());
    case 14: return exp(sub());
    case 15: return log(sub());
    case 16: return floor(sub());
    case 17: return min(sub(), sub());
    case 18: return max(sub(), sub());
    case 19: return atan2(sub(), sub());
    case 20: {
      Field c = sub(), a = sub();
      return select(c, a, sub());
    }
    case 21: return length(sub(), sub());
    case 22: {
      Field a = sub(), b = sub();
      return length(a, b, sub());
    }
    case 23: {
      // An eighth of the noise leaves are cellular noise instead (the same bytes read, so
      // the corpus keeps its meaning elsewhere), built through its scene function.
      const unsigned b = in.next();
      const int seed = int(in.next() % 4);
      if (b < 224) return noise(0.5 + b % 8, seed);
      return find_scene_function("cellular")
          ->build({{"frequency", 0.5 + b % 8},
                   {"seed", double(seed)},
                   {"kind", std::string(b % 2 ? "f1" : "f2-f1")}});
    }
    case 24: {
      FbmParams p;
      p.octaves = 1 + int(in.next() % 4);
      p.frequency = 0.5 + in.next() % 4;
      p.amplitude = 0.1 * (1 + in.next() % 4);
      return fbm(p);
    }
    case 25:
      return sphere(0.1 + in.next() % 16 * 0.1,
                    {in.coordinate(), in.coordinate(), in.coordinate()});
    case 26: return box({0.2 + in.next() % 8 * 0.2, 0.5, 1}, {in.coordinate(), 0, 0});
    case 27: {
      // A quarter are round unions and a quarter smooth ones (field/fillet.h), chosen by bits
      // the radius does not read, so the corpus keeps its meaning.
      const unsigned first = in.next();
      const BlendParams b{0.1 + first % 8 * 0.2, 0.1 + in.next() % 8 * 0.2,
                          double(1 + in.next() % 8)};
      Field a = sub();
      switch (first / 8 % 4) {
        case 2: return round_union(a, sub(), b.ra);
        case 3: return smooth_union(a, sub(), b.ra);
        default: return blended_union(a, sub(), b);
      }
    }
    case 28: return rotate(sub(), {in.coordinate(), in.coordinate(), 1}, in.coordinate());
    default: {
      Field f = sub(), u = sub(), v = sub();
      return remap(f, u, v, sub());
    }
  }
}

const Tape* current_tape = nullptr;  // printed with a failure

[[noreturn]] void fail(const char* what, Vec3 p, double a, double b) {
  std::fprintf(stderr, "eval_fuzzer: %s at (%.17g, %.17g, %.17g): %.17g vs %.17g\n", what, p.x, p.y,
               p.z, a, b);
  if (current_tape) std::fprintf(stderr, "the tape:\n%s", current_tape->listing().c_str());
  __builtin_trap();
}

// The float batch rounds every step to float. The SSA tape's intervals at the point, each
// widened after its rule by that step's rounding (float_step_rounding), hold every value the
// batch can compute there: by induction, a step's float operands lie in their intervals, and
// its result is the exact operation's on them up to its rounding.
// Jumps (floor, a select's switch) and poles need no special case: the widened operand
// interval reaches both sides.
std::vector<Interval> float_intervals(const Tape& ssa, Vec3 p) {
  std::vector<Interval> r(ssa.registers);
  r[Tape::kX] = p.x, r[Tape::kY] = p.y, r[Tape::kZ] = p.z;
  for (const Instr& ins : ssa.code) {
    const Interval exact = interval_rule(ins, r);
    const double rounding = float_step_rounding(ins, r, exact);
    r[ins.out] = sanitize({exact.lo - rounding, exact.hi + rounding});
  }
  return r;
}

// The gradient evaluator carries three components and the slope evaluator one derivative
// along dir: they sum the chain rule's terms in different orders, so each is off by the
// rounding of those terms, which is everything where the terms cancel (the length of a
// rotated (x, 1e64, y): its derivative, about 1e-64, comes out of both as 1e-16 of noise,
// which a square then scales by 2e64). A register's scale bounds its terms: the chain rule
// with every partial derivative and every operand's scale in absolute value, from |dir| at the
// coordinates (a Lipschitz bound where the partials are not at hand).
std::vector<double> derivative_scales(const Tape& ssa, const std::vector<Dual>& at, Vec3 dir) {
  // A partial of 0 passes nothing on, whatever its operand's scale: the branch a blended union
  // does not take may have a NaN or infinite one (an atan2 at −∞) under a finite derivative.
  const auto term = [](double partial, double scale) {
    return partial == 0 ? 0.0 : std::abs(partial) * scale;
  };
  std::vector<double> s(ssa.registers, 0.0);
  s[Tape::kX] = std::abs(dir.x), s[Tape::kY] = std::abs(dir.y), s[Tape::kZ] = std::abs(dir.z);
  for (const Instr& ins : ssa.code) {
    const double a = at[ins.in[0]].v, b = at[ins.in[1]].v;
    const double sa = s[ins.in[0]], sb = s[ins.in[1]], sc = ins.arity == 3 ? s[ins.in[2]] : 0.0;
    // Where no operand carries a derivative (atan2(0, 0) of constants), none flows on.
    bool flows = false;
    for (int k = 0; k < ins.arity; ++k) flows = flows || s[ins.in[k]] != 0;
    double scale = 0;  // constants, floor and the escape counts: no derivative to round
    switch (flows ? ins.op : Op::Const) {
      case Op::Neg:
      case Op::Abs:
      case Op::Sin:
      case Op::Cos:
      case Op::LipschitzHint: scale = sa; break;
      case Op::Sqrt: scale = sa / (2 * std::sqrt(std::abs(a))); break;  // partials never 0: no term
      case Op::Square: scale = term(2 * a, sa); break;
      case Op::Exp: scale = term(std::exp(a), sa); break;
      case Op::Log: scale = sa / std::abs(a); break;
      case Op::Add:
      case Op::Sub: scale = sa + sb; break;
      case Op::Mul: scale = term(b, sa) + term(a, sb); break;
      case Op::Div: scale = (sa + term(a / b, sb)) / std::abs(b); break;
      // Either operand may be the one taken; fmax, because the other may be a NaN (a blend
      // whose powers overflow, in the branch a select does not take).
      case Op::Min:
      case Op::Max: scale = std::fmax(sa, sb); break;
      case Op::Atan2: scale = (term(b, sa) + term(a, sb)) / (a * a + b * b); break;
      case Op::Select: scale = std::fmax(sb, sc); break;
      case Op::Length: scale = sa + sb + sc; break;  // 1-Lipschitz
      case Op::Primitive: {  // its own bound; one that jumps (an escape count) has no derivative to
                             // round
        const double lambda =
            ins.primitive->lipschitz({{a, b, at[ins.in[2]].v}, {a, b, at[ins.in[2]].v}});
        scale = std::isfinite(lambda) ? lambda * (sa + sb + sc) : 0.0;
        break;
      }
      case Op::Blend:
      case Op::BlendUnion: {  // the partials by the blend's own dual
        const Dual fa{a, {1, 0, 0}}, fb{b, {0, 1, 0}};
        const BlendParams params{ins.imm[0], ins.imm[1], ins.imm[2]};
        const Dual g = ins.op == Op::Blend ? superelliptic_blend(fa, fb, params)
                                           : blended_union(fa, fb, params);
        scale = term(g.d.x, sa) + term(g.d.y, sb);
        break;
      }
      case Op::RoundUnion:
      case Op::SmoothUnion: {  // the partials by the fillet's own dual
        const Dual g = fillet_union(ins.op, Dual{a, {1, 0, 0}}, Dual{b, {0, 1, 0}}, ins.imm[0]);
        scale = term(g.d.x, sa) + term(g.d.y, sb);
        break;
      }
      default: break;
    }
    s[ins.out] = scale;
  }
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in{data, size};
  const Field f = build(in, 0);
  const Tape tape = compile(f);
  current_tape = &tape;
  PointEvaluator exact(tape);
  BatchEvaluator batch(tape);
  const Tape ssa = compile_ssa(f);
  Pruner pruner;
  SlopeEvaluator slopes(ssa);
  PointEvaluator every_subexpression(ssa);  // SSA: no register is reused
  std::vector<float> xs, ys, zs;
  std::vector<Vec3> points;
  for (int i = 0; i < 8; ++i) {
    points.push_back({in.coordinate(), in.coordinate(), in.coordinate()});
    xs.push_back(float(points.back().x)), ys.push_back(float(points.back().y)),
        zs.push_back(float(points.back().z));
  }
  // In float, rounding can take a square root's or logarithm's argument below 0 (or make
  // 0/0, or a blend's base negative) where double stays in the domain: a NaN in the batch
  // there is the float evaluator's limit, not a bug.
  bool float_nan_prone = false;
  for (const Instr& ins : tape.code)
    float_nan_prone = float_nan_prone || ins.op == Op::Sqrt || ins.op == Op::Log ||
                      ins.op == Op::Div || ins.op == Op::Blend || ins.op == Op::BlendUnion;
  std::vector<float> out(points.size());
  batch.values(xs.data(), ys.data(), zs.data(), out.data(), out.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    // The batch works on the float-rounded point: judge everything there.
    const Vec3 p{double(xs[i]), double(ys[i]), double(zs[i])};
    const double v = exact.value(p);
    const Dual d = exact.gradient(p);
    if (!(v == d.v || (std::isnan(v) && std::isnan(d.v)))) {
      // The first subexpression where the two differ.
      const std::vector<double> values = every_subexpression.value_registers(p);
      const std::vector<Dual>& duals = every_subexpression.gradient_registers(p);
      for (const Instr& ins : ssa.code) {
        const double a = values[ins.out], b = duals[ins.out].v;
        if (a == b || (std::isnan(a) && std::isnan(b))) continue;
        std::fprintf(stderr,
                     "eval_fuzzer: first difference at r%u = %s: %.17g vs %.17g; the SSA tape:\n%s",
                     ins.out, std::string(op_name(ins.op)).c_str(), a, b, ssa.listing().c_str());
        for (int k = 0; k < ins.arity; ++k)
          std::fprintf(stderr, "  operand r%u: %.17g vs %.17g\n", ins.in[k], values[ins.in[k]],
                       duals[ins.in[k]].v);
        break;
      }
      fail("gradient evaluator's value", p, v, d.v);
    }
    const Vec3 h{1e-4, 1e-4, 1e-4};
    const Box around{p - h, p + h};
    // Region pruning: the tape pruned over a box holding p gives p's exact value, bit for
    // bit (NaN for NaN), from a box of the size the bytes choose (a tile's, a plot leaf's).
    {
      const double reach = std::exp2(-double(in.next() % 24));
      const Box region{p - Vec3{reach, reach, reach} * 0.3, p + Vec3{reach, reach, reach}};
      const double pruned = PointEvaluator(allocate_registers(pruner.prune(ssa, region))).value(p);
      if (!(std::bit_cast<std::uint64_t>(pruned) == std::bit_cast<std::uint64_t>(v) ||
            (std::isnan(pruned) && std::isnan(v))))
        fail("the tape pruned over a box holding the point", p, pruned, v);
    }
    const Interval iv = exact.interval(around);
    if (std::isnan(v)) continue;
    if (!iv.contains(v)) {
      std::fprintf(stderr, "eval_fuzzer: value %.17g\n", v);
      // The first subexpression whose interval over the point (the point's own value, for
      // arithmetic) leaves its interval over the box: where the rule is wrong.
      const std::vector<Interval> at_point = every_subexpression.interval_registers({p, p});
      const std::vector<Interval>& over_box = every_subexpression.interval_registers(around);
      for (const Instr& ins : ssa.code) {
        const Interval a = at_point[ins.out], b = over_box[ins.out];
        if (a.lo < b.lo || a.hi > b.hi) {
          std::fprintf(
              stderr,
              "eval_fuzzer: first miss at r%u = %s: point [%.17g, %.17g], box [%.17g, %.17g]\n",
              ins.out, std::string(op_name(ins.op)).c_str(), a.lo, a.hi, b.lo, b.hi);
          for (int k = 0; k < ins.arity; ++k)
            std::fprintf(stderr, "  operand r%u: point [%.17g, %.17g], box [%.17g, %.17g]\n",
                         ins.in[k], at_point[ins.in[k]].lo, at_point[ins.in[k]].hi,
                         over_box[ins.in[k]].lo, over_box[ins.in[k]].hi);
          break;
        }
      }
      fail("interval misses the value", p, iv.lo, iv.hi);
    }
    const Vec3 dir =
        normalize(Vec3{in.coordinate(), in.coordinate(), in.coordinate()} + Vec3{1e-3, 0, 0});
    const SlopeInterval si = slopes.over(around, dir);
    if (!si.value.contains(v)) {
      std::fprintf(stderr, "eval_fuzzer: value %.17g\n", v);
      fail("segment bounds miss the value", p, si.value.lo, si.value.hi);
    }
    // The segment tracer's query along dir: f > 0 (up to its rounding) where it proves so.
    const double len = 0.3 * std::abs(in.coordinate()) + 1e-6;
    const SegmentBound sb = slopes.segment(p, dir, len);
    if (!(sb.start_value == v)) fail("segment query's start value", p, sb.start_value, v);
    if (!(sb.free_length >= 0 && sb.free_length <= len))
      fail("segment query's free length", p, sb.free_length, len);
    // The bounds hold for the exact function; the evaluated one differs by its rounding, a
    // few ulps of the largest subexpression along the segment (amplified downstream: 2^-40
    // allows a factor of 4096). With a term like noise(y + 1e16), whose argument rounds to
    // steps of 2, that is everything: the evaluated field jumps where no derivative says so.
    double largest_along = 0;
    for (const Interval& r :
         every_subexpression.interval_registers(Box::spanning(p, p + dir * sb.free_length)))
      largest_along = std::max({largest_along, std::abs(r.lo), std::abs(r.hi)});
    const double rounding = 1e-12 * (1 + std::abs(v)) + 0x1p-40 * largest_along;
    for (int k = 1; k <= 8 && v > 0; ++k) {
      const double t = sb.free_length * k / 8;
      const double w = exact.value(p + dir * t);
      if (w <= -rounding) fail("f below 0 where the segment query proved it positive", p, t, w);
    }
    // The Lipschitz bound over a box holds for every difference quotient inside it (up to the
    // same rounding): the bound that sphere tracing divides by, checked from below.
    const Vec3 q = p + dir * len;
    const double lambda = lipschitz_bound(f, Box::spanning(p, q));
    const double wq = exact.value(q);
    double largest_pq = 0;
    for (const Interval& r : every_subexpression.interval_registers(Box::spanning(p, q)))
      largest_pq = std::max({largest_pq, std::abs(r.lo), std::abs(r.hi)});
    const double rounding_pq = 1e-12 * (1 + std::abs(v) + std::abs(wq)) + 0x1p-40 * largest_pq;
    if (std::isfinite(lambda) && std::isfinite(wq) &&
        std::abs(wq - v) > lambda * length(q - p) * (1 + 1e-12) + rounding_pq)
      fail("a difference quotient exceeds the Lipschitz bound", p, (wq - v) / length(q - p),
           lambda);
    const double dd = dot(d.d, dir);
    // The two evaluators' derivatives agree up to the rounding of the chain rule's terms: a
    // few ulps of the register's scale (derivative_scales), or, for the gradient's dot product
    // with dir, of its largest term (sin(exp(100)²) of y − z, with dir's y and z equal);
    // 2^-40 allows a factor of 4096 downstream. The scale is taken only when the cheaper
    // margin fails: it is the larger.
    const auto within = [&dir](double d, const Dual& dual, Interval s, double scale) {
      const Vec3& g = dual.d;
      const double terms = std::abs(g.x * dir.x) + std::abs(g.y * dir.y) + std::abs(g.z * dir.z);
      const double margin =
          1e-9 * (1 + std::abs(d)) + 0x1p-40 * std::max(terms, scale);  // a NaN scale: terms
      return d >= s.lo - margin && d <= s.hi + margin;
    };
    if (std::isfinite(dd) && !within(dd, d, si.slope, 0) &&
        !within(
            dd, d, si.slope,
            derivative_scales(ssa, every_subexpression.gradient_registers(p), dir)[ssa.result])) {
      // The first subexpression whose derivative leaves its slope interval.
      slopes.over(around, dir);
      const std::vector<Dual>& duals = every_subexpression.gradient_registers(p);
      const std::vector<double> scales = derivative_scales(ssa, duals, dir);
      for (const Instr& ins : ssa.code) {
        const double d = dot(duals[ins.out].d, dir);
        const Interval s = slopes.slope_registers()[ins.out];
        if (!std::isfinite(d) || within(d, duals[ins.out], s, scales[ins.out])) continue;
        std::fprintf(stderr,
                     "eval_fuzzer: first miss at r%u = %s: derivative %.17g, value %.17g; slope "
                     "[%.17g, %.17g], "
                     "value [%.17g, %.17g]\n",
                     ins.out, std::string(op_name(ins.op)).c_str(), d, duals[ins.out].v, s.lo, s.hi,
                     slopes.value_registers()[ins.out].lo, slopes.value_registers()[ins.out].hi);
        for (int k = 0; k < ins.arity; ++k)
          std::fprintf(
              stderr,
              "  operand r%u: derivative %.17g, value %.17g; slope [%.17g, %.17g], value [%.17g, "
              "%.17g]\n",
              ins.in[k], dot(duals[ins.in[k]].d, dir), duals[ins.in[k]].v,
              slopes.slope_registers()[ins.in[k]].lo, slopes.slope_registers()[ins.in[k]].hi,
              slopes.value_registers()[ins.in[k]].lo, slopes.value_registers()[ins.in[k]].hi);
        break;
      }
      fail("segment slope misses the directional derivative", p, dd, si.slope.lo);
    }
    // Float's range: beyond 1e18 a square inside length() or square() may overflow it
    // (3.4e38), and a blend raises (1 − f/r) to its degree p inside.
    const std::vector<Interval> in_float = float_intervals(ssa, p);
    double largest = 0;
    for (const Interval& r : in_float) largest = std::max(largest, r.magnitude());
    for (const Instr& ins : ssa.code)
      if (ins.op == Op::Blend || ins.op == Op::BlendUnion)
        for (int k = 0; k < 2; ++k)
          largest = std::max(largest, std::pow(1 + in_float[ins.in[k]].magnitude() /
                                                       std::min(ins.imm[0], ins.imm[1]),
                                               ins.imm[2]));
    if (!(largest < 1e18)) continue;
    const double b = out[i];
    if (std::isnan(b) && float_nan_prone) continue;
    const Interval range = in_float[ssa.result];
    if (!range.contains(b)) {
      std::fprintf(stderr, "eval_fuzzer: value %.17g, float interval [%.17g, %.17g]\n", v, range.lo,
                   range.hi);
      fail("batch outside the interval with float's rounding", p, b, v);
    }
    // The packet tracer's margin: the forward error bound holds at the point.
    const double error_bound = float_error_bound(ssa, {p, p});
    if (std::isfinite(v) && !(std::abs(b - v) <= error_bound))
      fail("batch farther from the exact value than float_error_bound", p, b - v, error_bound);
  }
  return 0;
}
