#include "asperity/eval/evaluator.h"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "asperity/field/blend.h"
#include "asperity/field/fillet.h"
#include "asperity/field/semantics.h"
#include "asperity/util/multiversion.h"

namespace asperity {

namespace {

BlendParams blend_params(const Instr& ins) { return {ins.imm[0], ins.imm[1], ins.imm[2]}; }

// ---- interval rules that the generic semantics cannot express ------------------------------

Interval influence_interval(Interval f, double r) {
  return max(Interval(1.0) - f * Interval(1.0 / r), Interval(0.0));
}

// f_AB = R·(1 − N) with R a weighted mean of r_A and r_B (so R ∈ [min r, max r]) and
// N = (g_A^p + g_B^p)^(1/p) increasing in both g.
Interval blend_interval(Interval fa, Interval fb, const BlendParams& b) {
  const Interval ga = influence_interval(fa, b.ra), gb = influence_interval(fb, b.rb);
  const auto norm = [&](double a, double c) {
    return blend_root(blend_power(a, b.p) + blend_power(c, b.p), b.p);
  };
  const Interval n = widen({norm(ga.lo, gb.lo), norm(ga.hi, gb.hi)});
  // Computed, the mean (r_A g_A + r_B g_B)/(g_A + g_B) rounds three times and can leave
  // [min r, max r] by an ulp or two: (0.7·g)/g is below 0.7 for some g.
  constexpr double kMeanRounding = 4 * std::numeric_limits<double>::epsilon();
  const Interval radius(std::min(b.ra, b.rb) * (1 - kMeanRounding),
                        std::max(b.ra, b.rb) * (1 + kMeanRounding));
  Interval result = radius * (Interval(1.0) - n);
  result = widen(result);
  // Points outside both radii of influence take min(f_A, f_B).
  if (ga.lo <= 0 && gb.lo <= 0) result = hull(result, min(fa, fb));
  return result;
}

// ---- the interpreter, one template for double and Dual; intervals by interval_rule --------

// One instruction on operand values a, b, c (double or Dual).
template <class T>
T apply(const Instr& ins, const T& a, const T& b, const T& c) {
  switch (ins.op) {
    case Op::Const: return T(ins.imm[0]);
    case Op::Select: return semantics::select(a, b, c);
    case Op::Length: return ins.arity == 2 ? semantics::length(a, b) : semantics::length(a, b, c);
    case Op::Blend: return superelliptic_blend(a, b, blend_params(ins));
    case Op::BlendUnion: return blended_union(a, b, blend_params(ins));
    case Op::RoundUnion:
    case Op::SmoothUnion: return fillet_union(ins.op, a, b, ins.imm[0]);
    case Op::LipschitzHint: return a;
    case Op::Primitive:
      if constexpr (std::is_same_v<T, Dual>)
        return ins.primitive->gradient(a, b, c);
      else
        return ins.primitive->value({a, b, c});
    default:
      return semantics::is_unary(ins.op) ? semantics::unary(ins.op, a)
                                         : semantics::binary(ins.op, a, b);
  }
}

// One instruction over n lanes of T, float (BatchEvaluator::values) or Dual (::gradients):
// the switch decided once per instruction, each lane by the point evaluator's rule
// (semantics.h). Always inlined, so that each instruction-set clone of the float batch
// (ASPERITY_MULTIVERSION) vectorizes its own copy of the loops.
template <Op op, class T>
[[gnu::always_inline]] inline void unary_lanes(const T* a, T* o, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) o[i] = semantics::unary(op, a[i]);
}
template <Op op, class T>
[[gnu::always_inline]] inline void binary_lanes(const T* a, const T* b, T* o, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) o[i] = semantics::binary(op, a[i], b[i]);
}
template <class T>
[[gnu::always_inline]] inline void run_lanes(const Instr& ins, const T* a, const T* b, const T* c,
                                             T* o, std::size_t n) {
  switch (ins.op) {
    case Op::Const: std::fill(o, o + n, T(ins.imm[0])); break;
    case Op::Neg: unary_lanes<Op::Neg>(a, o, n); break;
    case Op::Abs: unary_lanes<Op::Abs>(a, o, n); break;
    case Op::Sqrt: unary_lanes<Op::Sqrt>(a, o, n); break;
    case Op::Square: unary_lanes<Op::Square>(a, o, n); break;
    case Op::Sin: unary_lanes<Op::Sin>(a, o, n); break;
    case Op::Cos: unary_lanes<Op::Cos>(a, o, n); break;
    case Op::Exp: unary_lanes<Op::Exp>(a, o, n); break;
    case Op::Log: unary_lanes<Op::Log>(a, o, n); break;
    case Op::Floor: unary_lanes<Op::Floor>(a, o, n); break;
    case Op::Add: binary_lanes<Op::Add>(a, b, o, n); break;
    case Op::Sub: binary_lanes<Op::Sub>(a, b, o, n); break;
    case Op::Mul: binary_lanes<Op::Mul>(a, b, o, n); break;
    case Op::Div: binary_lanes<Op::Div>(a, b, o, n); break;
    case Op::Min: binary_lanes<Op::Min>(a, b, o, n); break;
    case Op::Max: binary_lanes<Op::Max>(a, b, o, n); break;
    case Op::Atan2: binary_lanes<Op::Atan2>(a, b, o, n); break;
    case Op::Select:
      for (std::size_t i = 0; i < n; ++i) o[i] = semantics::select(a[i], b[i], c[i]);
      break;
    case Op::Length:
      if (ins.arity == 2)
        for (std::size_t i = 0; i < n; ++i) o[i] = semantics::length(a[i], b[i]);
      else
        for (std::size_t i = 0; i < n; ++i) o[i] = semantics::length(a[i], b[i], c[i]);
      break;
    case Op::Blend:
      for (std::size_t i = 0; i < n; ++i) o[i] = superelliptic_blend(a[i], b[i], blend_params(ins));
      break;
    case Op::BlendUnion:
      for (std::size_t i = 0; i < n; ++i) o[i] = blended_union(a[i], b[i], blend_params(ins));
      break;
    case Op::RoundUnion:
      for (std::size_t i = 0; i < n; ++i) o[i] = round_union(a[i], b[i], ins.imm[0]);
      break;
    case Op::SmoothUnion:
      for (std::size_t i = 0; i < n; ++i) o[i] = smooth_union(a[i], b[i], ins.imm[0]);
      break;
    case Op::Primitive:
      if constexpr (std::is_same_v<T, Dual>)
        ins.primitive->gradients(a, b, c, o, n);
      else
        ins.primitive->values(a, b, c, o, n);
      break;
    default: std::copy(a, a + n, o); break;  // LipschitzHint: the identity in value
  }
}

template <class T>
void run(const Tape& tape, std::vector<T>& r) {
  for (const Instr& ins : tape.code) {
    const auto& in = ins.in;
    if constexpr (std::is_same_v<T, Interval>)
      r[ins.out] = interval_rule(ins, r);
    else
      r[ins.out] = apply(ins, r[in[0]], r[in[1]], r[in[2]]);
  }
}

}  // namespace

Interval interval_rule(const Instr& ins, const std::vector<Interval>& r) {
  const auto& in = ins.in;
  // An unknown operand (possibly NaN at points: sqrt or log of a negative, 0·∞, ∞ − ∞)
  // makes the result unknown. Narrower would be wrong: min, max and select turn a NaN into
  // their other operand, whatever interval the NaN's own expression was given. A select's
  // condition is the exception: unknown, it takes the hull of both branches below.
  for (int k = ins.op == Op::Select ? 1 : 0; k < ins.arity; ++k)
    if (r[in[k]].is_everything()) return Interval::everything();
  // sin and cos are NaN at ±∞ (a point there is NaN, not in [−1, 1]); so can the blend be,
  // whose formula subtracts and divides its operands. (Primitives answer for themselves.)
  if (ins.op == Op::Sin || ins.op == Op::Cos || ins.op == Op::Blend || ins.op == Op::BlendUnion ||
      is_fillet_union(ins.op))
    for (int k = 0; k < ins.arity; ++k)
      if (!std::isfinite(r[in[k]].lo) || !std::isfinite(r[in[k]].hi)) return Interval::everything();
  Interval value;
  switch (ins.op) {
    case Op::Const: value = Interval(ins.imm[0]); break;
    case Op::Select: {
      const Interval c = r[in[0]];
      value = c.hi < 0 ? r[in[1]] : c.lo >= 0 ? r[in[2]] : hull(r[in[1]], r[in[2]]);
      break;
    }
    case Op::Length: {
      Interval s = square(r[in[0]]) + square(r[in[1]]);
      if (ins.arity == 3) s = s + square(r[in[2]]);
      value = sqrt(s);
      break;
    }
    case Op::Blend: value = blend_interval(r[in[0]], r[in[1]], blend_params(ins)); break;
    case Op::BlendUnion:
      value = min(min(r[in[0]], r[in[1]]), blend_interval(r[in[0]], r[in[1]], blend_params(ins)));
      break;
    case Op::RoundUnion:
    case Op::SmoothUnion: value = fillet_interval(ins.op, r[in[0]], r[in[1]], ins.imm[0]); break;
    case Op::LipschitzHint: value = r[in[0]]; break;
    case Op::Primitive:
      value = ins.primitive->interval(box_of(r[in[0]], r[in[1]], r[in[2]]));
      break;
    case Op::Square: value = square(r[in[0]]); break;
    case Op::Min: value = min(r[in[0]], r[in[1]]); break;
    case Op::Max: value = max(r[in[0]], r[in[1]]); break;
    default:
      value = semantics::is_unary(ins.op) ? semantics::unary(ins.op, r[in[0]])
                                          : semantics::binary(ins.op, r[in[0]], r[in[1]]);
      break;
  }
  return sanitize(value);  // NaN bounds: unknown
}

// ---- PointEvaluator -----------------------------------------------------------------------

PointEvaluator::PointEvaluator(Tape tape)
    : tape_(std::move(tape)),
      values_(tape_.registers),
      duals_(tape_.registers),
      intervals_(tape_.registers) {}

const std::vector<double>& PointEvaluator::value_registers(Vec3 p) {
  values_[0] = p.x, values_[1] = p.y, values_[2] = p.z;
  run(tape_, values_);
  return values_;
}

double PointEvaluator::value(Vec3 p) { return value_registers(p)[tape_.result]; }

const std::vector<Dual>& PointEvaluator::gradient_registers(Vec3 p) {
  duals_[0] = Dual(p.x, {1, 0, 0});
  duals_[1] = Dual(p.y, {0, 1, 0});
  duals_[2] = Dual(p.z, {0, 0, 1});
  run(tape_, duals_);
  return duals_;
}

Dual PointEvaluator::gradient(Vec3 p) { return gradient_registers(p)[tape_.result]; }

const std::vector<Interval>& PointEvaluator::interval_registers(const Box& box) {
  intervals_[0] = {box.lo.x, box.hi.x};
  intervals_[1] = {box.lo.y, box.hi.y};
  intervals_[2] = {box.lo.z, box.hi.z};
  run(tape_, intervals_);
  return intervals_;
}

Interval PointEvaluator::interval(const Box& box) { return interval_registers(box)[tape_.result]; }

// ---- BatchEvaluator -----------------------------------------------------------------------

BatchEvaluator::BatchEvaluator(Tape tape)
    : tape_(std::move(tape)), registers_(std::size_t(tape_.registers) * kBatch) {}

void BatchEvaluator::values(const float* x, const float* y, const float* z, float* out,
                            std::size_t n) {
  for (std::size_t start = 0; start < n; start += kBatch)
    run_batch(x + start, y + start, z + start, out + start, std::min(kBatch, n - start));
}

void BatchEvaluator::gradients(const Vec3* p, Dual* out, std::size_t n) {
  if (duals_.empty()) duals_.resize(std::size_t(tape_.registers) * kBatch);
  for (std::size_t start = 0; start < n; start += kBatch)
    run_gradient_batch(p + start, out + start, std::min(kBatch, n - start));
}

void BatchEvaluator::run_gradient_batch(const Vec3* p, Dual* out, std::size_t n) {
  Dual* regs = duals_.data();
  const auto reg = [&](std::uint32_t i) { return regs + std::size_t(i) * kBatch; };
  for (std::size_t i = 0; i < n; ++i) {
    reg(0)[i] = Dual(p[i].x, {1, 0, 0});
    reg(1)[i] = Dual(p[i].y, {0, 1, 0});
    reg(2)[i] = Dual(p[i].z, {0, 0, 1});
  }
  for (const Instr& ins : tape_.code)  // the output may alias an operand: lanes are independent
    run_lanes(ins, reg(ins.in[0]), reg(ins.in[1]), reg(ins.in[2]), reg(ins.out), n);
  std::copy(reg(tape_.result), reg(tape_.result) + n, out);
}

// Cloned per instruction set so that the lane loops below vectorize to the widest one.
ASPERITY_MULTIVERSION
void BatchEvaluator::run_batch(const float* x, const float* y, const float* z, float* out,
                               std::size_t n) {
  float* regs = registers_.data();
  const auto reg = [&](std::uint32_t i) { return regs + std::size_t(i) * kBatch; };
  std::memcpy(reg(0), x, n * sizeof(float));
  std::memcpy(reg(1), y, n * sizeof(float));
  std::memcpy(reg(2), z, n * sizeof(float));
  // One switch per instruction, then a tight loop over the lanes that the compiler vectorizes.
  for (const Instr& ins : tape_.code)  // the output may alias an operand: lanes are independent
    run_lanes(ins, reg(ins.in[0]), reg(ins.in[1]), reg(ins.in[2]), reg(ins.out), n);
  std::memcpy(out, reg(tape_.result), n * sizeof(float));
}

}  // namespace asperity
