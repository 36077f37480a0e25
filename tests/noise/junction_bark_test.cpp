// junction_bark (noise/fbm.h): one phase for trunk and branch, so the grain runs on through
// the junction; what the closed-form check in eval/nodes_test cannot see.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "asperity/eval/lipschitz.h"
#include "asperity/noise/fbm.h"
#include "support.h"

namespace asperity {
namespace {

using test::Random;

// The frame comes from the axes alone: the junction turned and moved is the field turned
// and moved, for a branch at any angle (here 60° from the trunk's axis, fibres turning up).
TEST(JunctionBark, TurnedJunctionIsTheTurnedField) {
  JunctionBarkParams p;
  p.branch_axis = {std::sin(std::numbers::pi / 3), std::cos(std::numbers::pi / 3), 0};
  p.turn = 1;
  const Mat3 r = rotation(normalize(Vec3{1, 2, -0.5}), 0.9);
  const Vec3 shift{0.3, -0.7, 1.1};
  JunctionBarkParams q = p;
  q.trunk_axis = r * p.trunk_axis, q.branch_axis = r * p.branch_axis;
  q.trunk_center = r * p.trunk_center + shift, q.branch_center = r * p.branch_center + shift;
  PointEvaluator a(compile(junction_bark(p))), b(compile(junction_bark(q)));
  Random rng(7);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 x = rng.in_box({{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}});
    // 1e-9: rounding of the frames and the angles, times the phase's ≈ 100 ridges.
    ASSERT_NEAR(a.value(x), b.value(r * x + shift), 1e-9) << x.x << "," << x.y << "," << x.z;
  }
}

// The largest jump of f between the two sides of the plane z = 0, which holds both angles'
// cuts (the trunk's behind it, the skeleton's above the branch and behind the trunk).
double largest_jump_across_z0(const Field& f) {
  PointEvaluator ev(compile(f));
  Random rng(8);
  double worst = 0;
  for (int i = 0; i < 4000; ++i) {
    const double x = rng.uniform(-2, 2), y = rng.uniform(-2, 2);
    worst = std::max(worst, std::abs(ev.value({x, y, 1e-9}) - ev.value({x, y, -1e-9})));
  }
  return worst;
}

// Whole ridge counts make the bark continuous across the cuts, where each angle jumps by 2π.
TEST(JunctionBark, ContinuousAcrossBothAnglesCuts) {
  const Field bark = junction_bark({});
  // The bound times the 2e-9 between the sides (≈ 2e-8): nothing jumps.
  const double lambda = lipschitz_bound(bark, {{-2, -2, -2}, {2, 2, 2}});
  EXPECT_LE(largest_jump_across_z0(bark), lambda * 2e-9 * (1 + 1e-6));
  // The check sees a jump where there is one: the trunk's ridges alone at 24.5 to the turn.
  const Field half = sin(atan2(Field::z(), Field::x()) * 24.5) * 0.03;
  EXPECT_GT(largest_jump_across_z0(half), 0.01);
}

// The bound is the proved one (fbm.cpp): no difference quotient exceeds it, and the branch's
// share of it is needed: near the junction the slope passes what the trunk's terms alone
// would allow (a bound that forgot the branch's ridges would be broken).
TEST(JunctionBark, BoundHoldsAndNeedsTheBranchsTerm) {
  const JunctionBarkParams p;
  const Field f = junction_bark(p);
  const Box domain{{-1, -1, -1}, {1.5, 1.2, 1}};
  const double lambda = lipschitz_bound(f, domain);
  PointEvaluator ev(compile(f));
  Random rng(9);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const Vec3 a = rng.in_box(domain), b = a + rng.direction() * rng.uniform(1e-5, 1e-3);
    if (!domain.contains(b)) continue;
    worst = std::max(worst, std::abs(ev.value(a) - ev.value(b)) / length(a - b));
  }
  EXPECT_LE(worst, lambda * (1 + 1e-9));
  const double trunk_only = p.trunk_amplitude * 3 * p.trunk_frequency / p.trunk_radius;  // 4.32
  EXPECT_GT(worst, trunk_only) << "the branch's ridges add slope near the junction";
  RecordProperty("lipschitz_bound", std::to_string(lambda));
  RecordProperty("sampled_max", std::to_string(worst));
}

}  // namespace
}  // namespace asperity
