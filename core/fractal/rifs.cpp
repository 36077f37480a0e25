#include "asperity/fractal/rifs.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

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
  void visit(Vec3 y, int level, int j) {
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
      for (int i : *next) {
        const Vec3 z = s.inverse(i).apply(y);
        if (!inside(z)) continue;
        deeper = true;
        path.push_back(i);
        visit(z, level + 1, i);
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

EscapeResult escape_time(const Rifs& s, Vec3 x, int depth, bool continuous) {
  EscapeSearch search{s, depth, continuous};
  if (!search.inside(x)) return {0, 0, {}, -1};
  search.visit(x, 0, -1);
  const int discrete = search.best_level + 1;  // smallest n with x ∉ wⁿ(B)
  // Continuous: (n − 1) + res, which is 0 on the boundary of B (continuous with the 0
  // outside) and reaches each next integer where the next level begins.
  const double value = continuous
                           ? search.best_level + (search.best_level < depth ? search.best_res : 0.0)
                           : discrete;
  return {value, discrete, search.best_path, search.best_exit};
}

// ---- geometric distance -------------------------------------------------------------------

DistanceResult ifs_distance(const Rifs& s, Vec3 x, double epsilon, int max_depth) {
  struct Cell {
    AffineMap w;  // the composition w_{m1} ∘ … ∘ w_{mn}
    double radius;
    int last, level;
  };
  // The open cells live in an arena and the heap orders small (bound, index) entries, so a
  // heap step moves 16 bytes, not a whole map; both are kept per thread between calls (a
  // render makes millions of calls, each opening thousands of cells).
  struct Open {
    double lower;  // ‖x − centre‖ − radius
    std::uint32_t cell;
    bool operator>(const Open& o) const { return lower > o.lower; }
  };
  thread_local std::vector<Cell> cells;
  thread_local std::vector<Open> open;
  cells.clear(), open.clear();
  const Ball& B = s.bound();
  const auto lower_bound = [&](const AffineMap& w, double radius) {
    return length(x - w.apply(B.center)) - radius;
  };
  const auto push = [&](double lower, const AffineMap& w, double radius, int last, int level) {
    open.push_back({lower, std::uint32_t(cells.size())});
    cells.push_back({w, radius, last, level});
    std::push_heap(open.begin(), open.end(), std::greater<>{});
  };
  for (std::size_t j = 0; j < s.size(); ++j) {
    const double radius = s.contraction(j) * B.radius;
    push(lower_bound(s.map(j), radius), s.map(j), radius, int(j), 1);
  }
  DistanceResult best{std::numeric_limits<double>::infinity(), {}, 0};
  const double leaf_radius = 0.5 * epsilon;
  const long limit = fractal_cost_limits().distance_cells;
  while (!open.empty()) {
    std::pop_heap(open.begin(), open.end(), std::greater<>{});
    const Open top = open.back();
    open.pop_back();
    const Cell c = cells[top.cell];  // a copy: pushing children may move the arena
    if (++best.visited > limit)
      throw FractalCostError(
          "ifs_distance: more than " + std::to_string(limit) +
          " cells for one evaluation (raise epsilon, lower max_depth, or raise --fractal-cells)");
    if (top.lower >= best.value) break;  // every remaining cell is at least as far
    if (c.radius <= leaf_radius || c.level >= max_depth) {
      best.value = top.lower;
      best.ball = {c.w.apply(B.center), c.radius};
      continue;
    }
    for (int i : s.predecessors(c.last)) {
      const AffineMap w = compose(c.w, s.map(i));
      const double radius = c.radius * s.contraction(i);
      const double lower = lower_bound(w, radius);
      if (lower < best.value) push(lower, w, radius, i, c.level + 1);
    }
  }
  return best;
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
