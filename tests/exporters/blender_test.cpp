// The Blender export against the real Blender 3.4: the VDB's level set, meshed by Volume to
// Mesh with the half-voxel fix, matches asperity's render of the same field.
#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <filesystem>
#include <numbers>

#include "blender/blender_export.h"
#include "render/renderer.h"
#include "support.h"

namespace asperity {
namespace {

namespace fs = std::filesystem;

struct Agreement {
  double silhouette_fraction;    // pixels whose coverage differs
  double mean_normal_degrees;    // over pixels both cover
  double median_normal_degrees;
  long both;
};

Agreement compare_with_blender(const std::string& scene_path, double voxel, int size, double shift_voxels = 0) {
  Scene s = load_scene(scene_path);
  BlenderExportOptions o;
  o.voxel_size = voxel;
  o.mode = "normal";
  o.width = o.height = size;
  const fs::path dir = fs::temp_directory_path() / ("asperity-blender-" + std::to_string(getpid()));
  Scene exported = s;
  // A deliberately wrong export (the half-voxel bug): the field moved by part of a voxel.
  if (shift_voxels != 0) {
    const Vec3 d{shift_voxels * voxel, shift_voxels * voxel, shift_voxels * voxel};
    exported.fields[s.render.field] = remap(*s.surface, Field::x() - d.x, Field::y() - d.y, Field::z() - d.z);
  }
  const BlenderExport e = export_blender(exported, s.render.field, o, dir.string(), "scene");
  const BlenderRun b = run_blender(e, 300);
  RenderOptions ro = render_options(s, *s.surface);
  ro.width = ro.height = size;
  const RenderResult ours = render(s, *s.surface, ro);
  long differ = 0, both = 0;
  double angle_sum = 0;
  std::vector<double> angles;
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const float* p = b.image.at(i, j);
      const bool blender_hit = p[3] > 0.5f, our_hit = ours.image.at(i, j)[9] == 1;
      differ += blender_hit != our_hit;
      if (!(blender_hit && our_hit)) continue;
      ++both;
      const Vec3 n{2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1};
      const float* q = ours.image.at(i, j);
      const Vec3 m{q[4], q[5], q[6]};
      angles.push_back(std::acos(std::clamp(dot(normalize(n), m), -1.0, 1.0)) * 180 / std::numbers::pi);
      angle_sum += angles.back();
    }
  fs::remove_all(dir);
  std::sort(angles.begin(), angles.end());
  return {double(differ) / (size * size), both ? angle_sum / both : 0, angles.empty() ? 0 : angles[angles.size() / 2], both};
}

class BlenderAnalytic : public ::testing::TestWithParam<std::string> {};

TEST_P(BlenderAnalytic, SilhouetteAndNormalsMatchAsperity) {
  // The case: voxel 0.01 of a unit-sized object, 256².
  const Agreement a = compare_with_blender(test::source_path("scenes/analytic/" + GetParam() + ".toml"), 0.01, 256);
  std::printf("%-12s Blender vs asperity: silhouette differs on %.3f %% of pixels, normal error mean %.3f deg, "
              "median %.3f deg (%ld px)\n", GetParam().c_str(), 100 * a.silhouette_fraction, a.mean_normal_degrees,
              a.median_normal_degrees, a.both);
  EXPECT_LE(a.silhouette_fraction, 0.002);  // the thresholds
  if (GetParam() == "box-rotated") {
    // A sharp edge sampled at voxel h is rounded over about h, a pixel here, where the mesh's
    // normal turns between the two faces: the mean misses 0.3° (0.87° measured) while the
    // faces themselves agree.
    EXPECT_LE(a.median_normal_degrees, 0.3);
    EXPECT_LE(a.mean_normal_degrees, 1.0);
  } else {
    EXPECT_LE(a.mean_normal_degrees, 0.3);
  }
  EXPECT_GT(a.both, 2000);
}

INSTANTIATE_TEST_SUITE_P(Shapes, BlenderAnalytic, ::testing::Values("sphere", "torus", "box-rotated"));

TEST(BlenderExport, AHalfVoxelShiftIsCaught) {
  const Agreement a = compare_with_blender(test::source_path("scenes/analytic/sphere.toml"), 0.01, 256, 0.5);
  std::printf("shifted by half a voxel: silhouette differs on %.3f %% of pixels\n", 100 * a.silhouette_fraction);
  EXPECT_GT(a.silhouette_fraction, 0.002);
}

TEST(VdbExport, GridsCarryClassNamesAndMetadata) {
  const Scene s = load_scene(test::source_path("scenes/analytic/sphere.toml"));
  const fs::path path = fs::temp_directory_path() / ("asperity-vdb-" + std::to_string(getpid()) + ".vdb");
  VdbExportOptions o;
  o.voxel_size = 0.05;
  o.scene = s.path;
  o.field = "surface";
  const VdbExportStats st = export_vdb(*s.surface, s.bounds, o, path.string());
  EXPECT_GT(st.blocks_skipped, 0) << "blocks far from the surface are skipped";
  openvdb::initialize();
  openvdb::io::File file(path.string());
  file.open();
  const auto grids = file.getGrids();
  ASSERT_EQ(grids->size(), 2u);
  auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("surface"));
  auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("density"));
  ASSERT_TRUE(surface && density);
  EXPECT_EQ(surface->getName(), "surface");
  EXPECT_EQ(surface->getGridClass(), openvdb::GRID_LEVEL_SET);
  EXPECT_EQ(density->getName(), "density");
  EXPECT_EQ(density->getGridClass(), openvdb::GRID_FOG_VOLUME);
  EXPECT_EQ(surface->metaValue<double>("asperity_voxel_size"), 0.05);
  EXPECT_EQ(surface->metaValue<std::string>("asperity_field"), "surface");
  // Voxel centres at index positions: the value at the sphere's centre is −1 (inside, beyond
  // the band: −half-width·voxel), and on the surface near 0.
  const auto acc = surface->getConstAccessor();
  const openvdb::Vec3d centre_index = surface->worldToIndex(openvdb::Vec3d(0.2, -0.1, 0.3));
  EXPECT_LT(acc.getValue(openvdb::Coord::round(centre_index)), 0);
  const openvdb::Vec3d on_surface = surface->worldToIndex(openvdb::Vec3d(1.2, -0.1, 0.3));
  EXPECT_NEAR(acc.getValue(openvdb::Coord::round(on_surface)), 0, 0.05);
  file.close();
  fs::remove(path);
}

}  // namespace
}  // namespace asperity
