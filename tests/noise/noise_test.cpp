// Gradient noise: its range and period, float/double agreement of the lattice hash, and
// the Lipschitz constant against the largest gradient a search can find.
#include "asperity/noise/noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "asperity/eval/lipschitz.h"
#include "asperity/noise/fbm.h"
#include "asperity/noise/noise_batch.h"
#include "support.h"

namespace asperity {
namespace {

using test::Random;

// Hill-climb |∇n| from the best of many random starts (analytic gradients).
double largest_sampled_gradient(PointEvaluator& ev, int starts, std::uint64_t seed) {
  Random rng(seed);
  const Box period{{0, 0, 0}, {289, 289, 289}};
  std::vector<std::pair<double, Vec3>> best;
  for (int i = 0; i < 100000; ++i) {
    const Vec3 p = rng.in_box(period);
    best.emplace_back(length(ev.gradient(p).d), p);
  }
  std::sort(best.begin(), best.end(), [](auto& a, auto& b) { return a.first > b.first; });
  double top = 0;
  for (int s = 0; s < starts; ++s) {
    auto [g, p] = best[s];
    for (double step = 0.05; step > 1e-6;) {
      const Vec3 q = p + rng.direction() * step;
      const double gq = length(ev.gradient(q).d);
      if (gq > g) {
        g = gq;
        p = q;
      } else
        step *= 0.9;
    }
    top = std::max(top, g);
  }
  return top;
}

TEST(Noise, SingleOctaveBoundIsSoundAndWithinTwentyPercent) {
  PointEvaluator ev(compile(noise()));
  const double sampled = largest_sampled_gradient(ev, 200, 11);
  EXPECT_LE(sampled, kNoiseLipschitz);
  // The constant bounds every choice of corner gradients (whose supremum is ≥ 3.75) and this
  // hash reaches 3.30, so the bound is 1.15× the largest gradient found; 1.2 catches a
  // constant loosened beyond what the proof needs (the old search gave 3.4, 1.03×).
  EXPECT_LE(kNoiseLipschitz, 1.2 * sampled) << "sampled max " << sampled;
  RecordProperty("sampled_max_gradient", std::to_string(sampled));
  std::printf("noise: bound %.4f, largest sampled gradient %.4f, ratio %.3f\n", kNoiseLipschitz,
              sampled, kNoiseLipschitz / sampled);
}

TEST(Noise, FbmBoundOverSampledMaximum) {
  // For fBm the octave sum is looser (the octaves' peaks rarely align): report the ratio.
  for (int octaves : {4, 8}) {
    const Field f = fbm({octaves, 0.5, 2, 1, 1, 0});
    const Box d{{0, 0, 0}, {8, 8, 8}};
    const double bound = lipschitz_bound(f, d);
    PointEvaluator ev(compile(f));
    Random rng(5);
    double sampled = 0;
    for (int i = 0; i < 200000; ++i)
      sampled = std::max(sampled, length(ev.gradient(rng.in_box(d)).d));
    EXPECT_LE(sampled, bound);
    std::printf("fbm %d octaves: bound %.3f, sampled max %.3f, bound/sampled %.2f\n", octaves,
                bound, sampled, bound / sampled);
  }
}

TEST(Noise, RangeAndZerosAtLatticePoints) {
  Random rng(6);
  double peak = 0;
  for (int i = 0; i < 200000; ++i) {
    const Vec3 p = rng.in_box({{-100, -100, -100}, {100, 100, 100}});
    peak = std::max(peak, std::abs(gradient_noise(p.x, p.y, p.z)));
  }
  EXPECT_LE(peak, kNoiseRange);
  EXPECT_GT(peak, 0.5);                             // not degenerate
  EXPECT_EQ(gradient_noise(3.0, -7.0, 12.0), 0.0);  // gradient noise vanishes on the lattice
}

TEST(Noise, PeriodIs289) {
  Random rng(7);
  for (int i = 0; i < 1000; ++i) {
    const double x = std::floor(rng.uniform(-50, 50)) + 0.25, y = rng.uniform(-50, 50),
                 z = rng.uniform(-50, 50);
    // fx is exact for x = k + 0.25, so the two values agree to rounding of y and z only.
    EXPECT_NEAR(gradient_noise(x, y, z), gradient_noise(x + 289, y, z), 1e-12);
  }
}

TEST(Noise, FloatAndDoubleAgreeToFloatPrecision) {
  // The hash is exact in float (integers below 2^24): the two differ only by rounding.
  Random rng(8);
  double worst = 0;
  for (int i = 0; i < 100000; ++i) {
    const Vec3 p = rng.in_box({{-20, -20, -20}, {20, 20, 20}});
    const float fx = float(p.x), fy = float(p.y), fz = float(p.z);
    const double exact = gradient_noise(double(fx), double(fy), double(fz));
    worst = std::max(worst, std::abs(double(gradient_noise(fx, fy, fz)) - exact));
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(Noise, SimdBatchIsTheScalarFloatNoiseBitForBit) {
  // The batch evaluator's noise runs many lanes at once on the CPU's widest instruction set
  // (chosen at run time) and must give the bits of gradient_noise<float>, lane by lane:
  // every kernel this CPU can run (the baseline, and AVX2 and AVX-512 where present), at
  // test::lattice_hash_points (random, and the cases that take other paths).
  const auto [x, y, z] = test::lattice_hash_points(21);
  const LatticeShift shift{37, 71, 13};
  const auto kernels = detail::noise_kernels();
  ASSERT_FALSE(kernels.empty());
  std::printf("batch noise kernels on this CPU: %zu (chosen: %s)\n", kernels.size(),
              detail::noise_kernel_name());
  int differ = 0;
  for (const detail::NoiseKernel& kernel : kernels) {
    std::vector<float> got(x.size());
    kernel.run(x.data(), y.data(), z.data(), got.data(), x.size(), shift);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const float want = gradient_noise(x[i], y[i], z[i], shift);
      if (std::memcmp(&got[i], &want, sizeof want) == 0 || (std::isnan(got[i]) && std::isnan(want)))
        continue;
      if (++differ <= 5)
        ADD_FAILURE() << kernel.name << " at (" << x[i] << ", " << y[i] << ", " << z[i]
                      << "): " << got[i] << ", scalar " << want;
    }
  }
  // And the entry point the batch evaluator calls.
  std::vector<float> dispatched(x.size());
  gradient_noise_batch(x.data(), y.data(), z.data(), dispatched.data(), x.size(), shift);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const float want = gradient_noise(x[i], y[i], z[i], shift);
    differ += !(std::memcmp(&dispatched[i], &want, sizeof want) == 0 ||
                (std::isnan(dispatched[i]) && std::isnan(want)));
  }
  EXPECT_EQ(differ, 0);
}

TEST(Noise, SimdDualBatchIsTheScalarDualNoiseBitForBit) {
  // The gradient batch's noise (double lanes of dual numbers) must give the bits of
  // gradient_noise<Dual> for every kernel: value and all three derivatives, with inputs whose
  // derivatives are not the unit axes (a scaled, rotated noise's chain rule), including the
  // signed zeros a derivative picks up, and the special coordinates of the float test above.
  Random rng(22);
  std::vector<Dual> x, y, z;
  const double special[] = {0.0,    -0.0,      1.0,        -1.0,      288.0,     289.0,
                            -289.0, 1 - 1e-16, -1 + 1e-16, 8388607.0, 8388608.0, -8388609.0,
                            3e9,    INFINITY,  -INFINITY,  NAN,       1e-300};
  for (int i = 0; i < 20011; ++i) {
    const Vec3 p = rng.in_box({{-300, -300, -300}, {300, 300, 300}});
    const Vec3 a = rng.direction() * 3.0, b = rng.direction(), c{0, -0.0, i % 5 == 0 ? 0.0 : 2.0};
    x.push_back(Dual(p.x, a)), y.push_back(Dual(p.y, b)), z.push_back(Dual(p.z, c));
    if (i % 97 == 0) x.back().v = special[(i / 97) % std::size(special)];
    if (i % 89 == 0) y.back().v = std::floor(y.back().v);
  }
  const LatticeShift shift{37, 71, 13};
  auto same = [](double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
  };
  int differ = 0;
  auto check = [&](const char* name, const std::vector<Dual>& got) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const Dual want = gradient_noise(x[i], y[i], z[i], shift);
      if (same(got[i].v, want.v) && same(got[i].d.x, want.d.x) && same(got[i].d.y, want.d.y) &&
          same(got[i].d.z, want.d.z))
        continue;
      if (++differ <= 5)
        ADD_FAILURE() << name << " at (" << x[i].v << ", " << y[i].v << ", " << z[i].v
                      << "): " << got[i].v << " " << got[i].d.x << " " << got[i].d.y << " "
                      << got[i].d.z << ", scalar " << want.v << " " << want.d.x << " " << want.d.y
                      << " " << want.d.z;
    }
  };
  for (const detail::NoiseKernel& kernel : detail::noise_kernels()) {
    std::vector<Dual> got(x.size());
    kernel.run_dual(x.data(), y.data(), z.data(), got.data(), x.size(), shift);
    check(kernel.name, got);
  }
  std::vector<Dual> dispatched(x.size());
  gradient_noise_batch(x.data(), y.data(), z.data(), dispatched.data(), x.size(), shift);
  check("dispatched", dispatched);
  EXPECT_EQ(differ, 0);
}

}  // namespace
}  // namespace asperity
