// Region pruning (the idea behind libfive's and Fidget's tape simplification): over a box,
// the interval evaluator proves which operand of a min, max, select or blended union wins
// at every point of the box; the other operand's instructions are dropped, and primitives
// that can narrow their own search to the box (a fractal distance keeps only the hierarchy
// cells that can still hold the nearest ball) are replaced by that narrower copy. The
// pruned tape computes, at every point of the box, the same double value as the full tape,
// bit for bit: a dropped branch provably cannot win there (tests/eval/prune_test.cpp
// checks it on every bundled scene). In float (the batch evaluator) a min whose operands
// the double intervals separate can still round the other way, so pruned float values lie
// within the full tape's float error bound of the exact value, not bit for bit equal to
// the full tape's floats.
//
// Boxes nest: a tape pruned over a box can be pruned again over a sub-box, so callers
// subdivide (lattice_values below) and each level costs only what its parent kept.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "asperity/eval/tape.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

// One thread's scratch for pruning (the intervals of every register, the live marks).
class Pruner {
 public:
  // Prunes an SSA tape (compile_ssa, or an earlier prune's result) over the box. The result
  // is again SSA, ready to be pruned over a sub-box or allocated (allocate_registers) for
  // the evaluators. `result_interval`, if given, receives the field's enclosure over the box.
  Tape prune(const Tape& ssa, const Box& box, Interval* result_interval = nullptr);

 private:
  std::vector<Interval> intervals_;
  std::vector<Instr> code_;
  std::vector<std::uint32_t> alias_, number_;
  std::vector<char> live_;
};

// An axis-aligned lattice of points: point (i, j, k) = (x[i], y[j], z[k]), each coordinate
// list monotone (ascending or descending; a fixed coordinate is a list of one), values stored
// at (k·ny + j)·nx + i.
struct Lattice {
  std::array<std::vector<double>, 3> axes;
  std::size_t size() const { return axes[0].size() * axes[1].size() * axes[2].size(); }
};

struct PruneStats {
  std::size_t regions = 0;            // leaf regions evaluated point by point
  std::size_t instructions = 0;       // summed over the points: what their tapes held
  std::size_t points = 0;             // evaluated
  std::size_t filled_points = 0;      // decided by a region's enclosure (lattice_inside)
  std::size_t full_instructions = 0;  // the unpruned tape's length
  double mean_instructions() const { return points ? double(instructions) / points : 0; }
};

// The exact value of the SSA tape at every point of the lattice, bit for bit what
// PointEvaluator gives at each point, by region pruning: the lattice is split in halves
// along its longest axis, the tape pruned over each half's box, down to regions of at most
// `leaf_points` points (or whose tape is down to a few instructions), which the exact
// evaluator runs on the shortest tape. Parallel (TBB).
void lattice_values(const Tape& ssa, const Lattice& lattice, double* out,
                    PruneStats* stats = nullptr, std::size_t leaf_points = 64);

// Whether the exact value is below 0 at each point of the lattice (1; 0 where it is ≥ 0 or
// NaN), as lattice_values' values would say, stored alike: the sign image of Fidget's and
// the Prospero challenge's renders. A region whose enclosure lies wholly below 0, or at or
// above it, is filled without evaluating a point (interval culling); the rest are
// evaluated exactly on their pruned tapes.
void lattice_inside(const Tape& ssa, const Lattice& lattice, std::uint8_t* inside,
                    PruneStats* stats = nullptr, std::size_t leaf_points = 64);

// A box of a partition of some bounds, with the tape pruned over it.
struct PrunedRegion {
  Box box;
  Tape ssa;          // pruned over the box (SSA)
  Interval range;    // the field's enclosure over the box
  double lipschitz;  // lipschitz_bound(ssa, box): proved; ∞ where the rules find none
};

struct RegionSplitOptions {
  // Halvings are applied to every region at once while the count stays at most this.
  std::size_t max_regions = 64;
  // A region without a finite bound is halved further, up to this many times in all
  // (local bounds are often finite where the global one is not: a division whose
  // denominator vanishes somewhere else).
  int max_depth = 16;
};

// Boxes covering the part of `box` where the field can be ≤ 0 (a region whose enclosure is
// proved positive holds no surface and no material and is left out), each with its tape
// pruned over it: the box split in halves along its longest side, level by level.
std::vector<PrunedRegion> surface_regions(const Tape& ssa, const Box& box,
                                          const RegionSplitOptions& options = {});

}  // namespace asperity
