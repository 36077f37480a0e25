#include "asperity/eval/slope.h"

#include <algorithm>
#include <cmath>

#include "asperity/field/blend.h"
#include "asperity/field/fillet.h"
#include "asperity/field/semantics.h"

namespace asperity {

namespace {

const Interval kUnknown = Interval::everything();

Interval intersect(Interval a, Interval b) { return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)}; }

// min(a, b): where one is below the other throughout, its derivative; otherwise either.
Interval min_max_slope(Interval ra, Interval rb, Interval da, Interval db, bool is_min) {
  if (ra.hi < rb.lo) return is_min ? da : db;
  if (rb.hi < ra.lo) return is_min ? db : da;
  return hull(da, db);
}

// The bare blend f_AB over a box: the interval evaluator's rule for Op::Blend on the
// operands of a blended union.
Interval blend_range(const Instr& blended_union, const std::vector<Interval>& r) {
  Instr bare = blended_union;
  bare.op = Op::Blend;
  return interval_rule(bare, r);
}

// ∇f_AB·d over a box. With g = max(1 − f/r, 0), g' lies in hull(0, −f'/r) (its kink
// included); N = (g_A^p + g_B^p)^(1/p) has N' = w_A·g_A' + w_B·g_B' with weights (g/N)^(p−1)
// in [0, 1]; the weighted radius R has R' = (r_A − r_B)(g_A'·θ_B − g_B'·θ_A)/(g_A + g_B) with
// θ in [0, 1]; f_AB' = R'·(1 − N) − R·N'. Outside both radii f_AB is min(f_A, f_B), whose
// slope lies in the same bound, and the pieces meet continuously when r_A = r_B; with
// unequal radii f_AB jumps where both g vanish, so the box must stay away from that.
Interval blend_slope(Interval fa, Interval fb, Interval da, Interval db, const Instr& ins) {
  const double ra = ins.imm[0], rb = ins.imm[1], p = ins.imm[2];
  if (!(p >= 1)) return kUnknown;
  const Interval unit(0.0, 1.0);
  const Interval ga = max(Interval(1.0) - fa * Interval(1.0 / ra), Interval(0.0));
  const Interval gb = max(Interval(1.0) - fb * Interval(1.0 / rb), Interval(0.0));
  const Interval dga = hull(Interval(0.0), -da * Interval(1.0 / ra)),
                 dgb = hull(Interval(0.0), -db * Interval(1.0 / rb));
  const Interval dn = unit * dga + unit * dgb;
  const auto norm = [&](double a, double c) {
    return blend_root(blend_power(a, p) + blend_power(c, p), p);
  };
  const Interval n = widen({norm(ga.lo, gb.lo), norm(ga.hi, gb.hi)});
  Interval dr(0.0);
  if (ra != rb) {
    const Interval gsum = ga + gb;
    if (!(gsum.lo > 0)) return kUnknown;
    dr = Interval(ra - rb) * (dga * unit - dgb * unit) / gsum;
  }
  const Interval s = dr * (Interval(1.0) - n) - Interval(std::min(ra, rb), std::max(ra, rb)) * dn;
  return std::isnan(s.lo) || std::isnan(s.hi) ? kUnknown : s;
}

bool unbounded(Interval r) { return !std::isfinite(r.lo) || !std::isfinite(r.hi); }

// Whether an instruction can make a NaN out of operands that are not (0·∞, ∞ − ∞, 0/0, a
// square root or logarithm below 0, the sine of ∞, a blend or a fractal of ∞ ...), given
// their ranges over the box.
bool makes_nan(const Instr& ins, const std::vector<Interval>& r) {
  const Interval a = r[ins.in[0]], b = r[ins.in[1]];
  bool any_unbounded = false;
  for (int k = 0; k < ins.arity; ++k) any_unbounded = any_unbounded || unbounded(r[ins.in[k]]);
  switch (ins.op) {
    case Op::Const: return std::isnan(ins.imm[0]);
    case Op::Sqrt:
    case Op::Log: return !(a.lo >= 0);
    case Op::Div: return (a.contains(0) && b.contains(0)) || (unbounded(a) && unbounded(b));
    case Op::Mul: return (a.contains(0) && unbounded(b)) || (b.contains(0) && unbounded(a));
    case Op::Add:
      return (a.lo == -INFINITY && b.hi == INFINITY) || (a.hi == INFINITY && b.lo == -INFINITY);
    case Op::Sub:
      return (a.lo == -INFINITY && b.lo == -INFINITY) || (a.hi == INFINITY && b.hi == INFINITY);
    case Op::Sin:
    case Op::Cos:
    case Op::Blend:
    case Op::BlendUnion:
    case Op::RoundUnion:
    case Op::SmoothUnion:
    case Op::Primitive: return any_unbounded;
    default: return false;
  }
}

bool within_one_cell(Interval r) {
  return std::isfinite(r.lo) && std::isfinite(r.hi) && std::floor(r.lo) == std::floor(r.hi);
}

}  // namespace

double SlopeEvaluator::first_root(std::span<Piece> terms, double margin, double length) {
  for (Piece& k : terms) {
    if (!std::isfinite(k.c)) return 0;
    k.bottom = k.m < 0 ? (k.floor - k.c) / k.m : INFINITY;             // ∞ for an unbounded floor
    if (!(k.bottom > 0)) k.c = k.floor, k.m = 0, k.bottom = INFINITY;  // at its floor for x > 0
  }
  std::sort(terms.begin(), terms.end(),
            [](const Piece& a, const Piece& b) { return a.bottom < b.bottom; });
  // Piece by piece, between one term's bottoming out and the next. The value and the slope
  // are summed afresh on each piece: a running slope would lose a small term's slope to the
  // rounding of a huge one's (an exp(exp(x)) term) when the huge one drops out.
  double x = 0;
  for (std::size_t first = 0; x < length; ++first) {
    const double next = first < terms.size() ? std::min(terms[first].bottom, length) : length;
    double value = -margin, slope = 0;
    for (std::size_t k = 0; k < terms.size(); ++k) {
      if (k >= first)
        value += terms[k].c + terms[k].m * x, slope += terms[k].m;
      else
        value += terms[k].floor;
    }
    if (!(value > 0)) return x;  // −∞ (an unbounded term) or NaN included: nothing more proved
    if (slope < 0 && value + slope * (next - x) <= 0) return std::min(next, x + value / -slope);
    x = next;
  }
  return length;
}

SlopeEvaluator::SlopeEvaluator(Tape ssa)
    : points_(std::move(ssa)),
      values_(points_.tape().registers),
      slopes_(points_.tape().registers) {
  const Tape& tape = points_.tape();
  std::vector<const Instr*> writer(tape.registers, nullptr);
  for (const Instr& ins : tape.code) writer[ins.out] = &ins;
  plan(tape.result, writer);
}

int SlopeEvaluator::plan(std::uint32_t reg, const std::vector<const Instr*>& writer) {
  const int index = int(nodes_.size());
  nodes_.push_back({Node::Leaf, reg, {}});
  const Instr* w = writer[reg];
  // A shared subexpression is planned again wherever it is used, so a tape that reuses one
  // through many sums or minima would make a plan exponential in its depth (a fuzzer's
  // graph made a sum of 14 000 terms): past these sizes a node is bounded as a whole.
  constexpr std::size_t kMaxNodes = 1024, kMaxTerms = 64;
  if (!w || nodes_.size() > kMaxNodes) return index;
  const auto is_sum = [](Op op) { return op == Op::Add || op == Op::Sub || op == Op::Neg; };
  if (is_sum(w->op)) {
    std::vector<Term> terms, open{{reg, false}};
    while (!open.empty()) {
      const Term t = open.back();
      open.pop_back();
      const Instr* u = writer[t.reg];
      if (u && u->op == Op::Neg) {
        open.push_back({u->in[0], !t.negated});
      } else if (u && (u->op == Op::Add || u->op == Op::Sub)) {
        open.push_back({u->in[0], t.negated}),
            open.push_back({u->in[1], u->op == Op::Sub ? !t.negated : t.negated});
      } else {
        terms.push_back(t);
      }
      if (terms.size() + open.size() > kMaxTerms) return index;
    }
    nodes_[std::size_t(index)].kind = Node::Sum;
    nodes_[std::size_t(index)].terms = std::move(terms);
  } else if (w->op == Op::Min || w->op == Op::Max || w->op == Op::BlendUnion ||
             w->op == Op::Blend || is_fillet_union(w->op)) {
    const int a = plan(w->in[0], writer), b = plan(w->in[1], writer);
    Node& n = nodes_[std::size_t(index)];
    n.kind = w->op == Op::Min         ? Node::Min
             : w->op == Op::Max       ? Node::Max
             : w->op == Op::Blend     ? Node::Blend
             : is_fillet_union(w->op) ? Node::Fillet
                                      : Node::BlendUnion;
    n.a = a, n.b = b, n.ra = w->imm[0], n.rb = w->imm[1], n.fillet = w->op;
  }
  return index;
}

double SlopeEvaluator::free_length(int index, double length, double margin) {
  const Node& n = nodes_[std::size_t(index)];
  const std::vector<double>& at = *start_values_;
  // min and max pass a NaN of one side (semantics.h): a node that may be NaN proves nothing.
  if (may_be_nan_[n.reg]) return 0;
  // Interval sums are not rounded outward: falling slopes get a relative margin.
  const auto falling = [](double m) { return m < 0 ? m * (1 + 1e-9) - 1e-300 : m; };
  Piece own{at[n.reg], falling(slopes_[n.reg].lo), values_[n.reg].lo, 0};
  double best = first_root({&own, 1}, margin, length);
  switch (n.kind) {
    case Node::Leaf: break;
    case Node::Sum: {
      pieces_.clear();
      double scale = 0;  // the start values' sum may differ from the tape's by its rounding
      for (const Term& t : n.terms) {
        const Interval v = values_[t.reg], d = slopes_[t.reg];
        pieces_.push_back({t.negated ? -at[t.reg] : at[t.reg], falling(t.negated ? -d.hi : d.lo),
                           t.negated ? -v.hi : v.lo, 0});
        scale += std::abs(at[t.reg]);
      }
      best = std::max(best, first_root(pieces_, margin + 1e-15 * scale, length));
      break;
    }
    case Node::Min:
      best = std::max(best,
                      std::min(free_length(n.a, length, margin), free_length(n.b, length, margin)));
      break;
    case Node::Max:
      best = std::max(best,
                      std::max(free_length(n.a, length, margin), free_length(n.b, length, margin)));
      break;
    case Node::Fillet: {
      // Where the band cannot reach the segment, the fillet is min(f_A, f_B) bit for bit.
      const Interval va = values_[nodes_[std::size_t(n.a)].reg],
                     vb = values_[nodes_[std::size_t(n.b)].reg];
      if (fillet_is_plain_min(n.fillet, va, vb, n.ra))
        best = std::max(
            best, std::min(free_length(n.a, length, margin), free_length(n.b, length, margin)));
      break;
    }
    case Node::BlendUnion:
    case Node::Blend: {
      // Where one operand stays outside its radius of influence over the segment (both, for
      // the bare blend), the blend is min(f_A, f_B) (blend.h): for the union up to the
      // rounding of r_B·(1 − g_B), a few ulps of the radii.
      const Interval va = values_[nodes_[std::size_t(n.a)].reg],
                     vb = values_[nodes_[std::size_t(n.b)].reg];
      const bool bare = n.kind == Node::Blend;
      const bool a_out = va.lo >= (bare ? std::max(n.ra, n.rb) : n.ra);
      const bool b_out = vb.lo >= (bare ? std::max(n.ra, n.rb) : n.rb);
      if (bare ? (a_out && b_out) : (a_out || b_out)) {
        const double m = margin + 1e-15 * (n.ra + n.rb);
        best = std::max(best, std::min(free_length(n.a, length, m), free_length(n.b, length, m)));
      }
      break;
    }
  }
  return best;
}

SegmentBound SlopeEvaluator::segment(Vec3 start, Vec3 dir, double length) {
  start_values_ = &points_.value_registers(start);
  const double f0 = (*start_values_)[points_.tape().result];
  if (!(f0 > 0)) return {f0, 0};
  over(Box::spanning(start, start + dir * length), dir);
  return {f0, free_length(0, length, 0)};
}

SlopeInterval SlopeEvaluator::over(const Box& box, Vec3 dir) {
  const Tape& tape = points_.tape();
  // Value ranges by the interval evaluator's rules, except that the noise's come from its
  // cell polynomials where the box is within two cells along each axis: everything above
  // the noise is then tighter too.
  std::vector<Interval>& r = values_;
  r[Tape::kX] = {box.lo.x, box.hi.x}, r[Tape::kY] = {box.lo.y, box.hi.y},
  r[Tape::kZ] = {box.lo.z, box.hi.z};
  std::vector<Interval>& d = slopes_;
  d[Tape::kX] = dir.x, d[Tape::kY] = dir.y, d[Tape::kZ] = dir.z;
  may_be_nan_.assign(tape.registers, false);
  for (const Instr& ins : tape.code) {
    const auto& in = ins.in;
    const Interval ra = r[in[0]], rb = r[in[1]];
    const Interval da = d[in[0]], db = d[in[1]];
    if (ins.op != Op::Primitive) r[ins.out] = interval_rule(ins, r);
    Interval s = kUnknown;
    switch (ins.op) {
      case Op::Const: s = 0.0; break;
      case Op::Neg: s = -da; break;
      case Op::Abs: s = ra.lo >= 0 ? da : ra.hi <= 0 ? -da : hull(da, -da); break;
      case Op::Sqrt:
        if (ra.lo > 0) s = da / (Interval(2.0) * sqrt(ra));
        break;
      case Op::Square: s = Interval(2.0) * ra * da; break;
      case Op::Sin: s = da * cos(ra); break;
      case Op::Cos: s = -(da * sin(ra)); break;
      case Op::Exp: s = da * exp(ra); break;
      case Op::Log:
        if (ra.lo > 0) s = da / ra;
        break;
      case Op::Floor:
        if (within_one_cell(ra)) s = 0.0;
        break;  // else it may jump
      case Op::Add: s = da + db; break;
      case Op::Sub: s = da - db; break;
      case Op::Mul: s = da * rb + ra * db; break;
      // (a/b)' = (a' − (a/b)·b')/b: the quotient rule's b² would overflow (b = 1e156) to a
      // slope of 0.
      case Op::Div:
        if (rb.lo > 0 || rb.hi < 0) s = (da - r[ins.out] * db) / rb;
        break;
      case Op::Min: s = min_max_slope(ra, rb, da, db, true); break;
      case Op::Max: s = min_max_slope(ra, rb, da, db, false); break;
      case Op::Atan2: {  // atan2(y = a, x = b): (x·y' − y·x')/(x² + y²), unless the box meets the
                         // cut
        const Interval den = square(ra) + square(rb);
        if (!meets_atan2_cut(ra, rb) && den.lo > 0 && den.hi < INFINITY)
          s = (rb * da - ra * db) / den;
        break;
      }
      case Op::Select: {  // a condition that changes sign in the box may make f jump
        const Interval c = ra;
        if (c.hi < 0)
          s = d[in[1]];
        else if (c.lo >= 0)
          s = d[in[2]];
        break;
      }
      case Op::Length: {
        const Interval dc = ins.arity == 3 ? d[in[2]] : Interval(0.0);
        const Interval rc = ins.arity == 3 ? r[in[2]] : Interval(0.0);
        s = lipschitz_times(1, da, db, dc);
        const Interval len = r[ins.out];
        if (len.lo > 0) s = intersect(s, (ra * da + rb * db + rc * dc) / len);
        break;
      }
      case Op::Primitive: {
        // The primitive's own enclosures (the noise's come from its cell polynomials), or
        // the interval rule's where the coordinates are unknown.
        const SlopeInterval p = ins.primitive->slope(box_of(ra, rb, r[in[2]]), da, db, d[in[2]]);
        const bool known = !(ra.is_everything() || rb.is_everything() || r[in[2]].is_everything());
        r[ins.out] = known ? sanitize(p.value) : interval_rule(ins, r);
        s = p.slope;
        break;
      }
      case Op::Blend:
      case Op::BlendUnion: {
        // Where one operand stays outside its radius of influence (and, for the bare blend,
        // outside both radii), the result is min(f_A, f_B) or the other operand: the min
        // rule. Otherwise the bare blend is f_AB, and the union min(f_A, f_B, f_AB) takes the
        // slope of any of the three that is not above another throughout.
        const double r_a = ins.imm[0], r_b = ins.imm[1];
        const bool bare = ins.op == Op::Blend;
        const bool a_out = ra.lo >= (bare ? std::max(r_a, r_b) : r_a);
        const bool b_out = rb.lo >= (bare ? std::max(r_a, r_b) : r_b);
        if (bare ? (a_out && b_out) : (a_out || b_out)) {
          s = min_max_slope(ra, rb, da, db, true);
        } else if (bare) {
          s = blend_slope(ra, rb, da, db, ins);
        } else {
          const Interval rab = blend_range(ins, r);
          const double lowest = std::min({ra.hi, rb.hi, rab.hi});
          s = rab.lo <= lowest ? blend_slope(ra, rb, da, db, ins) : Interval(INFINITY, -INFINITY);
          if (ra.lo <= lowest) s = hull(s, da);
          if (rb.lo <= lowest) s = hull(s, db);
        }
        break;
      }
      case Op::RoundUnion:
      case Op::SmoothUnion: {  // f' = ∂f/∂a·a' + ∂f/∂b·b', the partials in [0, 1] (fillet.h)
        if (fillet_is_plain_min(ins.op, ra, rb, ins.imm[0])) {
          s = min_max_slope(ra, rb, da, db, true);
        } else {
          const FilletPartials w = fillet_partials(ins.op, ra, rb, ins.imm[0]);
          s = w.da * da + w.db * db;
          // The smooth union's partials sum to 1: f' = b' + ∂f/∂a·(a' − b') as well.
          if (ins.op == Op::SmoothUnion) s = intersect(s, db + w.da * (da - db));
        }
        break;
      }
      case Op::LipschitzHint: {  // the child is imm[0]-Lipschitz in the hint's coordinates
        const Interval bound = lipschitz_times(ins.imm[0], d[in[1]], d[in[2]], d[in[3]]);
        s = da.is_everything() ? bound : intersect(da, bound);
        break;
      }
      default: break;
    }
    if (std::isnan(s.lo) || std::isnan(s.hi)) s = kUnknown;
    d[ins.out] = s;
    bool nan = makes_nan(ins, r);
    for (int k = 0; k < ins.arity; ++k) nan = nan || may_be_nan_[ins.in[k]];
    may_be_nan_[ins.out] = nan;
  }
  return {r[tape.result], d[tape.result]};
}

}  // namespace asperity
