// asperity's volume renderer against closed forms (a constant slab lit from the front, an
// emitting slab), the exactness of its empty-space skipping, its convergence with the step,
// and its light.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "asperity/eval/evaluator.h"
#include "asperity/field/shapes.h"
#include "asperity/noise/fbm.h"
#include "asperity/render/volume.h"
#include "asperity/scene/scene.h"

namespace asperity {
namespace {

enum Channel { R, G, B, A, NX, NY, NZ, Z, EVALS, STATUS };

constexpr double kDepth = 0.5;  // the slab's thickness along z

// A slab [-1, 1]² × [-d/2, d/2] filling the bounds, seen head-on by an orthographic camera on
// +z, lit by a directional light that travels along −z (from behind the camera).
View slab_view() {
  View v;
  v.camera.eye = {0, 0, 5}, v.camera.look_at = {0, 0, 0};
  v.camera.orthographic = true, v.camera.ortho_width = 1.5;
  v.light.direction = {0, 0, -1}, v.light.intensity = 1, v.light.ambient = 0.1;
  v.bounds = {{-1, -1, -kDepth / 2}, {1, 1, kDepth / 2}};
  return v;
}

Medium constant_medium(double density, double scale, Vec3 colour) {
  Medium m;
  m.density = Field(density);
  m.scale = scale;
  m.color = colour;
  return m;
}

TEST(VolumeRender, ConstantSlabMatchesTheClosedFormOfItsSteps) {
  const double sigma = 4, step = kDepth / 10, x = sigma * step;
  const Vec3 c{0.8, 0.5, 0.2};
  const View view = slab_view();
  VolumeRenderOptions o;
  o.width = o.height = 8, o.step = step;
  const RenderResult r = render_volume(constant_medium(1, sigma, c), view, o);
  // Light from the front: a sample at depth t sees the light through t of the medium. The
  // steps take the light's transmittance at their midpoints, which sums to
  //   c·I·e^(−x/2)·(1 − e^(−2σd)) / (1 + e^(−x)),  x = σ·step,
  // against the exact c·I·(1 − e^(−2σd))/2: low by the factor sech(x/2) ≈ 1 − x²/8, the
  // midpoint rule's error. The ambient term, constant along the ray, is exact.
  const double light_steps =
      std::exp(-x / 2) * (1 - std::exp(-2 * sigma * kDepth)) / (1 + std::exp(-x));
  const double light_exact = (1 - std::exp(-2 * sigma * kDepth)) / 2;
  const double ambient = 0.1 * (1 - std::exp(-sigma * kDepth));
  const double alpha = 1 - std::exp(-sigma * kDepth);
  EXPECT_NEAR(light_steps / light_exact, 1 / std::cosh(x / 2), 1e-12);  // the algebra above
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const float* px = r.image.at(i, j);
      for (int k = 0; k < 3; ++k)
        // float accumulation of 10 steps: a few ulps
        EXPECT_NEAR(px[R + k], c[k] * (light_steps + ambient), 1e-6) << i << "," << j;
      EXPECT_NEAR(px[A], alpha, 1e-6);
      EXPECT_EQ(px[STATUS], 1);
    }
  // And what that error is: under x²/8 of the exact light, and not zero.
  const double error = c.x * (light_exact - light_steps);
  EXPECT_GT(error, 0);
  EXPECT_LE(error, c.x * light_exact * x * x / 8);
}

TEST(VolumeRender, EmittingSlabIsExactAndAbsorptionColourTintsIt) {
  // No scattering (black colour): σ_a = scale·(1 − √a) per channel; the emission ε is constant,
  // so every step is exact: L = ε·(1 − e^(−σ_a·d))/σ_a.
  Medium m = constant_medium(1, 3, {0, 0, 0});
  m.emission = 2, m.emission_color = {1, 0.5, 0.25};
  m.absorption_color = {0, 0.25, 1};  // √a = 0, 0.5, 1: σ_a = 3, 1.5, 0
  View view = slab_view();
  view.light.ambient = 0;
  VolumeRenderOptions o;
  o.width = o.height = 4, o.step = kDepth / 7;
  const RenderResult r = render_volume(m, view, o);
  const double sigma[3] = {3, 1.5, 0};
  for (int k = 0; k < 3; ++k) {
    const double e = 2 * m.emission_color[k];
    const double expected =
        sigma[k] > 0 ? e * (1 - std::exp(-sigma[k] * kDepth)) / sigma[k] : e * kDepth;
    EXPECT_NEAR(r.image.at(1, 2)[R + k], expected, 2e-6 * (1 + expected)) << "channel " << k;
  }
  const double alpha = 1 - (std::exp(-3 * kDepth) + std::exp(-1.5 * kDepth) + 1) / 3;
  EXPECT_NEAR(r.image.at(1, 2)[A], alpha, 1e-6);
}

// A small hypertexture: a soft shell of a rough sphere of radius 0.6 in much larger bounds.
Medium rough_ball() {
  Medium m;
  const Field surface =
      sphere(0.6) +
      fbm(FbmParams{
          .octaves = 3, .H = 0.5, .lacunarity = 2, .frequency = 4, .amplitude = 0.08, .seed = 0});
  m.density = -surface * Field(1 / 0.05);
  m.scale = 60;
  m.color = {0.9, 0.7, 0.5};
  return m;
}

View rough_ball_view() {
  View v;
  v.camera.eye = {0, 0.5, 3}, v.camera.look_at = {0, 0, 0}, v.camera.fov_degrees = 40;
  v.light.direction = {1, -0.3, -0.2};  // travels +x: lit from −x, the image's left
  v.light.ambient = 0.05;
  v.bounds = {{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}};
  return v;
}

TEST(VolumeRender, SkippingEmptySpaceChangesNoPixel) {
  // The rough ball, and a smooth one whose tight intervals leave a band of occupied cells
  // about one cell wide (there a lookup one cell off would drop the shell's edge).
  Medium smooth = rough_ball();
  smooth.density = -sphere(0.6) * Field(1 / 0.05);
  for (const Medium& m : {rough_ball(), smooth}) {
    VolumeRenderOptions o;
    o.width = o.height = 40, o.step = 0.02;
    const RenderResult skipped = render_volume(m, rough_ball_view(), o);
    o.occupancy_divisions = 1;  // one cell: every step inside the bounds is evaluated
    const RenderResult all = render_volume(m, rough_ball_view(), o);
    long differ = 0;
    for (int j = 0; j < o.height; ++j)
      for (int i = 0; i < o.width; ++i)
        for (int k = R; k <= Z; ++k) differ += skipped.image.at(i, j)[k] != all.image.at(i, j)[k];
    EXPECT_EQ(differ, 0);  // a skipped cell's density is proved 0: bit for bit the same image
    EXPECT_GT(skipped.stats.hits, 200);
    EXPECT_LT(skipped.stats.evaluations, all.stats.evaluations / 2)
        << "the occupancy grid should skip most of the bounds";
  }
}

TEST(VolumeRender, ConvergesAsTheStepShrinksAndIsDeterministic) {
  VolumeRenderOptions o;
  o.width = o.height = 32;
  o.step = 0.0025;
  const RenderResult reference = render_volume(rough_ball(), rough_ball_view(), o);
  double previous = INFINITY;
  for (double step : {0.04, 0.02, 0.01}) {
    o.step = step;
    const RenderResult r = render_volume(rough_ball(), rough_ball_view(), o);
    double error = 0;
    for (int j = 0; j < o.height; ++j)
      for (int i = 0; i < o.width; ++i)
        for (int k = R; k <= A; ++k)
          error += std::abs(r.image.at(i, j)[k] - reference.image.at(i, j)[k]);
    error /= 4.0 * o.width * o.height;
    // The midpoint rule's error falls as step²; a halving must at least halve it.
    EXPECT_LT(error, previous / 2) << "step " << step;
    previous = error;
  }
  EXPECT_LT(previous, 2e-3);  // at step 0.01, a fifth of the shell's ramp
  o.step = 0.0025;
  const RenderResult again = render_volume(rough_ball(), rough_ball_view(), o);
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i)
      for (int k = R; k <= Z; ++k) ASSERT_EQ(again.image.at(i, j)[k], reference.image.at(i, j)[k]);
}

TEST(VolumeRender, TheLitSideIsBrighterThanTheShadowedSide) {
  VolumeRenderOptions o;
  o.width = o.height = 48, o.step = 0.01;
  const RenderResult r = render_volume(rough_ball(), rough_ball_view(), o);
  double left = 0, right = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) (i < o.width / 2 ? left : right) += r.image.at(i, j)[G];
  // Lit from the left with an ambient of 0.05: the right half has mostly ambient light.
  EXPECT_GT(left, 2 * right);
  // Without shadow rays through the medium both halves would see the light alike; with the
  // light turned off only the ambient (symmetric) part stays.
  View dark = rough_ball_view();
  dark.light.intensity = 0;
  const RenderResult d = render_volume(rough_ball(), dark, o);
  double dl = 0, dr = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) (i < o.width / 2 ? dl : dr) += d.image.at(i, j)[G];
  EXPECT_NEAR(dl / dr, 1, 0.1);
}

// A directional light's transmittance from the light's depth grid against a shadow ray from
// every sample: the same image to within the grid's interpolation, for far fewer evaluations;
// in a dense medium the renderer keeps its shadow rays.
TEST(VolumeRender, LightGridAgreesWithShadowRays) {
  VolumeRenderOptions o;
  o.width = o.height = 32, o.step = 0.01;  // the grid's spacing 0.02
  const auto light_error = [&](const Medium& m, double spacing) {
    o.light_grid = false, o.light_spacing = 0;
    const RenderResult rays = render_volume(m, rough_ball_view(), o);
    o.light_grid = true, o.light_spacing = spacing;
    const RenderResult grid = render_volume(m, rough_ball_view(), o);
    double e = 0, v = 0;
    for (int j = 0; j < o.height; ++j)
      for (int i = 0; i < o.width; ++i) {
        for (int k = R; k <= B; ++k)
          e += std::abs(grid.image.at(i, j)[k] - rays.image.at(i, j)[k]),
              v += rays.image.at(i, j)[k];
        EXPECT_EQ(grid.image.at(i, j)[A], rays.image.at(i, j)[A]);  // alpha has no light in it
      }
    std::printf(
        "light grid at spacing %g, scale %g: %.2e of the light, %ld evaluations against %ld\n",
        spacing, m.scale, e / v, grid.stats.evaluations, rays.stats.evaluations);
    return std::pair{e / v, double(grid.stats.evaluations) / double(rays.stats.evaluations)};
  };
  Medium thin = rough_ball();
  thin.scale = 6;  // a grid cell's optical depth up to 0.12: the grid is used
  const auto [error, cost] = light_error(thin, 0);
  // 0.44 % of the light measured (2026-12-17); at twice the spacing, 1.5 %.
  EXPECT_LT(error, 0.006);
  EXPECT_LT(cost, 1.0 / 3);
  EXPECT_GT(light_error(thin, 0.04).first, 0.006);
  // The dense shell (optical depth 1.2 a cell): shadow rays, the same image bit for bit.
  EXPECT_EQ(light_error(rough_ball(), 0).first, 0);
}

TEST(VolumeRender, RefusesImpossibleOptions) {
  VolumeRenderOptions o;
  o.step = 0;
  EXPECT_THROW(render_volume(rough_ball(), rough_ball_view(), o), std::invalid_argument);
  o.step = 1e-9;
  EXPECT_THROW(render_volume(rough_ball(), rough_ball_view(), o), std::invalid_argument);
}

TEST(SceneVolume, DefaultsAreASoftShellOfTheSurfaceScaledToTheBounds) {
  const Scene s = parse_scene(R"toml(
[fields]
surface = "sphere(radius = 1)"
[material]
color = [0.5, 0.6, 0.7]
[bounds]
min = [-2, -2, -2]
max = [2, 2, 2]
)toml",
                              "shell.toml");
  const Medium m = scene_medium(s);
  const double shell = 4.0 / 64;
  EXPECT_DOUBLE_EQ(m.scale, 8 / shell);
  EXPECT_EQ(m.color.x, 0.5);
  EXPECT_EQ(m.color.z, 0.7);
  EXPECT_DOUBLE_EQ(volume_step(s), shell / 8);
  PointEvaluator ev(compile(m.clamped_density()));
  EXPECT_EQ(ev.value({0, 0, 0}), 1);                         // deep inside: 1
  EXPECT_EQ(ev.value({2, 0, 0}), 0);                         // outside: 0
  EXPECT_NEAR(ev.value({1 - shell / 2, 0, 0}), 0.5, 1e-12);  // half way through the ramp
  const Scene t = parse_scene(R"toml(
[fields]
surface = "sphere(radius = 1)"
[volume]
density = "clamp(0.5 - surface, 0, 0.25)"
scale = 7
color = [1, 0, 0]
step = 0.125
)toml",
                              "density.toml");
  const Medium n = scene_medium(t);
  EXPECT_EQ(n.scale, 7);
  EXPECT_EQ(n.color.x, 1);
  EXPECT_EQ(n.color.y, 0);
  EXPECT_EQ(volume_step(t), 0.125);
  EXPECT_EQ(PointEvaluator(compile(n.clamped_density())).value({0, 0, 0}), 0.25);
}

// The POV-Ray export's media container: the support must hold all the medium and, on a
// ball, fit it to within the octree's cell and the intervals' slack.
TEST(VolumeSupport, HoldsTheMediumAndFitsABall) {
  const double radius = 0.5, cell = 1.0 / 128;
  Medium ball;
  ball.density = (Field(radius) - length(Field::x() - 0.25, Field::y(), Field::z())) * 4;
  const Box bounds{{-1, -1, -1}, {1, 1, 1}};
  const std::optional<Box> s = medium_support(ball, bounds, cell);
  ASSERT_TRUE(s.has_value());
  const Vec3 centre{0.25, 0, 0};
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(s->lo[a], centre[a] - radius);
    EXPECT_GE(s->hi[a], centre[a] + radius);
    // A cell that the surface misses by more than its diagonal has a negative interval (the
    // length's interval over a cell is exact to within its width): two cells of slack.
    EXPECT_GE(s->lo[a], centre[a] - radius - 2 * cell);
    EXPECT_LE(s->hi[a], centre[a] + radius + 2 * cell);
  }
  // A medium that reaches the bounds is clipped to them.
  Medium everywhere = constant_medium(1, 1, {1, 1, 1});
  const std::optional<Box> all = medium_support(everywhere, bounds, 0.25);
  ASSERT_TRUE(all.has_value());
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(all->lo[a], -1);
    EXPECT_EQ(all->hi[a], 1);
  }
  EXPECT_FALSE(medium_support(constant_medium(0, 1, {1, 1, 1}), bounds, 0.25).has_value());
  EXPECT_THROW(medium_support(ball, bounds, 0), std::invalid_argument);
}

}  // namespace
}  // namespace asperity
