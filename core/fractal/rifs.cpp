#include "asperity/fractal/rifs.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "asperity/fractal/lanes.h"
#include "asperity/util/multiversion.h"

namespace asperity {

AffineMap affine_2d(double a, double b, double c, double d, double e, double f) {
  Mat3 m;
  m.m = {a, b, 0, d, e, 0, 0, 0, 1};
  Mat3 block = m;
  block(2, 2) = 0;
  m(2, 2) = std::max(spectral_norm(block), 1e-3);  // z shrinks like the plane does
  return {m, {c, f, 0}};
}

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

AffineMap invert(const AffineMap& w) {
  const Mat3 inv = inverse(w.m);
  return {inv, -(inv * w.t)};
}

AffineMap compose(const AffineMap& outer, const AffineMap& inner) {  // outer ∘ inner
  return {outer.m * inner.m, outer.m * inner.t + outer.t};
}

}  // namespace

Rifs::Rifs(std::string name, int dimension, std::vector<AffineMap> maps,
           std::vector<std::pair<int, int>> edges)
    : name_(std::move(name)),
      dimension_(dimension),
      maps_(std::move(maps)),
      complete_(edges.empty()) {
  const int n = int(maps_.size());
  if (n == 0) throw std::invalid_argument("an IFS needs at least one map");
  for (int j = 0; j < n; ++j) {
    const AffineMap& w = maps_[j];
    const double det = determinant(w.m);
    if (!(std::abs(det) > 1e-12))
      throw std::invalid_argument("map " + std::to_string(j) + " is not invertible (determinant " +
                                  fmt(det) + ")");
    // For a 2-D map the z row is the embedding's; report the plane's own norm.
    Mat3 block = w.m;
    if (dimension_ == 2) block(2, 2) = 0;
    const double norm = spectral_norm(block);
    if (!(norm < 1))
      throw std::invalid_argument("map " + std::to_string(j) +
                                  " is not contractive: its operator 2-norm is " + fmt(norm) +
                                  " (it must be < 1)");
    contraction_.push_back(std::max(norm, spectral_norm(w.m)));
    inverses_.push_back(invert(w));
  }
  in_.assign(n, {});
  if (complete_) {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) in_[j].push_back(i);
  } else {
    for (auto [i, j] : edges) {
      if (i < 0 || i >= n || j < 0 || j >= n)
        throw std::invalid_argument("edge [" + std::to_string(i) + ", " + std::to_string(j) +
                                    "] names a map that does not exist (maps are 0.." +
                                    std::to_string(n - 1) + ")");
      if (std::find(in_[j].begin(), in_[j].end(), i) == in_[j].end()) in_[j].push_back(i);
    }
    for (int j = 0; j < n; ++j)
      if (in_[j].empty())
        throw std::invalid_argument(
            "map " + std::to_string(j) +
            " has no incoming edge: its part of the attractor would be empty");
  }

  // Rice's bound about the mean of the fixed points: w_j(ball(c, R)) ⊆ ball(w_j(c), ρ_j R)
  // ⊆ ball(c, R) when ‖c − w_j(c)‖ + ρ_j R ≤ R.
  Vec3 c;
  for (const AffineMap& w : maps_) {
    Mat3 a;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) a(r, k) = (r == k ? 1.0 : 0.0) - w.m(r, k);
    c = c + asperity::inverse(a) * w.t * (1.0 / n);
  }
  double radius = 0;
  for (int j = 0; j < n; ++j)
    radius = std::max(radius, length(c - maps_[j].apply(c)) / (1 - contraction_[j]));
  bound_ = {c, std::max(radius * (1 + 1e-9), 1e-12)};
  // The margin of bound(): each w_j(B) lies inside B by (1 − s_j)·R·1e-9, far more than the
  // rounding of any lower bound, so a child's computed lower bound never undercuts its
  // parent's and the distance search's minimum does not depend on the order it visits cells.
  double scale = 1 + length(c) + bound_.radius;
  for (int j = 0; j < n; ++j) {
    image_centers_.push_back(maps_[j].apply(c));
    scale = std::max(scale, 1 + length(maps_[j].t) + bound_.radius + length(c));
  }
  rounding_scale_ = scale;
  for (int j = 0; j < n; ++j)
    root_cells_.push_back({maps_[j], contraction_[j] * bound_.radius, j, 1});
  children_.resize(n);
  for (int j = 0; j < n; ++j)
    for (int i : in_[j]) {
      Children& k = children_[j];
      k.map.push_back(i);
      k.cx.push_back(image_centers_[i].x), k.cy.push_back(image_centers_[i].y);
      k.cz.push_back(image_centers_[i].z), k.contraction.push_back(contraction_[i]);
    }
  for (Children& k : children_) {
    const std::size_t padded = (k.map.size() + kChildLanes - 1) / kChildLanes * kChildLanes;
    for (auto* v : {&k.cx, &k.cy, &k.cz, &k.contraction}) v->resize(padded, 0.0);
  }
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
  cell_cache_ = std::make_shared<CellCacheHolder>();

  // A point of each A_j: walk the digraph forwards (j then a successor k of j, applying
  // w_k) long enough that the walk forgets its start, ending at j.
  std::vector<std::vector<int>> out(n);
  for (int j = 0; j < n; ++j)
    for (int i : in_[j]) out[i].push_back(j);
  attractor_points_.resize(n);
  for (int j = 0; j < n; ++j) {
    // The walk must end at j: go backwards along predecessors, then apply forwards.
    std::vector<int> path{j};
    for (int k = 0; k < 200; ++k) path.push_back(in_[path.back()].front());
    Vec3 x = c;
    for (auto it = path.rbegin(); it != path.rend(); ++it) x = maps_[*it].apply(x);
    attractor_points_[j] = x;
  }
}

std::vector<Vec3> Rifs::chaos_game(std::size_t count, std::uint64_t seed) const {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<int>> out(size());
  for (std::size_t j = 0; j < size(); ++j)
    for (int i : in_[j]) out[i].push_back(int(j));
  std::vector<Vec3> pts;
  pts.reserve(count);
  int vertex = 0;
  Vec3 x = attractor_points_[0];
  for (std::size_t k = 0; pts.size() < count; ++k) {
    const auto& next = out[vertex];
    vertex = next[std::uniform_int_distribution<std::size_t>(0, next.size() - 1)(rng)];
    x = maps_[vertex].apply(x);
    if (k >= 32) pts.push_back(x);
  }
  return pts;
}

// ---- escape time --------------------------------------------------------------------------

namespace {

struct EscapeSearch {
  const Rifs& s;
  int depth;
  bool continuous;
  int best_level = -1;
  double best_res = -1;
  std::vector<int> path{}, best_path{};
  int best_exit = -1;
  long visits = 0;
  const EscapeCuts* cuts = nullptr;

  // "− R < 0", as the exported SDL's select() tests it.
  bool inside(Vec3 y) const { return length(y - s.bound().center) - s.bound().radius < 0; }

  // Eq. 14's residual of y = x_{n−1}: max over the allowed next inverse maps.
  std::pair<double, int> residual(Vec3 y, const std::vector<int>& next) const {
    const double R = s.bound().radius;
    const double ry = length(y - s.bound().center);
    double best = 0;
    int arg = -1;
    for (int i : next) {
      const double rz = length(s.inverse(i).apply(y) - s.bound().center);
      double res;
      if (ry < 1e-300)
        res = 1;  // at the very centre: as deep as a point of this level gets
      else
        res = (std::log(R) - std::log(ry)) / (std::log(rz) - std::log(ry));
      if (res > best || arg < 0) best = res, arg = i;
    }
    return {std::clamp(best, 0.0, 1.0), arg};
  }

  // y = x after `level` inverse maps, the last being w_j⁻¹ (j < 0 at level 0); y ∈ B.
  // `node`: the cuts' node of this prefix (−1: none).
  void visit(Vec3 y, int level, int j, int node = -1) {
    if (best_level >= depth) return;  // the cap is reached: nothing deeper to find
    if (++visits > fractal_cost_limits().escape_visits)
      throw FractalCostError("escape: more than " +
                             std::to_string(fractal_cost_limits().escape_visits) +
                             " inverse-map steps for one evaluation (overlapping maps at this "
                             "depth; lower it, or raise --escape-steps)");
    static const std::vector<int> none;
    std::vector<int> all;
    const std::vector<int>* next;
    if (j < 0) {
      for (std::size_t i = 0; i < s.size(); ++i) all.push_back(int(i));
      next = &all;
    } else {
      next = &s.predecessors(j);
    }
    bool deeper = false;
    if (level < depth) {
      const EscapeCuts::Node* cut = node >= 0 ? &cuts->nodes[std::size_t(node)] : nullptr;
      const std::vector<int>& tried = cut ? cut->maps : *next;
      for (std::size_t k = 0; k < tried.size(); ++k) {
        const int i = tried[k];
        const Vec3 z = s.inverse(i).apply(y);
        if (!inside(z)) continue;
        deeper = true;
        path.push_back(i);
        visit(z, level + 1, i, cut ? cut->child[k] : -1);
        path.pop_back();
        if (best_level >= depth) return;
      }
    }
    if (deeper) return;
    // y is a deepest point of its branch: a candidate x_{n−1} with n − 1 = level.
    const auto [res, exit] =
        (continuous && level < depth) ? residual(y, *next) : std::pair{0.0, -1};
    if (level > best_level || (level == best_level && res > best_res)) {
      best_level = level, best_res = res, best_path = path, best_exit = exit;
    }
  }
};

}  // namespace

FractalCostLimits& fractal_cost_limits() {
  static FractalCostLimits limits;
  return limits;
}

EscapeResult escape_time(const Rifs& s, Vec3 x, int depth, bool continuous,
                         const EscapeCuts* cuts) {
  EscapeSearch search{s, depth, continuous};
  search.cuts = cuts && !cuts->nodes.empty() ? cuts : nullptr;
  if (!search.inside(x)) return {0, 0, {}, -1};
  search.visit(x, 0, -1, search.cuts ? 0 : -1);
  const int discrete = search.best_level + 1;  // smallest n with x ∉ wⁿ(B)
  // Continuous: (n − 1) + res, which is 0 on the boundary of B (continuous with the 0
  // outside) and reaches each next integer where the next level begins.
  const double value = continuous
                           ? search.best_level + (search.best_level < depth ? search.best_res : 0.0)
                           : discrete;
  return {value, discrete, search.best_path, search.best_exit};
}

// ---- the cached top of the hierarchy --------------------------------------------------------

// The cells of levels 1..L breadth first (the root cells first, in map order), L as
// cell_cache() chooses (the levels above the frontier, within kCacheBytes). Each
// cell has a run of its children, in Children order (padded: run_length), from
// begin[cell]: the centre the search estimates for child i, W(w_i(c)) by the very
// expression of nearer_children, and the child's own place + 1 (0: below the cache). The
// cells are child_cell()'s, so a cached cell has the bits the search would form. A cell's
// place is the same in every cache of a system (breadth first), so seeds made with a smaller
// cache start a search with a larger one alike (places past a cache's end are not used).
struct Rifs::CellCache {
  std::vector<HierarchyCell> cells;
  std::vector<std::uint32_t> begin;
  std::vector<double> cx, cy, cz;
  std::vector<std::uint32_t> child;
};
constexpr int kMaxCachedLevels = 24;

struct Rifs::CellCacheHolder {
  std::once_flag once;
  int fitting = 0;                // how many levels the size limit allows
  int fitting_first = 0;          // and the first searches' smaller limit
  double largest = 0;             // the largest contraction
  std::atomic<long> searches{0};  // counted up to kFirstSearches
  struct Slot {
    std::once_flag once;
    std::unique_ptr<CellCache> cache;
  };
  std::array<Slot, kMaxCachedLevels + 1> slots;  // by their number of levels
};

namespace {

// The cache's size limit: cells (HierarchyCell) and entries (three centres and a place). The
// tetrahedron keeps 8 levels (~20 MB, its 512² render 2.19 s with 6 levels, 1.84 s with 8),
// the sponge 3 (~6 MB); only the levels a search can use are built. The first searches of a
// system use a cache of at most kFirstCacheBytes (the tetrahedron's 5 levels, the sponge's
// 2, built in well under a millisecond): a process that loads a fractal scene and searches
// a little (bounds, a test, a small render) does not pay for the large one (45 ms and
// 20 MB for the tetrahedron; under AddressSanitizer over a second, in every test process).
constexpr double kCacheBytes = 32.0 * (1 << 20);
constexpr double kFirstCacheBytes = 512.0 * (1 << 10);
constexpr long kFirstSearches = 10000;
constexpr double kCellBytes = sizeof(HierarchyCell), kEntryBytes = 3 * sizeof(double) + 4;

// The centre the searches estimate for child k of a cell whose map is W: W(w_i(c)), in the
// one order of operations nearer_children's lanes also use (the same bits).
inline Vec3 estimated_child_centre(const AffineMap& W, const Rifs::Children& kids, std::size_t k) {
  const auto& m = W.m.m;
  return {m[0] * kids.cx[k] + m[1] * kids.cy[k] + m[2] * kids.cz[k] + W.t.x,
          m[3] * kids.cx[k] + m[4] * kids.cy[k] + m[5] * kids.cz[k] + W.t.y,
          m[6] * kids.cx[k] + m[7] * kids.cy[k] + m[8] * kids.cz[k] + W.t.z};
}

// A cell's run length: its children, padded to a multiple of 4 (the tetrahedron's four
// children take 4 entries, not 8); the arrays end with kChildLanes zeros, so that a whole
// register loaded at a run's start stays within them (the lanes past the run are masked).
std::size_t run_length(const Rifs& s, int last) {
  const std::size_t n = s.children(std::size_t(last)).map.size();
  return (n + 3) / 4 * 4;
}

// The size of the first `levels` levels' cache, counted per vertex (the cells of a level
// whose last map is j) without forming a cell.
struct CacheSize {
  double cells = 0, entries = 0;
};
CacheSize cache_size(const Rifs& s, int levels) {
  std::vector<double> count(s.size(), 1.0), next(s.size());  // level 1: one cell per map
  CacheSize size;
  for (int level = 1; level <= levels; ++level) {
    for (std::size_t j = 0; j < s.size(); ++j) {
      size.cells += count[j];
      size.entries += count[j] * double(run_length(s, int(j)));
    }
    std::fill(next.begin(), next.end(), 0.0);
    for (std::size_t j = 0; j < s.size(); ++j)
      for (int i : s.children(j).map) next[std::size_t(i)] += count[j];
    count.swap(next);
  }
  return size;
}

// How many levels keep the cache within `limit` bytes.
int fitting_levels(const Rifs& s, double limit) {
  const auto bytes = [&](int levels) {
    const CacheSize size = cache_size(s, levels);
    return size.cells * kCellBytes + size.entries * kEntryBytes;
  };
  int levels = 0;
  while (levels < kMaxCachedLevels && bytes(levels + 1) <= limit) ++levels;
  return levels;
}

// The cache of the first `levels` levels (≥ 1).
std::unique_ptr<Rifs::CellCache> build_cell_cache(const Rifs& s, int levels) {
  auto cache = std::make_unique<Rifs::CellCache>();
  const CacheSize size = cache_size(s, levels);  // reserved: no copies as they grow
  std::vector<HierarchyCell>& cells = cache->cells;
  cells.reserve(std::size_t(size.cells)), cache->begin.reserve(std::size_t(size.cells));
  const std::size_t entries = std::size_t(size.entries) + Rifs::kChildLanes;
  for (auto* v : {&cache->cx, &cache->cy, &cache->cz}) v->reserve(entries);
  cache->child.reserve(entries);
  cells = s.root_cells();
  std::size_t level_begin = 0;
  for (int level = 1; level <= levels; ++level) {
    const std::size_t level_end = cells.size();
    const bool deeper = level < levels;  // the last level's children the search forms
    for (std::size_t q = level_begin; q < level_end; ++q) {
      const HierarchyCell c = cells[q];
      const Rifs::Children& kids = s.children(std::size_t(c.last));
      cache->begin.push_back(std::uint32_t(cache->cx.size()));
      for (std::size_t k = 0; k < run_length(s, c.last); ++k) {
        const Vec3 centre = estimated_child_centre(c.w, kids, k);
        cache->cx.push_back(centre.x), cache->cy.push_back(centre.y), cache->cz.push_back(centre.z);
        const bool kept = deeper && k < kids.map.size();
        cache->child.push_back(kept ? std::uint32_t(cells.size() + 1) : 0);
        if (kept) cells.push_back(child_cell(s, c, kids.map[k]));
      }
    }
    level_begin = level_end;
  }
  for (auto* v : {&cache->cx, &cache->cy, &cache->cz})
    v->resize(v->size() + Rifs::kChildLanes, 0.0);
  cache->child.resize(cache->child.size() + Rifs::kChildLanes, 0);
  return cache;
}

}  // namespace

const Rifs::CellCache& Rifs::cell_cache(double epsilon, int max_depth) const {
  CellCacheHolder& h = *cell_cache_;
  std::call_once(h.once, [&] {
    h.fitting = fitting_levels(*this, kCacheBytes);
    h.fitting_first = fitting_levels(*this, kFirstCacheBytes);
    h.largest = *std::max_element(contraction_.begin(), contraction_.end());
  });
  // Counted (relaxed: only a heuristic) while below the limit, then only read.
  const bool first = h.searches.load(std::memory_order_relaxed) < kFirstSearches &&
                     h.searches.fetch_add(1, std::memory_order_relaxed) < kFirstSearches;
  // The frontier's deepest level: every ball of the next is within ε/2 (radii shrink at
  // least by the largest contraction a level), or max_depth. Cells above it can be opened.
  int deepest = 1;
  for (double r = bound_.radius * h.largest; deepest < max_depth && r > 0.5 * epsilon;
       r *= h.largest)
    ++deepest;
  const int levels =
      std::clamp(std::min(deepest - 1, first ? h.fitting_first : h.fitting), 0, kMaxCachedLevels);
  CellCacheHolder::Slot& slot = h.slots[std::size_t(levels)];
  std::call_once(slot.once, [&] {
    slot.cache = levels > 0 ? build_cell_cache(*this, levels) : std::make_unique<CellCache>();
  });
  return *slot.cache;
}

// ---- geometric distance -------------------------------------------------------------------

namespace {

using lanes::kLanes;
using lanes::LaneMask;
using lanes::Lanes;
using lanes::load_lanes;
using lanes::passing_lanes;

// Which of a cell's children first, first + 1, … (at most 64) may hold a frontier ball
// nearer than the best, `bound` = best + tolerance: bit i set for child first + i, whose
// squared distance goes to d2[i]. Child i's centre is W(w_i(c)), from the cell's map W, or
// read from `centres` (a cached cell's: cx, cy, cz runs computed by the same expression).
// In SIMD lanes, each rounding as the scalar expression's would, and without a branch per
// child (most are rejected, unpredictably); the arrays are padded to whole registers.
ASPERITY_MULTIVERSION
std::uint64_t nearer_children(const AffineMap& W, const double* const* centres, Vec3 x,
                              const Rifs::Children& kids, std::size_t first, double radius,
                              double bound, double* d2) {
  static_assert(kLanes == Rifs::kChildLanes);
  const auto& m = W.m.m;
  const std::size_t n = std::min<std::size_t>(64, kids.map.size() - first);
  std::uint64_t mask = 0;
  for (std::size_t i = 0; i < n; i += kLanes) {
    const std::size_t at = first + i;
    Lanes dx, dy, dz;
    if (centres) {
      load_lanes(dx, centres[0] + at), load_lanes(dy, centres[1] + at);
      load_lanes(dz, centres[2] + at);
      dx = x.x - dx, dy = x.y - dy, dz = x.z - dz;
    } else {
      Lanes cx, cy, cz;
      load_lanes(cx, &kids.cx[at]), load_lanes(cy, &kids.cy[at]), load_lanes(cz, &kids.cz[at]);
      dx = x.x - (m[0] * cx + m[1] * cy + m[2] * cz + W.t.x);
      dy = x.y - (m[3] * cx + m[4] * cy + m[5] * cz + W.t.y);
      dz = x.z - (m[6] * cx + m[7] * cy + m[8] * cz + W.t.z);
    }
    const Lanes d = dx * dx + dy * dy + dz * dz;
    Lanes contraction;
    load_lanes(contraction, &kids.contraction[at]);
    std::memcpy(d2 + i, &d, sizeof d);
    mask |= passing_lanes(d, bound + radius * contraction) << i;
  }
  // Padding lanes are no children.
  if (n < 64) mask &= (std::uint64_t(1) << n) - 1;
  return mask;
}

// A warm start for the distance search: any frontier ball's distance is an upper bound of
// the minimum, and the search then opens only cells nearer than it: the seeds' ball (the
// one nearest their box's centre) or the one this thread found last for the same frontier
// (renders ask about neighbouring points one after another), whichever is nearer.
struct LastBall {
  std::uint64_t system = 0;  // Rifs::id()
  double epsilon = 0;
  int max_depth = 0;
  Ball ball;
};

// A cell of the search by reference: a place in `formed` or, with kInCache, in the cell
// cache.
constexpr std::uint32_t kInCache = 1u << 31;
struct Pending {
  double lower, radius;
  std::uint32_t parent;  // the parent cell (its map is formed)
  std::uint32_t cached;  // the cell's own place in the cache + 1; 0: formed on entry
  int map;               // w_map applied innermost; −1: the parent itself (a start cell)
  int level;
};
// Which way this thread answers a system's batches (ifs_distances), in groups or point by
// point: the values are the same either way, the cost is not (groups share the cells of
// points near one another, which pays where the balls overlap, as the leaf's do, and not
// where they barely touch, as the sponge's). Each way's recent cost per point, timed.
struct BatchClock {
  std::uint64_t system = 0;              // Rifs::id(), 0: unused
  double seconds_per_point[2] = {0, 0};  // [grouped, single]; 0: not yet tried
  unsigned calls = 0;
};
// The search's per-thread scratch, in one small thread-local object. In the static TLS block
// (initial-exec): a shared library's default model pays a __tls_get_addr call on every
// access, measured at ~8 % of a fractal render; the object is small enough for the surplus
// glibc keeps for libraries loaded later (the Python module).
struct SearchScratch {
  std::vector<HierarchyCell> formed;
  std::vector<Pending> stack, children;
  LastBall last;
  std::array<BatchClock, 4> clocks;
};
SearchScratch& search_scratch() {
  [[gnu::tls_model("initial-exec")]] thread_local SearchScratch scratch;
  return scratch;
}

const Ball* warm_start(const Rifs& s, Vec3 x, double epsilon, int max_depth,
                       const DistanceSeeds* seeds, const LastBall& last) {
  const Ball* from_seeds = seeds && seeds->warm ? &seeds->ball : nullptr;
  const Ball* from_last =
      last.system == s.id() && last.epsilon == epsilon && last.max_depth == max_depth ? &last.ball
                                                                                      : nullptr;
  if (!from_seeds || !from_last) return from_seeds ? from_seeds : from_last;
  const auto distance = [&](const Ball* b) { return length(x - b->center) - b->radius; };
  return distance(from_last) < distance(from_seeds) ? from_last : from_seeds;
}

template <class Visit>
void for_each_child(const Rifs& s, const HierarchyCell& c, Visit visit) {
  for (int i : s.predecessors(c.last)) visit(child_cell(s, c, i));
}

// Pushes a cell's surviving children with the nearest (least `key`) popped first, the rest
// in their order: the first descent is the greedy one, whose leaf usually prunes the rest.
template <auto Key, class P>
inline void push_nearest_last(std::vector<P>& stack, const std::vector<P>& children) {
  if (children.empty()) return;
  std::size_t nearest = 0;
  for (std::size_t k = 1; k < children.size(); ++k)
    if (children[k].*Key < children[nearest].*Key) nearest = k;
  for (std::size_t k = 0; k < children.size(); ++k)
    if (k != nearest) stack.push_back(children[k]);
  stack.push_back(children[nearest]);
}

[[noreturn, gnu::cold, gnu::noinline]] void too_many_cells() {
  throw FractalCostError(
      "ifs_distance: more than " + std::to_string(fractal_cost_limits().distance_cells) +
      " cells for one evaluation (raise epsilon, lower max_depth, or raise --fractal-cells)");
}

// Counts a cell a search opens against the cost limit.
inline void count_cell(long& visited, long limit) {
  if (++visited > limit) too_many_cells();
}

// The cell a search's reference names: kInCache | a place in the cell cache, or a place in
// `formed`.
inline const HierarchyCell& cell_at(const std::vector<HierarchyCell>& formed,
                                    const Rifs::CellCache& cache, std::uint32_t ref) {
  return ref & kInCache ? cache.cells[ref & ~kInCache] : formed[ref];
}

// The reference of the cell a pending entry names: cached (`cached`: its place + 1), a start
// cell already formed (map < 0: the parent itself), or the parent's child by that map, its
// map composed now, on entry.
inline std::uint32_t enter_cell(std::vector<HierarchyCell>& formed, const Rifs::CellCache& cache,
                                const Rifs& s, std::uint32_t parent, std::uint32_t cached, int map,
                                double radius, int level) {
  if (cached != 0) return kInCache | (cached - 1);
  if (map < 0) return parent;
  formed.push_back(
      {compose(cell_at(formed, cache, parent).w, s.map(std::size_t(map))), radius, map, level});
  return std::uint32_t(formed.size() - 1);
}

// A pending frontier ball's centre by its cell's map: cached, a start cell's, or composed
// here and not kept.
template <class P>
inline Vec3 frontier_centre(const std::vector<HierarchyCell>& formed, const Rifs::CellCache& cache,
                            const Rifs& s, const P& p) {
  const Vec3 c = s.bound().center;
  if (p.cached != 0) return cache.cells[p.cached - 1].w.apply(c);
  if (p.map < 0) return formed[p.parent].w.apply(c);
  return compose(cell_at(formed, cache, p.parent).w, s.map(std::size_t(p.map))).apply(c);
}

}  // namespace

HierarchyCell child_cell(const Rifs& s, const HierarchyCell& c, int i) {
  return {compose(c.w, s.map(std::size_t(i))), c.radius * s.contraction(std::size_t(i)), i,
          c.level + 1};
}

DistanceResult ifs_distance(const Rifs& s, Vec3 x, double epsilon, int max_depth,
                            const DistanceSeeds* seeds) {
  // Depth first over the cells, each cell's children nearest first, so the first leaf
  // reached is a greedy descent's (a close upper bound) and the rest is pruned against it:
  // a cell whose lower bound ‖x − centre‖ − radius is no nearer than the best leaf holds no
  // nearer one. A child's bound is estimated from its parent's map applied to w_i(c) (a
  // matrix-vector product); its own composed map W ∘ w_i (a matrix product, in the one
  // order that makes deeper cells round as every search does) is formed only when it is
  // entered. Bounds are monotone down the hierarchy with a slack of ~1e-9·R (Rifs()), which
  // dwarfs the estimates' rounding, so the result is the exact minimum over the frontier's
  // computed distances whatever the order or the start. Scratch is kept per thread.
  SearchScratch& scratch = search_scratch();  // one thread-local lookup per call
  // (references, not a structured binding: clang 14 cannot capture those in lambdas)
  std::vector<HierarchyCell>& formed = scratch.formed;
  std::vector<Pending>&stack = scratch.stack, &children = scratch.children;
  double distances2[64 + kLanes];  // nearer_children writes whole registers
  LastBall& last = scratch.last;
  formed.clear(), stack.clear();
  const Ball& B = s.bound();
  DistanceResult best{std::numeric_limits<double>::infinity(), {}, 0};
  if (const Ball* start = warm_start(s, x, epsilon, max_depth, seeds, last))
    best = {length(x - start->center) - start->radius, *start, 0};

  const double tolerance = 1e-10 * s.rounding_scale();  // ≫ an estimate's rounding
  const auto nearer = [&](double lower) { return lower - tolerance < best.value; };
  const Rifs::CellCache& cache = s.cell_cache(epsilon, max_depth);
  children.clear();
  // A start cell no nearer than the warm start's ball would be skipped when popped: it is
  // left out now, its cell not copied.
  const auto start_from = [&](const HierarchyCell& c, std::uint32_t cached) {
    if (cached > cache.cells.size()) cached = 0;  // a seed from a larger cache: formed
    const double lower = length(x - c.w.apply(B.center)) - c.radius;
    if (!nearer(lower)) return;
    if (cached != 0) return children.push_back({lower, c.radius, 0, cached, -1, c.level});
    formed.push_back(c);
    children.push_back({lower, c.radius, std::uint32_t(formed.size() - 1), 0, -1, c.level});
  };
  if (seeds) {
    // Nearest to the box first: once a seed's bound over the whole box is no nearer than
    // the best, neither is any later one's.
    for (std::size_t k = 0; k < seeds->cells.size() && nearer(seeds->box_lower[k]); ++k)
      start_from(seeds->cells[k], seeds->cached[k]);
  } else {
    for (std::size_t j = 0; j < s.size(); ++j)
      start_from(s.root_cells()[j], cache.cells.empty() ? 0 : std::uint32_t(j + 1));
  }
  push_nearest_last<&Pending::lower>(stack, children);

  const double leaf_radius = 0.5 * epsilon;
  const long limit = fractal_cost_limits().distance_cells;
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    if (!nearer(p.lower)) continue;
    count_cell(best.visited, limit);
    if (p.radius <= leaf_radius || p.level >= max_depth) {
      const Vec3 centre = frontier_centre(formed, cache, s, p);  // a frontier ball
      const double d = length(x - centre) - p.radius;
      if (d < best.value) best.value = d, best.ball = {centre, p.radius};
      continue;
    }
    // Entering the cell: cached, a start cell already formed, or its map composed now
    // (enter_cell written out: through the call this hot loop measured ~7 % slower, GCC 12).
    std::uint32_t ref = p.parent;
    if (p.cached != 0) {
      ref = kInCache | (p.cached - 1);
    } else if (p.map >= 0) {
      formed.push_back(
          {compose(cell_at(formed, cache, p.parent).w, s.map(p.map)), p.radius, p.map, p.level});
      ref = std::uint32_t(formed.size() - 1);
    }
    const HierarchyCell& c = cell_at(formed, cache, ref);
    children.clear();
    const Rifs::Children& kids = s.children(c.last);
    const double bound = best.value + tolerance;
    // A cached cell's children: their centres read, their own places in the cache.
    const std::uint32_t* child_places = nullptr;
    const double* centres[3];
    if (p.cached != 0) {
      const std::uint32_t at = cache.begin[p.cached - 1];
      centres[0] = &cache.cx[at], centres[1] = &cache.cy[at], centres[2] = &cache.cz[at];
      child_places = &cache.child[at];
    }
    for (std::size_t first = 0; first < kids.map.size(); first += 64) {
      // Most children are rejected on squares; the root is taken for the rest.
      for (std::uint64_t near = nearer_children(c.w, child_places ? centres : nullptr, x, kids,
                                                first, c.radius, bound, distances2);
           near != 0; near &= near - 1) {
        const int i = __builtin_ctzll(near);
        const std::size_t k = first + std::size_t(i);
        const double radius = c.radius * kids.contraction[k];
        children.push_back({std::sqrt(distances2[i]) - radius, radius, ref,
                            child_places ? child_places[k] : 0, kids.map[k], c.level + 1});
      }
    }
    push_nearest_last<&Pending::lower>(stack, children);
  }
  if (std::isfinite(best.value)) last = {s.id(), epsilon, max_depth, best.ball};
  return best;
}

namespace {

// A group of points searched together (ifs_distances): their coordinates, best values and
// balls side by side, padded to kGroup lanes (copies of a real point) so that every loop
// over them has a fixed length the compiler vectorizes.
constexpr std::size_t kGroup = kLanes;
struct Group {
  Lanes x, y, z;
  Lanes best;
  Lanes cx, cy, cz, r;  // each point's ball
};

// Whether some point of the group may have a frontier ball under the cell whose ball is
// (c, radius), nearer than its best: the scalar search's test ‖x − c‖ − r < best + tolerance
// on squares, for every point at once (passing_lanes: a group's coordinates are finite, so
// no lane's squares or reach are NaN); `d2` gets the squared distances.
inline bool may_hold_nearer(const Group& g, Vec3 c, double radius, double tolerance, Lanes& d2) {
  const Lanes dx = g.x - c.x, dy = g.y - c.y, dz = g.z - c.z;
  d2 = dx * dx + dy * dy + dz * dz;
  return lanes::any_passing(d2, g.best + tolerance + radius);
}

inline double least(const Lanes& v) {
  double m = v[0];
  for (std::size_t k = 1; k < kGroup; ++k) m = std::min(m, v[k]);
  return m;
}

// A frontier ball's distance for every point, kept where it is nearer: the scalar search's
// very expression, so each point's minimum has the same bits.
inline void take_nearer(Group& g, Vec3 c, double radius) {
  const Lanes dx = g.x - c.x, dy = g.y - c.y, dz = g.z - c.z;
  const Lanes d2 = dx * dx + dy * dy + dz * dz;
  Lanes v = d2;
  for (std::size_t k = 0; k < kGroup; ++k) v[k] = std::sqrt(v[k]);
  v -= radius;
  const LaneMask nearer = v < g.best;
  g.best = nearer ? v : g.best;
  g.cx = nearer ? Lanes{} + c.x : g.cx, g.cy = nearer ? Lanes{} + c.y : g.cy;
  g.cz = nearer ? Lanes{} + c.z : g.cz, g.r = nearer ? Lanes{} + radius : g.r;
}

struct GroupPending {
  Vec3 centre;  // the cell's centre as its parent estimated it (its bound's centre)
  double radius, order;
  std::uint32_t parent, cached;  // as Pending's
  int map, level;
};
struct GroupScratch {
  std::vector<HierarchyCell> formed;
  std::vector<GroupPending> stack, children;
};

// One group's search: the scalar search's cells and bounds, a cell opened when it may hold
// a nearer ball for any of the points; each point's minimum is the full search's. Compiled
// per instruction set with the lane helpers inlined into it.
ASPERITY_MULTIVERSION
long search_group(const Rifs& s, Group& g, double epsilon, int max_depth,
                  const DistanceSeeds* seeds, GroupScratch& scratch) {
  std::vector<HierarchyCell>& formed = scratch.formed;
  std::vector<GroupPending>&stack = scratch.stack, &children = scratch.children;
  formed.clear(), stack.clear(), children.clear();
  const Ball& B = s.bound();
  const double tolerance = 1e-10 * s.rounding_scale();
  const double leaf_radius = 0.5 * epsilon;
  const long limit = fractal_cost_limits().distance_cells * long(kGroup);
  long visited = 0;
  const Rifs::CellCache& cache = s.cell_cache(epsilon, max_depth);
  const auto start_from = [&](const HierarchyCell& c, std::uint32_t cached) {
    if (cached > cache.cells.size()) cached = 0;  // a seed from a larger cache: formed
    if (cached != 0)
      return children.push_back({c.w.apply(B.center), c.radius, 0, 0, cached, -1, c.level});
    formed.push_back(c);
    children.push_back(
        {c.w.apply(B.center), c.radius, 0, std::uint32_t(formed.size() - 1), 0, -1, c.level});
  };
  if (seeds) {
    double worst = g.best[0];
    for (std::size_t k = 1; k < kGroup; ++k) worst = std::max(worst, g.best[k]);
    for (std::size_t k = 0; k < seeds->cells.size() && seeds->box_lower[k] - tolerance < worst; ++k)
      start_from(seeds->cells[k], seeds->cached[k]);
  } else {
    for (std::size_t j = 0; j < s.size(); ++j)
      start_from(s.root_cells()[j], cache.cells.empty() ? 0 : std::uint32_t(j + 1));
  }
  Lanes d2;
  for (GroupPending& c : children) {
    may_hold_nearer(g, c.centre, c.radius, tolerance, d2);
    c.order = std::sqrt(least(d2)) - c.radius;
  }
  push_nearest_last<&GroupPending::order>(stack, children);
  while (!stack.empty()) {
    const GroupPending p = stack.back();
    stack.pop_back();
    if (!may_hold_nearer(g, p.centre, p.radius, tolerance, d2)) continue;
    count_cell(visited, limit);
    if (p.radius <= leaf_radius || p.level >= max_depth) {  // as the point search does
      const Vec3 centre = frontier_centre(formed, cache, s, p);
      take_nearer(g, centre, p.radius);
      continue;
    }
    const std::uint32_t ref =
        enter_cell(formed, cache, s, p.parent, p.cached, p.map, p.radius, p.level);
    const HierarchyCell& c = cell_at(formed, cache, ref);
    children.clear();
    const Rifs::Children& kids = s.children(c.last);
    const std::uint32_t at = p.cached != 0 ? cache.begin[p.cached - 1] : 0;
    for (std::size_t k = 0; k < kids.map.size(); ++k) {
      // nearer_children's centre: read from the cache, or formed by the same expression.
      const Vec3 centre = p.cached != 0 ? Vec3{cache.cx[at + k], cache.cy[at + k], cache.cz[at + k]}
                                        : estimated_child_centre(c.w, kids, k);
      const double radius = c.radius * kids.contraction[k];
      if (!may_hold_nearer(g, centre, radius, tolerance, d2)) continue;
      children.push_back({centre, radius, std::sqrt(least(d2)) - radius, ref,
                          p.cached != 0 ? cache.child[at + k] : 0, kids.map[k], c.level + 1});
    }
    push_nearest_last<&GroupPending::order>(stack, children);
  }
  return visited;
}

long search_grouped(const Rifs& s, const double* x, const double* y, const double* z, std::size_t n,
                    double epsilon, int max_depth, const DistanceSeeds* seeds, double* values,
                    Ball* balls, SearchScratch& single) {
  [[gnu::tls_model("initial-exec")]] thread_local GroupScratch scratch;  // see SearchScratch
  long visited = 0;
  Group g;
  for (std::size_t first = 0; first < n; first += kGroup) {
    const std::size_t count = std::min(kGroup, n - first);
    // A group holding a NaN or infinite coordinate goes point by point: may_hold_nearer
    // assumes no NaN, and an infinite point would pass every cell (its reach and squared
    // distances both ∞) where the point search enters none.
    bool finite = true;
    for (std::size_t i = first; i < first + count; ++i)
      finite = finite && std::isfinite(x[i]) && std::isfinite(y[i]) && std::isfinite(z[i]);
    if (!finite) {
      for (std::size_t i = first; i < first + count; ++i) {
        const DistanceResult d = ifs_distance(s, {x[i], y[i], z[i]}, epsilon, max_depth, seeds);
        values[i] = d.value, visited += d.visited;
        if (balls) balls[i] = d.ball;
      }
      continue;
    }
    for (std::size_t k = 0; k < kGroup; ++k) {
      const std::size_t i = first + std::min(k, count - 1);  // pad with the last point
      g.x[k] = x[i], g.y[k] = y[i], g.z[k] = z[i];
      g.best[k] = std::numeric_limits<double>::infinity();
    }
    // Warm starts as the scalar search takes them: each point from the nearer of the
    // seeds' ball and this thread's last one.
    for (std::size_t k = 0; k < kGroup; ++k) {
      const Vec3 p{g.x[k], g.y[k], g.z[k]};
      if (const Ball* start = warm_start(s, p, epsilon, max_depth, seeds, single.last)) {
        g.best[k] = length(p - start->center) - start->radius;
        g.cx[k] = start->center.x, g.cy[k] = start->center.y, g.cz[k] = start->center.z;
        g.r[k] = start->radius;
      }
    }
    visited += search_group(s, g, epsilon, max_depth, seeds, scratch);
    for (std::size_t k = 0; k < count; ++k) {
      values[first + k] = g.best[k];
      if (balls) balls[first + k] = {{g.cx[k], g.cy[k], g.cz[k]}, g.r[k]};
    }
    const std::size_t k = count - 1;
    if (std::isfinite(g.best[k]))
      single.last = {s.id(), epsilon, max_depth, {{g.cx[k], g.cy[k], g.cz[k]}, g.r[k]}};
  }
  return visited;
}

BatchClock& batch_clock(SearchScratch& scratch, std::uint64_t system) {
  for (BatchClock& c : scratch.clocks)
    if (c.system == system) return c;
  // A system not seen lately takes the least used slot.
  BatchClock* slot = &scratch.clocks[0];
  for (BatchClock& c : scratch.clocks)
    if (c.calls < slot->calls) slot = &c;
  *slot = {system};
  return *slot;
}

}  // namespace

long ifs_distances(const Rifs& s, const double* x, const double* y, const double* z, std::size_t n,
                   double epsilon, int max_depth, const DistanceSeeds* seeds, double* values,
                   Ball* balls, BatchWay forced) {
  if (n == 0) return 0;
  SearchScratch& scratch = search_scratch();
  BatchClock& clock = batch_clock(scratch, s.id());
  // The way that has cost less lately; the other now and then, as the points move on.
  const double* cost = clock.seconds_per_point;
  int way = cost[0] == 0 ? 0 : cost[1] == 0 ? 1 : cost[0] <= cost[1] ? 0 : 1;
  if (++clock.calls % 128 == 0) way = 1 - way;
  if (forced != BatchWay::Cheaper) way = forced == BatchWay::Grouped ? 0 : 1;
  const auto start = std::chrono::steady_clock::now();
  long visited = 0;
  if (way == 0) {
    visited = search_grouped(s, x, y, z, n, epsilon, max_depth, seeds, values, balls, scratch);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const DistanceResult d = ifs_distance(s, {x[i], y[i], z[i]}, epsilon, max_depth, seeds);
      values[i] = d.value;
      if (balls) balls[i] = d.ball;
      visited += d.visited;
    }
  }
  const double per_point =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / double(n);
  clock.seconds_per_point[way] = cost[way] == 0 ? per_point : 0.75 * cost[way] + 0.25 * per_point;
  return visited;
}

std::shared_ptr<const EscapeCuts> escape_cuts(const Rifs& s, const Box& box, int depth) {
  if (!(length(box.size()) < std::numeric_limits<double>::infinity())) return nullptr;
  // A prefix's points lie in its cell's ball W(B) (radius R·Πs_i around W(c)); a map whose
  // child ball misses the box cannot be followed from any point of it. The margin covers
  // the rounding of the search's inverse images, which may find a point just outside a
  // ball inside it.
  const Ball& B = s.bound();
  const double margin = 1e-9 * s.rounding_scale();
  const auto meets = [&](const HierarchyCell& c) {
    const Vec3 centre = c.w.apply(B.center);
    Vec3 gap;
    for (int a = 0; a < 3; ++a)
      gap[a] = std::max({box.lo[a] - centre[a], centre[a] - box.hi[a], 0.0});
    return !(length(gap) > c.radius + margin);
  };
  auto cuts = std::make_shared<EscapeCuts>();
  // Breadth first, so that the cap keeps the shallow levels; the root's cell is level 0.
  std::vector<std::pair<std::size_t, HierarchyCell>> queue{{0, {{}, B.radius, -1, 0}}};
  cuts->nodes.emplace_back();
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const auto [index, cell] = queue[q];
    std::vector<HierarchyCell> kept;
    const auto keep = [&](const HierarchyCell& c) {
      if (meets(c)) kept.push_back(c);
    };
    if (cell.level == 0)
      for (const HierarchyCell& c : s.root_cells()) keep(c);
    else
      for_each_child(s, cell, keep);
    EscapeCuts::Node node;
    for (const HierarchyCell& c : kept) {
      node.maps.push_back(c.last);
      // A node of its own while the cap allows and the search goes deeper there.
      const bool open = cell.level + 1 < depth && cuts->nodes.size() < kMaxEscapeCutNodes;
      node.child.push_back(open ? int(cuts->nodes.size()) : -1);
      if (open) {
        cuts->nodes.emplace_back();
        queue.push_back({cuts->nodes.size() - 1, c});
      }
    }
    cuts->nodes[index] = std::move(node);
  }
  return cuts;
}

std::shared_ptr<const DistanceSeeds> distance_seeds(const Rifs& s, const Box& box, double epsilon,
                                                    int max_depth, const DistanceSeeds* within) {
  const Vec3 centre = box.center();
  const double h = 0.5 * length(box.size());
  if (!std::isfinite(h)) return nullptr;
  // Every point of the box has a frontier ball within d(centre) + h (the field is
  // 1-Lipschitz); a cell whose ball is farther than that from the whole box holds no ball
  // that can win there. The margin covers the rounding of the computed distances (the
  // pruned search must still reach every ball the full one could return).
  const Ball& B = s.bound();
  const DistanceResult at_centre = ifs_distance(s, centre, epsilon, max_depth, within);
  const double reach = at_centre.value + h;
  const double margin = 1e-9 * (std::abs(reach) + length(centre - B.center) + B.radius);
  const double leaf_radius = 0.5 * epsilon;
  struct Seed {
    HierarchyCell cell;
    double box_lower;
    std::uint32_t cached;  // place in the cell cache + 1; 0: none
  };
  const Rifs::CellCache& cache = s.cell_cache(epsilon, max_depth);
  const auto can_win = [&](const HierarchyCell& c, std::uint32_t cached, std::vector<Seed>& into) {
    const double box_lower = length(centre - c.w.apply(B.center)) - c.radius - h;
    if (cached > cache.cells.size()) cached = 0;  // `within` from a larger cache
    if (box_lower <= reach + margin) into.push_back({c, box_lower - margin, cached});
  };
  std::vector<Seed> seeds, children;
  if (within) {
    for (std::size_t k = 0; k < within->cells.size(); ++k)
      can_win(within->cells[k], within->cached[k], seeds);
  } else {
    for (std::size_t j = 0; j < s.size(); ++j)
      can_win(s.root_cells()[j], cache.cells.empty() ? 0 : std::uint32_t(j + 1), seeds);
  }
  // Split the largest cell while the seeds stay at most kMaxDistanceSeeds: every search from
  // them starts that much deeper, and pays one bound per seed.
  const long limit = fractal_cost_limits().distance_cells;
  for (long splits = 0; splits < limit; ++splits) {
    std::size_t largest = seeds.size();
    for (std::size_t k = 0; k < seeds.size(); ++k) {
      const HierarchyCell& c = seeds[k].cell;
      if (c.radius > leaf_radius && c.level < max_depth &&
          (largest == seeds.size() || c.radius > seeds[largest].cell.radius))
        largest = k;
    }
    if (largest == seeds.size()) break;  // all leaves
    children.clear();
    const Seed& parent = seeds[largest];
    const std::vector<int>& maps = s.children(std::size_t(parent.cell.last)).map;
    for (std::size_t k = 0; k < maps.size(); ++k) {
      const std::uint32_t cached =
          parent.cached != 0 ? cache.child[cache.begin[parent.cached - 1] + k] : 0;
      can_win(child_cell(s, parent.cell, maps[k]), cached, children);
    }
    if (seeds.size() - 1 + children.size() > kMaxDistanceSeeds) break;
    seeds[largest] = seeds.back();
    seeds.pop_back();
    seeds.insert(seeds.end(), children.begin(), children.end());
  }
  // Nearest the box first (the search's early exit relies on the order).
  std::sort(seeds.begin(), seeds.end(),
            [](const Seed& a, const Seed& b) { return a.box_lower < b.box_lower; });
  auto out = std::make_shared<DistanceSeeds>();
  out->ball = at_centre.ball, out->warm = std::isfinite(at_centre.value);
  for (const Seed& seed : seeds) {
    out->cells.push_back(seed.cell);
    out->box_lower.push_back(seed.box_lower);
    out->cached.push_back(seed.cached);
  }
  return out;
}

// ---- hierarchy queries --------------------------------------------------------------------

int membership(const Rifs& s, Vec3 x, int depth,
               const std::function<void(const Ball&, int, bool)>& visit) {
  const Ball& B = s.bound();
  const bool in_b = length(x - B.center) <= B.radius;
  if (visit) visit(B, 0, in_b);
  if (!in_b) return -1;
  int deepest = 0;
  // Depth first over cells (composition, last map); a ball that does not hold x is a leaf.
  std::function<void(const AffineMap&, double, int, int)> dfs = [&](const AffineMap& w, double r,
                                                                    int last, int level) {
    const Ball ball{w.apply(B.center), r};
    const bool inside = length(x - ball.center) <= r;
    if (visit) visit(ball, level, inside);
    if (!inside) return;
    deepest = std::max(deepest, level);
    if (level >= depth || deepest >= depth) return;
    for (int i : s.predecessors(last))
      dfs(compose(w, s.map(i)), r * s.contraction(i), i, level + 1);
  };
  for (std::size_t j = 0; j < s.size() && deepest < depth; ++j)
    dfs(s.map(j), s.contraction(j) * B.radius, int(j), 1);
  return deepest;
}

HierarchyHit hierarchy_hit(const Rifs& s, Vec3 o, Vec3 d, double t_min, double t_max,
                           double footprint_at_1, double footprint_at_0, int max_depth) {
  HierarchyHit best;
  best.t = t_max;
  const Ball& B = s.bound();
  // Entry and exit of the ray in a ball (d is unit length).
  const auto span = [&](const Ball& b, double& t0, double& t1) {
    const Vec3 oc = o - b.center;
    const double half_b = dot(oc, d), c = dot(oc, oc) - b.radius * b.radius;
    const double disc = half_b * half_b - c;
    if (disc < 0) return false;
    const double root = std::sqrt(disc);
    t0 = -half_b - root, t1 = -half_b + root;
    return t1 >= t_min && t0 <= best.t;
  };
  struct Child {
    double t0;
    AffineMap w;
    double r;
    int last;
  };
  std::function<void(const AffineMap&, double, int, int, double)> dfs = [&](const AffineMap& w,
                                                                            double r, int last,
                                                                            int level, double t0) {
    const double entry = std::max(t0, t_min);
    if (entry >= best.t) return;
    if (r <= footprint_at_1 * entry + footprint_at_0 || level >= max_depth) {
      best.hit = true;
      best.t = entry;
      const Vec3 c = w.apply(B.center);
      const Vec3 n = o + d * entry - c;
      best.normal = length(n) > 0 ? normalize(n) : -d;
      return;
    }
    std::vector<Child> kids;
    for (int i : s.predecessors(last)) {
      const AffineMap cw = compose(w, s.map(i));
      const double cr = r * s.contraction(i);
      double a, b;
      ++best.visited;
      if (span({cw.apply(B.center), cr}, a, b)) kids.push_back({a, cw, cr, i});
    }
    std::sort(kids.begin(), kids.end(), [](const Child& x, const Child& y) { return x.t0 < y.t0; });
    for (const Child& k : kids) dfs(k.w, k.r, k.last, level + 1, k.t0);
  };
  std::vector<Child> roots;
  for (std::size_t j = 0; j < s.size(); ++j) {
    double a, b;
    ++best.visited;
    const Ball ball{s.map(j).apply(B.center), s.contraction(j) * B.radius};
    if (span(ball, a, b)) roots.push_back({a, s.map(j), ball.radius, int(j)});
  }
  std::sort(roots.begin(), roots.end(), [](const Child& x, const Child& y) { return x.t0 < y.t0; });
  for (const Child& k : roots) dfs(k.w, k.r, k.last, 1, k.t0);
  if (!best.hit) best.t = 0;
  return best;
}

}  // namespace asperity
