// For every bundled scene and every named field: no difference quotient exceeds the
// Lipschitz bound, for 10⁵ random pairs in the bounds and pairs straddling the surface.
#include <gtest/gtest.h>

#include "eval/lipschitz.h"
#include "scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

class SceneLipschitz : public ::testing::TestWithParam<std::string> {};

// Points near the zero set: Newton steps p ← p − f·∇f/|∇f|² from random starts.
std::vector<Vec3> near_surface(PointEvaluator& ev, const Box& bounds, test::Random& rng, int count) {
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
      for (int k = 0; k < 20; ++k) check(p - rng.direction() * 0.01, p + rng.direction() * rng.uniform(1e-4, 0.05));
    EXPECT_LE(worst, lambda * (1 + 1e-9)) << GetParam() << " field " << name;
    std::printf("%-28s %-14s bound %8.3f  sampled %8.3f  ratio %5.2f\n",
                std::filesystem::path(GetParam()).stem().c_str(), name.c_str(), lambda, worst,
                worst > 0 ? lambda / worst : 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Bundled, SceneLipschitz, ::testing::ValuesIn(test::bundled_scenes()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

}  // namespace
}  // namespace asperity
