// Recurrent iterated function systems (Hart 1995, §2): contractive affine maps w_j and a
// digraph G over them. The attractor is A = ∪ A_j with A_j = w_j(∪_{⟨i,j⟩∈G} A_i); a plain
// IFS is the complete digraph. 2-D systems (the paper's a b c d e f rows) are embedded in
// 3-D with z scaled by each map's own contraction, so that their attractor is A × {0}
// and one 3-D code path serves both.
//
// Everything here is built on a bounding ball B (centre c, radius R) that every map takes
// into itself (Rice's bound), so the images of B under allowed compositions form a
// hierarchy of nested balls: level n holds the points of escape time > n.
#pragma once

#include <stdexcept>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "asperity/math/vec.h"

namespace asperity {

struct AffineMap {
  Mat3 m;
  Vec3 t;
  Vec3 apply(Vec3 p) const { return m * p + t; }
};

// The paper's 2-D map w(x, y) = (a·x + b·y + c, d·x + e·y + f), embedded in 3-D with z
// scaled by the map's contraction (its attractor is the planar one, at z = 0).
AffineMap affine_2d(double a, double b, double c, double d, double e, double f);

struct Ball {
  Vec3 center;
  double radius;
};

// A cell of the ball hierarchy: the ball w(B) of radius `radius` at `level`, w the
// composition w_{m1} ∘ … ∘ w_{mn} whose innermost map is `last`.
struct HierarchyCell {
  AffineMap w;
  double radius;
  int last, level;
};

class Rifs;
// The child of a cell by the map i (a predecessor of its last): W ∘ w_i, radius r·s_i,
// composed in the one order every search uses (the distance search forms the same
// products), so that a cell carries the same bits however it was reached.
HierarchyCell child_cell(const Rifs& s, const HierarchyCell& c, int i);

class Rifs {
 public:
  // Throws std::invalid_argument naming the map (by index) and its norm when a map is not
  // contractive or not invertible, or the vertex that has no incoming edge.
  // edges: pairs (i, j) meaning A_i feeds A_j (w_j is applied to A_i); empty = complete.
  Rifs(std::string name, int dimension, std::vector<AffineMap> maps,
       std::vector<std::pair<int, int>> edges = {});

  const std::string& name() const { return name_; }
  int dimension() const { return dimension_; }
  std::size_t size() const { return maps_.size(); }
  const AffineMap& map(std::size_t j) const { return maps_[j]; }
  const AffineMap& inverse(std::size_t j) const { return inverses_[j]; }
  double contraction(std::size_t j) const { return contraction_[j]; }           // operator 2-norm
  const std::vector<int>& predecessors(std::size_t j) const { return in_[j]; }  // i with ⟨i,j⟩
  Vec3 image_center(std::size_t j) const { return image_centers_[j]; }          // w_j(centre of B)
  // The maps i that may follow vertex j innermost (its predecessors), with w_i(c) and s_i
  // as arrays, for searches that test all of a cell's children at once. The arrays are
  // padded with zeros to a multiple of kChildLanes entries, so that SIMD code loads whole
  // registers; map.size() is the count.
  static constexpr std::size_t kChildLanes = 8;
  struct Children {
    std::vector<int> map;
    std::vector<double> cx, cy, cz, contraction;
  };
  const Children& children(std::size_t j) const { return children_[j]; }
  // A magnitude that bounds the coordinates and translations the searches compute with
  // (1 + |c| + R + the largest translation): their rounding is a tiny multiple of it.
  double rounding_scale() const { return rounding_scale_; }
  // The level-1 cells: the images of B under each map.
  const std::vector<HierarchyCell>& root_cells() const { return root_cells_; }
  // The top levels of the hierarchy formed once, each cell with its children's centres
  // (rifs.cpp: CellCache), so that the distance search neither composes maps nor computes
  // centres there: the levels above the ε-frontier's deepest (at most max_depth), as many
  // as a size limit allows. Built on first use, shared by copies.
  struct CellCache;
  const CellCache& cell_cache(double epsilon, int max_depth) const;
  // Distinct for every system this process builds (unlike its address, never reused).
  std::uint64_t id() const { return id_; }
  bool complete() const { return complete_; }

  // B ⊇ A with w_j(B) ⊆ B for every j, and per vertex w_j(B) ⊇ A_j.
  const Ball& bound() const { return bound_; }
  Ball vertex_bound(std::size_t j) const {
    return {maps_[j].apply(bound_.center), contraction_[j] * bound_.radius};
  }
  // A point of A_j for each vertex (the end of a chaos game that respects the digraph).
  Vec3 attractor_point(std::size_t j) const { return attractor_points_[j]; }

  // n points on the attractor by the chaos game (respecting the digraph), deterministic.
  std::vector<Vec3> chaos_game(std::size_t n, std::uint64_t seed = 1) const;

 private:
  std::string name_;
  int dimension_;
  std::vector<AffineMap> maps_, inverses_;
  std::vector<double> contraction_;
  std::vector<std::vector<int>> in_;
  bool complete_;
  Ball bound_;
  std::vector<Vec3> attractor_points_;
  std::vector<Vec3> image_centers_;
  std::vector<Children> children_;
  double rounding_scale_ = 1;
  std::vector<HierarchyCell> root_cells_;
  std::uint64_t id_;
  struct CellCacheHolder;
  std::shared_ptr<CellCacheHolder> cell_cache_;
};

// ---- the fields of §2.2–2.3 ---------------------------------------------------------------

// Escape time: the smallest n with x ∉ wⁿ(B) (0 outside B), capped at depth + 1 on the
// attractor. The continuous version is (n − 1) + res with Eq. 14's fractional residual of
// the deepest point that stays in B (x_{n−1}), maximised over the candidates: 0 on the
// boundary of B, rising through each integer where the next level begins, and `depth` on
// the attractor, so that 1/e is 0 on the attractor and rises to ∞ at the boundary of B.
struct EscapeResult {
  double value;
  int discrete;
  // The inverse maps (outermost first) that lead to the winning x_{n−1}, for gradients.
  std::vector<int> path;
  int exit_map;  // the map whose inverse pushes x_{n−1} out of B furthest-inside (for res)
};
// The first levels of the escape search cut to a box: from each prefix of inverse maps, only
// the maps w_i whose image of the prefix's ball can meet the box (no point of the box is
// carried by w_i⁻¹ into B through any other): the search over a point of the box tries
// fewer maps and returns the very same result (the residual still reads every map).
struct EscapeCuts {
  struct Node {
    std::vector<int> maps;   // those worth trying, in the search's order
    std::vector<int> child;  // child[k]: the node below maps[k]; −1: no cuts below
  };
  std::vector<Node> nodes;  // nodes[0]: the root's
};
// How many nodes a box's cuts keep at most (each costs one ball test per map to build).
inline constexpr std::size_t kMaxEscapeCutNodes = 64;
std::shared_ptr<const EscapeCuts> escape_cuts(const Rifs& s, const Box& box, int depth);

// Throws FractalCostError past fractal_cost_limits().escape_visits. `cuts` (from escape_cuts
// over a box holding x) narrows the search's first levels.
EscapeResult escape_time(const Rifs& s, Vec3 x, int depth, bool continuous,
                         const EscapeCuts* cuts = nullptr);

// Geometric distance (Hepting, Prusinkiewicz & Saupe): branch and bound over the ball
// hierarchy. The ε-frontier is the fixed set of cells whose balls first have radius ≤ ε/2
// along each branch (or reach `max_depth`); the result is min over that frontier of
// ‖x − c‖ − r, which is 1-Lipschitz, lies in [d(x, A) − ε, d(x, A)] outside the balls and in
// [−ε/2, 0] on the attractor. Subtrees whose ball is already farther than the best are pruned.
// What one evaluation may cost, process-wide. distance_cells: the cells one distance
// evaluation may examine (memory stays below ~100 MB; overlapping maps that contract little,
// with a small ε, would need astronomically many). escape_visits: the same for one escape-
// time search (overlapping maps branch at every level). Raise them for a deliberate big job;
// the fuzzers lower them so that an input costs milliseconds.
struct FractalCostLimits {
  long distance_cells = 1L << 18;
  long escape_visits = 1L << 20;
};
FractalCostLimits& fractal_cost_limits();
class FractalCostError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The cells from which the distance search can start for every point of a box: those whose
// balls may still hold the nearest frontier ball of some point there (region pruning,
// eval/prune.h). A search from them returns what the search from the root returns.
struct DistanceSeeds {
  std::vector<HierarchyCell> cells;   // in order of box_lower
  std::vector<double> box_lower;      // a lower bound of each cell's distance over the box
  std::vector<std::uint32_t> cached;  // each cell's place in Rifs::cell_cache + 1; 0: none
  Ball ball;                          // the frontier ball nearest the box's centre (a warm start)
  bool warm = false;                  // whether `ball` is one
};
// How many seeds a box keeps at most: the search from them pays one bound for each.
inline constexpr std::size_t kMaxDistanceSeeds = 16;

struct DistanceResult {
  double value;
  Ball ball;     // the frontier ball that attains it: value = ‖x − centre‖ − radius
  long visited;  // cells examined
};
// Throws FractalCostError past fractal_cost_limits().distance_cells.
// `seeds` (from distance_seeds over a box holding x) replaces the root as the search's start.
DistanceResult ifs_distance(const Rifs& s, Vec3 x, double epsilon, int max_depth = 40,
                            const DistanceSeeds* seeds = nullptr);
// The distances of n points at once, each the very value (and ball, where the value is
// finite) ifs_distance returns for it, by one of two ways: groups of 8 points searched
// together over the union of the cells any of them must open, each cell's bound tested for
// the whole group in SIMD lanes (points near one another, a packet's rays or a block of
// voxels, share most of their cells), or point by point. `way` Cheaper: whichever has cost
// this thread less lately on this system (timed, the other tried now and then); the others
// force one, for tests. Returns the cells examined; throws FractalCostError as ifs_distance
// does.
enum class BatchWay { Cheaper, Grouped, PointByPoint };
long ifs_distances(const Rifs& s, const double* x, const double* y, const double* z, std::size_t n,
                   double epsilon, int max_depth, const DistanceSeeds* seeds, double* values,
                   Ball* balls = nullptr, BatchWay way = BatchWay::Cheaper);
// The seeds for a box, from those of an enclosing box (`within`) or the root; nullptr for
// an unbounded box.
std::shared_ptr<const DistanceSeeds> distance_seeds(const Rifs& s, const Box& box, double epsilon,
                                                    int max_depth,
                                                    const DistanceSeeds* within = nullptr);

// Point membership by depth-first search through the hierarchy (Figure 2): calls `visit`
// for every ball examined, with its level and whether x is inside it; returns the deepest
// level whose ball contains x (−1 outside B), capped at depth.
int membership(const Rifs& s, Vec3 x, int depth,
               const std::function<void(const Ball&, int level, bool inside)>& visit);

// First hit of a ray with the attractor by depth-first search ordered by entry distance,
// stopping at a ball smaller than the pixel footprint there (Hart & DeFanti 1991):
// footprint(t) = footprint_at_1 · t + footprint_at_0.
struct HierarchyHit {
  bool hit = false;
  double t = 0;
  Vec3 normal;       // from the stopping ball's centre
  long visited = 0;  // balls intersected
};
HierarchyHit hierarchy_hit(const Rifs& s, Vec3 origin, Vec3 dir, double t_min, double t_max,
                           double footprint_at_1, double footprint_at_0 = 0, int max_depth = 40);

}  // namespace asperity
