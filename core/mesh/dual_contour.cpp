#include "asperity/mesh/dual_contour.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/float_error.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/mesh/qef.h"
#include "asperity/util/progress.h"

namespace asperity {
namespace {

// Corners of a cell: index x + 2y + 4z. Edges: 4·axis + (offset along the lower other axis)
// + 2·(offset along the higher other axis), from corner kEdgeCorner[e][0] to [1] (+axis).
constexpr int kEdgeCorner[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7},   // x, offsets (y, z)
                                    {0, 2}, {1, 3}, {4, 6}, {5, 7},   // y, offsets (x, z)
                                    {0, 4}, {1, 5}, {2, 6}, {3, 7}};  // z, offsets (x, y)
constexpr int other_axes[3][2] = {{1, 2}, {0, 2}, {0, 1}};

int edge_index(int axis, const int offset[3]) {
  return 4 * axis + offset[other_axes[axis][0]] + 2 * offset[other_axes[axis][1]];
}

// A cell face: the four corners in the order (u, v) = (0,0), (1,0), (0,1), (1,1) over the
// face's two axes in increasing order, and its four edges: v = 0, v = 1 (along u), u = 0,
// u = 1 (along v).
struct Face {
  int corner[4];
  int edge[4];
};
constexpr Face make_face(int axis, int side) {
  Face f{};
  const int u = other_axes[axis][0], v = other_axes[axis][1];
  for (int k = 0; k < 4; ++k) {
    int offset[3] = {0, 0, 0};
    offset[axis] = side, offset[u] = k & 1, offset[v] = k >> 1;
    f.corner[k] = offset[0] + 2 * offset[1] + 4 * offset[2];
  }
  for (int k = 0; k < 2; ++k) {
    int along_u[3] = {0, 0, 0}, along_v[3] = {0, 0, 0};
    along_u[axis] = side, along_u[v] = k;
    along_v[axis] = side, along_v[u] = k;
    f.edge[k] = 4 * u + along_u[other_axes[u][0]] + 2 * along_u[other_axes[u][1]];
    f.edge[2 + k] = 4 * v + along_v[other_axes[v][0]] + 2 * along_v[other_axes[v][1]];
  }
  return f;
}
constexpr Face kFaces[6] = {make_face(0, 0), make_face(0, 1), make_face(1, 0),
                            make_face(1, 1), make_face(2, 0), make_face(2, 1)};

constexpr int kBrick = 8;  // cells along a brick's side
// False position stops at a bracket this wide (of the edge): a Newton step from within it
// lands at double precision where f is smooth, and one outside the bracket is refused.
constexpr double kBracket = 1e-4;
constexpr int kLeaf = 2;  // the smallest node the pruning tries
const double kCreaseCosine = std::cos(2 * M_PI / 180);

// Where the surface crosses an edge, and its unit normal there.
struct Crossing {
  Vec3 point, normal;
};

// A surface cell: 64 bytes, its crossings apart (most cells own one or two of their three).
struct Cell {
  std::uint64_t key;
  float value[8];  // at the corners (the batch evaluator's)
  std::uint32_t first_vertex = 0;
  // Its own edges' crossings (x, y, z from corner 0, those that cross) from this one on, in
  // its brick's list.
  std::uint32_t first_crossing = 0;
  std::int8_t component[12];  // per crossing edge: its patch (vertex first_vertex + it)
  std::int8_t components = 0;
};

bool inside(double v) { return v < 0; }

bool crosses(const float value[8], int edge) {
  return inside(value[kEdgeCorner[edge][0]]) != inside(value[kEdgeCorner[edge][1]]);
}

// The surface cells in their bricks' lists (each sorted by key), numbered in brick order:
// cell q is the (q − first[b])-th of brick b, first[b] ≤ q < first[b + 1].
class SurfaceCells {
 public:
  SurfaceCells(std::vector<std::vector<Cell>> by_brick,
               std::vector<std::vector<Crossing>> crossings)
      : by_brick_(std::move(by_brick)),
        crossings_(std::move(crossings)),
        first_(by_brick_.size() + 1, 0) {
    for (std::size_t b = 0; b < by_brick_.size(); ++b)
      first_[b + 1] = first_[b] + by_brick_[b].size();
  }
  std::size_t size() const { return first_.back(); }

  Cell& operator[](std::size_t q) {
    const std::size_t b = brick_of(q);
    return by_brick_[b][q - first_[b]];
  }
  std::size_t index(const Cell& cell) const {
    const std::size_t b = std::size_t(cell.key >> 9);
    return first_[b] + std::size_t(&cell - by_brick_[b].data());
  }
  // The crossing of the cell's own edge along this axis, which must cross.
  const Crossing& crossing(const Cell& cell, int axis) const {
    int before = 0;
    for (int a = 0; a < axis; ++a) before += crosses(cell.value, 4 * a);
    return crossings_[std::size_t(cell.key >> 9)][cell.first_crossing + std::uint32_t(before)];
  }
  // The cell with this key, which must be present.
  const Cell& find(std::uint64_t key) const {
    const std::vector<Cell>& cells = by_brick_[std::size_t(key >> 9)];
    return *std::lower_bound(cells.begin(), cells.end(), key,
                             [](const Cell& c, std::uint64_t k) { return c.key < k; });
  }

  // f(q, cell) for the cells numbered begin ≤ q < end, in order.
  template <class F>
  void for_each(std::size_t begin, std::size_t end, F&& f) {
    if (begin >= end) return;
    std::size_t b = brick_of(begin);
    for (std::size_t q = begin; q < end; ++q) {
      while (q >= first_[b + 1]) ++b;
      f(q, by_brick_[b][q - first_[b]]);
    }
  }
  // f(begin, end) for ranges of cell numbers that cover all, in parallel.
  template <class F>
  void parallel_for_ranges(F&& f) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, size()),
                      [&](const tbb::blocked_range<std::size_t>& r) { f(r.begin(), r.end()); });
  }
  // f(q, cell) for every cell, in parallel.
  template <class F>
  void parallel_for_each(F&& f) {
    parallel_for_ranges([&](std::size_t begin, std::size_t end) { for_each(begin, end, f); });
  }

 private:
  std::size_t brick_of(std::size_t q) const {
    return std::size_t(std::upper_bound(first_.begin(), first_.end(), q) - first_.begin()) - 1;
  }
  std::vector<std::vector<Cell>> by_brick_;
  std::vector<std::vector<Crossing>> crossings_;
  std::vector<std::size_t> first_;
};

// The segments in which the surface crosses a face, as pairs of the face's edge slots (0–3,
// Face::edge): none, one, or two when all four edges cross. Two are split by the asymptotic
// decider: where the bilinear interpolant's saddle has the sign of the (0,0) and (1,1)
// corners, those two connect across the face and the segments cut off the other two. The
// answer depends only on the face's four corner values in a fixed order, so both cells that
// share the face get the same.
int face_segments(const float value[8], const Face& f, int segment[2][2]) {
  int slots[4], count = 0;
  for (int k = 0; k < 4; ++k)
    if (crosses(value, f.edge[k])) slots[count++] = k;
  if (count == 2) {
    segment[0][0] = slots[0], segment[0][1] = slots[1];
    return 1;
  }
  if (count != 4) return 0;
  const double v00 = value[f.corner[0]], v10 = value[f.corner[1]], v01 = value[f.corner[2]],
               v11 = value[f.corner[3]];  // in double: the same for both cells either way
  const double saddle = (v00 * v11 - v10 * v01) / (v00 + v11 - v10 - v01);
  // Slots: 0 v = 0, 1 v = 1, 2 u = 0, 3 u = 1; corner (1,0) lies on slots 0 and 3, (0,1) on 1
  // and 2, (0,0) on 0 and 2, (1,1) on 1 and 3.
  if (inside(saddle) == inside(v00))
    segment[0][0] = 0, segment[0][1] = 3, segment[1][0] = 1, segment[1][1] = 2;
  else
    segment[0][0] = 0, segment[0][1] = 2, segment[1][0] = 1, segment[1][1] = 3;
  return 2;
}

struct Evaluators {
  PointEvaluator ev;
  BatchEvaluator batch;
  long evaluations = 0;
};

// Per thread: a brick's lattice and the work lists the batch evaluator runs over.
struct BrickScratch {
  struct Edge {
    int axis;
    Vec3 a, b;
    float fa, fb;
    double t = 0.5;         // the crossing a + (b − a)·t
    double lo = 0, hi = 1;  // the bracket it was found in
  };
  std::vector<char> wanted;
  std::vector<float> lattice;
  std::vector<std::array<long, 3>> nodes, level, next;
  std::vector<float> x, y, z, f;
  std::vector<std::uint32_t> at;
  std::vector<Edge> edges;
  std::vector<double> t0, t1;
  std::vector<float> f0, f1;
  std::vector<int> side;
  std::vector<std::size_t> active;
  std::vector<Vec3> points;  // where gradients are wanted, one batch
  std::vector<Dual> duals;
};

// The values and gradients at w.points, into w.duals, in one batch.
void batch_gradients(Evaluators& e, BrickScratch& w) {
  w.duals.resize(w.points.size());
  e.batch.gradients(w.points.data(), w.duals.data(), w.points.size());
  e.evaluations += long(w.points.size());
}

// Where f crosses zero along each edge of w.edges: false position with the Illinois
// modification, every edge still open evaluated in one batch per step, to a bracket of
// kBracket of the edge or 24 steps (the linear interpolation of the last bracket then). The
// double Newton step that follows takes the root the rest of the way.
void find_crossings(Evaluators& e, BrickScratch& w) {
  const std::size_t n = w.edges.size();
  w.t0.assign(n, 0), w.t1.assign(n, 1), w.side.assign(n, 0);
  w.f0.resize(n), w.f1.resize(n);
  w.active.resize(n);
  for (std::size_t q = 0; q < n; ++q)
    w.f0[q] = w.edges[q].fa, w.f1[q] = w.edges[q].fb, w.active[q] = q;
  std::vector<double> t(n);
  for (int step = 0; step < 24 && !w.active.empty(); ++step) {
    w.x.clear(), w.y.clear(), w.z.clear();
    for (std::size_t q : w.active) {
      double tq = (w.t0[q] * w.f1[q] - w.t1[q] * w.f0[q]) / (double(w.f1[q]) - w.f0[q]);
      if (!(tq > w.t0[q] && tq < w.t1[q])) tq = 0.5 * (w.t0[q] + w.t1[q]);
      t[q] = tq;
      const Vec3 p = w.edges[q].a + (w.edges[q].b - w.edges[q].a) * tq;
      w.x.push_back(float(p.x)), w.y.push_back(float(p.y)), w.z.push_back(float(p.z));
    }
    w.f.resize(w.x.size());
    e.batch.values(w.x.data(), w.y.data(), w.z.data(), w.f.data(), w.x.size());
    e.evaluations += long(w.x.size());
    std::size_t still = 0;
    for (std::size_t r = 0; r < w.active.size(); ++r) {
      const std::size_t q = w.active[r];
      const float ft = w.f[r];
      if (ft == 0) {
        w.t0[q] = w.t1[q] = t[q];
        continue;
      }
      if (inside(ft) == inside(w.f0[q])) {
        w.t0[q] = t[q], w.f0[q] = ft;
        if (w.side[q] == -1) w.f1[q] *= 0.5f;
        w.side[q] = -1;
      } else {
        w.t1[q] = t[q], w.f1[q] = ft;
        if (w.side[q] == 1) w.f0[q] *= 0.5f;
        w.side[q] = 1;
      }
      if (w.t1[q] - w.t0[q] > kBracket) w.active[still++] = q;
    }
    w.active.resize(still);
  }
  for (std::size_t q = 0; q < n; ++q) {
    const double d = double(w.f1[q]) - w.f0[q];
    double tq = d != 0 ? (w.t0[q] * w.f1[q] - w.t1[q] * w.f0[q]) / d : 0.5 * (w.t0[q] + w.t1[q]);
    if (!(tq >= w.t0[q] && tq <= w.t1[q])) tq = 0.5 * (w.t0[q] + w.t1[q]);
    w.edges[q].t = tq, w.edges[q].lo = w.t0[q], w.edges[q].hi = w.t1[q];
  }
}

Vec3 unit(const Dual& d, Vec3 fallback) {
  const double len = length(d.d);
  return len > 0 && std::isfinite(len) ? d.d * (1 / len) : fallback;
}

Vec3 unit_gradient(Evaluators& e, Vec3 p, Vec3 fallback) {
  ++e.evaluations;
  return unit(e.ev.gradient(p), fallback);
}

}  // namespace

double default_mesh_cell(const Field& f, const Box& bounds) {
  const Vec3 size = bounds.size();
  const double longest = std::max({size.x, size.y, size.z});
  return std::clamp(detail_wavelength(f, bounds) / 4, longest / 1024, longest / 256);
}

Field clipped_to_bounds(const Field& f, const Box& bounds) {
  const Vec3 half = bounds.size() * 0.5, mid = bounds.center();
  const Field slabs = max(max(abs(Field::x() - mid.x) - half.x, abs(Field::y() - mid.y) - half.y),
                          abs(Field::z() - mid.z) - half.z);
  return max(f, slabs);
}

Mesh mesh_field(const Field& field, const Box& bounds, const MeshOptions& o, MeshStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const double c = o.cell;
  if (!(c > 0) || !std::isfinite(c))
    throw std::invalid_argument("the cell size must be a positive number");
  const Vec3 size = bounds.size();
  long n[3];
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    // One cell more than the bounds need, centred: the outermost corners lie at least half a
    // cell outside the bounds, where the clipped field is positive, so no crossing edge lies
    // on the grid's boundary and every surface cell has its neighbours.
    n[a] = long(std::ceil(size[a] / c)) + 1;
    cells *= double(n[a]);
  }
  if (cells > double(o.max_cells))
    throw std::invalid_argument("cell size " + std::to_string(c) + " gives " +
                                std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" +
                                std::to_string(n[2]) + " cells, over the limit of " +
                                std::to_string(o.max_cells));
  const Vec3 origin = bounds.center() - Vec3{double(n[0]), double(n[1]), double(n[2])} * (0.5 * c);
  const Box grid_box{origin, origin + Vec3{double(n[0]), double(n[1]), double(n[2])} * c};
  const Field g = clipped_to_bounds(field, bounds);
  const double lambda = lipschitz_bound(g, grid_box);
  // The corners' signs come from the batch evaluator (float), which may lie this far from
  // the exact value; a cube is skipped only when even the float values cannot change sign
  // in it, so that no cell beside a skipped one sees a sign change the skipped one lacks.
  // Where the grid's bound is ∞ (an angle's atan2 near its axis or across its cut, which
  // bark has), each brick takes its own: ∞ only on the bricks near them.
  const Tape ssa = compile_ssa(g);
  const double grid_float_error = float_error_bound(ssa, grid_box);
  const Tape tape = compile(g);
  tbb::enumerable_thread_specific<Evaluators> evaluators([&] {
    return Evaluators{PointEvaluator(tape), BatchEvaluator(tape)};
  });
  tbb::enumerable_thread_specific<BrickScratch> scratch;
  auto corner_position = [&](long i, long j, long k) {
    return origin + Vec3{double(i), double(j), double(k)} * c;
  };

  // 1. Bricks: prune; evaluate the corners that remain and find the crossings on each kept
  //    cell's own three edges, both through the SIMD batch evaluator (in float; it gives a
  //    point the same value in any lane, tests/noise/noise_test.cpp, so two bricks that share
  //    a corner agree on its sign); keep the cells whose signs change.
  const long nb[3] = {(n[0] + kBrick - 1) / kBrick, (n[1] + kBrick - 1) / kBrick,
                      (n[2] + kBrick - 1) / kBrick};
  const long bricks = nb[0] * nb[1] * nb[2];
  // A cell's key: its brick's index, then its place in the brick; cells sorted by key are in
  // brick order, so the bricks' lists need no global sort.
  auto key_of = [&](long i, long j, long k) {
    const long brick = (i / kBrick) + nb[0] * ((j / kBrick) + nb[1] * (k / kBrick));
    return (std::uint64_t(brick) << 9) |
           std::uint64_t((k % kBrick) * 64 + (j % kBrick) * 8 + (i % kBrick));
  };
  auto unkey = [&](std::uint64_t key, long& i, long& j, long& k) {
    const long brick = long(key >> 9), local = long(key & 511);
    i = (brick % nb[0]) * kBrick + local % 8;
    j = ((brick / nb[0]) % nb[1]) * kBrick + (local / 8) % 8;
    k = (brick / (nb[0] * nb[1])) * kBrick + local / 64;
  };
  // Where it is ∞ over the grid, per region of kRegion³ bricks, when first asked: one bound
  // costs ~0.15 ms (Figure 6's tape), too much for every brick; regions of 8³ bricks made
  // Figure 6's mesh at 512 cells 2.3× faster than none (a 2³ or 16³ brick region, less).
  constexpr long kRegion = 8;
  const long nr[3] = {(nb[0] + kRegion - 1) / kRegion, (nb[1] + kRegion - 1) / kRegion,
                      (nb[2] + kRegion - 1) / kRegion};
  std::vector<double> region_errors;
  std::vector<std::once_flag> region_done;
  if (!std::isfinite(grid_float_error)) {
    region_errors.resize(std::size_t(nr[0] * nr[1] * nr[2]));
    region_done = std::vector<std::once_flag>(region_errors.size());
  }
  auto region_float_error = [&](long bi, long bj, long bk) {
    const long ri = bi / (kBrick * kRegion), rj = bj / (kBrick * kRegion),
               rk = bk / (kBrick * kRegion);
    const std::size_t r = std::size_t(ri + nr[0] * (rj + nr[1] * rk));
    std::call_once(region_done[r], [&] {
      const long side = kBrick * kRegion;
      region_errors[r] = float_error_bound(
          ssa, Box{corner_position(ri * side, rj * side, rk * side),
                   corner_position((ri + 1) * side, (rj + 1) * side, (rk + 1) * side)});
    });
    return region_errors[r];
  };
  std::vector<std::vector<Cell>> found(static_cast<std::size_t>(bricks));
  std::vector<std::vector<Crossing>> found_crossings(static_cast<std::size_t>(bricks));
  std::vector<char> skipped(static_cast<std::size_t>(bricks), 0);
  {
    Progress progress(o.progress, "mesh", bricks, "bricks");
    tbb::parallel_for(0L, bricks, [&](long b) {
      Evaluators& e = evaluators.local();
      BrickScratch& w = scratch.local();
      const long bi = (b % nb[0]) * kBrick, bj = ((b / nb[0]) % nb[1]) * kBrick,
                 bk = (b / (nb[0] * nb[1])) * kBrick;
      constexpr int L = kBrick + 1;
      auto lattice_index = [&](long i, long j, long k) {
        return std::size_t(((k - bk) * L + (j - bj)) * L + (i - bi));
      };
      const double float_error =
          std::isfinite(grid_float_error) ? grid_float_error : region_float_error(bi, bj, bk);
      w.wanted.assign(std::size_t(L * L * L), 0);
      w.nodes.clear();
      // The octree descent, a level at a time so that each level's centre values are one
      // batch: the 2³ nodes that may hold the surface, and their corners. A node is empty
      // when its centre's value, less the batch's error twice (once for the centre, once for
      // the corners to come), is further from zero than λ times its half-diagonal; or, for
      // nodes of 4³ and more (or without a finite λ), when its interval excludes zero by the
      // batch's error.
      w.level.assign(1, {bi, bj, bk});
      for (long s = kBrick; s >= kLeaf && !w.level.empty(); s /= 2) {
        const double reach = lambda * 0.5 * std::sqrt(3.0) * double(s) * c;
        if (std::isfinite(lambda)) {
          w.x.clear(), w.y.clear(), w.z.clear();
          for (const auto& node : w.level) {
            const Vec3 m =
                corner_position(node[0], node[1], node[2]) + Vec3{1, 1, 1} * (0.5 * double(s) * c);
            w.x.push_back(float(m.x)), w.y.push_back(float(m.y)), w.z.push_back(float(m.z));
          }
          w.f.resize(w.x.size());
          e.batch.values(w.x.data(), w.y.data(), w.z.data(), w.f.data(), w.x.size());
          e.evaluations += long(w.x.size());
        }
        w.next.clear();
        for (std::size_t r = 0; r < w.level.size(); ++r) {
          const long i0 = w.level[r][0], j0 = w.level[r][1], k0 = w.level[r][2];
          if (std::isfinite(lambda) && std::abs(double(w.f[r])) - 2 * float_error > reach) continue;
          if (s >= 4 || !std::isfinite(lambda)) {
            const Interval range = e.ev.interval(
                Box{corner_position(i0, j0, k0), corner_position(i0 + s, j0 + s, k0 + s)});
            ++e.evaluations;
            if (range.lo > float_error || range.hi < -float_error) continue;
          }
          if (s > kLeaf) {
            const long h = s / 2;
            for (int octant = 0; octant < 8; ++octant) {
              const long ci = i0 + (octant & 1) * h, cj = j0 + ((octant >> 1) & 1) * h,
                         ck = k0 + ((octant >> 2) & 1) * h;
              if (ci < n[0] && cj < n[1] && ck < n[2]) w.next.push_back({ci, cj, ck});
            }
            continue;
          }
          w.nodes.push_back({i0, j0, k0});
          for (long k = k0; k <= std::min(k0 + s, n[2]); ++k)
            for (long j = j0; j <= std::min(j0 + s, n[1]); ++j)
              for (long i = i0; i <= std::min(i0 + s, n[0]); ++i)
                w.wanted[lattice_index(i, j, k)] = 1;
        }
        std::swap(w.level, w.next);
      }
      std::vector<Cell>& out = found[std::size_t(b)];
      if (w.nodes.empty()) {
        skipped[std::size_t(b)] = 1;
        progress.advance();
        return;
      }
      // Corner values, batched.
      w.x.clear(), w.y.clear(), w.z.clear(), w.at.clear();
      for (long k = bk; k <= std::min(bk + kBrick, n[2]); ++k)
        for (long j = bj; j <= std::min(bj + kBrick, n[1]); ++j)
          for (long i = bi; i <= std::min(bi + kBrick, n[0]); ++i)
            if (w.wanted[lattice_index(i, j, k)]) {
              const Vec3 p = corner_position(i, j, k);
              w.x.push_back(float(p.x)), w.y.push_back(float(p.y)), w.z.push_back(float(p.z));
              w.at.push_back(std::uint32_t(lattice_index(i, j, k)));
            }
      w.f.resize(w.x.size());
      e.batch.values(w.x.data(), w.y.data(), w.z.data(), w.f.data(), w.x.size());
      e.evaluations += long(w.x.size());
      w.lattice.resize(std::size_t(L * L * L));
      for (std::size_t q = 0; q < w.at.size(); ++q) w.lattice[w.at[q]] = w.f[q];
      // The cells whose signs change, and their own edges' crossings to find.
      w.edges.clear();
      for (const auto& node : w.nodes)
        for (long k = node[2]; k < std::min(node[2] + kLeaf, n[2]); ++k)
          for (long j = node[1]; j < std::min(node[1] + kLeaf, n[1]); ++j)
            for (long i = node[0]; i < std::min(node[0] + kLeaf, n[0]); ++i) {
              Cell cell;
              int in = 0;
              for (int q = 0; q < 8; ++q) {
                cell.value[q] =
                    w.lattice[lattice_index(i + (q & 1), j + ((q >> 1) & 1), k + (q >> 2))];
                in += inside(cell.value[q]);
              }
              if (in == 0 || in == 8) continue;
              cell.key = key_of(i, j, k);
              cell.first_crossing = std::uint32_t(w.edges.size());
              for (int axis = 0; axis < 3; ++axis) {
                const int to = 1 << axis;  // corner 0 → the corner one step along the axis
                if (inside(cell.value[0]) == inside(cell.value[to])) continue;
                w.edges.push_back(
                    {axis, corner_position(i, j, k),
                     corner_position(i + (to & 1), j + ((to >> 1) & 1), k + (to >> 2)),
                     cell.value[0], cell.value[to]});
              }
              out.push_back(cell);
            }
      find_crossings(e, w);
      // The normals: the exact gradient (double) at each crossing, whose value also takes the
      // float root one Newton step along the edge, to double precision where f is smooth.
      w.points.clear();
      for (const BrickScratch::Edge& edge : w.edges)
        w.points.push_back(edge.a + (edge.b - edge.a) * edge.t);
      batch_gradients(e, w);
      std::vector<Crossing>& crossings = found_crossings[std::size_t(b)];
      crossings.resize(w.edges.size());  // in the cells' order of creation, as their edges
      for (std::size_t q = 0; q < w.edges.size(); ++q) {
        const BrickScratch::Edge& edge = w.edges[q];
        const Vec3 along_edge = edge.b - edge.a;
        const Vec3 p = w.points[q];
        const Dual& d = w.duals[q];
        const double slope = dot(d.d, along_edge);
        const double t = edge.t - (slope != 0 ? d.v / slope : 0);
        crossings[q].point =
            t >= std::max(0.0, edge.lo - kBracket) && t <= std::min(1.0, edge.hi + kBracket)
                ? edge.a + along_edge * t
                : p;
        Vec3 fallback{};
        fallback[edge.axis] = inside(edge.fa) ? 1 : -1;
        crossings[q].normal = unit(d, fallback);
      }
      std::sort(out.begin(), out.end(), [](const Cell& x, const Cell& y) { return x.key < y.key; });
      progress.advance();
    });
  }
  // The cells stay in their bricks' lists (a copy into one array costs more than the
  // bricks' work on a machine whose page faults are slow), numbered in brick order.
  SurfaceCells cells_found(std::move(found), std::move(found_crossings));
  auto find_cell = [&](long i, long j, long k) -> const Cell& {
    return cells_found.find(key_of(i, j, k));  // present: the callers know it crosses
  };

  // 2. Patches: within each cell, the crossing edges that the cube's faces join into one loop.
  cells_found.parallel_for_each([&](std::size_t, Cell& cell) {
    int parent[12];
    for (int e = 0; e < 12; ++e) parent[e] = e;
    auto root = [&](int e) {
      while (parent[e] != e) e = parent[e];
      return e;
    };
    auto join = [&](int a, int b) { parent[root(a)] = root(b); };
    for (const Face& f : kFaces) {
      int segment[2][2];
      const int n = face_segments(cell.value, f, segment);
      for (int q2 = 0; q2 < n; ++q2) join(f.edge[segment[q2][0]], f.edge[segment[q2][1]]);
    }
    int label[12];
    std::fill(label, label + 12, -1);
    cell.components = 0;
    for (int e = 0; e < 12; ++e) {
      cell.component[e] = -1;
      if (!crosses(cell.value, e)) continue;
      const int r = root(e);
      if (label[r] < 0) label[r] = cell.components++;
      cell.component[e] = std::int8_t(label[r]);
    }
  });
  std::uint32_t vertex_count = 0;
  cells_found.for_each(0, cells_found.size(), [&](std::size_t, Cell& cell) {
    cell.first_vertex = vertex_count, vertex_count += cell.components;
  });

  // 3. Vertices: each patch's QEF over its crossings (qef.h: in its cell, or on an edge
  //    within half a cell of it).
  auto patch_qefs = [&](const Cell& cell, long i, long j, long k, Qef qef[6]) {
    for (int edge = 0; edge < 12; ++edge) {
      if (cell.component[edge] < 0) continue;
      const int axis = edge / 4, lo = kEdgeCorner[edge][0];
      // The edge belongs to the cell whose corner 0 is its start.
      const Cell& owner = find_cell(i + (lo & 1), j + ((lo >> 1) & 1), k + (lo >> 2));
      const Crossing& x = cells_found.crossing(owner, axis);
      qef[cell.component[edge]].add(x.point, x.normal);
    }
  };
  Mesh mesh;
  // Room for the few crossings that split segments add (step 4), so that the arrays are not
  // copied to grow.
  const std::size_t room = vertex_count + vertex_count / 64 + 64;
  mesh.positions.reserve(room), mesh.normals.reserve(room);
  mesh.positions.resize(vertex_count);
  mesh.normals.resize(vertex_count);
  std::vector<char> feature(vertex_count, 0);
  feature.reserve(room);
  // How far apart vertices are kept near p: a thousandth of a cell, and more than a float's
  // rounding there.
  const auto separation = [c](Vec3 p) {
    return std::max(1e-3 * c, 64 * double(std::numeric_limits<float>::epsilon()) *
                                  std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z), 1.0}));
  };
  cells_found.parallel_for_ranges([&](std::size_t begin, std::size_t end) {
    cells_found.for_each(begin, end, [&](std::size_t, const Cell& cell) {
      long i, j, k;
      unkey(cell.key, i, j, k);
      Qef qef[6];
      patch_qefs(cell, i, j, k, qef);
      const Vec3 lo = corner_position(i, j, k), hi = corner_position(i + 1, j + 1, k + 1);
      const Box cell_box{lo, hi}, reach{lo - Vec3{c, c, c} * 0.5, hi + Vec3{c, c, c} * 0.5};
      // No two cells' vertices may coincide, in double or in a file's float.
      const double inset = separation(lo);
      for (int p = 0; p < cell.components; ++p) {
        const Qef::Solution s = qef[p].solve(cell_box, reach);
        Vec3 v = s.point;  // in the cell, the inset keeping it off the cell's faces, or on an edge
        if (cell_box.contains(v))
          for (int a = 0; a < 3; ++a) v[a] = std::clamp(v[a], lo[a] + inset, hi[a] - inset);
        const std::uint32_t id = cell.first_vertex + std::uint32_t(p);
        mesh.positions[id] = v;
        mesh.normals[id] = normalize(qef[p].mass_point() - (lo + hi) * 0.5);  // unless ∇f says
        feature[id] = s.rank >= 2;
      }
    });
    // The range's vertices are numbered consecutively: their normals in one batch.
    const std::uint32_t first = cells_found[begin].first_vertex;
    const std::uint32_t last =
        cells_found[end - 1].first_vertex + std::uint32_t(cells_found[end - 1].components);
    Evaluators& e = evaluators.local();
    BrickScratch& w = scratch.local();
    w.points.assign(mesh.positions.begin() + first, mesh.positions.begin() + last);
    batch_gradients(e, w);
    for (std::uint32_t id = first; id < last; ++id)
      mesh.normals[id] = unit(w.duals[id - first], mesh.normals[id]);
  });
  // The inset keeps cells' vertices apart, but not two that solve to the same point a little
  // outside their cells or two patches of one cell: bark's ridges meeting at a cap's centre
  // drew them within 1e-15 of each other on Figure 6 at 5 of 11 coarse cells (0.10–0.20), and
  // the quads between them had no area. Of two vertices closer than the separation, the
  // later steps that far toward its own patch's mass point.
  {
    // The mass point of vertex id's patch (wanted rarely: recomputed, not stored).
    auto mass_point_of = [&](std::uint32_t id) {
      std::size_t lo = 0, hi = cells_found.size();  // the last cell whose first vertex ≤ id
      while (hi - lo > 1) {
        const std::size_t mid = (lo + hi) / 2;
        (cells_found[mid].first_vertex <= id ? lo : hi) = mid;
      }
      const Cell& cell = cells_found[lo];
      long i, j, k;
      unkey(cell.key, i, j, k);
      Qef qef[6];
      patch_qefs(cell, i, j, k, qef);
      return qef[id - cell.first_vertex].mass_point();
    };
    const std::vector<Vec3>& placed = mesh.positions;  // moves are applied after the scan
    std::vector<std::uint32_t> by_x(vertex_count);
    std::iota(by_x.begin(), by_x.end(), 0u);
    tbb::parallel_sort(by_x.begin(), by_x.end(), [&](std::uint32_t a, std::uint32_t b) {
      return placed[a].x < placed[b].x || (placed[a].x == placed[b].x && a < b);
    });
    std::vector<std::pair<std::uint32_t, Vec3>> moves;
    for (std::size_t q = 0; q < by_x.size(); ++q) {
      const Vec3 v = placed[by_x[q]];
      const double apart = separation(v);
      for (std::size_t r = q + 1; r < by_x.size() && placed[by_x[r]].x - v.x < apart; ++r) {
        const std::uint32_t id = by_x[r];
        if (!(length(placed[id] - v) < apart)) continue;
        const Vec3 toward = mass_point_of(id) - placed[id];
        if (length(toward) > apart) moves.emplace_back(id, placed[id] + normalize(toward) * apart);
      }
    }
    for (const auto& [id, to] : moves) {
      mesh.positions[id] = to;
      mesh.normals[id] = unit_gradient(evaluators.local(), to, mesh.normals[id]);
    }
  }

  // 4. Faces: around every crossing edge c the four cells' patches make a ring, turned so
  //    that it faces out (a quad, split along a diagonal). Where two patches of neighbouring cells
  //    meet along both segments of one face (a loop of each that crosses the face twice: a tunnel
  //    thinner than a cell), that quad edge would belong to four triangles; those segments are
  //    split instead (Kobbelt et al.'s extended marching cubes, locally): each patch takes a
  //    triangle to the segment's two crossing points, which become vertices, and the ring takes c
  //    between the two patches. Each edge then lies in exactly two triangles.
  const std::uint32_t crossing_base = vertex_count;  // crossing (cell q, axis a): base + 3q + a
  auto cell_index = [&](const Cell& cell) { return std::uint32_t(cells_found.index(cell)); };
  // Whether the segment through `slot` of the face between `a` and its neighbour `b` (at
  // `face` of a) is split, and the slot of the segment's other end.
  auto split_segment = [&](const Cell& a, const Cell& b, int face, int slot, int& other_slot) {
    int segment[2][2];
    const Face& fa = kFaces[face];
    if (face_segments(a.value, fa, segment) != 2) return false;
    const Face& fb = kFaces[face ^ 1];
    auto same_patch_twice = [&](const Cell& cell, const Face& f) {
      return cell.component[f.edge[segment[0][0]]] == cell.component[f.edge[segment[1][0]]];
    };
    if (!same_patch_twice(a, fa) || !same_patch_twice(b, fb)) return false;
    for (const auto& seg : segment)
      if (seg[0] == slot || seg[1] == slot) other_slot = seg[0] == slot ? seg[1] : seg[0];
    return true;
  };
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (cells_found.size() + kChunk - 1) / kChunk;
  std::vector<std::vector<std::array<std::uint32_t, 3>>> triangles(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t chunk) {
    auto& out = triangles[chunk];
    std::vector<std::array<std::uint32_t, 4>> quads;
    cells_found.for_each(
        chunk * kChunk, std::min(cells_found.size(), (chunk + 1) * kChunk),
        [&](std::size_t q, const Cell& cell) {
          long i, j, k;
          unkey(cell.key, i, j, k);
          for (int axis = 0; axis < 3; ++axis) {
            const int to = 1 << axis;
            if (inside(cell.value[0]) == inside(cell.value[to])) continue;
            const std::uint32_t c_id = crossing_base + 3 * std::uint32_t(q) + std::uint32_t(axis);
            const int u = other_axes[axis][0], v = other_axes[axis][1];
            // Counter-clockwise about +axis when (u, v, axis) is right-handed: the quadrants
            // (−,−), (+,−), (+,+), (−,+) of the plane (u, v) around the edge.
            const bool right_handed = axis != 1;  // (y, z, x) and (x, y, z) are; (x, z, y) is not
            int du[4] = {-1, 0, 0, -1}, dv[4] = {-1, -1, 0, 0};
            // Outward is +axis when the edge runs from inside to outside.
            if (inside(cell.value[0]) != right_handed)
              std::swap(du[1], du[3]), std::swap(dv[1], dv[3]);
            const Cell* ring[4];
            int local_edge[4];
            for (int r = 0; r < 4; ++r) {
              long at[3] = {i, j, k};
              at[u] += du[r], at[v] += dv[r];
              int offset[3] = {0, 0, 0};
              offset[u] = -du[r], offset[v] = -dv[r];
              ring[r] = &find_cell(at[0], at[1], at[2]);
              local_edge[r] = edge_index(axis, offset);
            }
            auto patch = [&](int r) {
              return ring[r]->first_vertex + std::uint32_t(ring[r]->component[local_edge[r]]);
            };
            // The ring with c wherever the segment from ring[r] to ring[r + 1] is split.
            std::uint32_t seq[8];
            int n = 0;
            bool any_split = false;
            for (int r = 0; r < 4; ++r) {
              seq[n++] = patch(r);
              const int r1 = (r + 1) % 4;
              const int d = du[r1] != du[r] ? u : v;  // the axis the two cells differ along
              const int side = (d == u ? du[r1] - du[r] : dv[r1] - dv[r]) > 0 ? 1 : 0;
              const int face = 2 * d + side;
              int slot = 0;
              while (kFaces[face].edge[slot] != local_edge[r]) ++slot;
              int other_slot = -1;
              if (!split_segment(*ring[r], *ring[r1], face, slot, other_slot)) continue;
              seq[n++] = c_id;
              any_split = true;
              // The segment's far end: a crossing of ring[r]'s edge in that slot.
              const int far_edge = kFaces[face].edge[other_slot], lo = kEdgeCorner[far_edge][0];
              long at[3];
              unkey(ring[r]->key, at[0], at[1], at[2]);
              const Cell& owner =
                  find_cell(at[0] + (lo & 1), at[1] + ((lo >> 1) & 1), at[2] + (lo >> 2));
              const std::uint32_t far_id =
                  crossing_base + 3 * cell_index(owner) + std::uint32_t(far_edge / 4);
              // Each split segment's two triangles, once (from its lower-numbered end).
              if (c_id < far_id)
                out.push_back({c_id, patch(r), far_id}), out.push_back({patch(r1), c_id, far_id});
            }
            if (!any_split) {
              quads.push_back({seq[0], seq[1], seq[2], seq[3]});
              continue;
            }
            // Cut the ring at each c; each piece c, X1 … Xm (m ≥ 2) is a fan from c.
            int first_c = 0;
            while (seq[first_c] != c_id) ++first_c;
            for (int at = first_c, steps = 0; steps < n;) {
              int next = (at + 1) % n, m = 0;
              std::uint32_t piece[8];
              while (seq[next] != c_id) piece[m++] = seq[next], next = (next + 1) % n;
              for (int t = 0; t + 1 < m; ++t) out.push_back({c_id, piece[t], piece[t + 1]});
              steps += m + 1;
              at = next;
            }
          }
        });
    // Each quad's two triangles: a split whose smaller triangle is a sliver (three vertices
    // on one crease) loses; otherwise the diagonal whose middle lies nearer the surface (on
    // a crease, the one along it), the middles evaluated in one batch.
    Evaluators& e = evaluators.local();
    BrickScratch& w = scratch.local();
    w.x.clear(), w.y.clear(), w.z.clear();
    auto middle = [&](std::uint32_t a, std::uint32_t b) {
      const Vec3 m = (mesh.positions[a] + mesh.positions[b]) * 0.5;
      w.x.push_back(float(m.x)), w.y.push_back(float(m.y)), w.z.push_back(float(m.z));
    };
    for (const auto& q : quads) middle(q[0], q[2]), middle(q[1], q[3]);
    w.f.resize(w.x.size());
    e.batch.values(w.x.data(), w.y.data(), w.z.data(), w.f.data(), w.x.size());
    e.evaluations += long(w.x.size());
    const double sliver = 1e-6 * c * c;
    for (std::size_t t = 0; t < quads.size(); ++t) {
      const auto& q = quads[t];
      const Vec3 p0 = mesh.positions[q[0]], p1 = mesh.positions[q[1]], p2 = mesh.positions[q[2]],
                 p3 = mesh.positions[q[3]];
      const double a02 = std::min(length(cross(p1 - p0, p2 - p0)), length(cross(p2 - p0, p3 - p0))),
                   a13 = std::min(length(cross(p1 - p0, p3 - p0)), length(cross(p2 - p1, p3 - p1)));
      const bool split02 = (a02 > sliver) != (a13 > sliver)
                               ? a02 > sliver
                               : std::abs(w.f[2 * t]) <= std::abs(w.f[2 * t + 1]);
      if (split02)
        out.push_back({q[0], q[1], q[2]}), out.push_back({q[0], q[2], q[3]});
      else
        out.push_back({q[0], q[1], q[3]}), out.push_back({q[1], q[2], q[3]});
    }
  });
  for (auto& t : triangles) mesh.triangles.insert(mesh.triangles.end(), t.begin(), t.end()), t = {};

  // The crossings that became vertices (few: the ends of split segments), numbered after the
  // patches' in order.
  {
    std::vector<std::uint32_t> used;
    for (const auto& tri : mesh.triangles)
      for (std::uint32_t v : tri)
        if (v >= crossing_base) used.push_back(v - crossing_base);
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    for (std::uint32_t x : used) {
      const Crossing& crossing = cells_found.crossing(cells_found[x / 3], int(x % 3));
      mesh.positions.push_back(crossing.point);
      mesh.normals.push_back(crossing.normal);
      feature.push_back(0);
    }
    if (!used.empty())
      for (auto& tri : mesh.triangles)
        for (std::uint32_t& v : tri)
          if (v >= crossing_base)
            v = crossing_base +
                std::uint32_t(std::lower_bound(used.begin(), used.end(), v - crossing_base) -
                              used.begin());
  }

  // 5. Corner normals: at a vertex on a sharp feature each triangle takes the gradient a
  //    little way into itself, on its own side of the edge, where that differs from the
  //    vertex's by more than 2° (a crease, not curvature); elsewhere the vertex's own.
  {
    const std::size_t count = mesh.triangles.size(), chunks = (count + kChunk - 1) / kChunk;
    std::vector<std::vector<Mesh::SplitNormal>> split(chunks);
    tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t chunk) {
      BrickScratch& w = scratch.local();
      std::vector<Mesh::SplitNormal>& out = split[chunk];
      w.points.clear();
      for (std::size_t t = chunk * kChunk; t < std::min(count, (chunk + 1) * kChunk); ++t) {
        const auto& tri = mesh.triangles[t];
        if (!feature[tri[0]] && !feature[tri[1]] && !feature[tri[2]]) continue;
        const Vec3 centre =
            (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]) * (1.0 / 3);
        for (int corner = 0; corner < 3; ++corner) {
          const std::uint32_t v = tri[corner];
          if (!feature[v]) continue;
          w.points.push_back(mesh.positions[v] + (centre - mesh.positions[v]) * 0.01);
          out.push_back({std::uint32_t(t), std::uint32_t(corner), {}});
        }
      }
      batch_gradients(evaluators.local(), w);
      std::size_t kept = 0;
      for (std::size_t q = 0; q < out.size(); ++q) {
        const Vec3 n = mesh.normals[mesh.triangles[out[q].triangle][out[q].corner]];
        const Vec3 side = unit(w.duals[q], n);
        if (dot(side, n) < kCreaseCosine) out[kept] = out[q], out[kept++].normal = side;
      }
      out.resize(kept);
    });
    for (auto& s : split)
      mesh.split_normals.insert(mesh.split_normals.end(), s.begin(), s.end()), s = {};
  }

  if (stats) {
    *stats = {};
    for (int a = 0; a < 3; ++a) stats->grid[a] = n[a];
    stats->lipschitz = lambda;
    stats->bricks = bricks;
    for (char s : skipped) stats->bricks_skipped += s;
    stats->surface_cells = long(cells_found.size());
    for (const Evaluators& e : evaluators) stats->evaluations += e.evaluations;
    for (char f : feature) stats->feature_vertices += f;
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return mesh;
}

}  // namespace asperity
