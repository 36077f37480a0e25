// Image comparison: coverage, colour failure counts and normal angles on images whose
// differences are known.
#include "asperity/image/compare.h"

#include "asperity/math/vec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace asperity {
namespace {

Image disc(int size, double radius, float grey, Vec3 normal = {0, 0, 1}) {
  Image img(size, size, {"R", "G", "B", "A", "N.X", "N.Y", "N.Z"});
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double dx = x + 0.5 - size / 2.0, dy = y + 0.5 - size / 2.0;
      if (dx * dx + dy * dy > radius * radius) continue;
      float* p = img.at(x, y);
      p[0] = p[1] = p[2] = grey, p[3] = 1;
      p[4] = float(normal.x), p[5] = float(normal.y), p[6] = float(normal.z);
    }
  return img;
}

TEST(Compare, IdenticalImagesAgreeCompletely) {
  const Image a = disc(64, 20, 0.5f);
  const ImageComparison c = compare_images(a, a, {}, NormalSource::Aov, NormalSource::Aov);
  EXPECT_EQ(c.coverage_differ, 0);
  EXPECT_DOUBLE_EQ(c.coverage_iou, 1.0);
  EXPECT_EQ(c.rmse, 0);
  EXPECT_EQ(c.fail_pixels, 0);
  EXPECT_TRUE(c.passed);
  EXPECT_NEAR(c.normal_max, 0, 1e-6);
}

TEST(Compare, CountsCoverageColourAndNormalDifferences) {
  const Image a = disc(64, 20, 0.5f);
  const double tilt = 2 * std::numbers::pi / 180;  // 2° about y
  const Image b = disc(64, 22, 0.53f, {std::sin(tilt), 0, std::cos(tilt)});
  const ImageComparison c =
      compare_images(a, b, {0.02f, 1, INFINITY}, NormalSource::Aov, NormalSource::Aov);
  EXPECT_EQ(c.coverage_differ, c.covered_b - c.covered_a);  // a's disc lies inside b's
  EXPECT_NEAR(c.coverage_iou, double(c.covered_a) / c.covered_b, 1e-12);
  EXPECT_NEAR(c.normal_mean, 2.0, 1e-4);
  EXPECT_NEAR(c.normal_max, 2.0, 1e-4);
  // Every covered pixel differs by 0.03 > failthresh, and the ring by 0.53.
  EXPECT_EQ(c.fail_pixels, c.covered_b);
  EXPECT_FALSE(c.passed);
  const ImageComparison lax = compare_images(a, b, {0.6f, 1, INFINITY});
  EXPECT_TRUE(lax.passed);
}

// Two empty images (a camera looking away, bounds that miss) must not pass as agreeing.
TEST(Compare, EmptyImagesAgreeOnNothing) {
  const Image empty = disc(32, 0, 0.5f);
  const ImageComparison c = compare_images(empty, empty, {}, NormalSource::Aov, NormalSource::Aov);
  EXPECT_EQ(c.covered_a + c.covered_b, 0);
  EXPECT_EQ(c.coverage_iou, 0.0);
  EXPECT_EQ(c.covered_share_a, 0.0);
  EXPECT_TRUE(std::isnan(c.normal_mean) && std::isnan(c.normal_max));  // no "<= 1°" can hold
  const Image a = disc(32, 10, 0.5f);
  EXPECT_NEAR(compare_images(a, empty).covered_share_a, covered_share(a), 1e-15);
  EXPECT_GT(covered_share(a), 0.2);  // π·10²/32² = 0.31
}

// depth_rel_mean and depth_rel_max on a known offset: the right half of b lies 0.1 % deeper.
TEST(Compare, DepthMetricsMeasureAKnownOffset) {
  Image a(20, 10, {"R", "G", "B", "A", "Z"}), b = a;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) {
      a.at(x, y)[3] = b.at(x, y)[3] = 1;
      a.at(x, y)[4] = 2.0f;
      b.at(x, y)[4] = x < 10 ? 2.0f : 2.002f;
    }
  const ImageComparison c = compare_images(a, b);
  ASSERT_TRUE(c.has_depth);
  EXPECT_NEAR(c.depth_rel_max, 1e-3, 1e-6);  // float Z: 2.002f is 2.002 to 1e-7
  EXPECT_NEAR(c.depth_rel_mean, 0.5e-3, 1e-6);
}

TEST(Compare, RgbEncodedNormalsDecode) {
  Image a = disc(16, 6, 0.5f, {0, 1, 0});
  Image b = a;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      if (b.at(x, y)[3] > 0)
        b.at(x, y)[0] = 0.5f, b.at(x, y)[1] = 1.0f, b.at(x, y)[2] = 0.5f;  // n = (0, 1, 0)
  const ImageComparison c = compare_images(a, b, {}, NormalSource::Aov, NormalSource::Rgb);
  EXPECT_TRUE(c.has_normals);
  EXPECT_NEAR(c.normal_max, 0, 1e-4);
}

TEST(Compare, DifferentSizesAreAnError) {
  EXPECT_THROW(compare_images(disc(8, 2, 1), disc(9, 2, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace asperity
