// The dual-contouring mesher: closed manifold meshes near the surface with the field's
// normals, sharp edges kept, on analytic shapes and on every bundled 3-D scene.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "asperity/eval/lipschitz.h"
#include "asperity/field/shapes.h"
#include "asperity/mesh/dual_contour.h"
#include "asperity/noise/fbm.h"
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

// How far a triangle's centre may lie from the surface, in cells (dual_contour.h), and the
// crossing's own |f| after its Newton step.
const double kCentreReach = kMeshReachInCells + 1e-9;

// The angle between the normals of the two triangles at each edge, in degrees.
std::vector<double> dihedral_angles(const Mesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<Vec3>> by_edge;
  for (const auto& t : m.triangles) {
    const Vec3 n = normalize(
        cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
    for (int e = 0; e < 3; ++e)
      by_edge[{std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3])}].push_back(n);
  }
  std::vector<double> out;
  for (const auto& [edge, normals] : by_edge)
    if (normals.size() == 2)
      out.push_back(std::acos(std::clamp(dot(normals[0], normals[1]), -1.0, 1.0)) * 180 / M_PI);
  return out;
}

TEST(DualContour, RotatedBoxKeepsItsEdgesSharp) {
  const Box bounds{{-1.2, -1.2, -1.2}, {1.2, 1.2, 1.2}};
  const Field f = rotate(box({1.2, 0.8, 1.0}), normalize(Vec3{1, 2, 0.5}), 35 * M_PI / 180);
  for (int cells : {64, 128}) {
    MeshOptions o;
    o.cell = 2.4 / cells;
    const Mesh m = mesh_field(f, bounds, o);
    long flat = 0, crease = 0, other = 0;
    const std::vector<double> angles = dihedral_angles(m);
    for (double a : angles) (a < 1 ? flat : std::abs(a - 90) < 1 ? crease : other) += 1;
    std::printf("box at %3d cells: %ld edges flat, %ld at 90°, %ld else\n", cells, flat, crease,
                other);
    // A box's dihedral angles are 0° and 90°. Measured 2026-12-17: 67 of 18036 edges (64
    // cells) and 30 of 72540 (128) are neither within 1°, near the 8 corners; with vertices
    // kept inside their cells the creases were bevelled (2.8 % and 1.4 % of the edges).
    EXPECT_LE(double(other) / double(angles.size()), 0.006) << cells << " cells";
    // The 12 edges are 12 units long: an edge of the mesh per cell along them at least
    // (measured 1.5 per cell).
    EXPECT_GE(double(crease), 12 / o.cell) << cells << " cells";
  }
}

TEST(DetailWavelength, IsTheFinestOctaveInWorldUnits) {
  const Box bounds{{-2, -2, -2}, {2, 2, 2}};
  FbmParams p;
  p.octaves = 4, p.frequency = 3;  // lacunarity 2: the finest octave at frequency 24
  const Field rough = sphere(1) + fbm(p);
  EXPECT_NEAR(detail_wavelength(rough, bounds), 1.0 / 24, 1e-12);
  // Scaled up by 2 (the field read at p/2), the detail is twice as long.
  EXPECT_NEAR(detail_wavelength(scale(rough, {2, 2, 2}), bounds), 2.0 / 24, 1e-12);
  EXPECT_TRUE(std::isinf(detail_wavelength(sphere(1), bounds)));
  // The mesher's default: four cells to the wavelength, between bounds / 1024 and / 256.
  EXPECT_NEAR(default_mesh_cell(rough, bounds), 1.0 / 96, 1e-12);
  EXPECT_NEAR(default_mesh_cell(sphere(1), bounds), 4.0 / 256, 1e-12);
  p.octaves = 12;
  EXPECT_NEAR(default_mesh_cell(fbm(p), bounds), 4.0 / 1024, 1e-12);
}

TEST(DualContour, AnalyticShapesAreClosedManifoldsNearTheSurface) {
  const Box bounds{{-1.2, -1.2, -1.2}, {1.2, 1.2, 1.2}};
  struct Shape {
    const char* what;
    Field f;
    long euler;
    double mean_normal_degrees;  // bar on the triangles' own normals against the gradient
  };
  // Measured 2026-12-17 at 64 cells: 0.76° (sphere), 0.04° (box: flat faces), 1.70° (torus);
  // the bars allow 30 % on the curved shapes' faceting, and the box's ten times its
  // measure, still far below the 0.76° it had with bevelled creases.
  const Shape shapes[] = {
      {"sphere", sphere(0.8), 2, 1.0},
      {"box rotated", rotate(box({1.2, 0.8, 1.0}), normalize(Vec3{1, 2, 0.5}), 35 * M_PI / 180), 2,
       0.4},
      {"torus", torus(0.7, 0.25), 0, 2.2},
  };
  for (const Shape& shape : shapes) {
    MeshOptions o;
    o.cell = 2.4 / 64;
    MeshStats s;
    const Mesh m = mesh_field(shape.f, bounds, o, &s);
    const MeshTopology t = check_topology(m);
    const MeshAccuracy a = measure_accuracy(m, shape.f, lipschitz_bound(shape.f, bounds));
    print(shape.what, m, t, a, s);
    EXPECT_TRUE(t.closed_manifold()) << shape.what;
    EXPECT_EQ(t.components, 1) << shape.what;
    EXPECT_EQ(t.euler_characteristic, shape.euler) << shape.what;
    // Every vertex lies in its cell or within half a cell of it on an edge of the surface,
    // so within a cell's diagonal of a crossing (measured: under a tenth of a cell).
    EXPECT_LE(a.vertex_lipschitz_distance, std::sqrt(3.0) * o.cell) << shape.what;
    EXPECT_LE(a.centre_lipschitz_distance, kCentreReach * o.cell) << shape.what;
    EXPECT_LE(a.mean_triangle_normal_degrees, shape.mean_normal_degrees) << shape.what;
    // The stored normals are the field's gradient at each vertex.
    EXPECT_LE(a.worst_vertex_normal_degrees, 1e-4) << shape.what;
    // Folds: none on the smooth shapes; near the box's corners 0–5 of 12024 (measured).
    EXPECT_LE(a.inward_triangles, long(m.triangles.size() / 1000)) << shape.what;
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
  EXPECT_LE(a.vertex_lipschitz_distance, std::sqrt(3.0) * o.cell);
  EXPECT_LE(a.centre_lipschitz_distance, kCentreReach * o.cell);
}

// Cells the bundled test does not pick: where the bark's ridges meet at a cap's centre, two
// patches of one cell, or two cells whose points lie a little outside them, solved to that
// centre, and the quads between them had triangles of no area (a first version: Figure 6 at
// 5 of these 11 cells, the following grain at 1). A few hundredths of a second each.
TEST(DualContour, CoarseCellsOnBarkStayClosedManifolds) {
  for (const char* scene :
       {"scenes/figure6-fir-branch.toml", "scenes/figure6-following-grain.toml"}) {
    const Scene s = load_scene(test::source_path(scene));
    for (int hundredths = 10; hundredths <= 20; ++hundredths) {
      MeshOptions o;
      o.cell = hundredths / 100.0;
      const MeshTopology t = check_topology(mesh_field(*s.surface, s.bounds, o));
      EXPECT_TRUE(t.closed_manifold())
          << scene << " at cell " << o.cell << ": " << t.degenerate_triangles << " degenerate, "
          << t.open_edges << " open, " << t.non_manifold_vertices << " non-manifold vertices";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Bundled, BundledMesh,
                         ::testing::ValuesIn(test::bundled_scenes_with_a_surface()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

}  // namespace
}  // namespace asperity
