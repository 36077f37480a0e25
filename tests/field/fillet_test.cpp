// The fillet unions (field/fillet.h): the properties the evaluators, the bounds and region
// pruning rely on, each checked against a case that breaks it.
#include "asperity/field/fillet.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <numbers>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/prune.h"
#include "asperity/eval/slope.h"
#include "asperity/eval/tape.h"
#include "asperity/field/blend.h"
#include "asperity/field/shapes.h"
#include "support.h"

namespace asperity {
namespace {

using test::Random;

const Field X = Field::x(), Y = Field::y();

TEST(Fillet, OutsideItsBandItIsTheMinBitForBit) {
  Random rng(41);
  for (int i = 0; i < 100000; ++i) {
    const double a = rng.uniform(-3, 3), b = rng.uniform(-3, 3);
    if (!(a < 0.5 && b < 0.5)) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(round_union(a, b, 0.5)),
                std::bit_cast<std::uint64_t>(semantics::min(a, b)));
    }
    if (std::abs(a - b) >= 0.6) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(smooth_union(a, b, 0.6)),
                std::bit_cast<std::uint64_t>(semantics::min(a, b)));
    }
  }
}

TEST(Fillet, RoundUnionOfCrossingPlanesIsTheRollingBallsCircle) {
  // f_A = x and f_B = y are the distances to two planes at a right angle: the fillet of
  // radius r is the quarter circle centred at (r, r), tangent to both at distance r.
  const double r = 0.3;
  for (double t = 0.01; t < std::numbers::pi / 2; t += 0.01) {
    const double a = r - r * std::cos(t), b = r - r * std::sin(t);
    EXPECT_NEAR(round_union(a, b, r), 0.0, 1e-15) << t;
  }
  // The smooth union of width k fills the corner to depth k/4 along the diagonal.
  EXPECT_NEAR(smooth_union(0.15, 0.15, 0.6), 0.0, 1e-15);
}

// C¹: across the band's edge the partials (the dual's derivatives with respect to a and b)
// are continuous. The superelliptic blend of degree 1, a chamfer, is not: its partials jump
// at g = 0 (the edge of a radius of influence), which the same measure must catch.
TEST(Fillet, PartialsAreContinuousAcrossTheBandEdge) {
  const auto partial_jump = [](auto&& f, double a_edge, double b) {
    const auto grad = [&](double a) {
      const Dual g = f(Dual{a, {1, 0, 0}}, Dual{b, {0, 1, 0}});
      return Vec3{g.d.x, g.d.y, 0};
    };
    return length(grad(a_edge - 1e-9) - grad(a_edge + 1e-9));
  };
  for (double b : {-0.2, 0.0, 0.1, 0.3}) {
    // the round union's band ends at a = r; the smooth union's at a − b = k
    EXPECT_LT(partial_jump([](Dual a, Dual c) { return round_union(a, c, 0.5); }, 0.5, b), 1e-4)
        << b;
    EXPECT_LT(partial_jump([](Dual a, Dual c) { return smooth_union(a, c, 0.6); }, b + 0.6, b),
              1e-6)
        << b;
  }
  const auto chamfer = [](Dual a, Dual c) { return blended_union(a, c, {0.5, 0.5, 1}); };
  EXPECT_GT(partial_jump(chamfer, 0.5, 0.1), 0.5) << "the measure must see a chamfer's kink";
}

TEST(Fillet, PartialsLieInTheirEnclosuresAndTheUnitRange) {
  Random rng(42);
  for (const Op op : {Op::RoundUnion, Op::SmoothUnion}) {
    for (int i = 0; i < 20000; ++i) {
      const double a0 = rng.uniform(-1, 1), b0 = rng.uniform(-1, 1);
      const Interval a(a0, a0 + rng.uniform(0, 0.4)), b(b0, b0 + rng.uniform(0, 0.4));
      const FilletPartials w = fillet_partials(op, a, b, 0.5);
      const double fa = rng.uniform(a.lo, a.hi), fb = rng.uniform(b.lo, b.hi);
      const Dual g = fillet_union(op, Dual{fa, {1, 0, 0}}, Dual{fb, {0, 1, 0}}, 0.5);
      ASSERT_TRUE(w.da.contains(g.d.x) && w.db.contains(g.d.y))
          << op_name(op) << " at (" << fa << ", " << fb << "): (" << g.d.x << ", " << g.d.y
          << ") outside [" << w.da.lo << ", " << w.da.hi << "] x [" << w.db.lo << ", " << w.db.hi
          << "]";
      ASSERT_TRUE(fillet_interval(op, a, b, 0.5).contains(fillet_union(op, fa, fb, 0.5)));
    }
  }
}

// Sampled slopes never exceed the bound, and the bound is tight where it can be: the round
// union of a plane with a copy of itself shifted by r/2 has slope sqrt(2)·cos(π/4 − θ), up
// to sqrt(2) along the diagonal of its band; the smooth union stays 1-Lipschitz.
TEST(Fillet, LipschitzBoundsHoldAndAreTight) {
  struct Case {
    const char* name;
    Field f;
    double tight;  // the largest slope, where known
  };
  const Field crossing_b = X * 0.6 + Y * 0.8;
  const std::vector<Case> cases{
      {"round, parallel", round_union(X, X - 0.25, 0.5), std::sqrt(2.0)},
      {"round, crossing", round_union(X, crossing_b, 0.5), 0},
      {"round, spheres", round_union(sphere(0.5, {}), sphere(0.4, {0.7, 0, 0}), 0.3), 0},
      {"smooth, parallel", smooth_union(X, X - 0.25, 0.6), 1.0},
      {"smooth, crossing", smooth_union(X, crossing_b, 0.6), 0},
  };
  const Box d{{-1, -1, -1}, {1, 1, 1}};
  for (const Case& c : cases) {
    const double bound = lipschitz_bound(c.f, d);
    PointEvaluator ev(compile(c.f));
    Random rng(43);
    double worst = 0;
    for (int i = 0; i < 100000; ++i) worst = std::max(worst, length(ev.gradient(rng.in_box(d)).d));
    EXPECT_LE(worst, bound * (1 + 1e-12)) << c.name;
    // 1 % covers the samples missing the exact maximum.
    if (c.tight > 0) {
      EXPECT_LE(bound, 1.01 * worst) << c.name << ": the bound loosened";
    }
    std::printf("%s: largest sampled slope %.4f, bound %.4f\n", c.name, worst, bound);
  }
  // Over a box the band cannot reach, the round union is a min: the operands' bound.
  EXPECT_DOUBLE_EQ(fillet_lipschitz(Op::RoundUnion, 1, 1, {0.6, 2}, {-1, 1}, 0.5), 1.0);
  EXPECT_NEAR(fillet_lipschitz(Op::RoundUnion, 1, 1, {-1, 1}, {-1, 1}, 0.5), std::sqrt(2.0), 1e-12);
}

TEST(Fillet, SegmentSlopesHoldTheDirectionalDerivative) {
  const Field f = round_union(sphere(0.5, {}), sphere(0.4, {0.7, 0, 0}), 0.3);
  const Field g = smooth_union(sphere(0.5, {}), X * 0.6 + Y * 0.8 - 0.3, 0.4);
  Random rng(44);
  for (const Field& field : {f, g}) {
    SlopeEvaluator slopes(compile_ssa(field));
    PointEvaluator ev(compile(field));
    for (int i = 0; i < 3000; ++i) {
      const Box box = rng.sub_box({{-1, -1, -1}, {1.5, 1, 1}}, 0.3);
      const Vec3 dir = rng.direction();
      const SlopeInterval s = slopes.over(box, dir);
      for (int k = 0; k < 8; ++k) {
        const Vec3 p = rng.in_box(box);
        const double dd = dot(ev.gradient(p).d, dir);
        ASSERT_TRUE(s.slope.contains(dd))
            << dd << " outside [" << s.slope.lo << ", " << s.slope.hi << "]";
        ASSERT_TRUE(s.value.contains(ev.value(p)));
      }
    }
  }
}

// Where the band cannot reach a box, region pruning turns the fillet into a min, and the
// pruned tape keeps every value bit for bit; where it can, the fillet stays.
TEST(Fillet, PruningDropsTheBandWhereItCannotReach) {
  // Two balls 0.3 apart: the band (both within 0.3) lies between them.
  const Field f = round_union(sphere(0.5, {}), sphere(0.4, {1.2, 0, 0}), 0.3);
  const Tape ssa = compile_ssa(f);
  Pruner pruner;
  const Box far{{-1, -0.6, -0.6}, {-0.4, 0.6, 0.6}};  // 1.2 or more from the second ball
  const Tape pruned = pruner.prune(ssa, far);
  EXPECT_EQ(pruned.listing().find("round_union"), std::string::npos) << pruned.listing();
  PointEvaluator full(compile(f)), short_tape(pruned);
  Random rng(45);
  for (int i = 0; i < 10000; ++i) {
    const Vec3 p = rng.in_box(far);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(full.value(p)),
              std::bit_cast<std::uint64_t>(short_tape.value(p)));
  }
  const Box between{{0.5, -0.1, -0.1}, {0.8, 0.1, 0.1}};
  EXPECT_NE(pruner.prune(ssa, between).listing().find("round_union"), std::string::npos);
}

}  // namespace
}  // namespace asperity
