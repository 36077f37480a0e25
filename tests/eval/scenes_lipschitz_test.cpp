// For every bundled scene and every named field: no difference quotient exceeds the
// Lipschitz bound, for 10⁵ random pairs in the bounds and pairs straddling the surface; and
// the local bounds of segment tracing (eval/slope.h) hold on random segments.
#include <gtest/gtest.h>

#include "asperity/eval/lipschitz.h"
#include "asperity/eval/slope.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

class SceneLipschitz : public ::testing::TestWithParam<std::string> {};

// Points near the zero set: Newton steps p ← p − f·∇f/|∇f|² from random starts.
std::vector<Vec3> near_surface(PointEvaluator& ev, const Box& bounds, test::Random& rng,
                               int count) {
  std::vector<Vec3> out;
  for (int tries = 0; tries < count * 20 && int(out.size()) < count; ++tries) {
    Vec3 p = rng.in_box(bounds);
    for (int k = 0; k < 12; ++k) {
      const Dual d = ev.gradient(p);
      const double g2 = dot(d.d, d.d);
      if (!(g2 > 1e-12)) break;
      p = p - d.d * (d.v / g2);
    }
    if (bounds.contains(p) && std::abs(ev.value(p)) < 1e-3) out.push_back(p);
  }
  return out;
}

// The i-th random segment: from a point near the surface (odd i, where the tracer uses the
// bounds most) or anywhere in the bounds, in a random direction, of a length log-uniform
// from 1e-4 to `longest`.
struct Segment {
  Vec3 start, dir;
  double length;
};
Segment random_segment(test::Random& rng, const std::vector<Vec3>& near, const Box& bounds, int i,
                       double longest) {
  const Vec3 a = (i % 2 && !near.empty()) ? near[std::size_t(i) % near.size()] : rng.in_box(bounds);
  const Vec3 dir = rng.direction();
  return {a, dir, std::exp(rng.uniform(std::log(1e-4), std::log(longest)))};
}

TEST_P(SceneLipschitz, NoDifferenceQuotientExceedsTheBound) {
  const Scene scene = load_scene(GetParam());
  for (const std::string& name : scene.field_order) {
    const Field& f = scene.fields.at(name);
    const double lambda = lipschitz_bound(f, scene.bounds);
    if (!std::isfinite(lambda)) continue;  // nothing to check (e.g. Figure 1's step counts)
    PointEvaluator ev(compile(f));
    test::Random rng(13);
    double worst = 0;
    const auto check = [&](Vec3 p, Vec3 q) {
      if (!scene.bounds.contains(q) || length(p - q) == 0) return;
      worst = std::max(worst, std::abs(ev.value(p) - ev.value(q)) / length(p - q));
    };
    for (int i = 0; i < 100000; ++i) {
      const Vec3 p = rng.in_box(scene.bounds);
      check(p, p + rng.direction() * (i % 2 ? rng.uniform(1e-4, 0.02) : rng.uniform(0.02, 1)));
    }
    for (const Vec3& p : near_surface(ev, scene.bounds, rng, 500))
      for (int k = 0; k < 20; ++k)
        check(p - rng.direction() * 0.01, p + rng.direction() * rng.uniform(1e-4, 0.05));
    EXPECT_LE(worst, lambda * (1 + 1e-9)) << GetParam() << " field " << name;
    std::printf("%-28s %-14s bound %8.3f  sampled %8.3f  ratio %5.2f\n",
                std::filesystem::path(GetParam()).stem().c_str(), name.c_str(), lambda, worst,
                worst > 0 ? lambda / worst : 0.0);
  }
}

TEST_P(SceneLipschitz, LocalSegmentBoundsHold) {
  // Random segments (lengths 1e-4 to 0.3): at points along each, the value lies in the
  // segment's value interval and the directional derivative (the gradient evaluator's, and
  // difference quotients between the points) within its slope bound.
  const Scene scene = load_scene(GetParam());
  for (const std::string& name : scene.field_order) {
    const Field& f = scene.fields.at(name);
    PointEvaluator ev(compile(f));
    SlopeEvaluator slopes(compile_ssa(f));
    test::Random rng(17);
    const std::vector<Vec3> near = near_surface(ev, scene.bounds, rng, 200);
    long checked = 0, bounded = 0;
    for (int i = 0; i < 4000; ++i) {
      const auto [a, dir, len] = random_segment(rng, near, scene.bounds, i, 0.3);
      const Vec3 b = a + dir * len;
      const Box box = Box::spanning(a, b);
      const SlopeInterval s = slopes.over(box, dir);
      const double lambda = s.lipschitz() * (1 + 1e-9) + 1e-12;
      bounded += std::isfinite(lambda);
      double prev_v = 0, prev_t = 0;
      for (int k = 0; k <= 8; ++k) {
        const double t = len * k / 8;
        const Vec3 p = a + dir * t;
        const double v = ev.value(p);
        if (std::isnan(v)) continue;
        ++checked;
        EXPECT_TRUE(s.value.lo <= v && v <= s.value.hi)
            << name << ": value " << v << " outside [" << s.value.lo << ", " << s.value.hi << "]";
        if (std::isfinite(lambda)) {
          const double dd = dot(ev.gradient(p).d, dir);
          EXPECT_LE(std::abs(dd), lambda)
              << name << ": directional derivative outside the slope bound";
          if (k > 0) {
            EXPECT_LE(std::abs(v - prev_v), lambda * (t - prev_t) * (1 + 1e-9) + 1e-12) << name;
          }
        }
        prev_v = v, prev_t = t;
      }
      if (HasFailure()) return;
    }
    std::printf("%-28s %-14s %ld points checked, %.0f %% of segments with a finite local bound\n",
                std::filesystem::path(GetParam()).stem().c_str(), name.c_str(), checked,
                100.0 * bounded / 4000);
  }
}

TEST_P(SceneLipschitz, SegmentFreeLengthHolds) {
  // The segment tracer's query: over random segments (lengths 1e-4 to 1), f is positive (up
  // to its rounding) at 64 points spread over the length the query proves free, and its
  // start value is the exact evaluator's.
  const Scene scene = load_scene(GetParam());
  for (const std::string& name : scene.field_order) {
    const Field& f = scene.fields.at(name);
    PointEvaluator ev(compile(f));
    SlopeEvaluator slopes(compile_ssa(f));
    test::Random rng(29);
    const std::vector<Vec3> near = near_surface(ev, scene.bounds, rng, 200);
    double proved = 0, asked = 0;
    for (int i = 0; i < 3000; ++i) {
      const auto [a, dir, len] = random_segment(rng, near, scene.bounds, i, 1.0);
      const SegmentBound b = slopes.segment(a, dir, len);
      const double v0 = ev.value(a);
      ASSERT_TRUE(b.start_value == v0 || (std::isnan(v0) && std::isnan(b.start_value))) << name;
      ASSERT_GE(b.free_length, 0) << name;
      ASSERT_LE(b.free_length, len) << name;
      if (!(v0 > 0)) continue;
      asked += len, proved += b.free_length;
      for (int k = 1; k < 64; ++k) {
        const double t = b.free_length * k / 64;
        const double v = ev.value(a + dir * t);
        // The proof is about f, not about its rounding: 1e-12 of slack, as above.
        ASSERT_TRUE(v > -1e-12) << name << ": f = " << v << " at " << t
                                << " of a segment proved free for " << b.free_length << " (length "
                                << len << ", f at its start " << v0 << ")";
      }
    }
    std::printf("%-28s %-14s proved free: %.0f %% of the length asked\n",
                std::filesystem::path(GetParam()).stem().c_str(), name.c_str(),
                asked > 0 ? 100 * proved / asked : 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Bundled, SceneLipschitz, ::testing::ValuesIn(test::bundled_field_scenes()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

}  // namespace
}  // namespace asperity
