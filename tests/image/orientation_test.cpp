// The structure tensor's coherence (image/orientation.h): one grain reads near 1, two crossing
// grains near 0, whichever way the grain runs and whatever lies outside the mask.
#include "asperity/image/orientation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace asperity {
namespace {

constexpr int kSize = 128;
constexpr double kPeriod = 12;  // pixels

Image pattern(double (*f)(double, double)) {
  Image img(kSize, kSize, {"V"});
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) img.at(x, y)[0] = float(f(x, y));
  return img;
}

// The mean coherence over the mask's pixels at least 3σ from its edge.
double mean_inside(const Image& img, const std::vector<float>& mask) {
  const int channel[] = {0};
  const std::vector<float> c = orientation_coherence(img, channel, mask, 6).coherence;
  double sum = 0;
  int n = 0;
  for (int y = 20; y < kSize - 20; ++y)
    for (int x = 20; x < kSize - 20; ++x)
      if (mask[std::size_t(y) * kSize + x] > 0) sum += c[std::size_t(y) * kSize + x], ++n;
  return sum / n;
}

const double k = 2 * std::numbers::pi / kPeriod;

TEST(Orientation, OneGrainIsCoherentAndACrossHatchIsNot) {
  const std::vector<float> all(kSize * kSize, 1.0f);
  EXPECT_GT(mean_inside(pattern([](double x, double) { return std::sin(k * x); }), all), 0.95);
  EXPECT_GT(mean_inside(pattern([](double x, double y) {
                          return std::sin(k * (x * std::cos(0.5) + y * std::sin(0.5)));
                        }),
                        all),
            0.95);
  // Two equal grains crossing at a right angle: no dominant direction.
  EXPECT_LT(mean_inside(
                pattern([](double x, double y) { return std::sin(k * x) + std::sin(k * y); }), all),
            0.1);
  // A grain on a slow ramp (a curved surface's shading): the high pass leaves the grain.
  EXPECT_GT(
      mean_inside(pattern([](double x, double y) { return std::sin(k * x) + 0.05 * y; }), all),
      0.9);
}

TEST(Orientation, OnlyTheMaskCounts) {
  // Vertical stripes inside a disc, horizontal ones outside it: the disc reads one grain.
  const Image img = pattern([](double x, double y) {
    const double r = std::hypot(x - kSize / 2.0, y - kSize / 2.0);
    return r < 40 ? std::sin(k * x) : std::sin(k * y);
  });
  std::vector<float> disc(kSize * kSize, 0.0f);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      disc[std::size_t(y) * kSize + x] = std::hypot(x - kSize / 2.0, y - kSize / 2.0) < 40;
  EXPECT_GT(mean_inside(img, disc), 0.9);
  // Without the mask the two regions mix near the circle: the same image reads less coherent.
  const std::vector<float> all(kSize * kSize, 1.0f);
  EXPECT_LT(mean_inside(img, all), mean_inside(img, disc) - 0.05);
}

}  // namespace
}  // namespace asperity
