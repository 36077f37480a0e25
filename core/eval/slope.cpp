#include "eval/slope.h"

#include <cmath>

#include "field/blend.h"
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
ValueSlope operator*(ValueSlope a, ValueSlope b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }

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

}  // namespace

SlopeEvaluator::SlopeEvaluator(Tape ssa) : ranges_(std::move(ssa)), slopes_(ranges_.tape().registers) {}

SlopeInterval SlopeEvaluator::over(const Box& box, Vec3 dir) {
  const Tape& tape = ranges_.tape();
  const std::vector<Interval>& r = ranges_.interval_registers(box);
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
        if (within_one_cell(ra) && within_one_cell(rb) && within_one_cell(rc) && std::isfinite(s.lo)) {
          const LatticeShift shift{int(ins.imm[0]), int(ins.imm[1]), int(ins.imm[2])};
          const ValueSlope n = gradient_noise(ValueSlope(ra, da), ValueSlope(rb, db), ValueSlope(rc, dc), shift);
          s = intersect(s, n.d);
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
  }
  return {r[tape.result], d[tape.result]};
}

}  // namespace asperity
