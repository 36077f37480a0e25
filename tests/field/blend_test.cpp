// The superelliptic blend as we read Hart 1995, §5, Eq. 21–23.
#include "asperity/field/blend.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "asperity/eval/lipschitz.h"
#include "asperity/field/shapes.h"
#include "support.h"

namespace asperity {
namespace {

TEST(Blend, ReducesToTheComponentWhereTheOtherHasNoInfluence) {
  const BlendParams b{0.5, 4, 4};
  for (double fa : {-0.3, 0.0, 0.1, 0.3, 0.49})
    for (double fb : {4.0, 5.0, 10.0})  // g_B = 0
      EXPECT_NEAR(superelliptic_blend(fa, fb, b), fa, 1e-15) << fa << " " << fb;
}

TEST(Blend, ZeroSetIsTheSuperellipse) {
  for (double p : {1.0, 2.0, 4.0, 8.0, 2.5}) {
    const BlendParams b{0.5, 0.8, p};
    for (double ga = 0.05; ga < 1; ga += 0.05) {
      const double gb = std::pow(1 - std::pow(ga, p), 1 / p);  // g_A^p + g_B^p = 1
      const double fa = b.ra * (1 - ga), fb = b.rb * (1 - gb);
      EXPECT_NEAR(superelliptic_blend(fa, fb, b), 0.0, 1e-12) << "p=" << p << " ga=" << ga;
      // and it changes sign across it
      EXPECT_LT(superelliptic_blend(fa * 0.9, fb * 0.9, b), 0) << p;
      EXPECT_GT(superelliptic_blend(fa * 1.1 + 1e-3, fb * 1.1 + 1e-3, b), 0) << p;
    }
  }
}

TEST(Blend, LargeDegreeTendsToThePlainUnion) {
  test::Random rng(9);
  for (int i = 0; i < 1000; ++i) {
    const double fa = rng.uniform(-0.5, 1), fb = rng.uniform(-0.5, 1);
    EXPECT_NEAR(blended_union(fa, fb, {0.5, 0.5, 200}), std::min(fa, fb), 0.01);
  }
}

TEST(Blend, DistanceUnderestimateClaimIsTestedNumerically) {
  // The paper claims the blend of distance underestimates is one. Two half-spaces whose
  // gradients align in the blend region show that f_AB's slope reaches 2^(1/p) there, so
  // f_AB alone overestimates distance; asperity's Lipschitz rule accounts for it and sphere
  // tracing divides by the rule's bound.
  const Field a = Field::x(), b = Field::x() * 0.8 + Field::y() * 0.6;  // unit-slope planes
  for (double p : {1.0, 2.0, 4.0, 8.0}) {
    const BlendParams bp{0.5, 0.5, p};
    const Field f = blended_union(a, b, bp);
    const Box d{{-0.3, -0.3, -1}, {0.6, 0.6, 1}};
    const double bound = lipschitz_bound(f, d);
    PointEvaluator ev(compile(f));
    test::Random rng(10);
    double worst = 0;
    for (int i = 0; i < 100000; ++i) worst = std::max(worst, length(ev.gradient(rng.in_box(d)).d));
    EXPECT_LE(worst, bound) << p;
    EXPECT_GT(worst, 1.0) << "p=" << p << ": the blend is steeper than its components";
    std::printf("blend p=%g: largest slope %.3f, bound %.3f\n", p, worst, bound);
  }
}

// The rule in lipschitz.h is a proof; here sampling checks it from below. Gradients of the
// blended union are sampled where the blend is active, for equal and unequal radii (Figure 4
// uses 0.03 and 0.24), aligned and crossing operands. The bound must hold at every sample,
// and for equal radii it must be tight: two copies of one unit plane reach
// ‖(1, 1)‖_p = 2^(1/p) everywhere in the blend.
TEST(Blend, LipschitzBoundHoldsForEveryDegreeAndRadii) {
  const Field plane_a = Field::x(), plane_b = Field::x() * 0.8 + Field::y() * 0.6;
  const Field ball = sphere(0.5, {0, 0, 0}), slab = Field::y() + 0.4;
  struct Case {
    Field a, b;
    double ra, rb;
    bool aligned;
  };
  const std::vector<Case> cases{
      {plane_a, Field::x(), 0.5, 0.5, true}, {plane_a, plane_b, 0.5, 0.5, false},
      {ball, slab, 0.4, 0.4, false},         {plane_a, plane_b, 0.03, 0.24, false},
      {ball, slab, 0.4, 0.1, false},         {plane_a, plane_b, 0.5, 4, false}};
  const Box d{{-1, -1, -1}, {1, 1, 1}};
  for (double p : {1.0, 1.5, 2.0, 4.0, 8.0}) {
    for (const Case& c : cases) {
      const Field f = blended_union(c.a, c.b, {c.ra, c.rb, p});
      const double bound = lipschitz_bound(f, d);
      PointEvaluator ev(compile(f));
      test::Random rng(11);
      double worst = 0;
      for (int i = 0; i < 200000; ++i)
        worst = std::max(worst, length(ev.gradient(rng.in_box(d)).d));
      EXPECT_LE(worst, bound) << "p=" << p << " ra=" << c.ra << " rb=" << c.rb;
      // 2 % covers the samples missing the exact maximum at the blend's diagonal.
      if (c.aligned) EXPECT_LE(bound, 1.02 * worst) << "p=" << p << ": the bound loosened";
      std::printf("p=%g ra=%g rb=%g: largest sampled slope %.4f, bound %.4f\n", p, c.ra, c.rb,
                  worst, bound);
    }
  }
}

TEST(Blend, DegreeBelowOneHasNoBound) {
  // At p = 0.5 difference quotients near f_A = r_A reach 1.5e7 where a grid search gave 8 400.
  EXPECT_EQ(blend_lipschitz({1, 1, 0.5}, 1, 1, {-1, 1}, {-1, 1}, true),
            std::numeric_limits<double>::infinity());
  const Field f = blended_union(Field::x(), Field::y(), {1, 1, 0.5});
  EXPECT_EQ(lipschitz_bound(f, {{-1, -1, -1}, {1, 1, 1}}), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace asperity
