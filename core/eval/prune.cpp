#include "asperity/eval/prune.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/field/fillet.h"
#include "asperity/field/primitive.h"

namespace asperity {

namespace {

constexpr std::uint32_t kUndecided = ~std::uint32_t(0);

// The operand slot (0, 1, 2) that the instruction provably returns at every point of the
// box whose operand intervals are r, or kUndecided. Each rule mirrors its operation's
// definition in field/semantics.h and field/blend.h: the intervals enclose the values the
// point evaluator computes, so "a.hi < b.lo" means a < b at every point, and min(a, b) = a.
std::uint32_t winner(const Instr& ins, const std::vector<Interval>& r) {
  const auto operand = [&](int k) { return r[ins.in[k]]; };
  switch (ins.op) {
    case Op::Min: {  // a < b ? a : b
      const Interval a = operand(0), b = operand(1);
      if (a.hi < b.lo) return 0;
      if (b.hi < a.lo) return 1;
      return kUndecided;
    }
    case Op::Max: {  // a > b ? a : b
      const Interval a = operand(0), b = operand(1);
      if (a.lo > b.hi) return 0;
      if (b.lo > a.hi) return 1;
      return kUndecided;
    }
    case Op::Select: {  // c < 0 ? a : b, NaN takes b (an unknown c decides nothing)
      const Interval c = operand(0);
      if (c.is_everything()) return kUndecided;
      if (c.hi < 0) return 1;
      if (c.lo >= 0) return 2;
      return kUndecided;
    }
    default: return kUndecided;
  }
}

// g = max(1 − f·(1/r), 0) over f's interval, as evaluator.cpp bounds it.
Interval influence_over(Interval f, double r) {
  return max(Interval(1.0) - f * Interval(1.0 / r), Interval(0.0));
}

// Whether a blend or blended union provably equals min(a, b) over the box: outside both
// radii of influence the blend f_AB is defined as min(a, b) itself (field/blend.h), and
// where a blended union's f_AB lies above min(a, b), its outer min returns min(a, b).
bool blend_is_plain_union(const Instr& ins, const std::vector<Interval>& r) {
  const Interval a = r[ins.in[0]], b = r[ins.in[1]];
  if (a.is_everything() || b.is_everything()) return false;
  if (influence_over(a, ins.imm[0]).hi <= 0 && influence_over(b, ins.imm[1]).hi <= 0) return true;
  if (ins.op != Op::BlendUnion) return false;
  Instr blend = ins;
  blend.op = Op::Blend;
  return min(a, b).hi < interval_rule(blend, r).lo;
}

}  // namespace

Tape Pruner::prune(const Tape& ssa, const Box& box, Interval* result_interval) {
  const std::uint32_t n = ssa.registers;
  intervals_.assign(n, Interval());
  intervals_[Tape::kX] = {box.lo.x, box.hi.x};
  intervals_[Tape::kY] = {box.lo.y, box.hi.y};
  intervals_[Tape::kZ] = {box.lo.z, box.hi.z};
  alias_.resize(n);
  std::iota(alias_.begin(), alias_.end(), 0u);

  // Forward: every register's interval over the box, and the instructions that reduce to
  // one of their operands there (blended unions that reduce to a min become that min).
  code_.assign(ssa.code.begin(), ssa.code.end());
  std::vector<Instr>& code = code_;
  for (Instr& ins : code) {
    intervals_[ins.out] = interval_rule(ins, intervals_);
    // A fillet union returns min(a, b)'s bits where its band cannot reach (field/fillet.h).
    const bool plain_fillet =
        is_fillet_union(ins.op) &&
        fillet_is_plain_min(ins.op, intervals_[ins.in[0]], intervals_[ins.in[1]], ins.imm[0]);
    if (plain_fillet || ((ins.op == Op::Blend || ins.op == Op::BlendUnion) &&
                         blend_is_plain_union(ins, intervals_))) {
      ins.op = Op::Min;
      ins.imm = {};
    }
    const std::uint32_t k = winner(ins, intervals_);
    if (k != kUndecided) alias_[ins.out] = alias_[ins.in[k]];
    for (int i = 0; i < ins.arity; ++i) ins.in[i] = alias_[ins.in[i]];
  }
  if (result_interval) *result_interval = intervals_[ssa.result];

  // Backward: what the result still reads.
  live_.assign(n, 0);
  const std::uint32_t result = alias_[ssa.result];
  live_[result] = 1;
  for (auto it = code.rbegin(); it != code.rend(); ++it) {
    if (!live_[it->out] || alias_[it->out] != it->out) continue;
    for (int i = 0; i < it->arity; ++i) live_[it->in[i]] = 1;
  }

  // Emit the live instructions, renumbered densely; primitives narrowed to their box (in
  // their own coordinates: the intervals of the registers they read).
  Tape out;
  out.ssa = true;
  std::vector<std::uint32_t>& number = number_;
  number.assign(n, 0);
  for (std::uint32_t i = 0; i < 3; ++i) number[i] = i;
  out.code.reserve(code.size());
  for (Instr ins : code) {
    if (!live_[ins.out] || alias_[ins.out] != ins.out) continue;
    if (ins.op == Op::Primitive) {
      const auto kept = std::find_if(ssa.primitives.begin(), ssa.primitives.end(),
                                     [&](const auto& p) { return p.get() == ins.primitive; });
      std::shared_ptr<const Primitive> primitive = *kept;
      const Box own = box_of(intervals_[ins.in[0]], intervals_[ins.in[1]], intervals_[ins.in[2]]);
      if (std::isfinite(own.lo.x + own.lo.y + own.lo.z + own.hi.x + own.hi.y + own.hi.z))
        if (auto narrow = primitive->restricted(own)) primitive = std::move(narrow);
      ins.primitive = primitive.get();
      if (std::find(out.primitives.begin(), out.primitives.end(), primitive) ==
          out.primitives.end())
        out.primitives.push_back(std::move(primitive));
    }
    for (int i = 0; i < ins.arity; ++i) ins.in[i] = number[ins.in[i]];
    number[ins.out] = out.registers;
    ins.out = out.registers++;
    out.code.push_back(ins);
  }
  out.result = number[result];
  return out;
}

// ---- lattice_values ---------------------------------------------------------------------

namespace {

struct Region {
  std::array<std::size_t, 3> lo, hi;  // index ranges [lo, hi) per axis
  std::size_t size() const { return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]); }
};

class LatticeRun {
 public:
  // Exactly one of `values`, `inside` receives the results.
  LatticeRun(const Lattice& lattice, double* values, std::uint8_t* inside, std::size_t leaf_points)
      : l_(lattice),
        values_(values),
        inside_(inside),
        leaf_points_(std::max<std::size_t>(leaf_points, 1)) {}

  void run(const Tape& ssa, const Region& r) {
    Interval range;
    Tape pruned = pruners_.local().prune(ssa, box(r), inside_ ? &range : nullptr);
    // For signs, a region whose enclosure lies wholly below 0, or at or above it, is
    // decided without a point (a NaN anywhere makes the enclosure everything).
    if (inside_ && (range.hi < 0 || range.lo >= 0)) return fill(r, range.hi < 0);
    // A region is evaluated point by point once it is small, or once its tape is so short
    // that pruning smaller regions cannot repay its own cost, unless the tape holds a
    // primitive (a fractal distance narrows itself to smaller boxes: eval/prune.h) or the
    // region is big enough to share between threads.
    // (For signs a region is worth splitting while a part of it may be decided by its bound.)
    const bool short_tape = !inside_ && pruned.code.size() <= kShortTape &&
                            std::none_of(pruned.code.begin(), pruned.code.end(),
                                         [](const Instr& ins) { return ins.op == Op::Primitive; });
    if (r.size() <= leaf_points_ || (short_tape && r.size() <= kParallelPoints))
      return evaluate(pruned, r);
    // Halve the longest axis; big regions in parallel.
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (r.hi[a] - r.lo[a] > r.hi[axis] - r.lo[axis]) axis = a;
    Region first = r, second = r;
    first.hi[axis] = second.lo[axis] = r.lo[axis] + (r.hi[axis] - r.lo[axis]) / 2;
    if (r.size() > kParallelPoints)
      tbb::parallel_invoke([&] { run(pruned, first); }, [&] { run(pruned, second); });
    else
      run(pruned, first), run(pruned, second);
  }

  PruneStats stats() const {
    PruneStats s;
    s.regions = regions_;
    s.instructions = instructions_;
    s.points = points_;
    s.filled_points = filled_points_;
    return s;
  }

 private:
  static constexpr std::size_t kParallelPoints = 1 << 14;
  static constexpr std::size_t kShortTape = 8;

  Box box(const Region& r) const {
    Box b;
    for (int a = 0; a < 3; ++a) {
      const double first = l_.axes[a][r.lo[a]], last = l_.axes[a][r.hi[a] - 1];
      b.lo[a] = std::min(first, last), b.hi[a] = std::max(first, last);
    }
    return b;
  }

  void evaluate(const Tape& pruned, const Region& r) {
    PointEvaluator ev(allocate_registers(pruned));
    const std::size_t nx = l_.axes[0].size(), ny = l_.axes[1].size();
    for (std::size_t k = r.lo[2]; k < r.hi[2]; ++k)
      for (std::size_t j = r.lo[1]; j < r.hi[1]; ++j)
        for (std::size_t i = r.lo[0]; i < r.hi[0]; ++i) {
          const double v = ev.value({l_.axes[0][i], l_.axes[1][j], l_.axes[2][k]});
          const std::size_t at = (k * ny + j) * nx + i;
          if (values_)
            values_[at] = v;
          else
            inside_[at] = v < 0;
        }
    regions_ += 1;
    points_ += r.size();
    instructions_ += r.size() * ev.tape().code.size();
  }

  void fill(const Region& r, bool inside) {
    const std::size_t nx = l_.axes[0].size(), ny = l_.axes[1].size();
    for (std::size_t k = r.lo[2]; k < r.hi[2]; ++k)
      for (std::size_t j = r.lo[1]; j < r.hi[1]; ++j)
        std::fill_n(inside_ + (k * ny + j) * nx + r.lo[0], r.hi[0] - r.lo[0], inside);
    filled_points_ += r.size();
  }

  const Lattice& l_;
  double* values_;
  std::uint8_t* inside_;
  std::size_t leaf_points_;
  tbb::enumerable_thread_specific<Pruner> pruners_;
  std::atomic<std::size_t> regions_{0}, instructions_{0}, points_{0}, filled_points_{0};
};

}  // namespace

namespace {

void run_lattice(const Tape& ssa, const Lattice& lattice, double* values, std::uint8_t* inside,
                 PruneStats* stats, std::size_t leaf_points) {
  if (lattice.size() == 0) return;
  LatticeRun run(lattice, values, inside, leaf_points);
  run.run(ssa,
          {{0, 0, 0}, {lattice.axes[0].size(), lattice.axes[1].size(), lattice.axes[2].size()}});
  if (stats) {
    *stats = run.stats();
    stats->full_instructions = allocate_registers(ssa).code.size();
  }
}

}  // namespace

void lattice_values(const Tape& ssa, const Lattice& lattice, double* out, PruneStats* stats,
                    std::size_t leaf_points) {
  run_lattice(ssa, lattice, out, nullptr, stats, leaf_points);
}

void lattice_inside(const Tape& ssa, const Lattice& lattice, std::uint8_t* inside,
                    PruneStats* stats, std::size_t leaf_points) {
  run_lattice(ssa, lattice, nullptr, inside, stats, leaf_points);
}

std::vector<PrunedRegion> surface_regions(const Tape& ssa, const Box& box,
                                          const RegionSplitOptions& options) {
  Pruner pruner;
  const auto region = [&](const Tape& parent, const Box& b) {
    PrunedRegion r{b, {}, {}, 0};
    r.ssa = pruner.prune(parent, b, &r.range);
    r.lipschitz = lipschitz_bound(r.ssa, b);
    return r;
  };
  const auto halves = [](const Box& b) {
    const Vec3 size = b.size();
    const int axis = size.x >= size.y && size.x >= size.z ? 0 : size.y >= size.z ? 1 : 2;
    const double mid = 0.5 * (b.lo[axis] + b.hi[axis]);
    Box lo = b, hi = b;
    lo.hi[axis] = mid, hi.lo[axis] = mid;
    return std::array<Box, 2>{lo, hi};
  };
  const auto holds_surface = [](const PrunedRegion& r) { return !(r.range.lo > 0); };
  std::vector<PrunedRegion> regions;
  if (PrunedRegion root = region(ssa, box); holds_surface(root)) regions.push_back(std::move(root));
  for (int depth = 0; depth < options.max_depth; ++depth) {
    // Every region is halved while the count allows it; past that, only those without a
    // finite bound.
    const bool all = 2 * regions.size() <= options.max_regions;
    if (!all && regions.size() >= 8 * options.max_regions) break;  // unbounded nearly everywhere
    std::vector<PrunedRegion> next;
    bool split = false;
    for (PrunedRegion& r : regions) {
      if (!all && std::isfinite(r.lipschitz)) {
        next.push_back(std::move(r));
        continue;
      }
      split = true;
      for (const Box& half : halves(r.box))
        if (PrunedRegion h = region(r.ssa, half); holds_surface(h)) next.push_back(std::move(h));
    }
    regions = std::move(next);
    if (!split) break;
  }
  return regions;
}

}  // namespace asperity
