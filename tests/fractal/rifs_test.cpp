// Linear fractals: validation, the escape time and distance fields against points whose
// answers are known, and the hierarchy tracer against sphere tracing of the distance.
#include "asperity/fractal/rifs.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

#include "asperity/eval/evaluator.h"
#include "asperity/fractal/fields.h"
#include "asperity/fractal/frontier.h"
#include "asperity/render/renderer.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

std::shared_ptr<const Rifs> system_of(const std::string& scene, const std::string& name) {
  return load_scene(test::source_path("scenes/" + scene + ".toml")).systems.at(name);
}

std::shared_ptr<const Rifs> cantor_dust() {  // the middle-thirds Cantor set on [0, 1] × {0}
  return std::make_shared<Rifs>("cantor", 2,
                                std::vector{affine_2d(1.0 / 3, 0, 0, 0, 1.0 / 3, 0),
                                            affine_2d(1.0 / 3, 0, 2.0 / 3, 0, 1.0 / 3, 0)});
}

// Distance from t to the Cantor set, by its own recursion (not the IFS code).
double cantor_distance_1d(double t, int depth = 40) {
  double lo = 0, hi = 1;
  for (int k = 0; k < depth; ++k) {
    if (t <= lo) return lo - t;
    if (t >= hi) return t - hi;
    const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
    if (t > a && t < b) return std::min(t - a, b - t);
    if (t <= a)
      hi = a;
    else
      lo = b;
  }
  return 0;
}

TEST(Rifs, RejectsNonContractiveSingularAndUnfedMaps) {
  const auto expect_error = [](auto make, const std::string& part) {
    try {
      make();
      FAIL() << "no error for " << part;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect_error(
      [] {
        Rifs("s", 2, {affine_2d(0.5, 0, 0, 0, 0.5, 0), affine_2d(1.2, 0, 0, 0, 0.3, 0)});
      },
      "map 1 is not contractive: its operator 2-norm is 1.2");
  expect_error([] { Rifs("s", 2, {affine_2d(0.5, 0.5, 0, 0.5, 0.5, 0)}); },
               "map 0 is not invertible");
  expect_error(
      [] {
        Rifs("s", 2, {affine_2d(0.5, 0, 0, 0, 0.5, 0), affine_2d(0.5, 0, 1, 0, 0.5, 0)},
             {{0, 0}, {0, 0}});
      },
      "map 1 has no incoming edge");
  expect_error([] { Rifs("s", 2, {affine_2d(0.5, 0, 0, 0, 0.5, 0)}, {{0, 3}}); }, "does not exist");
}

TEST(Rifs, BoundingBallHoldsEveryImageAndTheAttractor) {
  for (const auto& [scene, name] :
       {std::pair{"figure4-leaf-stem", "leaf"}, std::pair{"figure2-gasket", "gasket"},
        std::pair{"menger-sponge", "sponge"}, std::pair{"rifs-two-components", "pair"}}) {
    const auto s = system_of(scene, name);
    const Ball& B = s->bound();
    for (std::size_t j = 0; j < s->size(); ++j) {
      const Ball b = s->vertex_bound(j);
      EXPECT_LE(length(b.center - B.center) + b.radius, B.radius * (1 + 1e-9))
          << name << " map " << j;
    }
    for (const Vec3& p : s->chaos_game(2000)) EXPECT_LE(length(p - B.center), B.radius) << name;
  }
}

TEST(Rifs, ChaosGamePointsEscapeAtTheCapAndLieWithinEpsilon) {
  const double eps = 0.01;
  const int depth = 10;
  for (const auto& [scene, name] :
       {std::pair{"figure4-leaf-stem", "leaf"}, std::pair{"figure4-leaf-stem", "stem"},
        std::pair{"figure2-gasket", "gasket"}, std::pair{"sierpinski-tetrahedron", "tetrahedron"},
        std::pair{"menger-sponge", "sponge"}, std::pair{"rifs-two-components", "pair"}}) {
    const auto s = system_of(scene, name);
    const auto points = s->chaos_game(name == std::string("sponge") ? 20000 : 100000, 3);
    int off = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Vec3& p = points[k];
      if (escape_time(*s, p, depth, false).discrete != depth + 1) ++off;
      // The distance costs more: every 10th point (10⁴ per system).
      if (k % 10 == 0) {
        const double d = ifs_distance(*s, p, eps).value;
        EXPECT_LE(std::abs(d), eps) << name;
      }
    }
    EXPECT_EQ(off, 0) << name << ": chaos-game points below the depth cap";
  }
}

// A batch of points searched together (in groups, or point by point, whichever this thread
// has found cheaper: a new system's first batch goes in groups, its second point by point)
// gets each point's own value and ball, bit for bit, on every bundled system with a
// distance: clustered points (a packet's), scattered ones, with and without a box's seeds,
// batches that fill a group, fall short of one and spill into the next.
TEST(Rifs, BatchDistancesAreEachPointsOwnBitForBit) {
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  struct Case {
    const char *scene, *system;
    double epsilon;  // the scene's
  };
  const Case cases[] = {
      {"menger-sponge", "sponge", 0.006},    {"sierpinski-tetrahedron", "tetrahedron", 0.005},
      {"figure4-leaf-stem", "leaf", 0.008},  {"figure4-leaf-stem", "stem", 0.008},
      {"rifs-two-components", "pair", 0.01},  // a digraph
      {"figure2-gasket", "gasket", 0.01}};
  test::Random rng(31);
  long points = 0;
  for (const Case& c : cases) {
    const std::shared_ptr<const Rifs> system = system_of(c.scene, c.system);
    const Rifs& s = *system;
    const double eps = c.epsilon;
    const Ball& b = s.bound();
    for (int trial = 0; trial < 24; ++trial) {
      const std::size_t n = std::size_t(std::vector{1, 7, 8, 9, 16, 37, 64}[trial % 7]);
      const bool clustered = trial % 2 == 0, seeded = trial % 3 == 0;
      const Vec3 on = s.chaos_game(1, 500 + trial)[0];
      const double spread = clustered ? 0.02 * b.radius : 1.5 * b.radius;
      const Vec3 centre = clustered ? on : b.center, half{spread, spread, spread};
      const Box box{centre - half, centre + half};
      const auto seeds = seeded ? distance_seeds(s, box, eps, 40) : nullptr;
      std::vector<double> x(n), y(n), z(n), v(n);
      std::vector<Ball> balls(n);
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3 p = rng.in_box(box);
        x[i] = p.x, y[i] = p.y, z[i] = p.z;
      }
      // A NaN or infinite coordinate now and then: its group goes point by point.
      if (trial % 8 == 5) x[n / 2] = std::numeric_limits<double>::quiet_NaN();
      if (trial % 8 == 7) z[0] = -std::numeric_limits<double>::infinity();
      // Both ways, and the timed choice between them.
      const BatchWay way = std::vector{BatchWay::Grouped, BatchWay::PointByPoint,
                                       BatchWay::Cheaper}[std::size_t(trial) % 3];
      ifs_distances(s, x.data(), y.data(), z.data(), n, eps, 40, seeds.get(), v.data(),
                    balls.data(), way);
      for (std::size_t i = 0; i < n; ++i, ++points) {
        const DistanceResult d = ifs_distance(s, {x[i], y[i], z[i]}, eps, 40, seeds.get());
        if (std::isnan(d.value) && std::isnan(v[i])) continue;
        ASSERT_EQ(bits(v[i]), bits(d.value)) << s.name() << " trial " << trial << " point " << i
                                             << ": " << v[i] << " vs " << d.value;
        if (!std::isfinite(d.value)) continue;  // no ball is nearer: the warm start's is kept
        ASSERT_EQ(bits(balls[i].radius), bits(d.ball.radius)) << s.name() << " " << trial;
        ASSERT_EQ(bits(balls[i].center.x), bits(d.ball.center.x)) << s.name() << " " << trial;
      }
    }
  }
  EXPECT_GT(points, 2000);  // 2652: the loops above ran
}

// The listed frontier (fractal/frontier.h) gives the search's value and ball, bit for bit,
// near the attractor and far from it, on the overlapping leaf (which renders with it), the
// gasket, a digraph, the tetrahedron and the sponge (which do not, but could); and it is
// listed only where the maps' images overlap, and refused past its size. The listing forms
// its balls by child_cell() alone, so it also checks the search's cached top levels
// (Rifs::cell_cache, the levels above the frontier): the tetrahedron's ε = 0.012 frontier
// is 9 levels deep, the sponge's ε = 0.1 one 4.
TEST(Rifs, ListedFrontierIsTheSearchBitForBit) {
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  struct Case {
    const char *scene, *system;
    double epsilon;
  };
  test::Random rng(41);
  for (const Case& c :
       {Case{"figure4-leaf-stem", "leaf", 0.008}, Case{"figure2-gasket", "gasket", 0.01},
        Case{"rifs-two-components", "pair", 0.01},
        Case{"sierpinski-tetrahedron", "tetrahedron", 0.012},
        Case{"menger-sponge", "sponge", 0.1}}) {
    const auto system = system_of(c.scene, c.system);
    const auto listed = FrontierIndex::build(*system, c.epsilon, 40, kMaxListedFrontier);
    ASSERT_TRUE(listed) << c.system;
    const Ball& b = system->bound();
    const std::vector<Vec3> on = system->chaos_game(300, 3);
    for (std::size_t i = 0; i < on.size(); ++i) {
      // Along a walk (as a ray's steps come) and scattered, near the attractor and far.
      const double spread = std::vector{0.001, 0.01, 0.1, 1.0}[i % 4] * b.radius;
      const Vec3 p = on[i] + rng.direction() * (spread * rng.uniform(0, 1));
      const DistanceResult a = ifs_distance(*system, p, c.epsilon, 40);
      const DistanceResult l = listed->distance(p);
      ASSERT_EQ(bits(l.value), bits(a.value)) << c.system << " at point " << i;
      ASSERT_EQ(bits(l.ball.radius), bits(a.ball.radius)) << c.system << " " << i;
      ASSERT_EQ(bits(l.ball.center.z), bits(a.ball.center.z)) << c.system << " " << i;
    }
  }
  EXPECT_TRUE(images_overlap(*system_of("figure4-leaf-stem", "leaf")));  // Σ s² = 1.19
  EXPECT_FALSE(images_overlap(*system_of("menger-sponge", "sponge")));   // Σ s³ = 0.74
  EXPECT_FALSE(images_overlap(*system_of("sierpinski-tetrahedron", "tetrahedron")));
  // The gasket's frontier at ε = 0.01 has 3⁸ = 6 561 balls.
  const auto gasket = system_of("figure2-gasket", "gasket");
  EXPECT_FALSE(FrontierIndex::build(*gasket, 0.01, 40, 6560));
  EXPECT_EQ(FrontierIndex::build(*gasket, 0.01, 40, 6561)->size(), 6561u);
}

TEST(Rifs, DistanceToKnownAttractorsWithinEpsilon) {
  const double eps = 1e-3;
  test::Random rng(21);
  // The stem: the segment from (0, -0.5) to (0, 0).
  const auto stem = system_of("figure4-leaf-stem", "stem");
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p{rng.uniform(-1, 1), rng.uniform(-1.2, 0.7), rng.uniform(-0.5, 0.5)};
    const double along = std::clamp(p.y, -0.5, 0.0);
    const double exact = length(p - Vec3{0, along, 0});
    const double d = ifs_distance(*stem, p, eps).value;
    EXPECT_LE(d, exact + 1e-12);
    EXPECT_GE(d, exact - eps);
  }
  // Cantor dust.
  const auto cantor = cantor_dust();
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p{rng.uniform(-0.5, 1.5), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)};
    // The set lies on the x axis: its nearest point is the nearest on the line.
    const double along = cantor_distance_1d(p.x);
    const double exact = std::sqrt(along * along + p.y * p.y + p.z * p.z);
    const double d = ifs_distance(*cantor, p, eps).value;
    EXPECT_LE(d, exact + 1e-12);
    EXPECT_GE(d, exact - eps);
  }
  // The gasket's corners: beyond a corner, in its normal cone, the corner is nearest.
  const auto gasket = system_of("figure2-gasket", "gasket");
  const Vec3 apex{0, 0.8660254037844386, 0}, left{-1, -0.8660254037844386, 0};
  for (double r : {0.05, 0.2, 0.6}) {
    EXPECT_NEAR(ifs_distance(*gasket, apex + Vec3{0, r, 0}, eps).value, r, eps);
    EXPECT_NEAR(ifs_distance(*gasket, left + normalize(Vec3{-1, -0.6, 0}) * r, eps).value, r, eps);
    EXPECT_NEAR(ifs_distance(*gasket, apex + Vec3{0, 0, r}, eps).value, r, eps);  // off the plane
  }
}

// The continuous escape time climbs through each level without jumps: between samples 2e-5
// apart along the line below its largest change is 0.030 (where it is steepest, near the
// attractor), against 1 for the discrete count at every level. A bound of 0.1 would catch
// any real jump (a discontinuity does not shrink with the spacing).
constexpr double kEscapeJumpBound = 0.1;

TEST(Rifs, ContinuousEscapeTimeHasNoJumpAboveItsBound) {
  const auto leaf = system_of("figure4-leaf-stem", "leaf");
  const int depth = 8;
  double worst = 0, worst_discrete = 0;
  double prev = escape_time(*leaf, {-0.9, 0.3, 0}, depth, true).value;
  double prev_d = escape_time(*leaf, {-0.9, 0.3, 0}, depth, false).value;
  for (double x = -0.9; x <= 0.9; x += 2e-5) {
    const double e = escape_time(*leaf, {x, 0.3, 0}, depth, true).value;
    const double d = escape_time(*leaf, {x, 0.3, 0}, depth, false).value;
    if (e < depth && prev < depth)
      worst = std::max(worst, std::abs(e - prev));  // off the attractor
    worst_discrete = std::max(worst_discrete, std::abs(d - prev_d));
    prev = e, prev_d = d;
  }
  std::printf("continuous escape time: largest step %.3f (discrete: %.0f)\n", worst,
              worst_discrete);
  EXPECT_LE(worst, kEscapeJumpBound);
  EXPECT_GE(worst_discrete, 1.0);  // the line does cross levels
}

// A single map that halves about its fixed point c has nested balls B_k = (c, R/2^k), so the
// escape time has a closed form: x at distance ρ from c leaves after n = ⌊log2(R/ρ)⌋ + 1
// inverse maps, and Eq. 14's residual makes the continuous version exactly log2(R/ρ); the
// Figure 2 membership search returns the deepest level holding x, ⌊log2(R/ρ)⌋, visiting
// B_0 … B_level (inside) and then B_level+1 (outside). The attractor is the point c, so
// Rice's bound is its floor radius, 1e-12; the closed form does not care about the scale, and
// with c at the origin the points and their inverse images (doublings) are exact in double.
std::shared_ptr<const Rifs> halving_map(Vec3 c) {
  AffineMap m;
  m.m.m = {0.5, 0, 0, 0, 0.5, 0, 0, 0, 0.5};
  m.t = c * 0.5;  // w(x) = c + (x − c)/2
  return std::make_shared<Rifs>("halving", 3, std::vector{m});
}

TEST(Rifs, Eq14ContinuousEscapeIsLog2OfTheRadiusRatioForOneHalvingMap) {
  const Vec3 c{0, 0, 0};
  const auto s = halving_map(c);
  ASSERT_EQ(length(s->bound().center - c), 0) << "the bound is not centred at c";
  const double R = s->bound().radius;
  const int depth = 12;
  test::Random rng(31);
  for (int i = 0; i < 2000; ++i) {
    const double rho = R * std::exp2(-rng.uniform(0.01, depth - 0.01));  // inside, off the cap
    const Vec3 x = c + rng.direction() * rho;
    const EscapeResult e = escape_time(*s, x, depth, true);
    EXPECT_NEAR(e.value, std::log2(R / rho), 1e-9) << "rho = " << rho;
    EXPECT_EQ(escape_time(*s, x, depth, false).value, std::floor(std::log2(R / rho)) + 1);
  }
  EXPECT_EQ(escape_time(*s, c + Vec3{R * 1.01, 0, 0}, depth, true).value, 0.0);  // outside B
}

TEST(Rifs, Figure2MembershipVisitsTheNestedBallsToTheDeepestHoldingThePoint) {
  const Vec3 c{0, 0, 0};
  const auto s = halving_map(c);
  const double R = s->bound().radius;
  test::Random rng(32);
  for (int i = 0; i < 500; ++i) {
    const double rho = R * std::exp2(-rng.uniform(0.01, 9.99));
    const Vec3 x = c + rng.direction() * rho;
    const int want = int(std::floor(std::log2(R / rho)));
    std::vector<std::pair<int, bool>> visited;
    const int got = membership(*s, x, 20, [&](const Ball& b, int level, bool inside) {
      EXPECT_EQ(length(b.center - c), 0);
      EXPECT_NEAR(b.radius, R * std::exp2(-level), 1e-12 * R);
      visited.push_back({level, inside});
    });
    EXPECT_EQ(got, want) << "rho = " << rho;
    ASSERT_EQ(int(visited.size()), want + 2);
    for (int k = 0; k <= want; ++k) EXPECT_EQ(visited[k], std::make_pair(k, true));
    EXPECT_EQ(visited.back(), std::make_pair(want + 1, false));
  }
  EXPECT_EQ(membership(*s, c + Vec3{0, 2 * R, 0}, 20, [](const Ball&, int, bool) {}), -1);
}

TEST(Rifs, EscapeGradientMatchesFiniteDifference) {
  const auto leaf = system_of("figure4-leaf-stem", "leaf");
  PointEvaluator ev(compile(escape_field(leaf, 8, true)));
  test::Random rng(22);
  int checked = 0;
  for (int i = 0; i < 3000 && checked < 300; ++i) {
    const Vec3 p{rng.uniform(-0.8, 0.8), rng.uniform(-0.3, 1.1), 0};
    const Vec3 fd = test::finite_difference_gradient(ev, p, 1e-7);
    const Vec3 fd2 = test::finite_difference_gradient(ev, p, 5e-8);
    const double v = ev.value(p);
    if (v >= 8 || length(fd - fd2) > 1e-4 * (1 + length(fd)))
      continue;  // at a switch or on the attractor
    ++checked;
    EXPECT_LT(length(ev.gradient(p).d - fd), 1e-4 * (1 + length(fd))) << p.x << "," << p.y;
  }
  EXPECT_GT(checked, 100);
}

// Renders the distance field of a system by sphere tracing and by the hierarchy tracer,
// both stopping at the same ε-frontier of balls, and compares their coverage.
double hierarchy_agreement(const std::string& scene, const std::string& name, double eps) {
  Scene s = load_scene(test::source_path("scenes/" + scene + ".toml"));
  const Field f = distance_field(s.systems.at(name), eps);
  RenderOptions o = render_options(s, f);
  o.width = o.height = 256;
  const RenderResult traced = render(f, s.view(), o);
  o.tracer.kind = TracerKind::Hierarchy;
  o.tracer.footprint_at_0 = eps / 2;  // the frontier: stop at balls of radius ≤ ε/2
  o.tracer.footprint_at_1 = 1e-300;
  const RenderResult walked = render(f, s.view(), o);
  long differ = 0, covered = 0;
  for (int j = 0; j < 256; ++j)
    for (int i = 0; i < 256; ++i) {
      const bool a = traced.image.at(i, j)[9] == 1, b = walked.image.at(i, j)[9] == 1;
      differ += a != b;
      covered += a;
    }
  std::printf(
      "%s: hierarchy vs sphere tracing, %ld of 65536 px differ (%ld covered); %.1f evaluations vs "
      "%.1f balls "
      "per pixel\n",
      name.c_str(), differ, covered, traced.stats.evaluations_per_pixel(65536),
      walked.stats.evaluations_per_pixel(65536));
  EXPECT_GT(covered, 5000);
  return 1 - differ / 65536.0;
}

TEST(HierarchyTracer, AgreesWithSphereTracingOnTheTetrahedron) {
  EXPECT_GE(hierarchy_agreement("sierpinski-tetrahedron", "tetrahedron", 0.004), 0.995);
}

TEST(HierarchyTracer, AgreesWithSphereTracingOnTheSponge) {
  EXPECT_GE(hierarchy_agreement("menger-sponge", "sponge", 0.006), 0.995);
}

}  // namespace
}  // namespace asperity

namespace asperity {
namespace {

TEST(FractalNodes, IntervalsContainSampledValuesAndDistanceGradientIsExact) {
  const auto leaf = system_of("figure4-leaf-stem", "leaf");
  for (const Field& f :
       {escape_field(leaf, 6, true), escape_field(leaf, 6, false), distance_field(leaf, 0.01)}) {
    PointEvaluator ev(compile(f));
    test::Random rng(23);
    const Box domain{{-1, -0.6, -0.3}, {1, 1.4, 0.3}};
    for (int i = 0; i < 10000; ++i) {
      const Box box = rng.sub_box(domain, i % 2 ? 0.05 : 0.8);
      const Interval iv = ev.interval(box);
      for (int k = 0; k < 4; ++k) {
        const double v = ev.value(rng.in_box(box));
        ASSERT_TRUE(iv.contains(v)) << v << " outside [" << iv.lo << ", " << iv.hi << "]";
      }
    }
  }
  PointEvaluator ev(compile(distance_field(leaf, 0.01)));
  test::Random rng(24);
  for (int i = 0; i < 500; ++i) {
    const Vec3 p{rng.uniform(-1, 1), rng.uniform(-0.6, 1.4), rng.uniform(-0.3, 0.3)};
    const Vec3 fd = test::finite_difference_gradient(ev, p, 1e-6);
    if (length(fd - test::finite_difference_gradient(ev, p, 5e-7)) > 1e-6)
      continue;  // where the nearest ball changes
    EXPECT_LT(length(ev.gradient(p).d - fd), 1e-6);
  }
}

}  // namespace
}  // namespace asperity

#include "asperity/fractal/julia.h"

namespace asperity {
namespace {

TEST(JuliaEscape, CountOfSquaringIsTheClosedFormIterativeDistanceToTheCircle) {
  // |qⁿ(z)| = |z|^(2ⁿ), so the count is floor(log2(log(1/ε)/|log|z||)) + 1 (Hart 1995, §1).
  const Scene s = load_scene(test::source_path("scenes/figure1-circle-distances.toml"));
  PointEvaluator iterated(compile(s.fields.at("iterated"))),
      closed(compile(s.fields.at("iterative")));
  test::Random rng(25);
  int compared = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p{rng.uniform(-2, 2), rng.uniform(-2, 2), 0};
    const double level = std::log2(std::log(1e4) / std::abs(std::log(length(p))));
    if (std::abs(level - std::round(level)) < 1e-6) continue;  // on a level's edge rounding decides
    ++compared;
    EXPECT_EQ(iterated.value(p), closed.value(p)) << p.x << "," << p.y;
  }
  EXPECT_GT(compared, 19000);
}

}  // namespace
}  // namespace asperity
