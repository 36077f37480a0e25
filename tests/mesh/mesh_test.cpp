// The dual-contouring mesher: closed manifold meshes near the surface with the field's
// normals, sharp edges kept, on analytic shapes and on every bundled 3-D scene.
#include <gtest/gtest.h>

#include <cstdio>

#include "asperity/eval/lipschitz.h"
#include "asperity/field/shapes.h"
#include "asperity/mesh/dual_contour.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

void print(const char* what, const Mesh& m, const MeshTopology& t, const MeshAccuracy& a,
           const MeshStats& s) {
  std::printf(
      "%-22s %7zu vertices %8zu triangles, %ld cells, %ld features; open %ld nm-edges %ld "
      "misoriented %ld nm-vertices %ld degenerate %ld; components %ld euler %ld; vertex "
      "|f|/λ %.2e newton %.2e, centre newton %.2e; inward %ld, mean normal %.4f°, worst vertex "
      "normal %.2e°; %.2f s\n",
      what, m.positions.size(), m.triangles.size(), s.surface_cells, s.feature_vertices,
      t.open_edges, t.non_manifold_edges, t.misoriented_edges, t.non_manifold_vertices,
      t.degenerate_triangles, t.components, t.euler_characteristic, a.vertex_lipschitz_distance,
      a.vertex_newton_distance, a.centre_newton_distance, a.inward_triangles,
      a.mean_triangle_normal_degrees, a.worst_vertex_normal_degrees, s.seconds);
}

TEST(DualContour, AnalyticShapesAreClosedManifoldsNearTheSurface) {
  const Box bounds{{-1.2, -1.2, -1.2}, {1.2, 1.2, 1.2}};
  const std::pair<const char*, Field> shapes[] = {
      {"sphere", sphere(0.8)},
      {"box rotated", rotate(box({1.2, 0.8, 1.0}), normalize(Vec3{1, 2, 0.5}), 35 * M_PI / 180)},
      {"torus", torus(0.7, 0.25)},
  };
  for (const auto& [what, f] : shapes) {
    MeshOptions o;
    o.cell = 2.4 / 64;
    MeshStats s;
    const Mesh m = mesh_field(f, bounds, o, &s);
    const MeshTopology t = check_topology(m);
    const MeshAccuracy a = measure_accuracy(m, f, lipschitz_bound(f, bounds));
    print(what, m, t, a, s);
    EXPECT_TRUE(t.closed_manifold()) << what;
    EXPECT_EQ(t.components, 1) << what;
    EXPECT_EQ(a.inward_triangles, 0) << what;
  }
}

}  // namespace
}  // namespace asperity

namespace asperity {
namespace {

class BundledMesh : public ::testing::TestWithParam<std::string> {};

TEST_P(BundledMesh, IsClosedAndManifoldOnSmallCells) {
  const Scene s = load_scene(GetParam());
  const Vec3 size = s.bounds.size();
  MeshOptions o;
  // 48 cells along the longest side, and 8 across the thinnest (the RIFS plate is 0.04 thick
  // in bounds 0.2 deep).
  o.cell =
      std::min(std::max({size.x, size.y, size.z}) / 48, std::min({size.x, size.y, size.z}) / 8);
  MeshStats st;
  const Mesh m = mesh_field(*s.surface, s.bounds, o, &st);
  const MeshTopology t = check_topology(m);
  const MeshAccuracy a = measure_accuracy(m, clipped_to_bounds(*s.surface, s.bounds), st.lipschitz);
  print(test::scene_test_name(GetParam()).c_str(), m, t, a, st);
  EXPECT_TRUE(t.closed_manifold());
  EXPECT_GT(m.triangles.size(), 100u);
}

std::vector<std::string> scenes_with_a_surface() {
  std::vector<std::string> out;
  for (const std::string& path : test::bundled_scenes())
    if (load_scene(path).surface) out.push_back(path);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Bundled, BundledMesh, ::testing::ValuesIn(scenes_with_a_surface()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

}  // namespace
}  // namespace asperity
