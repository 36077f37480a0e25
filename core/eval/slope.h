// Local Lipschitz bounds along a ray, for segment tracing (Galin et al. 2020): over a box
// (the bounding box of a ray segment) and a unit direction d, an interval holding every
// value of f and one holding every directional derivative ∇f·d. Then for t on the segment,
// |f(t) − f(t')| ≤ λ_seg·|t − t'| with λ_seg = sup |∇f·d|, usually far below the global
// bound: the finest noise octaves count with their local gradient, not their worst one.
//
// One pass over the SSA tape computes both: value ranges by the interval evaluator's rules
// (interval_rule), except a primitive's, which it gives itself with its derivative
// (Primitive::slope: the noise's from its cell polynomial in each lattice cell the box
// touches), and derivatives in forward mode on intervals, using those ranges. Where a rule
// cannot bound the derivative (a select or floor that may jump, a blend with unequal radii
// where both influences may vanish, an escape count) it falls back to the operation's global
// bound or is unknown, and the tracer falls back to the global bound.
//
// The bounds hold for the exact function. The evaluated one differs by its rounding, a few
// ulps of its largest subexpression: nothing in practice, but a term like noise(y + 1e16),
// whose argument rounds in whole lattice steps, jumps where no derivative says so (as it
// does for the global bound of sphere tracing).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/tape.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

// One segment-tracing query along a ray: f at the segment's start, and how far along the
// segment f > 0 is proved.
struct SegmentBound {
  double start_value;  // f(start), as PointEvaluator::value computes it
  double free_length;  // f > 0 on [start, start + free_length·dir); = length for all of it
};

class SlopeEvaluator {
 public:
  explicit SlopeEvaluator(Tape ssa);  // an SSA tape (compile_ssa): every register kept
  SlopeInterval over(const Box& box, Vec3 dir);
  // Every register's value and slope intervals from the last over() (for diagnostics).
  const std::vector<Interval>& value_registers() const { return values_; }
  const std::vector<Interval>& slope_registers() const { return slopes_; }

  // The segment [start, start + length·dir] (dir a unit vector). Where f is a sum of terms
  // g_k, each is bounded on its own, f(start + x·dir) ≥ Σ_k max(g_k + x·min g_k', min g_k):
  // a rough octave falls at its local rate only until it reaches the bottom of its range
  // over the segment, so a long segment does not pay for its finest octave's slope all the
  // way. Through min and max (and a blend where it is one) the operands are bounded apart:
  // min(a, b) > 0 where both are. Each node keeps the better of that and the bound on its
  // own value and slope.
  SegmentBound segment(Vec3 start, Vec3 dir, double length);

 private:
  // How the tape's result is built, as far as the segment bound looks into it.
  struct Term {
    std::uint32_t reg;
    bool negated;
  };
  struct Node {
    enum Kind { Leaf, Sum, Min, Max, BlendUnion, Blend, Fillet } kind;
    std::uint32_t reg;
    std::vector<Term> terms;  // Sum: the leaves, through additions, subtractions, negations
    int a = -1, b = -1;       // Min, Max, Blend*: the operands' nodes
    double ra = 0, rb = 0;    // Blend*: the radii of influence; Fillet: ra its radius
    Op fillet = Op::Min;      // Fillet: which union
  };
  int plan(std::uint32_t reg, const std::vector<const Instr*>& writer);
  double free_length(int node, double length, double margin);

  // One term's lower bound along the segment, max(c + m·x, floor), which reaches its floor
  // at x = bottom.
  struct Piece {
    double c, m, floor, bottom;
  };
  static double first_root(std::span<Piece> terms, double margin, double length);

  PointEvaluator points_;  // values at the segment's start (over the SSA tape: every subexpression)
  std::vector<Interval> values_, slopes_;
  std::vector<bool> may_be_nan_;  // per register, at some point of the box
  const std::vector<double>* start_values_ = nullptr;
  std::vector<Node> nodes_;  // nodes_[0] is the result's
  std::vector<Piece> pieces_;
};

}  // namespace asperity
