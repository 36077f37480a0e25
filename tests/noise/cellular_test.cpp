// Cellular (Worley) noise, the primitive of core/primitives/cellular.cpp: its searches and
// batch kernels agree bit for bit, its derived Lipschitz bounds hold and are tight, it is
// continuous across the lattice's faces (which holds only if the 27-cell search finds the true
// nearest two points), its gradient and intervals agree with its values, and the scene language
// checks its arguments.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/noise/cellular.h"
#include "asperity/noise/noise_batch.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

Field field_of(const std::string& expression) {
  const Scene s = parse_scene("[fields]\nsurface = \"" + expression + "\"\n", "cellular.toml");
  return *s.surface;
}

struct Kind {
  const char* expression;
  double lambda;  // the derived bound per unit of frequency
};
const Kind kKinds[] = {{"cellular(kind = 'f1')", 1}, {"cellular(kind = 'f2-f1', seed = 5)", 2}};

// The largest gradient at random points comes within 1.2× of the bound and never exceeds it
// (the bound is derived: F1 is a distance, F2 − F1 a difference of two).
TEST(CellularNoise, SampledGradientsStayWithinTheBoundAndReach1Point2xOfIt) {
  for (const Kind& k : kKinds) {
    const Field f = field_of(k.expression);
    const Box domain{{-6, -6, -6}, {6, 6, 6}};
    EXPECT_NEAR(lipschitz_bound(f, domain), k.lambda, 1e-9 * k.lambda)
        << k.expression;  // spectral_norm rounds up
    PointEvaluator ev(compile(f));
    test::Random rng(7);
    double largest = 0;
    for (int i = 0; i < 40000; ++i)
      largest = std::max(largest, length(ev.gradient(rng.in_box(domain)).d));
    EXPECT_LE(largest, k.lambda * (1 + 1e-12)) << k.expression;
    EXPECT_GE(largest, k.lambda / 1.2) << k.expression;  // the tightness bar
  }
}

// Pairs of points 1e-6 apart on both sides of a lattice face (where the searched block of
// cells changes) differ by at most λ times their distance. A search that missed a nearer
// point outside its 27 cells would jump there: with a jitter margin of 0 instead of 0.27
// (feature points anywhere in their cell, which 27 cells cannot serve exactly), 4 (F1) and
// 170 (F2 − F1) of these pairs jump (tried 2026-12-17), so the check can fail. (At 0.1 none
// did; the proof in noise/cellular.h needs 0.268.)
TEST(CellularNoise, ContinuousAcrossTheLatticeFaces) {
  for (const Kind& k : kKinds) {
    PointEvaluator ev(compile(field_of(k.expression)));
    test::Random rng(11);
    int jumps = 0;
    for (int i = 0; i < 200000; ++i) {
      // Near a corner of the lattice, where the own cell's point can be farthest, on a face.
      Vec3 p;
      for (int a = 0; a < 3; ++a) p[a] = std::round(rng.uniform(-20, 20)) + rng.uniform(-0.2, 0.2);
      const int axis = i % 3;
      p[axis] = std::round(p[axis]);
      Vec3 a = p, b = p;
      a[axis] -= 5e-7, b[axis] += 5e-7;
      // The values round to a few ulps of the coordinates (|x| ≤ 20): 1e-12 covers that.
      if (std::abs(ev.value(a) - ev.value(b)) > k.lambda * 1e-6 + 1e-12) ++jumps;
    }
    EXPECT_EQ(jumps, 0) << k.expression;
  }
}

TEST(CellularNoise, GradientMatchesFiniteDifferencesAndValuesExactly) {
  for (const Kind& k : kKinds) {
    const Field f = field_of(k.expression);
    PointEvaluator ev(compile(f));
    test::Random rng(13);
    int compared = 0;
    for (int i = 0; i < 2000; ++i) {
      const Vec3 p = rng.in_box({{-4, -4, -4}, {4, 4, 4}});
      const Dual d = ev.gradient(p);
      ASSERT_EQ(d.v, ev.value(p)) << "the dual's value is the exact value, bit for bit";
      // Away from the kinks (where the nearest points change) the derivative is smooth.
      const Vec3 fd = test::finite_difference_gradient(ev, p, 1e-5);
      const Vec3 fd2 = test::finite_difference_gradient(ev, p, 2e-5);
      if (length(fd - fd2) > 1e-6) continue;
      ++compared;
      EXPECT_NEAR(length(d.d - fd), 0, 1e-6)
          << k.expression << " at " << p.x << ", " << p.y << ", " << p.z;
    }
    EXPECT_GT(compared, 1800) << "most points lie away from the kinks";
  }
}

// The values-only search (squares, two roots) and the SIMD batch kernels of every
// instruction set this CPU has give the full search's f1 and f2 bit for bit (the batch
// rounded once to float, as the default batch path rounds value()), at the noise kernels'
// test points (test::lattice_hash_points).
TEST(CellularNoise, DistancesAndSimdBatchAreTheFullSearchBitForBit) {
  const auto same = [](double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
  };
  const auto [x, y, z] = test::lattice_hash_points(17);
  const LatticeShift shift{53, 97, 29};
  int differ = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const CellularNearest n = cellular_nearest({x[i], y[i], z[i]}, shift);
    const CellularDistances d = cellular_distances({x[i], y[i], z[i]}, shift);
    if (!same(d.f1, n.f1) || !same(d.f2, n.f2))
      if (++differ <= 5) ADD_FAILURE() << "distances at " << x[i] << ", " << y[i] << ", " << z[i];
  }
  for (const detail::NoiseKernel& kernel : detail::noise_kernels())
    for (const bool gap : {false, true}) {
      std::vector<float> got(x.size());
      kernel.run_cellular(x.data(), y.data(), z.data(), got.data(), x.size(), shift, gap);
      for (std::size_t i = 0; i < x.size(); ++i) {
        const CellularNearest n = cellular_nearest({x[i], y[i], z[i]}, shift);
        const float want = static_cast<float>(gap ? n.f2 - n.f1 : n.f1);
        if (!same(got[i], want) && ++differ <= 5)
          ADD_FAILURE() << kernel.name << (gap ? " f2-f1" : " f1") << " at (" << x[i] << ", "
                        << y[i] << ", " << z[i] << "): " << got[i] << ", scalar " << want;
      }
    }
  EXPECT_EQ(differ, 0);
}

TEST(CellularNoise, IntervalsHoldEveryValueInTheirBox) {
  for (const Kind& k : kKinds) {
    PointEvaluator ev(compile(field_of(k.expression)));
    test::Random rng(17);
    for (int b = 0; b < 200; ++b) {
      const Box box = rng.sub_box({{-8, -8, -8}, {8, 8, 8}}, b % 2 ? 0.05 : 1.5);
      const Interval iv = ev.interval(box);
      EXPECT_LE(iv.width(), 2 * k.lambda * length(box.size()) + 1e-12)
          << "as tight as the bound allows";
      for (int i = 0; i < 50; ++i) {
        const Vec3 p = rng.in_box(box);
        const double v = ev.value(p);
        EXPECT_TRUE(iv.contains(v)) << v << " outside [" << iv.lo << ", " << iv.hi << "]";
      }
    }
  }
}

TEST(CellularNoise, SeedsAndKindsAreDistinctFieldsAndEqualCallsTheSame) {
  EXPECT_EQ(field_of("cellular(3, seed = 2)"),
            field_of("cellular(frequency = 3, seed = 2, kind = \\\"f1\\\")"));
  EXPECT_FALSE(field_of("cellular(3, seed = 2)") == field_of("cellular(3, seed = 3)"));
  EXPECT_FALSE(field_of("cellular(3)") == field_of("cellular(3, kind = 'f2-f1')"));
}

TEST(CellularNoise, BadArgumentsPointAtTheArgument) {
  struct Bad {
    const char* expression;
    const char* message;
    int column;  // in the expression, 1-based
  };
  for (const Bad& b : {Bad{"cellular(kind = 'f3')", "kind must be \"f1\" or \"f2-f1\"", 17},
                       Bad{"cellular(0)", "frequency must be > 0", 10},
                       Bad{"cellular(kind = 2)", "must be a quoted word", 17},
                       Bad{"cellular(kind = 'f1", "unterminated quoted word", 17},
                       Bad{"1 + 'f1'", "a quoted word cannot be added", 5}}) {
    try {
      field_of(b.expression);
      ADD_FAILURE() << b.expression << " loaded";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(b.message), std::string::npos) << e.what();
      EXPECT_EQ(e.pos().line, 2) << e.what();
      // The expression starts at column 12 of 'surface = "...'
      EXPECT_EQ(e.pos().column, 11 + b.column) << e.what();
    }
  }
}

}  // namespace
}  // namespace asperity
