// asperity's tracers against exact answers: the camera's primary rays, analytic
// intersections of transformed shapes, and the fine fixed-step march on the rough scenes.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "asperity/eval/float_error.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/field/shapes.h"
#include "asperity/noise/fbm.h"
#include "asperity/render/renderer.h"
#include "asperity/scene/scene.h"
#include "asperity/scene/vm_import.h"
#include "support.h"

namespace asperity {
namespace {

enum Channel { R, G, B, A, NX, NY, NZ, Z, EVALS, STATUS };

Scene scene_with(const Field& f, Camera cam, Box bounds) {
  Scene s;
  s.fields["surface"] = f;
  s.field_order = {"surface"};
  s.surface = f;
  s.camera = cam;
  s.bounds = bounds;
  return s;
}

// The unit sphere seen by the default camera, rendered at size² with adjusted options.
RenderResult render_unit_sphere(int size, const std::function<void(RenderOptions&)>& adjust = {}) {
  const Scene s = scene_with(sphere(1.0), Camera{}, {{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}});
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = size;
  if (adjust) adjust(o);
  return render(*s.surface, s.view(), o);
}

TEST(Camera, PixelRayHitsATinySphereAtExactlyThatPixel) {
  Camera cam;
  cam.eye = {0.3, 0.7, 4.2};
  cam.look_at = {-0.1, 0.2, 0};
  cam.fov_degrees = 50;
  const int w = 64, h = 48;
  const PinholeCamera pc(cam, w, h);
  for (auto [i, j] : {std::pair{5, 7}, std::pair{40, 30}, std::pair{63, 0}, std::pair{0, 47}}) {
    // A sphere far smaller than a pixel's footprint, centred on the pixel's ray.
    const Vec3 c = pc.pixel_ray(i, j).at(4.0);
    const Scene s =
        scene_with(sphere(0.004, c), cam, {c - Vec3{0.01, 0.01, 0.01}, c + Vec3{0.01, 0.01, 0.01}});
    RenderOptions o = render_options(s, *s.surface);
    o.width = w, o.height = h;
    const RenderResult r = render(*s.surface, s.view(), o);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        EXPECT_EQ(r.image.at(x, y)[STATUS], (x == i && y == j) ? 1.0f : 0.0f)
            << "pixel " << x << "," << y;
  }
}

TEST(Camera, RightHandedImageIsNotMirrored) {
  // Looking down −z with y up, +x must be on the right of the image.
  Camera cam;
  cam.eye = {0, 0, 5};
  cam.look_at = {0, 0, 0};
  const PinholeCamera pc(cam, 100, 100);
  EXPECT_GT(pc.pixel_ray(90, 50).dir.x, 0);
  EXPECT_GT(pc.pixel_ray(50, 10).dir.y, 0);
}

// ---- analytic intersections ---------------------------------------------------------------

// Exact first hits in a shape's own frame; the renders place the shapes by a transform
// (rotation and translation), so the test inverts it to get there.
struct Placed {
  Mat3 rot;
  Vec3 offset;
  Ray to_local(const Ray& r) const {
    const Mat3 inv = transpose(rot);
    return {inv * (r.origin - offset), inv * r.dir};
  }
  Vec3 normal_to_world(Vec3 n) const { return rot * n; }
};

struct Exact {
  bool hit = false;
  double t = 0;
  Vec3 normal;
  double chord = INFINITY;  // how far the ray stays inside after t (∞: not computed)
};

Exact sphere_hit(const Ray& r, double radius) {
  const double b = dot(r.origin, r.dir), c = dot(r.origin, r.origin) - radius * radius;
  const double disc = b * b - c;
  if (disc < 0) return {};
  const double t = -b - std::sqrt(disc);
  if (t < 0) return {};
  return {true, t, normalize(r.at(t)), 2 * std::sqrt(disc)};
}

Exact box_hit(const Ray& r, Vec3 half) {
  double enter = 0, exit = INFINITY;
  int axis = 0;
  for (int a = 0; a < 3; ++a) {
    double t0 = (-half[a] - r.origin[a]) / r.dir[a], t1 = (half[a] - r.origin[a]) / r.dir[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > enter) enter = t0, axis = a;
    exit = std::min(exit, t1);
  }
  if (enter > exit) return {};
  Vec3 n;
  n[axis] = r.dir[axis] > 0 ? -1 : 1;
  return {true, enter, n, exit - enter};
}

Exact plane_hit(const Ray& r, Vec3 n, double offset) {
  const double denom = dot(n, r.dir);
  if (denom == 0) return {};
  const double t = (offset - dot(n, r.origin)) / denom;
  if (t < 0) return {};
  return {true, t, n};
}

// The torus (around y) as the quartic q(t) = (|p|² + R² − r²)² − 4R²(x² + z²), in long
// double and independent of the SDF code: over the ray's span inside the bounding sphere of
// radius R + r, a grid of q finds sign changes (then bisection) and local minima, which a
// ternary search probes for a dip below zero (grazing rays whose crossings the grid skips).
Exact torus_hit(const Ray& r, double R, double rr) {
  using LD = long double;
  const auto q = [&](LD t) {
    const LD x = r.origin.x + t * r.dir.x, y = r.origin.y + t * r.dir.y,
             z = r.origin.z + t * r.dir.z;
    const LD s = x * x + y * y + z * z + R * R - rr * rr;
    return s * s - 4 * R * R * (x * x + z * z);
  };
  const Exact sphere = sphere_hit(r, R + rr);
  if (!sphere.hit) return {};
  const LD t0 = sphere.t, t1 = -dot(r.origin, r.dir) + (-dot(r.origin, r.dir) - sphere.t) + 1e-9;
  const auto finish = [&](LD lo, LD hi) {  // q(lo) > 0 ≥ q(hi)
    for (int k = 0; k < 100; ++k) {
      const LD mid = 0.5L * (lo + hi);
      (q(mid) > 0 ? lo : hi) = mid;
    }
    const Vec3 p = r.at(double(hi));
    const double rho = std::hypot(p.x, p.z);
    return Exact{true, double(hi), normalize(p - Vec3{p.x / rho * R, 0, p.z / rho * R})};
  };
  const int n = 400;
  const LD h = (t1 - t0) / n;
  LD before = q(t0 - h), prev = q(t0);
  for (int k = 1; k <= n; ++k) {
    const LD t = t0 + k * h, cur = q(t);
    if (prev > 0 && cur <= 0) return finish(t - h, t);
    if (prev < before && prev <= cur) {  // a local minimum near t − h
      LD lo = t - 2 * h, hi = t;
      for (int it = 0; it < 200; ++it) {
        const LD m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
        (q(m1) < q(m2) ? hi : lo) = (q(m1) < q(m2) ? m2 : m1);
      }
      if (q(lo) <= 0) return finish(t - 2 * h, lo);
    }
    before = prev, prev = cur;
  }
  return {};
}

struct AnalyticCase {
  std::string name;
  Field field;
  Placed place;
  std::function<Exact(const Ray&)> exact;  // in the local frame
};

class AnalyticTest : public ::testing::TestWithParam<AnalyticCase> {};

TEST_P(AnalyticTest, HitsAndNormalsMatchTheExactIntersection) {
  const AnalyticCase& c = GetParam();
  Camera cam;
  cam.eye = {0.4, 0.9, 4.5};
  cam.look_at = {0, 0, 0};
  cam.fov_degrees = 40;
  const Scene s = scene_with(c.field, cam, {{-2, -2, -2}, {2, 2, 2}});
  // Sphere tracing (with packets, the default) and segment tracing (per ray, local bounds).
  for (const TracerKind kind : {TracerKind::Sphere, TracerKind::Segment}) {
    RenderOptions o = render_options(s, *s.surface);
    o.width = o.height = 512;
    o.tracer.kind = kind;
    const RenderResult res = render(*s.surface, s.view(), o);
    const PinholeCamera pc(cam, o.width, o.height);
    long covered = 0, coverage_mismatch = 0, slivers = 0;
    double worst_t = 0, worst_angle = 0;
    for (int j = 0; j < o.height; ++j)
      for (int i = 0; i < o.width; ++i) {
        const Ray world = pc.pixel_ray(i, j);
        const Span span = clip(world, s.bounds);
        const Ray local = c.place.to_local(world);
        Exact e = c.exact(local);
        if (e.hit && (span.empty() || e.t < span.enter || e.t > span.exit)) e.hit = false;
        const float* px = res.image.at(i, j);
        ASSERT_NE(px[STATUS], 2.0f) << c.name << ": step cap at " << i << "," << j;
        if (e.hit != (px[STATUS] == 1)) {
          // A ray inside the solid for less than 2·hit_tolerance may be taken either way: the
          // tracer's crossing probe looks 2·tolerance ahead (tracer.h).
          if (e.hit && e.chord < 2 * o.tracer.hit_tolerance)
            ++slivers;
          else
            ++coverage_mismatch;
          continue;
        }
        if (!e.hit) continue;
        ++covered;
        worst_t = std::max(worst_t, std::abs(double(px[Z]) - e.t));
        const Vec3 n = c.place.normal_to_world(e.normal);
        const Vec3 got{px[NX], px[NY], px[NZ]};
        worst_angle =
            std::max(worst_angle, std::acos(std::clamp(dot(n, got) / length(got), -1.0, 1.0)) *
                                      180 / std::numbers::pi);
      }
    const std::string what = c.name + ", " + tracer_name(kind) + " tracer";
    EXPECT_EQ(coverage_mismatch, 0) << what;
    EXPECT_LE(slivers, 4) << what;  // edge-grazing rays: a handful of the 262144 at most
    EXPECT_GT(covered, 1000) << what;
    // The stored images' precision, which the tracers reach (measured 2.39e-7 and 3.0e-6°):
    // Z is a float, within half an ulp (2^-24·8 = 4.8e-7) at the hits' t < 8; N.X N.Y N.Z are
    // floats, each within 2^-24 relative, ≈ 1e-7 rad ≈ 6e-6° on the angle.
    EXPECT_LE(worst_t, 4.8e-7) << what;
    EXPECT_LE(worst_angle, 1e-5) << what;
    std::printf(
        "%-8s %-7s covered %ld px (%ld sliver px either way), worst |t - exact| %.2e, worst normal "
        "%.2e deg, "
        "%.1f evaluations/pixel\n",
        c.name.c_str(), tracer_name(kind), covered, slivers, worst_t, worst_angle,
        res.stats.evaluations_per_pixel(o.width * o.height));
  }
}

std::vector<AnalyticCase> analytic_cases() {
  const Mat3 rot = rotation({1, 2, 0.5}, 0.6);
  const Vec3 off{0.15, -0.1, 0.2};
  const Placed placed{rot, off};
  return {
      {"sphere",
       translate(sphere(1.0), off),
       {Mat3{}, off},
       [](const Ray& r) { return sphere_hit(r, 1.0); }},
      {"box", transform(box({1.2, 0.8, 1.0}), rot, off), placed,
       [](const Ray& r) {
         return box_hit(r, {0.6, 0.4, 0.5});
       }},
      {"torus", transform(torus(0.8, 0.3), rot, off), placed,
       [](const Ray& r) { return torus_hit(r, 0.8, 0.3); }},
      {"plane",
       rotate(plane({0, 1, 0}, -0.3), {1, 0, 0.3}, 0.4),
       {rotation({1, 0, 0.3}, 0.4), {}},
       [](const Ray& r) {
         return plane_hit(r, {0, 1, 0}, -0.3);
       }},
  };
}

INSTANTIATE_TEST_SUITE_P(Shapes, AnalyticTest, ::testing::ValuesIn(analytic_cases()),
                         [](const auto& info) { return info.param.name; });

// ---- rough scenes: sphere tracing against the fine march -----------------------------------

class RoughSceneTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RoughSceneTest, NoStepCapAndCoverageAgreesWithFineMarch) {
  const Scene s = load_scene(test::source_path("scenes/" + GetParam() + ".toml"));
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 96;  // small: the 1e-4 march is the slow side
  const RenderResult sphere = render(*s.surface, s.view(), o);
  EXPECT_EQ(sphere.stats.step_cap_pixels, 0) << "default settings must not cap";
  RenderOptions m = o;
  m.tracer.kind = TracerKind::March;
  m.tracer.march_step = 1e-4;
  const RenderResult march = render(*s.surface, s.view(), m);
  long differ = 0, covered = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const bool a = sphere.image.at(i, j)[STATUS] == 1, b = march.image.at(i, j)[STATUS] == 1;
      differ += a != b;
      covered += a;
    }
  const double agree = 1 - double(differ) / (o.width * o.height);
  std::printf(
      "%s: coverage agreement %.5f (%ld of %d px differ, %ld covered); %.1f vs %.1f "
      "evaluations/pixel\n",
      GetParam().c_str(), agree, differ, o.width * o.height, covered,
      sphere.stats.evaluations_per_pixel(o.width * o.height),
      march.stats.evaluations_per_pixel(o.width * o.height));
  EXPECT_GE(agree, 0.999);  // the threshold
  EXPECT_GT(covered, 500);
}

TEST_P(RoughSceneTest, PacketsAgreeWithPerRayDoubleTracing) {
  // The packet marcher (float, SIMD) hands each ray to the double tracer where its step
  // falls below the hit tolerance, so the image should be the per-ray one: the same coverage
  // except where a grazing ray's skimming probes start from a slightly different point (a
  // handful of silhouette pixels at most), hit depths within the hit tolerance (1e-5 in
  // f/λ, so well under 1e-5 of a depth of about 3), and about the same number of evaluations.
  const Scene s = load_scene(test::source_path("scenes/" + GetParam() + ".toml"));
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 128;
  ASSERT_TRUE(o.tracer.packets);
  const RenderResult packets = render(*s.surface, s.view(), o);
  o.tracer.packets = false;
  const RenderResult per_ray = render(*s.surface, s.view(), o);
  long differ = 0, both = 0;
  double worst_depth = 0, worst_normal = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const float* a = packets.image.at(i, j);
      const float* b = per_ray.image.at(i, j);
      if ((a[STATUS] == 1) != (b[STATUS] == 1)) {
        ++differ;
        continue;
      }
      if (a[STATUS] != 1) continue;
      ++both;
      worst_depth = std::max(worst_depth, std::abs(double(a[Z]) - b[Z]) / b[Z]);
      const double c = a[NX] * b[NX] + a[NY] * b[NY] + a[NZ] * b[NZ];
      worst_normal = std::max(worst_normal, std::acos(std::min(1.0, c)) * 180 / M_PI);
    }
  const long pixels = o.width * o.height;
  std::printf(
      "%s: packets vs per ray: %ld of %ld px differ in coverage; depth rel. max %.2e, normal max "
      "%.3g deg; "
      "%.1f vs %.1f evaluations/pixel\n",
      GetParam().c_str(), differ, pixels, worst_depth, worst_normal,
      packets.stats.evaluations_per_pixel(pixels), per_ray.stats.evaluations_per_pixel(pixels));
  EXPECT_LE(differ, pixels / 2000);  // ≤ 0.05 %: 8 pixels of 16384
  EXPECT_GT(both, 1000);
  EXPECT_LT(worst_depth, 1e-5);
  EXPECT_NEAR(packets.stats.evaluations_per_pixel(pixels),
              per_ray.stats.evaluations_per_pixel(pixels),
              0.05 * per_ray.stats.evaluations_per_pixel(pixels));
}

// The packet marcher steps on (f_batch − E)/λ with E = float_error_bound over the bounds.
// Where float rounding matters most (8-octave fBm, top frequency 512, a thousand units from
// the origin, where float spaces its coordinates 6e-5 apart and x·frequency 0.03 apart), E
// must hold at every sampled point, the old fixed margin 4e-7·(1 + |x|) must be seen to fall
// short (so this test fails on it), and packets must give the per-ray double image.
TEST(PacketTracer, FloatMarginHoldsForHighFrequencyFbmFarFromTheOrigin) {
  FbmParams fp;
  fp.octaves = 8, fp.frequency = 4;
  const Field surface = translate(Field::y() - fbm(fp) * 0.1, {1000, 0, 0});
  const Box bounds{{999, -0.4, -1}, {1001, 0.4, 1}};
  const Tape ssa = compile_ssa(surface);
  const double bound = float_error_bound(ssa, bounds);
  PointEvaluator exact(compile(surface));
  BatchEvaluator batch(compile(surface));
  test::Random rng(21);
  constexpr int kPoints = 20000;
  std::vector<float> x(kPoints), y(kPoints), z(kPoints), out(kPoints);
  std::vector<Vec3> p(kPoints);
  for (int i = 0; i < kPoints; ++i) {
    p[i] = rng.in_box(bounds);
    x[i] = float(p[i].x), y[i] = float(p[i].y), z[i] = float(p[i].z);
  }
  batch.values(x.data(), y.data(), z.data(), out.data(), kPoints);
  double worst = 0, worst_over_old = 0;
  for (int i = 0; i < kPoints; ++i) {
    const double error = std::abs(double(out[i]) - exact.value(p[i]));
    worst = std::max(worst, error);
    worst_over_old = std::max(worst_over_old, error / (4e-7 * (1 + std::abs(p[i].x))));
  }
  std::printf("float error: largest %.3g, bound %.3g (%.1fx); %.1fx the old margin\n", worst, bound,
              bound / worst, worst_over_old);
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst_over_old, 1) << "the old fixed margin held here: the test lost its point";
  // A bound 100x too loose would still be safe but would stall the packets.
  EXPECT_LT(bound, 100 * worst);

  Camera cam;
  cam.eye = {1000, 0.9, 2.2}, cam.look_at = {1000, 0, 0}, cam.fov_degrees = 40;
  const Scene s = scene_with(surface, cam, bounds);
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 48;
  const RenderResult packets = render(*s.surface, s.view(), o);
  o.tracer.packets = false;
  const RenderResult per_ray = render(*s.surface, s.view(), o);
  long differ = 0, hits = 0;
  double worst_depth = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const float *a = packets.image.at(i, j), *b = per_ray.image.at(i, j);
      if (a[STATUS] != b[STATUS]) ++differ;
      if (a[STATUS] == 1 && b[STATUS] == 1)
        ++hits, worst_depth = std::max(worst_depth, std::abs(double(a[Z]) - b[Z]) / b[Z]);
    }
  EXPECT_GT(hits, 1000);  // the surface fills most of the view
  EXPECT_LE(differ, 2);   // a grazing ray's probes may fall differently (as on the rough scenes)
  EXPECT_LT(worst_depth, 1e-5);
}

TEST_P(RoughSceneTest, SegmentTracingAgreesWithSphereTracingInFewerEvaluations) {
  // Local bounds only lengthen steps where they are proved safe, and hits keep the same
  // tolerance and refinement: the same coverage but for a few silhouette pixels where a
  // grazing ray's probes fall differently, depths within the hit tolerance, and fewer
  // evaluations (slope evaluations counted as evaluations).
  const Scene s = load_scene(test::source_path("scenes/" + GetParam() + ".toml"));
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 128;
  o.tracer.packets = false;
  const RenderResult sphere = render(*s.surface, s.view(), o);
  o.tracer.kind = TracerKind::Segment;
  const RenderResult segment = render(*s.surface, s.view(), o);
  long differ = 0;
  double worst_depth = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const float* a = sphere.image.at(i, j);
      const float* b = segment.image.at(i, j);
      if ((a[STATUS] == 1) != (b[STATUS] == 1)) {
        ++differ;
        continue;
      }
      if (a[STATUS] == 1) worst_depth = std::max(worst_depth, std::abs(double(a[Z]) - b[Z]) / a[Z]);
    }
  const long pixels = o.width * o.height;
  const double e_sphere = sphere.stats.evaluations_per_pixel(pixels),
               e_segment = segment.stats.evaluations_per_pixel(pixels);
  std::printf(
      "%s: segment vs sphere tracing: %ld of %ld px differ in coverage, depth rel. max %.2e; "
      "%.1f vs %.1f evaluations/pixel (%.2fx)\n",
      GetParam().c_str(), differ, pixels, worst_depth, e_segment, e_sphere, e_sphere / e_segment);
  EXPECT_EQ(segment.stats.step_cap_pixels, 0);
  EXPECT_LE(differ, pixels / 2000);  // ≤ 0.05 %
  EXPECT_LT(worst_depth, 1e-5);
  EXPECT_LT(e_segment, e_sphere);
}

INSTANTIATE_TEST_SUITE_P(Bundled, RoughSceneTest,
                         ::testing::Values("hypertexture-sphere", "figure5-ramiform",
                                           "figure6-fir-branch"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

// A field with no global bound (a factor that is infinite on a plane inside the bounds)
// but finite local ones near its surface: the segment tracer draws it on those alone. The
// factor 1/(x − 1.3)² is positive, so the zero set is the unit sphere's.
TEST(SegmentTracer, TracesAFieldWithoutAGlobalBoundOnItsLocalBounds) {
  const Field x = Field::x();
  const Field f = sphere(1.0) / square(x - 1.3);
  const Scene s = scene_with(f, Camera{}, {{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}});
  RenderOptions o = render_options(s, *s.surface);
  ASSERT_FALSE(std::isfinite(o.tracer.lipschitz));
  o.width = o.height = 64;
  o.tracer.kind = TracerKind::Segment;
  const RenderResult traced = render(f, s.view(), o);
  const RenderResult reference = render_unit_sphere(64);
  long differ = 0;
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i)
      differ += (traced.image.at(i, j)[STATUS] == 1) != (reference.image.at(i, j)[STATUS] == 1);
  // The same silhouette but for a grazing pixel or two (of the ~140 around its edge).
  EXPECT_LE(differ, 2);
  EXPECT_EQ(traced.stats.step_cap_pixels, 0);
}

// A row of eight CSG models (a .vm file's ball and box), seen from the side: a min over
// many terms that region pruning cuts per tile.
Scene csg_row_scene() {
  const Field model = read_vm_file(test::source_path("tests/data/models/ball-and-box.vm"));
  Field row = model;
  for (int i = 1; i < 8; ++i)
    row = min(row, remap(model, Field::x() - 1.2 * i, Field::y(), Field::z() + 0.3 * i));
  Camera side;
  side.eye = {4.2, 1.5, 9}, side.look_at = {4.2, 0, 1};
  return scene_with(row, side, {{-1.2, -1, -2.6}, {9.8, 1, 1}});
}

// Tiles traced on their pruned tapes draw the very image the whole field does (the values
// along their rays are the same bits), on a fractal, a blend scene and a row of CSG models.
TEST(Render, TilePruningKeepsTheImageBitForBit) {
  std::vector<Scene> scenes{load_scene(test::source_path("scenes/menger-sponge.toml")),
                            load_scene(test::source_path("scenes/figure6-fir-branch.toml"))};
  scenes.push_back(csg_row_scene());
  for (const Scene& s : scenes)
    for (const TracerKind kind : {TracerKind::Sphere, TracerKind::Segment}) {
      RenderOptions o = render_options(s, *s.surface);
      o.width = o.height = 48;
      o.tracer.kind = kind;
      const RenderResult pruned = render(*s.surface, s.view(), o);
      o.prune_tiles = false;
      const RenderResult whole = render(*s.surface, s.view(), o);
      ASSERT_GT(whole.stats.hits, 100) << s.title;
      for (int j = 0; j < o.height; ++j)
        for (int i = 0; i < o.width; ++i)
          for (int c : {R, G, B, A, NX, NY, NZ, Z, STATUS})
            ASSERT_EQ(pruned.image.at(i, j)[c], whole.image.at(i, j)[c])
                << s.title << " " << tracer_name(kind) << " pixel " << i << ", " << j;
    }
}

// The march tracer over a tile's rays at once (TileMarcher: interval culling shared among
// them, samples only where it proves nothing) takes the samples the march of each ray from
// its entry takes but for those proved positive: the very image, at a fraction of the cost.
// On a field without a global bound (infinite on the plane x = 1.3, whose boxes the
// intervals cannot bound) and on a row of CSG models.
TEST(Render, TileMarchIsEachRaysMarchBitForBit) {
  const Field x = Field::x();
  std::vector<Scene> scenes{
      scene_with(sphere(1.0) / square(x - 1.3), Camera{}, {{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}})};
  scenes.push_back(csg_row_scene());
  for (const Scene& s : scenes) {
    RenderOptions o = render_options(s, *s.surface);
    o.width = o.height = 48;
    o.tracer.kind = TracerKind::March;
    o.tracer.march_step = 0.004;
    const RenderResult tiles = render(*s.surface, s.view(), o);
    o.prune_tiles = false;  // each ray marched on its own, on the whole field
    const RenderResult rays = render(*s.surface, s.view(), o);
    ASSERT_GT(rays.stats.hits, 100);
    for (int j = 0; j < o.height; ++j)
      for (int i = 0; i < o.width; ++i)
        for (int c : {R, G, B, A, NX, NY, NZ, Z, STATUS})
          ASSERT_EQ(tiles.image.at(i, j)[c], rays.image.at(i, j)[c]) << "pixel " << i << ", " << j;
    // What the tiles are for: measured 0.27 (the sphere) and 0.21 (the row) of the per-ray
    // march's evaluations (2026-12-22); a march that culled nothing would take about all.
    EXPECT_LT(tiles.stats.evaluations, rays.stats.evaluations / 2);
  }
}

// Sphere tracing needs a finite global bound: a scene that names no tracer marches a field
// without one (the bear head of Fidget's models renders as it is), and one that names a
// tracer keeps it (the renderer then says why it cannot).
TEST(RenderOptions, MarchesAFieldWithoutAGlobalBoundUnlessTheSceneNamesATracer) {
  const std::string unbounded =
      "[fields]\nsurface = \"(length(x, y, z) - 1) / (x - 1.3)^2\"\n"
      "[bounds]\nmin = [-1.5, -1.5, -1.5]\nmax = [1.5, 1.5, 1.5]\n";
  const Scene plain = parse_scene(unbounded, "unbounded.toml");
  EXPECT_EQ(render_options(plain, *plain.surface).tracer.kind, TracerKind::March);
  const Scene named = parse_scene(unbounded + "[render]\ntracer = \"sphere\"\n", "named.toml");
  EXPECT_EQ(render_options(named, *named.surface).tracer.kind, TracerKind::Sphere);
  const Scene bounded = parse_scene("[fields]\nsurface = \"length(x, y, z) - 1\"\n", "ball.toml");
  EXPECT_EQ(render_options(bounded, *bounded.surface).tracer.kind, TracerKind::Sphere);
}

TEST(PovTracer, AgreesWithSphereTracingOnASphereWithinItsAccuracy) {
  const RenderResult a = render_unit_sphere(64);
  const RenderResult b =
      render_unit_sphere(64, [](RenderOptions& o) { o.tracer.kind = TracerKind::Pov; });
  const double accuracy = TracerSettings{}.accuracy;
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i) {
      const float *pa = a.image.at(i, j), *pb = b.image.at(i, j);
      ASSERT_EQ(pa[STATUS], pb[STATUS]) << i << "," << j;
      if (pa[STATUS] != 1) continue;
      // POV-Ray's hits lie up to `accuracy` past the surface along the ray.
      EXPECT_GE(pb[Z], pa[Z] - 1e-6);
      EXPECT_LE(pb[Z], pa[Z] + accuracy + 1e-6);
    }
}

// Figure 3's step record: a ray past the unit sphere at offset 0.5 from its centre line. Each
// recorded step holds f at its point and the radius f/λ, the next step starts that far on,
// the radii shrink toward the hit, and the last point lies at the analytic hit 3 − √0.75.
TEST(SphereTracer, Figure3StepRecordFollowsTheUnboundingSpheres) {
  const Field f = sphere(1.0);
  TracerSettings ts;
  ts.lipschitz = 1;
  ts.packets = false;
  const Box bounds{{-2, -2, -4}, {2, 2, 2}};
  auto tracer = make_tracer(compile(f), ts, bounds);
  const Ray ray{{0.5, 0, -3}, {0, 0, 1}};
  std::vector<TraceStep> steps;
  const TraceResult hit = tracer->trace(ray, &steps);
  ASSERT_EQ(hit.status, HitStatus::Hit);
  const double t_hit = 3 - std::sqrt(0.75);
  EXPECT_NEAR(hit.t, t_hit, 1e-5);
  ASSERT_GE(steps.size(), 4u);
  PointEvaluator ev(compile(f));
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const TraceStep& st = steps[k];
    EXPECT_DOUBLE_EQ(st.f, ev.value(ray.at(st.t))) << k;
    EXPECT_DOUBLE_EQ(st.radius, st.f / ts.lipschitz) << k;
    EXPECT_LE(st.t, t_hit + 1e-12) << k << ": a step passed the surface";
    if (k + 1 < steps.size() && st.radius >= ts.hit_tolerance) {
      EXPECT_NEAR(steps[k + 1].t, st.t + st.radius, 1e-12) << k;
      EXPECT_LT(steps[k + 1].radius, st.radius) << k;
    }
  }
  EXPECT_EQ(steps.front().t, 0.0);  // the ray enters the bounds at its origin (z = −3 > −4)
  EXPECT_NEAR(steps.back().t, t_hit, 1e-5);
}

TEST(SphereTracer, OverRelaxationKeepsTheImageAndSavesSteps) {
  const Scene s = load_scene(test::source_path("scenes/hypertexture-sphere.toml"));
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 64;
  const RenderResult plain = render(*s.surface, s.view(), o);
  o.tracer.relaxation = 1.6;
  const RenderResult relaxed = render(*s.surface, s.view(), o);
  long differ = 0;
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i)
      differ += plain.image.at(i, j)[STATUS] != relaxed.image.at(i, j)[STATUS];
  EXPECT_LE(differ, 4);  // the safe fallback never oversteps; a few grazing pixels may flip
  EXPECT_LT(relaxed.stats.evaluations, plain.stats.evaluations);
}

TEST(SphereTracer, StepCapIsReportedNotDrawnAsAMiss) {
  const Scene s = load_scene(test::source_path("scenes/hypertexture-sphere.toml"));
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 32;
  o.tracer.max_steps = 3;  // far too few
  const RenderResult r = render(*s.surface, s.view(), o);
  EXPECT_GT(r.stats.step_cap_pixels, 0);
  long magenta = 0;
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i) {
      const float* px = r.image.at(i, j);
      if (px[STATUS] == 2) magenta += px[R] > 0.9f && px[G] < 0.1f && px[B] > 0.9f && px[A] == 1.0f;
    }
  EXPECT_EQ(magenta, r.stats.step_cap_pixels);
}

}  // namespace
}  // namespace asperity

namespace asperity {
namespace {

TEST(Camera, OrthographicRaysAreParallelAndSpanTheWidth) {
  Camera cam;
  cam.orthographic = true;
  cam.ortho_width = 4;
  cam.eye = {0, 0, 5};
  const Scene s = scene_with(sphere(1.0), cam, {{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}});
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 200;
  const RenderResult r = render(*s.surface, s.view(), o);
  // The unit sphere covers π·1² of the 4×4 view: π/16 of the pixels, up to its rim.
  long hits = 0;
  for (int j = 0; j < 200; ++j)
    for (int i = 0; i < 200; ++i) hits += r.image.at(i, j)[STATUS] == 1;
  EXPECT_NEAR(double(hits) / (200 * 200), std::numbers::pi / 16, 0.003);
  // A hit at image-plane point (x, y) lies at depth eye.z − sqrt(1 − x² − y²) along −z;
  // pixel (100, 100)'s centre is at (0.01, −0.01).
  const float* px = r.image.at(100, 100);
  const double x = 0.01, y = -0.01, zs = std::sqrt(1 - x * x - y * y);
  EXPECT_NEAR(px[Z], 5 - zs, 1e-6);
  EXPECT_NEAR(px[NX], x, 1e-6);
  EXPECT_NEAR(px[NZ], zs, 1e-6);
}

TEST(Shading, ShadowRaysDarkenWhatTheyShouldAndNothingElse) {
  Camera cam;
  cam.eye = {0, 3, 4};
  cam.look_at = {0, 0, 0};
  Scene s = scene_with(csg_union(sphere(0.5, {0, 0.8, 0}), plane({0, 1, 0}, 0)), cam,
                       {{-3, -0.5, -3}, {3, 2, 3}});
  s.light.direction = {0, -1, 0};  // straight down: the shadow is the disc under the ball
  RenderOptions o = render_options(s, *s.surface);
  o.width = o.height = 96;
  const RenderResult lit = render(*s.surface, s.view(), o);
  s.light.shadows = true;
  const RenderResult shadowed = render(*s.surface, s.view(), o);
  const PinholeCamera pc(cam, 96, 96);
  long darkened = 0, wrong = 0;
  for (int j = 0; j < 96; ++j)
    for (int i = 0; i < 96; ++i) {
      const float a = lit.image.at(i, j)[R], b = shadowed.image.at(i, j)[R];
      const Ray ray = pc.pixel_ray(i, j);
      const Vec3 p = ray.at(shadowed.image.at(i, j)[Z]);
      const bool under_ball =
          shadowed.image.at(i, j)[STATUS] == 1 && p.y < 0.01 && std::hypot(p.x, p.z) < 0.49;
      if (b < a - 1e-6) ++darkened;
      if ((b < a - 1e-6) != under_ball && std::abs(std::hypot(p.x, p.z) - 0.5) > 0.02) ++wrong;
    }
  EXPECT_GT(darkened, 20);
  EXPECT_EQ(wrong, 0);
}

TEST(Shading, SupersamplingGivesFractionalCoverageOnlyAtEdges) {
  const RenderResult r = render_unit_sphere(64, [](RenderOptions& o) { o.spp = 9; });
  EXPECT_EQ(r.stats.rays, 64L * 64 * 9);
  long partial = 0;
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i) {
      const float a = r.image.at(i, j)[A];
      if (a > 0 && a < 1) {
        ++partial;
        const Ray ray = PinholeCamera(Camera{}, 64, 64).pixel_ray(i, j);
        const double miss_distance = length(cross(ray.dir, -ray.origin));  // ray to the centre
        EXPECT_NEAR(miss_distance, 1.0, 0.06) << i << "," << j;  // within a pixel of the rim
      }
    }
  EXPECT_GT(partial, 50);
}

TEST(Render, DisplayModesShowTheirAov) {
  const RenderResult r = render_unit_sphere(32, [](RenderOptions& o) { o.display = Mode::Normal; });
  const float* c = r.image.at(16, 16);
  EXPECT_NEAR(c[R], c[NX] * 0.5f + 0.5f, 1e-6);
  EXPECT_NEAR(c[B], c[NZ] * 0.5f + 0.5f, 1e-6);
  EXPECT_GT(c[B], 0.95f);  // facing the camera
}

}  // namespace
}  // namespace asperity
