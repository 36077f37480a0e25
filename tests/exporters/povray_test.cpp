// The POV-Ray export against the real POV-Ray 3.7: the exported functions compute the exact
// evaluator's values bit for bit, and POV-Ray's renders match asperity's POV-compatible
// tracer (and nearly its sphere tracer) pixel for pixel.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/prune.h"
#include "asperity/eval/tape.h"
#include "asperity/povray/df3.h"
#include "asperity/povray/pov_runner.h"
#include "asperity/povray/pov_writer.h"
#include "asperity/render/renderer.h"
#include "asperity/render/volume.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("asperity-pov-" + name + "-" + std::to_string(getpid()));
  fs::create_directories(d);
  return d;
}

std::string stem(const std::string& path) { return fs::path(path).stem().string(); }

class PovValues : public ::testing::TestWithParam<std::string> {};

// A value POV-Ray must compute: the function `function` at the point equals `expected`.
struct PovCheck {
  std::string function;
  Vec3 point;
  double expected;
};

// POV-Ray's values of the checks' functions (declared in `sdl`), compared with the expected
// ones by POV-Ray's exact '!=' (the literals parse to the same doubles: 17 digits). Returns
// what POV-Ray wrote: the mismatches, then "mismatches N".
std::string pov_mismatches(const std::string& sdl, const std::vector<PovCheck>& checks,
                           const std::string& name) {
  std::ostringstream pov;
  pov << "#version 3.7;\n" << sdl << "#fopen Out \"values.txt\" write\n#declare Bad = 0;\n";
  for (std::size_t i = 0; i < checks.size(); ++i) {
    const Vec3 p = checks[i].point;
    const std::string call = checks[i].function + "(" + pov_number(p.x) + ", " + pov_number(p.y) +
                             ", " + pov_number(p.z) + ")";
    pov << "#if (" << call << " != " << pov_number(checks[i].expected)
        << ") #declare Bad = Bad + 1; #write (Out, \"" << i << " \", str(" << call
        << ", 0, 20), \"\\n\") #end\n";
  }
  pov << "#write (Out, \"mismatches \", str(Bad, 0, 0), \"\\n\")\n#fclose Out\n"
         "camera { location <0, 0, -1> look_at <0, 0, 0> }\n";
  const fs::path dir = temp_dir("values-" + name);
  std::ofstream(dir / "values.pov") << pov.str();
  run_povray((dir / "values.pov").string(), (dir / "values.png").string(), 1, 1,
             {.timeout_seconds = 300});
  std::ifstream in(dir / "values.txt");
  std::stringstream got;
  got << in.rdbuf();
  fs::remove_all(dir);
  return got.str();
}

// The same for one field at the points; `checked` counts the points with a finite value.
std::string pov_value_mismatches(const Field& f, const std::vector<Vec3>& points,
                                 const std::string& name, int& checked) {
  PovFunctionWriter w;
  w.name(f, "F_surface");
  w.count(f);
  w.declare(f);
  PointEvaluator ev(compile(f));
  std::vector<PovCheck> checks;
  for (const Vec3 p : points)
    if (const double v = ev.value(p); std::isfinite(v)) checks.push_back({"F_surface", p, v});
  checked = int(checks.size());
  return pov_mismatches(w.text(), checks, name);
}

TEST_P(PovValues, ParseTimeValuesEqualTheExactEvaluatorBitForBit) {
  const Scene s = load_scene(GetParam());
  test::Random rng(31);
  std::vector<Vec3> points;
  for (int i = 0; i < 1000; ++i) points.push_back(rng.in_box(s.bounds));
  int checked = 0;
  const std::string got = pov_value_mismatches(*s.surface, points, stem(GetParam()), checked);
  EXPECT_NE(got.find("mismatches 0\n"), std::string::npos) << GetParam() << ":\n" << got;
  EXPECT_GE(checked, 900);
}

// A scene expression's export against the exact evaluator at 1000 random points of the box.
void expect_pov_equals_exact(const std::string& expression, const Box& box, unsigned seed,
                             const std::string& name) {
  const Scene s = parse_scene("[fields]\nsurface = \"" + expression + "\"\n", name + ".toml");
  test::Random rng(seed);
  std::vector<Vec3> points;
  for (int i = 0; i < 1000; ++i) points.push_back(rng.in_box(box));
  int checked = 0;
  const std::string got = pov_value_mismatches(*s.surface, points, name, checked);
  EXPECT_NE(got.find("mismatches 0\n"), std::string::npos) << expression << ":\n"
                                                           << got.substr(0, 2000);
  EXPECT_EQ(checked, 1000);
}

// The cellular primitive's twin (pov_primitives.cpp), both kinds and a seed, at 1000 points
// each over several cells, 10 cells away from the origin too (larger lattice indices).
TEST(PovPrimitives, CellularNoiseEqualsTheExactEvaluatorBitForBit) {
  for (const char* expression :
       {"cellular(2, kind = 'f1')", "cellular(1.5, seed = 4, kind = 'f2-f1')"})
    expect_pov_equals_exact(expression, {{-3, -3, -3}, {7, 7, 7}}, 37, "cellular");
}

// The fillet unions' twins (pov_writer.cpp), at 1000 points where their bands act and beyond,
// around two balls crossing, touching and apart.
TEST(PovFillets, RoundAndSmoothUnionsEqualTheExactEvaluatorBitForBit) {
  for (const char* expression : {"round_union(sphere(0.5), sphere(0.4, center = [0.7, 0, 0]), 0.3)",
                                 "smooth_union(sphere(0.5), box(size = [0.6, 0.6, 0.6], "
                                 "center = [0, -0.9, 0]), 0.35)"})
    expect_pov_equals_exact(expression, {{-1.2, -1.5, -1}, {1.4, 1, 1}}, 38, "fillet");
}

INSTANTIATE_TEST_SUITE_P(Bundled, PovValues,
                         ::testing::ValuesIn(test::bundled_scenes_with_a_surface()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

// Region pruning in the export (PovExportOptions::regions): each region's function, the
// surface's tape pruned over the region and written back as a field, computes the full
// field's values bit for bit at points of its region (fractal distances from their seeds).
class PovRegions : public ::testing::TestWithParam<std::string> {};

TEST_P(PovRegions, EachRegionsFunctionEqualsTheFullFieldInItsRegion) {
  const Scene s = load_scene(GetParam());
  const std::vector<PrunedRegion> regions =
      surface_regions(compile_ssa(*s.surface), s.bounds, {.max_regions = 64});
  ASSERT_FALSE(regions.empty());
  PovFunctionWriter w;
  std::vector<Field> fields;
  for (const PrunedRegion& r : regions) w.count(fields.emplace_back(tape_field(r.ssa)));
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    w.name(fields[i], "F_region" + std::to_string(i));
    ids.push_back(w.declare(fields[i]));
  }
  PointEvaluator full(compile(*s.surface));
  test::Random rng(33);
  std::vector<PovCheck> checks;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 p = rng.in_box(s.bounds);
    for (std::size_t k = 0; k < regions.size(); ++k)
      if (regions[k].box.contains(p)) {
        if (const double v = full.value(p); std::isfinite(v)) checks.push_back({ids[k], p, v});
        break;
      }
  }
  // Regions proved positive are left out, so some points find none; most scenes keep most.
  EXPECT_GE(checks.size(), 100u);
  const std::string got = pov_mismatches(w.text(), checks, "regions-" + stem(GetParam()));
  EXPECT_NE(got.find("mismatches 0\n"), std::string::npos) << GetParam() << ":\n"
                                                           << got.substr(0, 2000);
}

INSTANTIATE_TEST_SUITE_P(Bundled, PovRegions,
                         ::testing::ValuesIn(test::bundled_scenes_with_a_surface()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

class PovRender : public ::testing::TestWithParam<std::string> {};

TEST_P(PovRender, PovRayMatchesThePovCompatibleTracer) {
  const Scene s = load_scene(GetParam());
  // 96², the harness's size: the fractal scenes' POV-Ray traces are a minute at 128².
  const int n = 96;
  PovExportOptions o;
  o.mode = Mode::Depth;
  o.width = o.height = n;
  const fs::path dir = temp_dir("render-" + stem(GetParam()));
  std::ofstream(dir / "scene.pov") << export_pov_scene(s, s.render.field, o);
  const PovRun pov =
      run_povray((dir / "scene.pov").string(), (dir / "scene.png").string(), n, n,
                 {.timeout_seconds = 600, .threads = 1});  // one thread: see PovRunOptions
  EXPECT_FALSE(pov.stats.holes_warning) << "POV-Ray says the isosurface may contain holes";

  RenderOptions ro = render_options(s, *s.surface);
  ro.width = ro.height = n;
  ro.tracer.kind = TracerKind::Pov;
  const RenderResult ours = render(*s.surface, s.view(), ro);
  ro.tracer.kind = TracerKind::Sphere;
  const RenderResult sphere = render(*s.surface, s.view(), ro);

  const double scale = pov_depth_scale(s);
  long coverage_vs_pov = 0, coverage_vs_sphere = 0, both = 0, pov_only = 0;
  double worst_depth = 0;  // relative
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float* p = pov.image.at(i, j);
      const bool pov_hit = p[3] > 0.5f;
      const bool our_hit = ours.image.at(i, j)[9] == 1, sphere_hit = sphere.image.at(i, j)[9] == 1;
      coverage_vs_pov += pov_hit != our_hit;
      pov_only += pov_hit && !our_hit;
      coverage_vs_sphere += pov_hit != sphere_hit;
      if (pov_hit && our_hit) {
        ++both;
        const double z = ours.image.at(i, j)[7];
        worst_depth = std::max(worst_depth, std::abs(decode_pov_depth(p[0], p[1], scale) - z) / z);
      }
    }
  const double px = n * n;
  std::printf(
      "%-26s POV-Ray %.2f s trace: coverage differs on %ld px vs pov tracer (%ld hit by POV-Ray "
      "only), "
      "%ld vs sphere tracer; worst relative depth difference %.2e over %ld px\n",
      stem(GetParam()).c_str(), pov.stats.trace_seconds, coverage_vs_pov, pov_only,
      coverage_vs_sphere, worst_depth, both);
  // The pov tracer predicts POV-Ray pixel for pixel (with one POV-Ray thread; with two,
  // rifs-two-components differs on 0–2 pixels from run to run, as POV-Ray's ray cache
  // carries between blocks in the order its threads happen to take them).
  EXPECT_EQ(coverage_vs_pov, 0);
  // The sphere tracer is another method: up to 41 px (the gasket's frontier) of 16384.
  EXPECT_LE(coverage_vs_sphere / px, 0.005);
  // Our Z is stored as float (2⁻²⁴ relative); POV-Ray's depth is decoded from 32 bits of a
  // [0, scale) range (≈ 2e-9): measured ≤ 1e-7 relative; the bar is 1e-6.
  EXPECT_LE(worst_depth, 1e-6);
  EXPECT_GT(both, 500);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Bundled, PovRender,
                         ::testing::ValuesIn(test::bundled_scenes_with_a_surface()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

// POV-Ray's media on a constant slab lit from the front (the scene of VolumeRender's
// closed-form test): the same medium in POV-Ray's terms. Its transmittance is exact; its
// light converges to the closed form as 1/samples (its media steps add each interval's
// source unattenuated within the interval), and it converges to the same number as
// asperity's: the conventions (isotropic phase, light colour = I) agree.
TEST(PovMedia, ConstantSlabConvergesToTheClosedForm) {
  const Scene s = parse_scene(R"toml(
[fields]
surface = "box(size = [2, 2, 0.5])"
[volume]
density = "clamp(2 - surface, 0, 1)"
scale = 4
color = [0.8, 0.5, 0.2]
emission = 0.5
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
projection = "orthographic"
width = 1.5
[light]
direction = [0, 0, -1]
ambient = 0.1
[bounds]
min = [-1, -1, -0.25]
max = [1, 1, 0.25]
)toml",
                              "slab.toml");
  // σ_t = 4 (black absorption colour), σ_s = 4c, d = 0.5: L = c·(1 − e^(−2σd))/2 from the
  // light, (0.1·4c + 0.5)·(1 − e^(−σd))/σ from the ambient and the emission.
  const double sigma = 4, d = 0.5, decay = 1 - std::exp(-sigma * d);
  const Vec3 c{0.8, 0.5, 0.2};
  double previous = INFINITY;
  const fs::path dir = temp_dir("media");
  for (int samples : {8, 32}) {
    PovExportOptions o;
    o.mode = Mode::Volume;
    o.width = o.height = 4;
    o.media_samples = samples;
    std::ofstream(dir / "slab.pov") << export_pov_scene(s, "surface", o);
    const PovRun pov = run_povray((dir / "slab.pov").string(), (dir / "slab.png").string(), 4, 4,
                                  {.timeout_seconds = 120, .threads = 1});
    const float* p = pov.image.at(2, 1);
    EXPECT_NEAR(p[3], decay, 2e-5) << "alpha = 1 − e^(−σd) (16-bit PNG)";
    double error = 0;
    for (int k = 0; k < 3; ++k) {
      const double exact =
          c[k] * (1 - std::exp(-2 * sigma * d)) / 2 + (0.1 * sigma * c[k] + 0.5) * decay / sigma;
      error = std::max(error, std::abs(p[k] - exact) / exact);
    }
    std::printf("POV-Ray media, %d samples: largest relative error %.4f\n", samples, error);
    // Measured 0.27 at 8 samples, 0.078 at 32: a first-order error of about 2.5/samples.
    EXPECT_LT(error, 3.5 / samples) << samples << " samples";
    EXPECT_LT(error, previous / 3) << "a fourfold sample count must cut the error near fourfold";
    previous = error;
  }
  fs::remove_all(dir);
}

// The medium's density sampled for POV-Ray: every sample is the clamped density at its
// node (blocks proved 0 or 1 by the intervals included), and POV-Ray's media of the df3 file
// render what its media of the exact functions render, to within the trilinear read.
TEST(PovMedia, SampledDensityMatchesTheFunctions) {
  const Scene s = load_scene(test::source_path("scenes/hypertexture-cloud.toml"));
  const Field density = scene_medium(s).clamped_density();
  const DensityGrid g = sample_medium_density(scene_medium(s), s.bounds, 32);
  PointEvaluator ev(compile(density));
  long differ = 0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const bool border =
            i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1;
        const double rho =
            border ? 0 : ev.value(g.origin + Vec3{double(i), double(j), double(k)} * g.spacing);
        const auto v = g.values[(std::size_t(k) * g.ny + j) * g.nx + i];
        differ += v != std::uint16_t(std::lround(std::clamp(rho, 0.0, 1.0) * 65535));
      }
  EXPECT_EQ(differ, 0);
  EXPECT_LT(g.evaluated, long(g.values.size())) << "the intervals should prove some blocks";

  const fs::path dir = temp_dir("sampled-media");
  constexpr int kSize = 24;
  PovExportOptions o;
  o.mode = Mode::Volume;
  o.width = o.height = kSize;
  o.media_samples = 16;
  const auto render = [&](const std::string& text, const std::string& name) {
    std::ofstream(dir / (name + ".pov")) << text;
    return run_povray((dir / (name + ".pov")).string(), (dir / (name + ".png")).string(), kSize,
                      kSize, {.timeout_seconds = 300, .threads = 1})
        .image;
  };
  const Image functions = render(export_pov_scene(s, "surface", o), "functions");
  o.sampled_resolution = 128;
  o.df3_file = "cloud.df3";
  DensityGrid grid;
  const std::string sampled_text = export_pov_scene(s, "surface", o, &grid);
  write_df3(grid, (dir / "cloud.df3").string());
  const auto rms = [&](const Image& a) {
    double e = 0;
    for (int j = 0; j < kSize; ++j)
      for (int i = 0; i < kSize; ++i)
        for (int k = 0; k < 3; ++k) e += std::pow(a.at(i, j)[k] - functions.at(i, j)[k], 2);
    return std::sqrt(e / (3.0 * kSize * kSize));
  };
  const double sampled = rms(render(sampled_text, "sampled"));
  // A placement error of two samples (0.05, a sixth of the cloud's ramp) must fail the bar.
  std::string shifted = sampled_text;
  const std::string call = "F_sampled_density(x, y, z)";
  ASSERT_NE(shifted.find(call), std::string::npos);
  shifted.replace(shifted.find(call), call.size(),
                  "F_sampled_density(x + " + std::to_string(2 * grid.spacing) + ", y, z)");
  const double misplaced = rms(render(shifted, "shifted"));
  std::printf("sampled media against functions: RMS %.4f; misplaced by two samples %.4f\n", sampled,
              misplaced);
  // Measured 0.0050 (128 samples over 3.2 units against the noise's finest octave, 1/24) and
  // 0.053 misplaced (2026-12-17): the bar at twice the first.
  EXPECT_LT(sampled, 0.01);
  EXPECT_GT(misplaced, 0.01);
  fs::remove_all(dir);
}

TEST(PovRunner, MissingPovRayIsAClearError) {
  const fs::path dir = temp_dir("missing");
  std::ofstream(dir / "a.pov") << "camera { location <0,0,-1> look_at 0 }\n";
  try {
    run_povray((dir / "a.pov").string(), (dir / "a.png").string(), 1, 1,
               {.timeout_seconds = 10, .executable = "povray-that-does-not-exist"});
    FAIL();
  } catch (const PovError& e) {
    EXPECT_NE(std::string(e.what()).find("not installed"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "bad.pov") << "camera { locatoin <0,0,-1> }\n";
  try {
    run_povray((dir / "bad.pov").string(), (dir / "bad.png").string(), 1, 1,
               {.timeout_seconds = 30});
    FAIL();
  } catch (const PovError& e) {
    EXPECT_NE(std::string(e.what()).find("POV-Ray failed"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(PovRunner, ParsesWrappedStatistics) {
  const PovStats s = parse_pov_stats(
      "Function VM calls:           12345\nIsosurface roots:     77\n"
      "Trace Time:       0 hours  0 minutes  1 seconds (1.234 seconds)\n"
      "              using 2 thread(s) with 2.400 CPU-seconds total\n"
      "Warning: The maximum gradient found was 3.500, but max_gradient of\nthe isosurface "
      "was set to 2.000. The isosurface may contain holes!\n");
  EXPECT_EQ(s.function_vm_calls, 12345);
  EXPECT_EQ(s.isosurface_roots, 77);
  EXPECT_DOUBLE_EQ(s.trace_seconds, 1.234);
  EXPECT_EQ(s.threads, 2);
  EXPECT_DOUBLE_EQ(s.cpu_seconds, 2.4);
  EXPECT_TRUE(s.holes_warning);
  EXPECT_DOUBLE_EQ(s.found_gradient, 3.5);
  EXPECT_DOUBLE_EQ(s.set_gradient, 2.0);
}

}  // namespace
}  // namespace asperity

#include "asperity/fractal/fields.h"

namespace asperity {
namespace {

// A sampled export: POV-Ray renders the df3 density; coverage follows the field up to the
// sampling (features smaller than the grid spacing are lost, so the fields are chosen smooth
// at that scale).
double sampled_agreement(const Scene& s, const Field& f, int resolution, int size) {
  Scene scene = s;
  scene.fields["tested"] = f;
  scene.field_order.push_back("tested");
  PovExportOptions o;
  o.width = o.height = size;
  o.mode = Mode::Depth;
  o.sampled_resolution = resolution;
  o.df3_file = "grid.df3";
  DensityGrid grid;
  const fs::path dir = temp_dir("sampled");
  std::ofstream(dir / "scene.pov") << export_pov_scene(scene, "tested", o, &grid);
  write_df3(grid, (dir / "grid.df3").string());
  // The file is what was sampled: sizes and values round-trip, the border is outside.
  const DensityGrid back = read_df3((dir / "grid.df3").string());
  EXPECT_EQ(back.nx, grid.nx);
  EXPECT_EQ(back.values, grid.values);
  EXPECT_EQ(fs::file_size(dir / "grid.df3"), 6 + 2 * grid.values.size());
  EXPECT_EQ(back.values.front(), 0);
  const PovRun pov = run_povray((dir / "scene.pov").string(), (dir / "scene.png").string(), size,
                                size, {.timeout_seconds = 300});
  RenderOptions ro = render_options(scene, f);
  ro.width = ro.height = size;
  const RenderResult ours = render(f, scene.view(), ro);
  long differ = 0;
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i)
      differ += (pov.image.at(i, j)[3] > 0.5f) != (ours.image.at(i, j)[9] == 1);
  fs::remove_all(dir);
  const double agreement = 1 - double(differ) / (size * size);
  std::printf(
      "sampled export at %d samples: coverage agrees on %.4f of %dx%d px (%ld of %zu samples "
      "evaluated)\n",
      resolution, agreement, size, size, grid.evaluated, grid.values.size());
  return agreement;
}

TEST(PovSampled, HypertextureRendersFromItsDensityFile) {
  const Scene s = load_scene(test::source_path("scenes/hypertexture-sphere.toml"));
  // 128 samples over 3.2 units: 0.025 apart, against noise features of about 1/24: about
  // 1 % of the silhouette's pixels flip.
  EXPECT_GE(sampled_agreement(s, *s.surface, 128, 96), 0.98);
}

TEST(PovSampled, FractalsExportSampled) {
  const Scene s = load_scene(test::source_path("scenes/sierpinski-tetrahedron.toml"));
  const Field fat =
      distance_field(s.systems.at("tetrahedron"), 0.01) - 0.03;  // thicker than a sample
  EXPECT_GE(sampled_agreement(s, fat, 96, 96), 0.98);
}

}  // namespace
}  // namespace asperity

namespace asperity {
namespace {

// Escape time exported as chains of level functions: within 1e-12 of the C++ search (the
// same operations, but not every step in the same order).
TEST(PovFractals, EscapeTimeChainsMatchTheSearch) {
  struct Case {
    std::string scene, system;
    int depth;
    bool continuous;
  };
  for (const Case& c :
       {Case{"figure4-leaf-stem", "leaf", 8, true}, Case{"figure4-leaf-stem", "leaf", 8, false},
        Case{"figure2-gasket", "gasket", 6, true}, Case{"rifs-two-components", "pair", 7, true}}) {
    const Scene s = load_scene(test::source_path("scenes/" + c.scene + ".toml"));
    const Field f = escape_field(s.systems.at(c.system), c.depth, c.continuous);
    PovFunctionWriter w;
    w.name(f, "F_escape");
    w.count(f);
    w.declare(f);
    PointEvaluator ev(compile(f));
    test::Random rng(32);
    const Ball& b = s.systems.at(c.system)->bound();
    std::ostringstream pov;
    pov << "#version 3.7;\n" << w.text() << "#fopen Out \"values.txt\" write\n#declare Bad = 0;\n";
    int nonzero = 0;
    for (int i = 0; i < 1000; ++i) {
      const Vec3 p =
          b.center +
          Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.2, 0.2)} * b.radius;
      const double v = ev.value(p);
      nonzero += v > 0;
      pov << "#declare V = F_escape(" << pov_number(p.x) << ", " << pov_number(p.y) << ", "
          << pov_number(p.z) << ");\n"
          << "#if (abs(V - " << pov_number(v)
          << ") > 1e-12) #declare Bad = Bad + 1; #write (Out, \"" << i
          << " \", str(V, 0, 16), \" want " << v << "\\n\") #end\n";
    }
    pov << "#write (Out, \"mismatches \", str(Bad, 0, 0), \"\\n\")\n#fclose Out\ncamera { location "
           "<0, 0, -1> look_at <0, 0, 0> }\n";
    const fs::path dir = temp_dir("escape");
    std::ofstream(dir / "values.pov") << pov.str();
    run_povray((dir / "values.pov").string(), (dir / "values.png").string(), 1, 1,
               {.timeout_seconds = 300});
    std::ifstream in(dir / "values.txt");
    std::stringstream got;
    got << in.rdbuf();
    EXPECT_NE(got.str().find("mismatches 0\n"), std::string::npos) << c.system << ":\n"
                                                                   << got.str().substr(0, 2000);
    EXPECT_GT(nonzero, 300) << "the points should mostly lie in the bounding ball";
    fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace asperity
