#include "asperity/eval/bulge.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/prune.h"
#include "asperity/eval/tape.h"
#include "asperity/field/blend.h"
#include "asperity/field/fillet.h"

namespace asperity {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool is_blend(Op op) { return op == Op::Blend || op == Op::BlendUnion || is_fillet_union(op); }

std::string describe(const Field& node) {
  std::ostringstream os;
  os << op_name(node.op()) << '(';
  const auto& p = node.params();
  if (is_fillet_union(node.op()))
    os << (node.op() == Op::RoundUnion ? "r=" : "k=") << p[0];
  else
    os << "r_A=" << p[0] << ", r_B=" << p[1] << ", p=" << p[2];
  os << ')';
  return os.str();
}

// Whether the blend may differ from min(f_A, f_B) somewhere its operands take these ranges.
bool may_act(const Field& node, Interval a, Interval b) {
  const auto& p = node.params();
  if (is_fillet_union(node.op())) return !fillet_is_plain_min(node.op(), a, b, p[0]);
  return a.lo < p[0] && b.lo < p[1];  // both within their radii of influence
}

// Felzenszwalb & Huttenlocher, "Distance transforms of sampled functions" (Theory of
// Computing 8, 2012): the squared distance transform of one line of samples f (0 on the set,
// ∞ off it), in place, as the lower envelope of the parabolas rooted at each sample.
void distance_transform_line(double* f, std::size_t n, std::size_t stride, std::vector<double>& d,
                             std::vector<std::size_t>& v, std::vector<double>& z) {
  d.resize(n), v.resize(n), z.resize(n + 1);
  std::size_t k = 0;
  bool any = false;
  for (std::size_t q = 0; q < n; ++q) {
    const double fq = f[q * stride];
    if (!std::isfinite(fq)) continue;
    if (!any) {
      v[0] = q, z[0] = -kInf, z[1] = kInf, any = true;
      continue;
    }
    double s;
    for (;;) {
      const std::size_t p = v[k];
      s = ((fq + double(q) * double(q)) - (f[p * stride] + double(p) * double(p))) /
          (2.0 * (double(q) - double(p)));
      if (s <= z[k] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    if (s <= z[k]) {  // k == 0 and the new parabola is lower everywhere
      v[0] = q, z[0] = -kInf, z[1] = kInf;
      continue;
    }
    ++k;
    v[k] = q, z[k] = s, z[k + 1] = kInf;
  }
  if (!any) return;  // no sample of the set on this line: all stay ∞
  std::size_t j = 0;
  for (std::size_t q = 0; q < n; ++q) {
    while (z[j + 1] < double(q)) ++j;
    const double dq = double(q) - double(v[j]);
    d[q] = dq * dq + f[v[j] * stride];
  }
  for (std::size_t q = 0; q < n; ++q) f[q * stride] = d[q];
}

// Squared distances, in lattice steps, from every lattice point to the nearest point with
// grid value 0 (the others ∞), separably along x, then y, then z.
void distance_transform(std::vector<double>& grid, std::size_t nx, std::size_t ny, std::size_t nz) {
  const auto pass = [&](std::size_t lines, std::size_t n, std::size_t stride, auto start_of) {
    tbb::parallel_for(std::size_t(0), lines, [&](std::size_t line) {
      thread_local std::vector<double> d, z;
      thread_local std::vector<std::size_t> v;
      distance_transform_line(grid.data() + start_of(line), n, stride, d, v, z);
    });
  };
  pass(ny * nz, nx, 1, [&](std::size_t l) { return l * nx; });
  pass(nx * nz, ny, nx, [&](std::size_t l) { return (l / nx) * nx * ny + l % nx; });
  pass(nx * ny, nz, nx * ny, [&](std::size_t l) { return l; });
}

struct Grid {
  Lattice lattice;
  std::size_t nx = 0, ny = 0, nz = 0;
  std::vector<double> a, b;
};

Grid sample(const BlendSite& site, const Box& box, double h) {
  Grid g;
  for (int axis = 0; axis < 3; ++axis) {
    const double lo = box.lo[axis], hi = box.hi[axis];
    const std::size_t n = std::size_t(std::ceil((hi - lo) / h)) + 1;
    for (std::size_t i = 0; i < n; ++i) g.lattice.axes[axis].push_back(lo + double(i) * h);
  }
  g.nx = g.lattice.axes[0].size(), g.ny = g.lattice.axes[1].size(), g.nz = g.lattice.axes[2].size();
  g.a.resize(g.lattice.size()), g.b.resize(g.lattice.size());
  lattice_values(compile_ssa(site.a), g.lattice, g.a.data());
  lattice_values(compile_ssa(site.b), g.lattice, g.b.data());
  return g;
}

// The hull of the boxes of the bounds where the blend can add material, by interval
// subdivision (boxes where it provably adds none are dropped); empty if none is left.
Box active_region(const BlendSite& site, const Field& world_node, const Box& bounds) {
  PointEvaluator fa(compile(site.a)), fb(compile(site.b)), f(compile(world_node));
  Box hull{{kInf, kInf, kInf}, {-kInf, -kInf, -kInf}};
  constexpr int kDepth = 6;  // boxes down to 1/64 of the bounds along each axis
  const auto visit = [&](auto&& self, const Box& box, int depth) -> void {
    const Interval a = fa.interval(box), b = fb.interval(box);
    if (!(a.hi > 0 && b.hi > 0) || !may_act(site.node, a, b) || !(f.interval(box).lo <= 0)) return;
    if (depth == kDepth) {
      for (int i = 0; i < 3; ++i)
        hull.lo[i] = std::min(hull.lo[i], box.lo[i]), hull.hi[i] = std::max(hull.hi[i], box.hi[i]);
      return;
    }
    const Vec3 mid = (box.lo + box.hi) * 0.5;
    for (int k = 0; k < 8; ++k) {
      Box child;
      for (int i = 0; i < 3; ++i) {
        const bool upper = k >> i & 1;
        child.lo[i] = upper ? mid[i] : box.lo[i];
        child.hi[i] = upper ? box.hi[i] : mid[i];
      }
      self(self, child, depth + 1);
    }
  };
  visit(visit, bounds, 0);
  return hull;
}

Field in_world(Field f, const std::vector<Field>& remaps) {
  for (auto it = remaps.rbegin(); it != remaps.rend(); ++it)
    f = remap(f, it->child(1), it->child(2), it->child(3));
  return f;
}

}  // namespace

double BulgeMeasure::distance_to_contact(Vec3 p) const {
  if (!contact_distance || !(spacing > 0)) return kInf;
  const std::size_t n[3] = {nx, ny, nz};
  std::size_t index[3];
  for (int a = 0; a < 3; ++a) {
    const double t = std::round((p[a] - region.lo[a]) / spacing);
    if (!(t >= 0 && t < double(n[a]))) return kInf;
    index[a] = std::size_t(t);
  }
  return (*contact_distance)[(index[2] * ny + index[1]) * nx + index[0]];
}

double blend_value(const Field& node, double fa, double fb) {
  const auto& p = node.params();
  switch (node.op()) {
    case Op::Blend: return superelliptic_blend(fa, fb, {p[0], p[1], p[2]});
    case Op::BlendUnion: return blended_union(fa, fb, {p[0], p[1], p[2]});
    default: return fillet_union(node.op(), fa, fb, p[0]);
  }
}

std::vector<BlendSite> find_blends(const Field& root) {
  std::vector<BlendSite> sites;
  std::set<std::pair<const Node*, const Node*>> seen_sites;
  // (node, the innermost remap above it): a subgraph shared under one transform is walked once
  std::set<std::pair<const Node*, const Node*>> visited;
  std::vector<Field> remaps;
  const auto walk = [&](auto&& self, const Field& f) -> void {
    if (!visited.insert({f.id(), remaps.empty() ? nullptr : remaps.back().id()}).second) return;
    if (is_blend(f.op())) {
      BlendSite site{f, in_world(f.child(0), remaps), in_world(f.child(1), remaps), describe(f)};
      if (seen_sites.insert({site.a.id(), site.b.id()}).second) sites.push_back(site);
    }
    if (f.op() == Op::Remap) {
      remaps.push_back(f);
      self(self, f.child(0));
      remaps.pop_back();
      return;
    }
    for (const Field& c : f.children()) self(self, c);
  };
  walk(walk, root);
  return sites;
}

BulgeMeasure measure_bulge(const BlendSite& site, const Box& bounds, const BulgeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  BulgeMeasure m;
  // The node at world points: its operands are, so the node over them is.
  const Field world_node = Field::make(site.node.op(), {site.a, site.b}, site.node.params());
  const Box active = active_region(site, world_node, bounds);
  const auto finish = [&] {
    m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return m;
  };
  if (!(active.lo.x <= active.hi.x)) return finish();  // nowhere can it add material

  const auto spacing_for = [&](const Box& box, double finest) {
    const Vec3 size = box.hi - box.lo;
    double h =
        std::min(finest, std::max({size.x, size.y, size.z}) / std::max(options.resolution, 2));
    const auto points = [&](double s) {
      return (std::ceil(size.x / s) + 1) * (std::ceil(size.y / s) + 1) *
             (std::ceil(size.z / s) + 1);
    };
    while (points(h) > double(options.max_points)) h *= 1.25;
    return h;
  };
  // First the depth over the active region (M lies in it), then the lattice again over it
  // padded by ρ (clipped to the bounds), where the contact region's nearest points may lie.
  const double h = spacing_for(active, kInf);
  // The depth a lattice sees: the largest min(f_A, f_B) over its points of M.
  const auto deepest = [&](const Grid& g) {
    double t = 0;
    for (std::size_t i = 0; i < g.a.size(); ++i) {
      const double a = g.a[i], b = g.b[i];
      if (a > 0 && b > 0 && blend_value(site.node, a, b) <= 0) t = std::max(t, std::min(a, b));
    }
    return t;
  };
  const double depth = deepest(sample(site, active, h));
  // ρ from the first lattice pads the region (by a quarter more, since the finer lattice's
  // depth can be a little larger) and sets the second lattice's spacing.
  const double first_radius = depth / (1 - 1 / std::sqrt(2.0));
  Box region = active;
  for (int i = 0; i < 3; ++i) {
    region.lo[i] = std::max(bounds.lo[i], active.lo[i] - 1.25 * first_radius - 2 * h);
    region.hi[i] = std::min(bounds.hi[i], active.hi[i] + 1.25 * first_radius + 2 * h);
  }
  const double first_thickness = options.thickness_fraction * depth;
  // Fine enough to see material δ thick (at most twice as fine as the first lattice), as
  // far as the point budget allows.
  m.spacing =
      spacing_for(region, first_thickness > 0 ? std::max(0.5 * first_thickness, 0.5 * h) : h);
  m.region = region;
  Grid g = sample(site, region, m.spacing);
  m.points = g.a.size();
  // The depth, ρ, δ and the contact region all from this lattice, so that ρ = T/(1 − 1/√2)
  // of the T reported; the first lattice's depth only where this one is no finer.
  const double depth_again = deepest(g);
  m.depth = m.spacing < h ? depth_again : std::max(depth, depth_again);
  m.fillet_radius = m.depth / (1 - 1 / std::sqrt(2.0));
  m.thickness = options.thickness_fraction * m.depth;
  std::vector<double> to_contact(g.a.size());
  std::vector<char> added(g.a.size(), 0);
  for (std::size_t i = 0; i < g.a.size(); ++i) {
    const double a = g.a[i], b = g.b[i];
    to_contact[i] = a <= m.fillet_radius && b <= m.fillet_radius ? 0.0 : kInf;
    if (a > 0 && b > 0 && blend_value(site.node, a, b) <= 0) {
      ++m.added_points;
      added[i] = std::min(a, b) >= m.thickness ? 2 : 1;  // 2: counts for the thick bulge
    }
  }
  distance_transform(to_contact, g.nx, g.ny, g.nz);
  auto distances = std::make_shared<std::vector<float>>(to_contact.size());
  for (std::size_t i = 0; i < to_contact.size(); ++i)
    (*distances)[i] = float(std::sqrt(to_contact[i]) * m.spacing);
  m.contact_distance = distances;
  m.nx = g.nx, m.ny = g.ny, m.nz = g.nz;
  double worst = 0, worst_thick = 0;
  std::size_t worst_at = 0;
  bool any_thick = false;
  for (std::size_t i = 0; i < added.size(); ++i) {
    if (added[i] && to_contact[i] >= worst) worst = to_contact[i], worst_at = i;
    if (added[i] == 2) worst_thick = std::max(worst_thick, to_contact[i]), any_thick = true;
  }
  m.added_volume = double(m.added_points) * m.spacing * m.spacing * m.spacing;
  m.thick_bulge = any_thick ? std::sqrt(worst_thick) * m.spacing : 0.0;
  m.bulge = m.added_points ? std::sqrt(worst) * m.spacing : 0.0;
  if (m.added_points) {
    const std::size_t i = worst_at % g.nx, j = worst_at / g.nx % g.ny, k = worst_at / (g.nx * g.ny);
    m.bulge_at = {g.lattice.axes[0][i], g.lattice.axes[1][j], g.lattice.axes[2][k]};
  }
  return finish();
}

}  // namespace asperity
