#include "asperity/fractal/frontier.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>

#include "asperity/fractal/lanes.h"
#include "asperity/util/multiversion.h"

namespace asperity {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Which of a bucket's n balls (n a multiple of the lanes) may be nearer than the best,
// `bound` = best + tolerance: bit k for ball k, its squared distance to d2[k]. The scalar
// test in SIMD lanes (lanes.h), the distances by the search's expression; a NaN passes
// harmlessly (its distance is no nearer) and an empty slot, at infinity, never.
ASPERITY_MULTIVERSION
unsigned bucket_candidates(const double* cx, const double* cy, const double* cz, const double* r,
                           std::size_t n, Vec3 x, double bound, double* d2) {
  using lanes::Lanes;
  unsigned mask = 0;
  for (std::size_t i = 0; i < n; i += lanes::kLanes) {
    Lanes px, py, pz, radius;
    lanes::load_lanes(px, cx + i), lanes::load_lanes(py, cy + i), lanes::load_lanes(pz, cz + i);
    lanes::load_lanes(radius, r + i);
    const Lanes dx = x.x - px, dy = x.y - py, dz = x.z - pz;
    const Lanes d = dx * dx + dy * dy + dz * dz;
    std::memcpy(d2 + i, &d, sizeof d);
    mask |= unsigned(lanes::passing_lanes(d, bound + radius)) << i;
  }
  return mask;
}

// 21 bits of each coordinate interleaved: balls near one another in space are near in
// this order, so the buckets and boxes over runs of it are small.
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

std::uint64_t morton(Vec3 p, Vec3 lo, double scale) {
  const auto q = [&](double v, double l) {
    return std::uint64_t(std::clamp((v - l) * scale, 0.0, double(0x1fffff)));
  };
  return spread_bits(q(p.x, lo.x)) | spread_bits(q(p.y, lo.y)) << 1 |
         spread_bits(q(p.z, lo.z)) << 2;
}

// Each thread's last ball per index: the next point asked is most often near the last.
// With it, the ball of each point of the last batch: the packet tracer asks about its rays
// in the same order step after step, so the point at an index is most often the same ray a
// step on.
struct LastListed {
  const FrontierIndex* index = nullptr;
  Ball ball;
  std::vector<Ball> batch;
};
[[gnu::tls_model("initial-exec")]] thread_local LastListed last_listed;  // see rifs.cpp

}  // namespace

bool images_overlap(const Rifs& s) {
  const int d = s.dimension();
  for (std::size_t j = 0; j < s.size(); ++j) {
    double measure = 0;
    for (int i : s.predecessors(j)) measure += std::pow(s.contraction(std::size_t(i)), d);
    if (measure > 1) return true;
  }
  return false;
}

std::shared_ptr<const FrontierIndex> FrontierIndex::build(const Rifs& s, double epsilon,
                                                          int max_depth, std::size_t max_balls) {
  // The frontier, depth first from the root: the cells whose radius first drops to ε/2
  // along each branch, or that reach max_depth, as the search takes them.
  const Ball& B = s.bound();
  const double leaf_radius = 0.5 * epsilon;
  std::vector<Ball> balls;
  std::vector<HierarchyCell> stack(s.root_cells().begin(), s.root_cells().end());
  std::size_t opened = 0;
  while (!stack.empty()) {
    const HierarchyCell c = stack.back();
    stack.pop_back();
    if (c.radius <= leaf_radius || c.level >= max_depth) {
      if (balls.size() == max_balls) return nullptr;
      balls.push_back({c.w.apply(B.center), c.radius});
      continue;
    }
    if (++opened > 4 * max_balls) return nullptr;  // long chains of single children
    for (int i : s.predecessors(std::size_t(c.last))) stack.push_back(child_cell(s, c, i));
  }
  if (balls.empty()) return nullptr;

  auto index = std::shared_ptr<FrontierIndex>(new FrontierIndex);
  FrontierIndex& f = *index;
  f.balls_ = balls.size();
  f.tolerance_ = 1e-10 * s.rounding_scale();
  const Vec3 lo = B.center - Vec3{B.radius, B.radius, B.radius};
  const double scale = double(0x1fffff) / (2 * B.radius);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> order(balls.size());
  for (std::size_t i = 0; i < balls.size(); ++i)
    order[i] = {morton(balls[i].center, lo, scale), std::uint32_t(i)};
  tbb::parallel_sort(order.begin(), order.end());

  // Buckets padded to a power of two, so the tree is complete (heap order); an empty slot
  // is a ball at infinity, which no point is nearer to than to a real one.
  std::size_t buckets = 1;
  while (buckets * kBucket < balls.size()) buckets *= 2;
  const std::size_t slots = buckets * kBucket;
  f.cx_.assign(slots, kInf), f.cy_.assign(slots, kInf), f.cz_.assign(slots, kInf);
  f.r_.assign(slots, 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Ball& b = balls[order[k].second];
    f.cx_[k] = b.center.x, f.cy_[k] = b.center.y, f.cz_[k] = b.center.z, f.r_[k] = b.radius;
  }
  f.first_bucket_ = buckets - 1;
  const Node empty{{kInf, kInf, kInf}, {-kInf, -kInf, -kInf}, 0};
  f.nodes_.assign(2 * buckets - 1, empty);
  for (std::size_t b = 0; b < buckets; ++b) {
    Node& n = f.nodes_[f.first_bucket_ + b];
    for (std::size_t k = b * kBucket; k < (b + 1) * kBucket && k < balls.size(); ++k) {
      const Vec3 c{f.cx_[k], f.cy_[k], f.cz_[k]};
      n.lo = {std::min(n.lo.x, c.x), std::min(n.lo.y, c.y), std::min(n.lo.z, c.z)};
      n.hi = {std::max(n.hi.x, c.x), std::max(n.hi.y, c.y), std::max(n.hi.z, c.z)};
      n.max_radius = std::max(n.max_radius, f.r_[k]);
    }
  }
  for (std::size_t k = f.first_bucket_; k-- > 0;) {
    const Node &a = f.nodes_[2 * k + 1], &b = f.nodes_[2 * k + 2];
    f.nodes_[k] = {{std::min(a.lo.x, b.lo.x), std::min(a.lo.y, b.lo.y), std::min(a.lo.z, b.lo.z)},
                   {std::max(a.hi.x, b.hi.x), std::max(a.hi.y, b.hi.y), std::max(a.hi.z, b.hi.z)},
                   std::max(a.max_radius, b.max_radius)};
  }
  return index;
}

DistanceResult FrontierIndex::distance(Vec3 x, const Ball* warm) const {
  DistanceResult best{kInf, {}, 0};
  const auto take = [&](const Ball& b) {
    const double d = length(x - b.center) - b.radius;
    if (d < best.value) best.value = d, best.ball = b;
  };
  if (warm) take(*warm);
  if (last_listed.index == this) take(last_listed.ball);
  // No ball of a box is nearer than the box of its centres less its largest radius; the
  // tests compare squares (a box may hold a nearer ball while its centres' box lies within
  // best + radius), and a square root is taken only for a ball that may win.
  const auto box_distance2 = [&](const Node& n) {
    const double dx = std::max({n.lo.x - x.x, x.x - n.hi.x, 0.0});
    const double dy = std::max({n.lo.y - x.y, x.y - n.hi.y, 0.0});
    const double dz = std::max({n.lo.z - x.z, x.z - n.hi.z, 0.0});
    return dx * dx + dy * dy + dz * dz;
  };
  const auto may_hold_nearer = [&](double distance2, double radius) {
    const double reach = best.value + tolerance_ + radius;
    return reach > 0 && distance2 <= reach * reach * (1 + 1e-12);
  };
  // Depth first, the nearer child first: with a warm start (the renders' points come one
  // near another) the first bucket reached is about the nearest and the rest are cut
  // against it. (Best first, by a heap of pending boxes, opened fewer boxes for scattered
  // points but made the leaf's render twice as slow.)
  struct Pending {
    std::size_t node;
    double distance2;
  };
  Pending stack[128];  // the tree's depth is at most 64; each level leaves one box pending
  std::size_t depth = 0;
  stack[depth++] = {0, box_distance2(nodes_[0])};
  while (depth > 0) {
    const Pending p = stack[--depth];
    if (!may_hold_nearer(p.distance2, nodes_[p.node].max_radius)) continue;
    ++best.visited;
    if (p.node >= first_bucket_) {
      static_assert(kBucket % lanes::kLanes == 0 && kBucket <= 32);
      const std::size_t first = (p.node - first_bucket_) * kBucket;
      double d2[kBucket];
      for (unsigned near = bucket_candidates(&cx_[first], &cy_[first], &cz_[first], &r_[first],
                                             kBucket, x, best.value + tolerance_, d2);
           near != 0; near &= near - 1) {
        const int i = __builtin_ctz(near);
        const std::size_t k = first + std::size_t(i);
        // The search's very expression for a frontier ball's distance, length(x − c) − r.
        const double d = std::sqrt(d2[i]) - r_[k];
        if (d < best.value) best.value = d, best.ball = {{cx_[k], cy_[k], cz_[k]}, r_[k]};
      }
      continue;
    }
    const std::size_t a = 2 * p.node + 1, b = a + 1;
    const double da = box_distance2(nodes_[a]), db = box_distance2(nodes_[b]);
    if (da <= db)
      stack[depth++] = {b, db}, stack[depth++] = {a, da};
    else
      stack[depth++] = {a, da}, stack[depth++] = {b, db};
  }
  if (std::isfinite(best.value)) last_listed.index = this, last_listed.ball = best.ball;
  return best;
}

void FrontierIndex::values(const float* x, const float* y, const float* z, float* out,
                           std::size_t n) const {
  std::vector<Ball>& batch = last_listed.batch;
  if (last_listed.index != this) batch.clear();
  const std::size_t hinted = std::min(n, batch.size());
  batch.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const DistanceResult d = distance({x[i], y[i], z[i]}, i < hinted ? &batch[i] : nullptr);
    out[i] = static_cast<float>(d.value);
    batch[i] = d.ball;
  }
}

}  // namespace asperity
