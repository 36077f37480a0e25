// Pinned exact values and the batch evaluator's measured difference from them.
//
// tests/eval/pinned_values.txt holds the bits of 480 exact values of fields that cover every
// node kind (defined here, not read from scenes/, so that editing a scene moves no pin). Any change
// to the arithmetic, its order or the compiler flags (FMA contraction) shows up here before it
// breaks POV-Ray's agreement. After an intended change, regenerate with ASPERITY_WRITE_PINNED=1 and
// say why in the commit.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "asperity/field/shapes.h"
#include "asperity/noise/fbm.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

std::vector<std::pair<std::string, Field>> pinned_fields() {
  const Field X = Field::x(), Y = Field::y(), Z = Field::z();
  const Field trunk = capped_cylinder(0.45, {0, -1.8, 0}, {0, 1.8, 0});
  const Field branch = capped_cylinder(0.3, {0, -0.2, 0}, {1.3, 1.3, 0});
  return {
      {"noise", noise()},
      {"noise_seeded", noise(2.5, 7)},
      {"fbm4", fbm({4, 0.5, 2, 3, 0.12, 0})},
      {"fbm8", fbm({8, 0.5, 2, 1.3, 0.7, 3})},
      {"hypertexture", sphere(1.0) + fbm({4, 0.5, 2, 3, 0.12, 0})},
      {"blend_union",
       blended_union(sphere(1.0), box({1.5, 0.3, 1.5}, {0, -0.8, 0}), {0.4, 0.3, 4})},
      {"blend_term", blend_term(sphere(1.0), plane({0, 1, 0}, -0.5), {0.5, 2, 2.5})},
      {"bark", bark({0.05, 16, 3, 0.5, 1.0, {0, 1, 0}, {}})},
      {"ramiform",
       blended_union(trunk + stretch(fbm({4, 0.6, 2, 6, 0.05, 0}), {0, 1, 0}, 6),
                     branch + stretch(fbm({4, 0.6, 2, 6, 0.05, 1}), {1, 1, 0}, 6), {0.5, 0.5, 4})},
      {"torus_rotated", rotate(rotate(torus(0.8, 0.3), {1, 0, 0}, 0.87), {0, 0, 1}, 0.35)},
      {"capsule", capsule({-1, 0, 0}, {1, 0.5, 0.2}, 0.3)},
      {"closed_forms", select(X, sin(Y * 3.0) * exp(Z * 0.5), cos(atan2(Y, X + 3.0))) +
                           sqrt(abs(X * Y) + 1.0) - log(square(Z) + 2.0) / (floor(X * 2.0) + 5.0) +
                           min(X, max(Y, Z))},
  };
}

TEST(ExactEvaluator, PinnedValuesAreBitIdentical) {
  const std::string file = test::source_path("tests/eval/pinned_values.txt");
  const bool write = std::getenv("ASPERITY_WRITE_PINNED") != nullptr;
  std::ostringstream out;
  std::map<std::string, std::string> want;
  if (!write) {
    std::ifstream in(file);
    ASSERT_TRUE(in) << file << " missing: run with ASPERITY_WRITE_PINNED=1";
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      const auto cut = line.rfind(' ');
      want[line.substr(0, cut)] = line.substr(cut + 1);
    }
  }
  std::size_t count = 0;
  for (const auto& [name, field] : pinned_fields()) {
    PointEvaluator ev(compile(field));
    test::Random rng(std::hash<std::string>{}(name)&0xffff);
    for (int i = 0; i < 40; ++i) {
      const Vec3 p = rng.in_box({{-1.7, -1.7, -1.7}, {1.7, 1.7, 1.7}});
      char key[160], value[40];
      std::snprintf(key, sizeof key, "%s %a %a %a", name.c_str(), p.x, p.y, p.z);
      std::snprintf(value, sizeof value, "%a", ev.value(p));
      ++count;
      if (write)
        out << key << ' ' << value << '\n';
      else
        EXPECT_EQ(want[key], value) << key;
    }
  }
  EXPECT_GE(count, 300u);
  if (write) {
    std::ofstream(file) << "# field x y z value, all as C99 hex floats (see values_test.cpp)\n"
                        << out.str();
    GTEST_SKIP() << "wrote " << count << " values to " << file;
  }
}

TEST(BatchEvaluator, FloatDifferenceFromExactIsMeasured) {
  // The batch evaluator runs in float: its error grows with the coordinates' magnitude times
  // the field's slope (float keeps 24 bits of the lattice coordinate: at octave 7 of fbm8 the
  // coordinates reach ~280, where a float step is 3e-5). Measured worst here: 4.1e-6 (fbm8),
  // the others below 1.5e-6; the threshold keeps a 5x margin. The numbers are printed.
  for (const auto& [name, field] : pinned_fields()) {
    const Tape tape = compile(field);
    PointEvaluator exact(tape);
    BatchEvaluator batch(tape);
    test::Random rng(12);
    const std::size_t n = 4096;
    std::vector<float> x(n), y(n), z(n), out(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p = rng.in_box({{-1.7, -1.7, -1.7}, {1.7, 1.7, 1.7}});
      x[i] = float(p.x), y[i] = float(p.y), z[i] = float(p.z);
    }
    batch.values(x.data(), y.data(), z.data(), out.data(), n);
    double worst = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double e = exact.value({x[i], y[i], z[i]});
      if (std::isfinite(e)) worst = std::max(worst, std::abs(double(out[i]) - e));
    }
    std::printf("batch vs exact, %-28s max |float - double| = %.2e\n", name.c_str(), worst);
    EXPECT_LT(worst, 2e-5) << name;
  }
}

TEST(BatchEvaluator, HandlesPartialBatchesAndLongArrays) {
  const Field f = sphere(1.0) + fbm({3, 0.5, 2, 2, 0.1, 0});
  const Tape tape = compile(f);
  PointEvaluator exact(tape);
  BatchEvaluator batch(tape);
  for (std::size_t n : {1u, 7u, 255u, 256u, 257u, 1000u}) {
    std::vector<float> x(n), y(n), z(n), out(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = float(i) * 0.01f, y[i] = 0.3f, z[i] = -0.2f;
    batch.values(x.data(), y.data(), z.data(), out.data(), n);
    for (std::size_t i = 0; i < n; ++i)
      EXPECT_NEAR(out[i], exact.value({x[i], y[i], z[i]}), 1e-5) << n << " " << i;
  }
}

// Bit for bit, or both NaN.
bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

// The gradient batch is the point evaluator's gradient in other clothes: the same bits at
// every point (the mesher's crossings, vertices and normals rely on it), for the node kinds
// of the pinned fields and for every bundled scene's surface, with a partial last batch.
TEST(BatchEvaluator, GradientsArePointGradientsBitForBit) {
  std::vector<std::pair<std::string, Field>> fields = pinned_fields();
  std::vector<Box> boxes(fields.size(), Box{{-1.7, -1.7, -1.7}, {1.7, 1.7, 1.7}});
  for (const std::string& path : test::bundled_scenes_with_a_surface()) {
    const Scene scene = load_scene(path);
    fields.emplace_back(test::scene_test_name(path), *scene.surface);
    boxes.push_back(scene.bounds);
  }
  for (std::size_t f = 0; f < fields.size(); ++f) {
    const Tape tape = compile(fields[f].second);
    PointEvaluator exact(tape);
    BatchEvaluator batch(tape);
    test::Random rng(31);
    const std::size_t n = 300;
    std::vector<Vec3> p(n);
    for (Vec3& q : p) q = rng.in_box(boxes[f]);
    std::vector<Dual> got(n);
    batch.gradients(p.data(), got.data(), n);
    int differ = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Dual want = exact.gradient(p[i]);
      differ += !(same_bits(got[i].v, want.v) && same_bits(got[i].d.x, want.d.x) &&
                  same_bits(got[i].d.y, want.d.y) && same_bits(got[i].d.z, want.d.z));
    }
    EXPECT_EQ(differ, 0) << fields[f].first;
  }
}

}  // namespace
}  // namespace asperity
