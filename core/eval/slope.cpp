#include "eval/slope.h"

#include <cmath>

#include "field/blend.h"
#include "field/semantics.h"
#include "noise/noise.h"

namespace asperity {

namespace {

// A value interval and a derivative interval, for running the noise template over a box
// that lies inside one lattice cell (there the noise is a polynomial).
struct ValueSlope {
  Interval v, d;
  ValueSlope(double c) : v(c), d(0.0) {}  // NOLINT: a number is a constant
  ValueSlope(Interval value, Interval slope) : v(value), d(slope) {}
};
ValueSlope operator+(ValueSlope a, ValueSlope b) { return {a.v + b.v, a.d + b.d}; }
ValueSlope operator-(ValueSlope a, ValueSlope b) { return {a.v - b.v, a.d - b.d}; }
ValueSlope operator-(ValueSlope a) { return {-a.v, -a.d}; }

// The noise's fade and lerp, found by argument-dependent lookup before its templates: the
// generic interval forms suffer from dependency (t appears several times) and overestimate
// a box a quarter of a cell wide several times over; these use the functions' shape.
// fade(t) = 6t⁵ − 15t⁴ + 10t³ rises on [0, 1]; fade'(t) = 30·(t(1 − t))², largest at ½.
ValueSlope fade(ValueSlope t) {
  const auto f = [](double x) { return x * x * x * (x * (x * 6 - 15) + 10); };
  const auto u = [](double x) { return x * (1 - x); };
  const double lo = std::max(t.v.lo, 0.0), hi = std::min(t.v.hi, 1.0);
  const double u_lo = std::min(u(lo), u(hi)), u_hi = (lo <= 0.5 && hi >= 0.5) ? 0.25 : std::max(u(lo), u(hi));
  // The point evaluator's rounded fade need not be monotone to the last ulp: a margin of a
  // few ulps of 1 (fade ≤ 1) keeps every rounded value inside.
  const Interval value{f(lo) - 1e-15, f(hi) + 1e-15};
  const Interval slope_of_fade = widen({30 * u_lo * u_lo, 30 * u_hi * u_hi});
  return {value, t.d * slope_of_fade};
}
// lerp(t, a, b) = (1 − t)·a + t·b for t in [0, 1]: bilinear, so its extremes over the box
// are at the ends of t with the matching ends of a and b; the same for the derivative's
// (1 − t)·a' + t·b' part.
Interval convex(Interval t, Interval a, Interval b) {
  const auto at = [](double w, double x, double y) { return (1 - w) * x + w * y; };
  const double tl = std::max(t.lo, 0.0), th = std::min(t.hi, 1.0);
  // The point evaluator rounds a + t·(b − a), not (1 − t)·a + t·b: a margin of a few ulps of
  // the operands covers the difference.
  const double margin = 1e-15 * (a.magnitude() + b.magnitude());
  return {std::min(at(tl, a.lo, b.lo), at(th, a.lo, b.lo)) - margin,
          std::max(at(tl, a.hi, b.hi), at(th, a.hi, b.hi)) + margin};
}
ValueSlope lerp(ValueSlope t, ValueSlope a, ValueSlope b) {
  return {convex(t.v, a.v, b.v), t.d * (b.v - a.v) + convex(t.v, a.d, b.d)};
}

}  // namespace

namespace noise_detail {
// The lattice cell of the box (the caller makes sure there is only one).
template <> struct ValueOf<ValueSlope> {
  using type = double;
  static double get(const ValueSlope& s) { return s.v.lo; }
};
}  // namespace noise_detail

namespace {

const Interval kUnknown = Interval::everything();

Interval intersect(Interval a, Interval b) { return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)}; }

// |∇g·d| ≤ λ·|J·d| for a λ-Lipschitz g of coordinates with derivatives dk along d.
Interval lipschitz_times(double lambda, Interval d0, Interval d1, Interval d2) {
  const double m = std::sqrt(d0.magnitude() * d0.magnitude() + d1.magnitude() * d1.magnitude() +
                             d2.magnitude() * d2.magnitude());
  if (!std::isfinite(m)) return kUnknown;
  return {-lambda * m, lambda * m};
}

// min(a, b): where one is below the other throughout, its derivative; otherwise either.
Interval min_max_slope(Interval ra, Interval rb, Interval da, Interval db, bool is_min) {
  if (ra.hi < rb.lo) return is_min ? da : db;
  if (rb.hi < ra.lo) return is_min ? db : da;
  return hull(da, db);
}

bool within_one_cell(Interval r) {
  return std::isfinite(r.lo) && std::isfinite(r.hi) && std::floor(r.lo) == std::floor(r.hi);
}

ValueSlope noise_slope(Interval x, Interval y, Interval z, Interval dx, Interval dy, Interval dz, const Instr& ins);

// The noise's directional derivative over a box of its coordinates: the cell polynomial's,
// in each lattice cell the box touches (up to two along each axis; more is left to the
// global bound), joined. The coordinates' derivatives hold over the whole box, so over each
// piece too.
ValueSlope noise_slope(Interval x, Interval y, Interval z, Interval dx, Interval dy, Interval dz, const Instr& ins) {
  Interval pieces[3][2];
  int count[3];
  const Interval axes[3] = {x, y, z};
  for (int a = 0; a < 3; ++a) {
    const Interval r = axes[a];
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi)) return {kUnknown, kUnknown};
    const double cell = std::floor(r.lo), top = std::floor(r.hi);
    if (top == cell) {
      pieces[a][0] = r, count[a] = 1;
    } else if (top == cell + 1) {
      pieces[a][0] = {r.lo, std::nextafter(top, cell)}, pieces[a][1] = {top, r.hi}, count[a] = 2;
    } else {
      return {kUnknown, kUnknown};
    }
  }
  const LatticeShift shift{int(ins.imm[0]), int(ins.imm[1]), int(ins.imm[2])};
  ValueSlope joined(0.0);
  bool first = true;
  for (int i = 0; i < count[0]; ++i)
    for (int j = 0; j < count[1]; ++j)
      for (int k = 0; k < count[2]; ++k) {
        const ValueSlope n = gradient_noise(ValueSlope(pieces[0][i], dx), ValueSlope(pieces[1][j], dy),
                                            ValueSlope(pieces[2][k], dz), shift);
        joined = first ? n : ValueSlope(hull(joined.v, n.v), hull(joined.d, n.d));
        first = false;
      }
  // The polynomial's range bounds the exact noise; the rounded one may stray by this much.
  joined.v = {joined.v.lo - kNoiseRounding, joined.v.hi + kNoiseRounding};
  return joined;
}

// An instruction's value interval from its operands' (tightened) intervals, by the interval
// evaluator's rules for arithmetic; other operations keep the evaluator's range.
Interval tightened(const Instr& ins, const std::vector<Interval>& r) {
  // An unbounded operand may stand for NaN at points, which min and max turn into their
  // other operand (evaluator.cpp): no tightening then.
  for (int k = 0; k < ins.arity; ++k)
    if (!std::isfinite(r[ins.in[k]].lo) || !std::isfinite(r[ins.in[k]].hi)) return kUnknown;
  const Interval a = r[ins.in[0]], b = r[ins.in[1]];
  Interval v = kUnknown;
  switch (ins.op) {
    case Op::Square: v = square(a); break;
    case Op::Min: v = min(a, b); break;
    case Op::Max: v = max(a, b); break;
    case Op::Length: v = sqrt(square(a) + square(b) + (ins.arity == 3 ? square(r[ins.in[2]]) : Interval(0.0))); break;
    default:
      if (semantics::is_unary(ins.op)) v = semantics::unary(ins.op, a);
      else if (semantics::is_binary(ins.op)) v = semantics::binary(ins.op, a, b);
      break;
  }
  return sanitize(v);
}

}  // namespace

SlopeEvaluator::SlopeEvaluator(Tape ssa) : ranges_(std::move(ssa)), slopes_(ranges_.tape().registers) {}

SlopeInterval SlopeEvaluator::over(const Box& box, Vec3 dir) {
  const Tape& tape = ranges_.tape();
  // The interval evaluator's ranges, tightened as the pass goes (the noise's from its cell
  // polynomials, and the arithmetic above it recomputed from tightened operands).
  values_ = ranges_.interval_registers(box);
  std::vector<Interval>& r = values_;
  std::vector<Interval>& d = slopes_;
  d[Tape::kX] = dir.x, d[Tape::kY] = dir.y, d[Tape::kZ] = dir.z;
  for (const Instr& ins : tape.code) {
    const auto& in = ins.in;
    const Interval ra = r[in[0]], rb = r[in[1]];
    const Interval da = d[in[0]], db = d[in[1]];
    Interval s = kUnknown;
    switch (ins.op) {
      case Op::Const: s = 0.0; break;
      case Op::Neg: s = -da; break;
      case Op::Abs: s = ra.lo >= 0 ? da : ra.hi <= 0 ? -da : hull(da, -da); break;
      case Op::Sqrt: if (ra.lo > 0) s = da / (Interval(2.0) * sqrt(ra)); break;
      case Op::Square: s = Interval(2.0) * ra * da; break;
      case Op::Sin: s = da * cos(ra); break;
      case Op::Cos: s = -(da * sin(ra)); break;
      case Op::Exp: s = da * exp(ra); break;
      case Op::Log: if (ra.lo > 0) s = da / ra; break;
      case Op::Floor: if (within_one_cell(ra)) s = 0.0; break;  // else it may jump
      case Op::Add: s = da + db; break;
      case Op::Sub: s = da - db; break;
      case Op::Mul: s = da * rb + ra * db; break;
      case Op::Div: if (rb.lo > 0 || rb.hi < 0) s = (da * rb - ra * db) / square(rb); break;
      case Op::Min: s = min_max_slope(ra, rb, da, db, true); break;
      case Op::Max: s = min_max_slope(ra, rb, da, db, false); break;
      case Op::Atan2: {  // atan2(y = a, x = b): (x·y' − y·x')/(x² + y²), unless the box meets the cut
        const Interval den = square(ra) + square(rb);
        const bool cut = rb.lo < 0 && ra.lo <= 0 && ra.hi >= 0;
        if (!cut && den.lo > 0) s = (rb * da - ra * db) / den;
        break;
      }
      case Op::Select: {  // a condition that changes sign in the box may make f jump
        const Interval c = ra;
        if (c.hi < 0) s = d[in[1]];
        else if (c.lo >= 0) s = d[in[2]];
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
      case Op::Noise: {
        const Interval rc = r[in[2]], dc = d[in[2]];
        s = lipschitz_times(kNoiseLipschitz, da, db, dc);
        if (std::isfinite(s.lo)) {
          const ValueSlope n = noise_slope(ra, rb, rc, da, db, dc, ins);
          s = intersect(s, n.d);
          r[ins.out] = intersect(r[ins.out], n.v);  // the cell polynomial's range is tighter
        }
        break;
      }
      case Op::Blend:
      case Op::BlendUnion: {
        // Where one operand stays outside its radius of influence (and, for the bare blend,
        // outside both radii, so that the pieces meet continuously), the result is
        // min(f_A, f_B) or the other operand: the min rule holds. Inside the blend region the
        // derivative is left unknown (the global rule covers it).
        const double r_a = ins.imm[0], r_b = ins.imm[1];
        const bool bare = ins.op == Op::Blend;
        const bool a_out = ra.lo >= (bare ? std::max(r_a, r_b) : r_a);
        const bool b_out = rb.lo >= (bare ? std::max(r_a, r_b) : r_b);
        if (a_out || b_out) s = min_max_slope(ra, rb, da, db, true);
        break;
      }
      case Op::LipschitzHint: {  // the child is imm[0]-Lipschitz in the hint's coordinates
        const Interval bound = lipschitz_times(ins.imm[0], d[in[1]], d[in[2]], d[in[3]]);
        s = da.is_everything() ? bound : intersect(da, bound);
        break;
      }
      case Op::IfsDistance: s = lipschitz_times(1, da, db, d[in[2]]); break;  // 1-Lipschitz
      default: break;  // escape counts jump: unknown
    }
    if (std::isnan(s.lo) || std::isnan(s.hi)) s = kUnknown;
    d[ins.out] = s;
    if (ins.op != Op::Noise) r[ins.out] = intersect(r[ins.out], tightened(ins, r));
  }
  return {r[tape.result], d[tape.result]};
}

}  // namespace asperity
