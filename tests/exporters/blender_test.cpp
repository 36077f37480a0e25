// The Blender export against the real Blender 3.4: the VDB's level set, meshed by Volume to
// Mesh with the half-voxel fix, and asperity's own mesh, each match asperity's render of the
// same field.
#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <filesystem>
#include <numbers>

#include "asperity/blender/blender_export.h"
#include "asperity/eval/evaluator.h"
#include "asperity/fractal/fields.h"
#include "asperity/image/compare.h"
#include "asperity/render/renderer.h"
#include "asperity/render/volume.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

namespace fs = std::filesystem;

NormalAgreement compare_with_blender(const std::string& scene_path, double voxel, int size,
                                     double shift_voxels = 0,
                                     const std::string& blender_mode = "surface") {
  Scene s = load_scene(scene_path);
  BlenderExportOptions o;
  o.voxel_size = voxel;
  o.blender_mode = blender_mode;
  o.modes = {Mode::Normal};
  o.width = o.height = size;
  const fs::path dir = fs::temp_directory_path() / ("asperity-blender-" + std::to_string(getpid()));
  Scene exported = s;
  // A deliberately wrong export (the half-voxel bug): the field moved by part of a voxel.
  if (shift_voxels != 0) {
    const Vec3 d{shift_voxels * voxel, shift_voxels * voxel, shift_voxels * voxel};
    exported.fields[s.render.field] =
        remap(*s.surface, Field::x() - d.x, Field::y() - d.y, Field::z() - d.z);
  }
  const BlenderExport e = export_blender(exported, s.render.field, o, dir.string(), "scene");
  const BlenderRun b = run_blender(e, 300);
  RenderOptions ro = render_options(s, *s.surface);
  ro.width = ro.height = size;
  const RenderResult ours = render(*s.surface, s.view(), ro);
  fs::remove_all(dir);
  return compare_normals(ours.image, b.images.at(Mode::Normal));
}

class BlenderAnalytic : public ::testing::TestWithParam<std::string> {};

TEST_P(BlenderAnalytic, SilhouetteAndNormalsMatchAsperity) {
  // The case: voxel 0.01 of a unit-sized object, 256².
  const NormalAgreement a =
      compare_with_blender(test::source_path("scenes/analytic/" + GetParam() + ".toml"), 0.01, 256);
  std::printf(
      "%-12s Blender vs asperity: silhouette differs on %.3f %% of pixels, normal error mean %.3f "
      "deg, "
      "median %.3f deg (%ld px)\n",
      GetParam().c_str(), 100 * a.coverage_mismatch, a.mean_degrees, a.median_degrees, a.both);
  EXPECT_LE(a.coverage_mismatch, 0.002);  // the thresholds
  if (GetParam() == "box-rotated") {
    // A sharp edge sampled at voxel h is rounded over about h, a pixel here, where the mesh's
    // normal turns between the two faces: the mean misses 0.3° (0.87° measured) while the
    // faces themselves agree.
    EXPECT_LE(a.median_degrees, 0.3);
    EXPECT_LE(a.mean_degrees, 1.0);
  } else {
    EXPECT_LE(a.mean_degrees, 0.3);
  }
  EXPECT_GT(a.both, 2000);
}

INSTANTIATE_TEST_SUITE_P(Shapes, BlenderAnalytic,
                         ::testing::Values("sphere", "torus", "box-rotated"));

// #6's criterion on the third path: asperity's mesh (cell = the voxel) with its exact normals.
class BlenderMeshAnalytic : public ::testing::TestWithParam<std::string> {};

TEST_P(BlenderMeshAnalytic, SilhouetteAndNormalsMatchAsperity) {
  const NormalAgreement a = compare_with_blender(
      test::source_path("scenes/analytic/" + GetParam() + ".toml"), 0.01, 256, 0, "mesh");
  std::printf(
      "%-12s Blender mesh vs asperity: silhouette differs on %.4f %% of pixels, normal error "
      "mean %.5f deg, median %.5f deg (%ld px)\n",
      GetParam().c_str(), 100 * a.coverage_mismatch, a.mean_degrees, a.median_degrees, a.both);
  // The bars: 0.2 % of pixels; 0.3° on the box, 0.1° on the smooth shapes.
  EXPECT_LE(a.coverage_mismatch, 0.002);
  EXPECT_LE(a.mean_degrees, GetParam() == "box-rotated" ? 0.3 : 0.1);
  // And what was measured (2026-12-17: box 0.0002°, sphere and torus 0.006°) with room
  // for a few times that: a regression to bevelled edges or face normals (0.8°) fails.
  EXPECT_LE(a.mean_degrees, 0.03);
  EXPECT_GT(a.both, 2000);
}

INSTANTIATE_TEST_SUITE_P(Shapes, BlenderMeshAnalytic,
                         ::testing::Values("sphere", "torus", "box-rotated"));

TEST(BlenderExport, AHalfVoxelShiftIsCaught) {
  const NormalAgreement a =
      compare_with_blender(test::source_path("scenes/analytic/sphere.toml"), 0.01, 256, 0.5);
  std::printf("shifted by half a voxel: silhouette differs on %.3f %% of pixels\n",
              100 * a.coverage_mismatch);
  EXPECT_GT(a.coverage_mismatch, 0.002);
}

TEST(VdbExport, GridsCarryClassNamesAndMetadata) {
  const Scene s = load_scene(test::source_path("scenes/analytic/sphere.toml"));
  const fs::path path =
      fs::temp_directory_path() / ("asperity-vdb-" + std::to_string(getpid()) + ".vdb");
  VdbExportOptions o;
  o.voxel_size = 0.05;
  o.scene = s.path;
  o.field = "surface";
  o.medium = scene_medium(s);  // the default: a soft shell of the sphere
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
  EXPECT_EQ(density->metaValue<double>("asperity_density_scale"), o.medium->scale);
  EXPECT_EQ(density->metaValue<double>("asperity_density_max"), 1);
  // The density grid is the medium's clamped density at the voxel centres (float), active
  // wherever it is above 0, which the interval pruning must not lose.
  {
    PointEvaluator rho(compile(o.medium->clamped_density()));
    const auto dacc = density->getConstAccessor();
    double worst = 0;
    long checked = 0, missing = 0;
    for (double x = -1.4; x <= 1.4; x += 0.0371)
      for (double y = -1.4; y <= 1.4; y += 0.0413) {
        const openvdb::Coord c = openvdb::Coord::round(density->worldToIndex({x, y, 0.3}));
        const openvdb::Vec3d w = density->indexToWorld(c);
        const double exact = rho.value({w.x(), w.y(), w.z()});
        worst = std::max(worst, std::abs(double(dacc.getValue(c)) - exact));
        missing += exact > 1e-5 && !dacc.isValueOn(c);  // (float may round a trace to 0)
        ++checked;
      }
    EXPECT_GT(checked, 4000);
    EXPECT_LT(worst, 1e-5) << "the density grid should hold the sampled density";
    EXPECT_EQ(missing, 0) << "voxels with density that the export left inactive";
  }
  EXPECT_EQ(surface->metaValue<std::string>("asperity_field"), "surface");
  // Voxel centres at index positions: the value at the sphere's centre is −1 (inside, beyond
  // the band: −half-width·voxel), and on the surface near 0.
  const auto acc = surface->getConstAccessor();
  const openvdb::Vec3d centre_index = surface->worldToIndex(openvdb::Vec3d(0.2, -0.1, 0.3));
  EXPECT_LT(acc.getValue(openvdb::Coord::round(centre_index)), 0);
  const openvdb::Vec3d on_surface = surface->worldToIndex(openvdb::Vec3d(1.2, -0.1, 0.3));
  EXPECT_NEAR(acc.getValue(openvdb::Coord::round(on_surface)), 0, 0.05);
  // Every active voxel holds f/λ at its centre: sampled in float by the batch evaluator, so
  // within float rounding (~1e-7 at these magnitudes; 1e-6 allows a few ulps) of the exact value.
  PointEvaluator exact(compile(*s.surface));
  const double lambda = surface->metaValue<double>("asperity_lipschitz");
  double worst = 0;
  long active = 0;
  for (auto it = surface->cbeginValueOn(); it; ++it, ++active) {
    const openvdb::Vec3d w = surface->indexToWorld(it.getCoord());
    worst = std::max(worst, std::abs(double(*it) - exact.value({w.x(), w.y(), w.z()}) / lambda));
  }
  EXPECT_GT(active, 1000);
  EXPECT_LT(worst, 1e-6) << "largest difference from the exact f/λ over " << active << " voxels";
  file.close();
  fs::remove(path);
}

}  // namespace
}  // namespace asperity

namespace asperity {
namespace {

// Every bundled 3-D scene goes through the VDB into Blender without errors (small and coarse
// here; `asperity voxel-study` measures how the difference falls with the voxel size).
class BlenderBundled : public ::testing::TestWithParam<std::string> {};

TEST_P(BlenderBundled, RendersFromItsExport) {
  const Scene s = load_scene(GetParam());
  BlenderExportOptions o;
  o.voxel_size = std::max({s.bounds.size().x, s.bounds.size().y, s.bounds.size().z}) / 64;
  o.modes = {Mode::Normal};
  o.width = o.height = 64;
  const fs::path dir =
      fs::temp_directory_path() / ("asperity-blender-all-" + std::to_string(getpid()));
  const BlenderExport e = export_blender(s, s.render.field, o, dir.string(), "scene");
  const BlenderRun b = run_blender(e, 300);
  RenderOptions ro = render_options(s, *s.surface);
  ro.width = ro.height = 64;
  const RenderResult ours = render(*s.surface, s.view(), ro);
  const NormalAgreement a = compare_normals(ours.image, b.images.at(Mode::Normal));
  std::printf(
      "%-26s voxel %.4f: %ld active voxels, coverage differs on %.2f %%, normals %.2f deg mean\n",
      fs::path(GetParam()).stem().c_str(), o.voxel_size, e.vdb_stats.active_voxels,
      100 * a.coverage_mismatch, a.mean_degrees);
  EXPECT_EQ(b.images.at(Mode::Normal).width, 64);
  // Attractors fattened by about a voxel or less at this coarse size (the gasket, the pair and
  // the tetrahedron, by 0.01 to 0.02) lose their detail; every other scene must show most of
  // its surface.
  if (ours.stats.hits > 500 && !fractal_system_of(*s.surface)) {
    EXPECT_GT(a.both, ours.stats.hits / 2);
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Bundled, BlenderBundled,
                         ::testing::ValuesIn(test::bundled_scenes_with_a_surface()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

// The scene's medium in Blender (Principled Volume on the sampled density) against asperity's
// volume render: the same transmittance, the scene's colour, and the lit side brighter.
struct VolumeAgreement {
  double alpha_mean_abs = 0, psnr = 0;
  Vec3 mean_a, mean_b;  // mean R G B
  double lit_over_shadow_a = 0,
         lit_over_shadow_b = 0;  // luminance of the lit quadrant / the opposite
};

VolumeAgreement volume_agreement(const Scene& s, double scale_factor, int size, int samples) {
  Scene exported = s;
  exported.volume.scale = scene_medium(s).scale * scale_factor;
  BlenderExportOptions o;
  o.blender_mode = "volume";
  const Vec3 b = s.bounds.size();
  o.voxel_size = std::max({b.x, b.y, b.z}) / 256;  // the harness's default voxel
  o.width = o.height = size;
  o.samples = samples;
  const fs::path dir =
      fs::temp_directory_path() / ("asperity-blender-volume-" + std::to_string(getpid()));
  const BlenderRun blender =
      run_blender(export_blender(exported, "surface", o, dir.string(), "v"), 300);
  fs::remove_all(dir);
  VolumeRenderOptions vo;
  vo.width = vo.height = size;
  vo.step = volume_step(s);
  const RenderResult ours = render_volume(scene_medium(s), s.view(), vo);
  VolumeAgreement a;
  double squared = 0, lit[2] = {0, 0}, shadow[2] = {0, 0};
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const float *p = ours.image.at(i, j), *q = blender.images.at(Mode::Volume).at(i, j);
      a.alpha_mean_abs += std::abs(p[3] - q[3]);
      for (int k = 0; k < 3; ++k) {
        squared += (p[k] - q[k]) * (p[k] - q[k]);
        a.mean_a[k] += p[k], a.mean_b[k] += q[k];
      }
      // The light comes from +x, +y (the image's upper right); its opposite is the lower left.
      const bool upper_right = i >= size / 2 && j < size / 2,
                 lower_left = i < size / 2 && j >= size / 2;
      for (int r = 0; r < 2; ++r) {
        const float* px = r == 0 ? p : q;
        const double y = 0.2126 * px[0] + 0.7152 * px[1] + 0.0722 * px[2];
        if (upper_right) lit[r] += y;
        if (lower_left) shadow[r] += y;
      }
    }
  const double n = double(size) * size;
  a.alpha_mean_abs /= n;
  a.mean_a = a.mean_a * (1 / n), a.mean_b = a.mean_b * (1 / n);
  a.psnr = 10 * std::log10(1 / (squared / (3 * n)));
  a.lit_over_shadow_a = lit[0] / shadow[0], a.lit_over_shadow_b = lit[1] / shadow[1];
  return a;
}

TEST(BlenderVolume, HypertextureShowsTheScenesColourAndLight) {
  const Scene s = load_scene(test::source_path("scenes/hypertexture-cloud.toml"));
  const VolumeAgreement a = volume_agreement(s, 1, 48, 32);
  std::printf(
      "Blender volume vs asperity: alpha mean |Δ| %.4f, colour PSNR %.1f dB, mean RGB asperity "
      "%.4f %.4f %.4f, Blender %.4f %.4f %.4f; lit/shadowed quadrant %.2f and %.2f\n",
      a.alpha_mean_abs, a.psnr, a.mean_a.x, a.mean_a.y, a.mean_a.z, a.mean_b.x, a.mean_b.y,
      a.mean_b.z, a.lit_over_shadow_a, a.lit_over_shadow_b);
  EXPECT_LE(a.alpha_mean_abs, 0.02);  // the bar for the transmittance
  // The scene's colour: each channel's mean within 15 % of asperity's (Blender's trilinear
  // samples of the density at voxel bounds/256 were measured 9 % brighter, falling to 3 % at
  // half that voxel), so the colour's ratios hold too.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.mean_b[k] / a.mean_a[k], 1, 0.15) << "channel " << k;
  // The light: the quadrant facing it is much brighter than the one facing away, in both.
  EXPECT_GT(a.lit_over_shadow_a, 1.5);
  EXPECT_GT(a.lit_over_shadow_b, 1.5);
  // A medium twice as dense in Blender only is caught by the transmittance bar.
  const VolumeAgreement doubled = volume_agreement(s, 2, 48, 8);
  std::printf("with the density scale doubled in Blender: alpha mean |Δ| %.4f\n",
              doubled.alpha_mean_abs);
  EXPECT_GT(doubled.alpha_mean_abs, 0.02);
}

}  // namespace
}  // namespace asperity
