#include "asperity/mesh/mesh.h"

#include <tbb/combinable.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "asperity/eval/evaluator.h"

namespace asperity {
namespace {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void join(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

constexpr double kDegrees = 180 / M_PI;

double angle_degrees(Vec3 a, Vec3 b) {
  const double la = length(a), lb = length(b);
  if (!(la > 0) || !(lb > 0)) return 180;
  return std::acos(std::clamp(dot(a, b) / (la * lb), -1.0, 1.0)) * kDegrees;
}

}  // namespace

std::vector<std::array<Vec3, 3>> Mesh::corner_normals() const {
  std::vector<std::array<Vec3, 3>> corners(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) corners[t][c] = normals[triangles[t][c]];
  for (const SplitNormal& s : split_normals) corners[s.triangle][s.corner] = s.normal;
  return corners;
}

MeshTopology check_topology(const Mesh& mesh) {
  MeshTopology t;
  const std::size_t nv = mesh.positions.size();
  // Every directed edge, keyed by its undirected pair.
  struct Edge {
    std::uint32_t lo, hi;
    bool forward;  // runs lo → hi
  };
  std::vector<Edge> edges;
  edges.reserve(mesh.triangles.size() * 3);
  std::vector<std::uint32_t> fan_count(nv + 1, 0);
  for (const auto& tri : mesh.triangles) {
    const Vec3 a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
    const double longest = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] ||
        !(length(cross(b - a, c - a)) > 1e-12 * longest))
      ++t.degenerate_triangles;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t u = tri[e], v = tri[(e + 1) % 3];
      edges.push_back({std::min(u, v), std::max(u, v), u < v});
      ++fan_count[u];
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const Edge& a, const Edge& b) { return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi; });
  long unique_edges = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    ++unique_edges;
    if (j - i == 1) ++t.open_edges;
    if (j - i > 2) ++t.non_manifold_edges;
    if (j - i == 2 && edges[i].forward == edges[i + 1].forward) ++t.misoriented_edges;
    i = j;
  }

  // Around each vertex the triangles (v, b, c) link b to c; one fan is one connected chain.
  std::vector<std::uint32_t> start(nv + 1, 0);
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] = start[v] + fan_count[v];
  std::vector<std::array<std::uint32_t, 2>> links(start[nv]);
  std::vector<std::uint32_t> filled(start.begin(), start.end() - 1);
  for (const auto& tri : mesh.triangles)
    for (int e = 0; e < 3; ++e) links[filled[tri[e]]++] = {tri[(e + 1) % 3], tri[(e + 2) % 3]};
  long used_vertices = 0;
  std::vector<std::uint32_t> ends;
  for (std::size_t v = 0; v < nv; ++v) {
    const std::uint32_t n = start[v + 1] - start[v];
    if (n == 0) continue;
    ++used_vertices;
    ends.clear();
    for (std::uint32_t k = start[v]; k < start[v + 1]; ++k)
      ends.push_back(links[k][0]), ends.push_back(links[k][1]);
    std::sort(ends.begin(), ends.end());
    ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
    UnionFind fan(ends.size());
    auto index = [&](std::uint32_t w) {
      return std::uint32_t(std::lower_bound(ends.begin(), ends.end(), w) - ends.begin());
    };
    for (std::uint32_t k = start[v]; k < start[v + 1]; ++k)
      fan.join(index(links[k][0]), index(links[k][1]));
    long pieces = 0;
    for (std::uint32_t i = 0; i < ends.size(); ++i) pieces += fan.find(i) == i;
    if (pieces > 1) ++t.non_manifold_vertices;
  }

  UnionFind pieces(nv);
  for (const auto& tri : mesh.triangles) pieces.join(tri[0], tri[1]), pieces.join(tri[1], tri[2]);
  for (std::size_t v = 0; v < nv; ++v)
    if (fan_count[v] > 0 && pieces.find(std::uint32_t(v)) == v) ++t.components;
  t.euler_characteristic = used_vertices - unique_edges + long(mesh.triangles.size());
  return t;
}

MeshAccuracy measure_accuracy(const Mesh& mesh, const Field& f, double lipschitz) {
  const Tape tape = compile(f);
  tbb::enumerable_thread_specific<PointEvaluator> evaluators([&] { return PointEvaluator(tape); });
  struct Worst {
    MeshAccuracy a;
    double weighted_angle = 0, area = 0;
  };
  tbb::combinable<Worst> worst;
  tbb::parallel_for(std::size_t(0), mesh.positions.size(), [&](std::size_t v) {
    const Dual d = evaluators.local().gradient(mesh.positions[v]);
    MeshAccuracy& a = worst.local().a;
    a.vertex_lipschitz_distance = std::max(a.vertex_lipschitz_distance, std::abs(d.v) / lipschitz);
    a.vertex_newton_distance = std::max(a.vertex_newton_distance, std::abs(d.v) / length(d.d));
    if (v < mesh.normals.size())
      a.worst_vertex_normal_degrees =
          std::max(a.worst_vertex_normal_degrees, angle_degrees(mesh.normals[v], d.d));
  });
  tbb::parallel_for(std::size_t(0), mesh.triangles.size(), [&](std::size_t i) {
    const auto& tri = mesh.triangles[i];
    const Vec3 a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
    const Vec3 centre = (a + b + c) * (1.0 / 3), area_normal = cross(b - a, c - a);
    const Dual d = evaluators.local().gradient(centre);
    Worst& w = worst.local();
    w.a.centre_lipschitz_distance =
        std::max(w.a.centre_lipschitz_distance, std::abs(d.v) / lipschitz);
    w.a.centre_newton_distance = std::max(w.a.centre_newton_distance, std::abs(d.v) / length(d.d));
    if (!(dot(area_normal, d.d) > 0)) ++w.a.inward_triangles;
    const double area = 0.5 * length(area_normal);
    w.weighted_angle += area * angle_degrees(area_normal, d.d);
    w.area += area;
  });
  Worst all;
  worst.combine_each([&](const Worst& w) {
    MeshAccuracy& a = all.a;
    a.vertex_lipschitz_distance =
        std::max(a.vertex_lipschitz_distance, w.a.vertex_lipschitz_distance);
    a.vertex_newton_distance = std::max(a.vertex_newton_distance, w.a.vertex_newton_distance);
    a.centre_lipschitz_distance =
        std::max(a.centre_lipschitz_distance, w.a.centre_lipschitz_distance);
    a.centre_newton_distance = std::max(a.centre_newton_distance, w.a.centre_newton_distance);
    a.worst_vertex_normal_degrees =
        std::max(a.worst_vertex_normal_degrees, w.a.worst_vertex_normal_degrees);
    a.inward_triangles += w.a.inward_triangles;
    all.weighted_angle += w.weighted_angle, all.area += w.area;
  });
  all.a.mean_triangle_normal_degrees = all.area > 0 ? all.weighted_angle / all.area : 0;
  return all.a;
}

}  // namespace asperity
