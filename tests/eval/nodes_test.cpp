// Every node kind (and the sugar built from them) answers every question correctly:
// value against a closed form, forward-mode gradient against a sixth-order finite
// difference, interval soundness on 10⁴ random boxes, and a Lipschitz bound that no
// difference quotient of 10⁵ random pairs exceeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>

#include "asperity/eval/lipschitz.h"
#include "asperity/field/shapes.h"
#include "asperity/noise/fbm.h"
#include "asperity/noise/noise.h"
#include "support.h"

namespace asperity {
namespace {

using test::Random;

const Field X = Field::x(), Y = Field::y(), Z = Field::z();

struct NodeCase {
  std::string name;
  Field field;
  std::function<double(Vec3)> reference;  // closed form of the value
  Box domain{{-2, -2, -2}, {2, 2, 2}};
};

double box_sdf(Vec3 p, Vec3 half) {
  const Vec3 q{std::abs(p.x) - half.x, std::abs(p.y) - half.y, std::abs(p.z) - half.z};
  const Vec3 m{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
  return length(m) + std::min(std::max({q.x, q.y, q.z}), 0.0);
}

double segment_distance(Vec3 p, Vec3 a, Vec3 b) {
  const Vec3 ab = b - a;
  const double t = std::clamp(dot(p - a, ab) / dot(ab, ab), 0.0, 1.0);
  return length(p - (a + ab * t));
}

double blend_ref(double fa, double fb, double ra, double rb, double p) {
  const double ga = std::max(1 - fa / ra, 0.0), gb = std::max(1 - fb / rb, 0.0);
  if (ga + gb == 0) return std::min(fa, fb);
  return (ra * ga + rb * gb) / (ga + gb) * (1 - std::pow(std::pow(ga, p) + std::pow(gb, p), 1 / p));
}

double round_ref(double fa, double fb, double r) {
  return fa < r && fb < r ? r - std::hypot(r - fa, r - fb) : std::min(fa, fb);
}

double smooth_ref(double fa, double fb, double k) {
  const double h = std::max(k - std::abs(fa - fb), 0.0) / k;
  return std::min(fa, fb) - h * h * k / 4;
}

std::vector<NodeCase> cases() {
  const Box positive{{0.1, 0.1, 0.1}, {3, 3, 3}};
  const BlendParams bp{0.5, 0.8, 4};
  const Field a = sphere(1.0, {-0.5, 0, 0}), b = sphere(0.8, {0.6, 0.1, 0});
  const auto fa = [](Vec3 p) { return length(p - Vec3{-0.5, 0, 0}) - 1; };
  const auto fb = [](Vec3 p) { return length(p - Vec3{0.6, 0.1, 0}) - 0.8; };
  const Mat3 rot = rotation({1, 2, 0.5}, 0.7);
  std::vector<NodeCase> c = {
      {"x", X, [](Vec3 p) { return p.x; }},
      {"y", Y, [](Vec3 p) { return p.y; }},
      {"z", Z, [](Vec3 p) { return p.z; }},
      {"const", Field(1.5) + X * 0.0, [](Vec3) { return 1.5; }},
      {"neg", -(X * Y), [](Vec3 p) { return -(p.x * p.y); }},
      {"abs", abs(X - Y), [](Vec3 p) { return std::abs(p.x - p.y); }},
      {"sqrt", sqrt(X + Y), [](Vec3 p) { return std::sqrt(p.x + p.y); }, positive},
      {"square", square(X - Z), [](Vec3 p) { return (p.x - p.z) * (p.x - p.z); }},
      {"sin", sin(X * 3.0 + Y), [](Vec3 p) { return std::sin(p.x * 3 + p.y); }},
      {"cos", cos(Y * 2.0 - Z), [](Vec3 p) { return std::cos(p.y * 2 - p.z); }},
      {"exp", exp(X * 0.5), [](Vec3 p) { return std::exp(p.x * 0.5); }},
      {"log", log(X * Y), [](Vec3 p) { return std::log(p.x * p.y); }, positive},
      {"floor", floor(X * 2.0), [](Vec3 p) { return std::floor(p.x * 2); }},
      {"add", X + Y * Z, [](Vec3 p) { return p.x + p.y * p.z; }},
      {"sub", X - Y * Z, [](Vec3 p) { return p.x - p.y * p.z; }},
      {"mul", X * Y, [](Vec3 p) { return p.x * p.y; }},
      {"div", X / (Y + 3.0), [](Vec3 p) { return p.x / (p.y + 3); }, {{-2, -2, -2}, {2, 2, 2}}},
      {"min", min(X, Y * 2.0), [](Vec3 p) { return std::min(p.x, p.y * 2); }},
      {"max", max(X, Y * 2.0), [](Vec3 p) { return std::max(p.x, p.y * 2); }},
      {"atan2", atan2(Y, X), [](Vec3 p) { return std::atan2(p.y, p.x); }, positive},
      {"select", select(X, Y, Z), [](Vec3 p) { return p.x < 0 ? p.y : p.z; }},
      {"length2", length(X, Y * 2.0), [](Vec3 p) { return std::hypot(p.x, 2 * p.y); }},
      {"length3", length(X, Y, Z), [](Vec3 p) { return length(p); }},
      {"remap", remap(sin(X) * Y, Y * 2.0, X + Z, Z),
       [](Vec3 p) { return std::sin(2 * p.y) * (p.x + p.z); }},
      {"noise", gradient_noise_field(), [](Vec3 p) { return gradient_noise(p.x, p.y, p.z); }},
      {"blend", blend_term(a, b, bp), [=](Vec3 p) { return blend_ref(fa(p), fb(p), 0.5, 0.8, 4); }},
      {"blend_union", blended_union(a, b, bp),
       [=](Vec3 p) {
         return std::min({fa(p), fb(p), blend_ref(fa(p), fb(p), 0.5, 0.8, 4)});
       }},
      {"round_union", round_union(a, b, 0.5), [=](Vec3 p) { return round_ref(fa(p), fb(p), 0.5); }},
      {"smooth_union", smooth_union(a, b, 0.6),
       [=](Vec3 p) { return smooth_ref(fa(p), fb(p), 0.6); }},
      {"lipschitz_hint", lipschitz_hint(X * 2.0 + Y, 3.0), [](Vec3 p) { return 2 * p.x + p.y; }},
      // sugar: shapes, transforms, noise
      {"sphere", sphere(1.2, {0.1, 0.2, 0.3}),
       [](Vec3 p) {
         return length(p - Vec3{0.1, 0.2, 0.3}) - 1.2;
       }},
      {"box", box({1.0, 2.0, 0.6}),
       [](Vec3 p) {
         return box_sdf(p, {0.5, 1.0, 0.3});
       }},
      {"plane", plane({1, 2, 2}, 0.5),
       [](Vec3 p) {
         return dot(p, Vec3{1, 2, 2}) / 3 - 0.5;
       }},
      {"cylinder", cylinder(0.5, {0, 0, 1}), [](Vec3 p) { return std::hypot(p.x, p.y) - 0.5; }},
      {"capped_cylinder", capped_cylinder(0.4, {0, -1, 0}, {0, 1, 0}),
       [](Vec3 p) {
         const double dr = std::hypot(p.x, p.z) - 0.4, dh = std::abs(p.y) - 1;
         return std::hypot(std::max(dr, 0.0), std::max(dh, 0.0)) + std::min(std::max(dr, dh), 0.0);
       }},
      {"torus", torus(1.0, 0.3),
       [](Vec3 p) { return std::hypot(std::hypot(p.x, p.z) - 1, p.y) - 0.3; }},
      {"capsule", capsule({-1, 0, 0}, {1, 0.5, 0}, 0.3),
       [](Vec3 p) {
         return segment_distance(p, {-1, 0, 0}, {1, 0.5, 0}) - 0.3;
       }},
      {"translate", translate(sphere(1.0), {0.5, 0, 0}),
       [](Vec3 p) {
         return length(p - Vec3{0.5, 0, 0}) - 1;
       }},
      {"scale", scale(sphere(1.0), {2, 1, 1}),
       [](Vec3 p) {
         return length(Vec3{p.x / 2, p.y, p.z}) - 1;
       }},
      {"rotate", rotate(box({1.0, 0.5, 0.8}), {1, 2, 0.5}, 0.7),
       [=](Vec3 p) {
         return box_sdf(transpose(rot) * p, {0.5, 0.25, 0.4});
       }},
      {"stretch", stretch(gradient_noise_field(), {0, 1, 0}, 4),
       [](Vec3 p) { return gradient_noise(p.x, p.y / 4, p.z); }},
      {"fbm", fbm({4, 0.5, 2, 2, 0.3, 0}),
       [](Vec3 p) {
         double s = 0, amp = 0.3, f = 2;
         for (int i = 0; i < 4; ++i, amp *= std::pow(2, -0.5), f *= 2)
           s += gradient_noise(p.x * f, p.y * f, p.z * f) * amp;
         return s;
       }},
      {"soft_min", -log(exp(sphere(1.0) * -8.0) + exp(plane({0, 1, 0}, 0.2) * -8.0)) / 8.0,
       [](Vec3 p) {
         return -std::log(std::exp(-8 * (length(p) - 1)) + std::exp(-8 * (p.y - 0.2))) / 8;
       }},
      {"bark", bark({0.05, 16, 2, 0.5, 1.0, {0, 1, 0}, {}}),
       [](Vec3 p) {
         const double th = std::atan2(p.z, p.x), r = std::hypot(p.x, p.z);
         return (0.05 * std::sin(16 * th) + 0.025 * std::sin(32 * th)) * std::min(r, 1.0);
       }},
      // Figure 6's junction with defaults, against the right-angle case written out: the
      // wedge below the branch's axis and beside the trunk's, its apex at (bend, 0.2 − bend).
      {"junction_bark", junction_bark({}),
       [](Vec3 p) {
         const double bend = 0.25, qx = p.x - bend, qy = p.y - 0.2 + bend;
         double wedge;
         if (qx >= 0 && qy <= 0)
           wedge = -(-qy * qx) / (-qy + qx + 1e-300);
         else if (qx >= 0)
           wedge = qy;
         else if (qy <= 0)
           wedge = -qx;
         else
           wedge = std::hypot(qx, qy);
         const double u = bend - wedge, rb = std::hypot(u, p.z), ra = std::hypot(p.x, p.z);
         const double phase = 24 * std::atan2(p.z, p.x) + 12 * std::atan2(p.z, u);
         const double w = std::clamp(rb / 0.22 - 1, 0.0, 1.0);
         const double amplitude = 0.02 + 0.01 * w * w * (3 - 2 * w);
         const double ridges =
             std::sin(phase) + 0.5 * std::sin(2 * phase) + 0.25 * std::sin(4 * phase);
         return amplitude * std::min(ra / 0.5, 1.0) * std::min(rb / 0.22, 1.0) * ridges;
       }},
  };
  return c;
}

class NodeTest : public ::testing::TestWithParam<NodeCase> {};

TEST_P(NodeTest, ValueMatchesClosedForm) {
  const NodeCase& c = GetParam();
  PointEvaluator ev(compile(c.field));
  Random rng(1);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p = rng.in_box(c.domain);
    const double want = c.reference(p);
    // The tape evaluates in its own order (e.g. multiplication by a reciprocal), so allow
    // rounding; the POV-Ray exactness is pinned separately in values_test.
    EXPECT_NEAR(ev.value(p), want, 1e-12 * (1 + std::abs(want)))
        << c.name << " at " << p.x << "," << p.y << "," << p.z;
  }
}

TEST_P(NodeTest, GradientMatchesFiniteDifference) {
  const NodeCase& c = GetParam();
  PointEvaluator ev(compile(c.field));
  Random rng(2);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p = rng.in_box(c.domain);
    // A small step: noise is only C² across lattice cells, so a wide stencil that straddles
    // a cell face loses the sixth order.
    const Vec3 fd = test::finite_difference_gradient(ev, p, 5e-6);
    // Near a kink or jump (abs, min, floor, select...) two step sizes disagree: skip there.
    const Vec3 fd_half = test::finite_difference_gradient(ev, p, 2.5e-6);
    if (length(fd - fd_half) > 1e-7 * (1 + length(fd))) continue;
    ++checked;
    const Dual d = ev.gradient(p);
    EXPECT_NEAR(d.v, ev.value(p), 0) << c.name;
    // 1e-6: at h = 5e-6 the difference is accurate to ~1e-8 (rounding ~1e-11, and the C²
    // joins of noise cells ~h²·|f'''| ≤ 1e-7 at the highest octave tested).
    EXPECT_LT(length(d.d - fd), 1e-6 * (1 + length(fd)))
        << c.name << " at " << p.x << "," << p.y << "," << p.z;
  }
  EXPECT_GT(checked, 1600) << c.name << ": too few smooth points to judge the gradient";
}

TEST_P(NodeTest, IntervalsContainEverySampledValue) {
  const NodeCase& c = GetParam();
  PointEvaluator ev(compile(c.field));
  Random rng(3);
  for (int i = 0; i < 10000; ++i) {
    const Box box = rng.sub_box(c.domain, i % 2 ? 0.05 : 1.0);
    const Interval iv = ev.interval(box);
    for (int k = 0; k < 16; ++k) {
      const Vec3 p = k < 8 ? Vec3{k & 1 ? box.hi.x : box.lo.x, k & 2 ? box.hi.y : box.lo.y,
                                  k & 4 ? box.hi.z : box.lo.z}
                           : rng.in_box(box);
      const double v = ev.value(p);
      if (std::isnan(v)) continue;
      ASSERT_TRUE(iv.contains(v)) << c.name << ": " << v << " outside [" << iv.lo << ", " << iv.hi
                                  << "]";
    }
  }
}

TEST_P(NodeTest, LipschitzBoundHoldsForRandomPairs) {
  const NodeCase& c = GetParam();
  const double lambda = lipschitz_bound(c.field, c.domain);
  // floor and select jump; the bare blend term jumps at g_A = g_B = 0 when r_A ≠ r_B.
  if (c.name == "floor" || c.name == "select" || c.name == "blend") {
    EXPECT_TRUE(std::isinf(lambda)) << c.name << " jumps: no finite bound";
    return;
  }
  ASSERT_TRUE(std::isfinite(lambda)) << c.name;
  PointEvaluator ev(compile(c.field));
  Random rng(4);
  double worst = 0;
  for (int i = 0; i < 100000; ++i) {
    const Vec3 p = rng.in_box(c.domain);
    const double r = i % 2 ? rng.uniform(1e-4, 0.05) : rng.uniform(0.05, 2);
    const Vec3 q = p + rng.direction() * r;
    if (!c.domain.contains(q)) continue;
    worst = std::max(worst, std::abs(ev.value(p) - ev.value(q)) / length(p - q));
  }
  // A relative 1e-9 absorbs the rounding of the two values.
  EXPECT_LE(worst, lambda * (1 + 1e-9)) << c.name;
  // Affine fields and exact distances are bounded exactly, not loosely.
  if (c.name == "x" || c.name == "plane" || c.name == "sphere" || c.name == "rotate" ||
      c.name == "translate" || c.name == "cylinder") {
    EXPECT_NEAR(lambda, 1.0, 1e-9) << c.name;  // all of them have slope 1
  }
  RecordProperty("lipschitz_bound", std::to_string(lambda));
  RecordProperty("sampled_max", std::to_string(worst));
}

// atan2 jumps by 2π across its cut (y = 0, x < 0): a box that meets the cut has no bound (the
// eval fuzzer found the rule giving 12.4 where a difference quotient reached 15.7), one beside
// it keeps 1/r.
TEST(Lipschitz, Atan2HasNoBoundAcrossItsCut) {
  const Field f = atan2(Y, X);
  EXPECT_EQ(lipschitz_bound(f, {{-2, -0.1, -1}, {-1, 0.1, 1}}),
            std::numeric_limits<double>::infinity());
  EXPECT_EQ(lipschitz_bound(f, {{-2, 0, -1}, {-1, 0.1, 1}}),
            std::numeric_limits<double>::infinity());
  EXPECT_NEAR(lipschitz_bound(f, {{1, -0.1, -1}, {2, 0.1, 1}}), 1.0, 1e-9);  // 1/r, r ≥ 1
  PointEvaluator ev(compile(f));
  const double jump = ev.value({-1.5, 1e-9, 0}) - ev.value({-1.5, -1e-9, 0});
  EXPECT_NEAR(jump, 2 * M_PI, 1e-6);
}

// log(e^u + e^v) averages the gradients of u and v: a soft minimum of two distances is
// 1-Lipschitz. The rule for log alone gives λ_u / inf(e^u + e^v), here above 10^8.
TEST(Lipschitz, SoftMinimumIsBoundedByItsOperands) {
  const Box d{{-2, -2, -2}, {2, 2, 2}};
  const Field soft = -log(exp(sphere(1.0) * -8.0) + exp(plane({0, 1, 0}, 0.2) * -8.0)) / 8.0;
  EXPECT_NEAR(lipschitz_bound(soft, d), 1.0, 1e-9);
  // Not of that form (a product of exponentials): the rule for log stands.
  const Field other = log(exp(X * -8.0) * exp(Y * -8.0) + 1.0);
  EXPECT_GT(lipschitz_bound(other, d), 100.0);
}

INSTANTIATE_TEST_SUITE_P(AllNodes, NodeTest, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.name; });

TEST(Lipschitz, AffineMapsAndExactDistancesAreTight) {
  const Box d{{-2, -2, -2}, {2, 2, 2}};
  EXPECT_NEAR(lipschitz_bound(X * 3.0 - Y * 4.0, d), 5.0, 1e-9);
  EXPECT_NEAR(lipschitz_bound(rotate(sphere(1.0), {1, 1, 1}, 1.0), d), 1.0, 1e-9);
  EXPECT_NEAR(lipschitz_bound(rotate(box({1, 1, 1}), {1, 1, 1}, 1.0), d), 1.0, 1e-9);
  EXPECT_NEAR(lipschitz_bound(scale(sphere(1.0), {2, 2, 2}), d), 0.5, 1e-9);
  // Noise: the constant times the frequency; stretched by 4 along y it keeps its x slope.
  EXPECT_NEAR(lipschitz_bound(noise(3.0), d), 3 * kNoiseLipschitz, 1e-9);
  EXPECT_NEAR(lipschitz_bound(stretch(noise(1.0), {0, 1, 0}, 4), d), kNoiseLipschitz, 1e-9);
  // fBm: the octave sum of Eq. 15, Σ amplitude·2^(−iH)·λ·2^i.
  const double want = kNoiseLipschitz * 0.3 * 2 * (1 + std::pow(2, 0.5) + 2 + std::pow(2, 1.5));
  EXPECT_NEAR(lipschitz_bound(fbm({4, 0.5, 2, 2, 0.3, 0}), d), want, 1e-9);
}

}  // namespace
}  // namespace asperity
