// Shared test helpers: seeded random points and boxes, the bundled scenes, and a high-order
// finite difference for checking gradients.
#pragma once

#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "asperity/eval/evaluator.h"
#include "asperity/math/vec.h"
#include "asperity/scene/scene.h"

namespace asperity::test {

inline std::string source_path(const std::string& rel) {
  return std::string(ASPERITY_SOURCE_DIR) + "/" + rel;
}

inline std::vector<std::string> bundled_scenes() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(source_path("scenes")))
    if (e.path().extension() == ".toml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// A volume scene ([harness] modes = ["volume"]): its fields are other scenes' (the
// hypertexture sphere's, the sponge's) and tested there.
inline bool volume_only(const Scene& s) {
  return s.harness.modes.size() == 1 && s.harness.modes[0] == Mode::Volume;
}

// The bundled scenes whose fields the per-scene tests check: not the volume scenes.
inline std::vector<std::string> bundled_field_scenes() {
  std::vector<std::string> out;
  for (const std::string& path : bundled_scenes())
    if (!volume_only(load_scene(path))) out.push_back(path);
  return out;
}

// Of those, the ones that have a surface (the 2-D plots have none).
inline std::vector<std::string> bundled_scenes_with_a_surface() {
  std::vector<std::string> out;
  for (const std::string& path : bundled_field_scenes())
    if (load_scene(path).surface) out.push_back(path);
  return out;
}

// A gtest parameter name for a scene file: its stem with every non-alphanumeric as '_'.
inline std::string scene_test_name(const std::string& path) {
  std::string n = std::filesystem::path(path).stem().string();
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

class Random {
 public:
  explicit Random(std::uint64_t seed) : rng_(seed) {}
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  Vec3 in_box(const Box& b) {
    return {uniform(b.lo.x, b.hi.x), uniform(b.lo.y, b.hi.y), uniform(b.lo.z, b.hi.z)};
  }
  Vec3 direction() {
    for (;;) {
      const Vec3 v{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
      const double l = length(v);
      if (l > 1e-3 && l <= 1) return v * (1 / l);
    }
  }
  // A random sub-box of b whose edges are up to max_edge long.
  Box sub_box(const Box& b, double max_edge) {
    Box r;
    for (int i = 0; i < 3; ++i) {
      const double e = uniform(0, max_edge);
      r.lo[i] = uniform(b.lo[i], b.hi[i] - e);
      r.hi[i] = r.lo[i] + e;
    }
    return r;
  }

 private:
  std::mt19937_64 rng_;
};

// Points in float for the lattice-hash batch kernels (noise/noise_batch.h): 20 011 of them
// (a short last group), random over two periods of the hash, and now and then a case that
// takes another path: lattice points, signed zeros, values just below integers, huge,
// infinite and NaN coordinates (a group holding one falls back to the scalar code).
struct FloatPoints {
  std::vector<float> x, y, z;
};
inline FloatPoints lattice_hash_points(std::uint64_t seed) {
  Random rng(seed);
  FloatPoints p;
  const float special[] = {0.f,    -0.f,        1.f,          -1.f,      288.f,     289.f,
                           -289.f, 0.99999994f, -0.99999994f, 8388607.f, 8388608.f, -8388609.f,
                           3e9f,   INFINITY,    -INFINITY,    NAN,       1e-30f,    0.5f};
  for (int i = 0; i < 20011; ++i) {
    const Vec3 q = rng.in_box({{-300, -300, -300}, {300, 300, 300}});
    p.x.push_back(float(q.x)), p.y.push_back(float(q.y)), p.z.push_back(float(q.z));
    if (i % 97 == 0) p.x.back() = special[(i / 97) % std::size(special)];
    if (i % 89 == 0) p.y.back() = std::floor(p.y.back());
  }
  return p;
}

// Sixth-order central difference of the exact evaluator.
inline Vec3 finite_difference_gradient(PointEvaluator& ev, Vec3 p, double h = 1e-3) {
  Vec3 g;
  for (int i = 0; i < 3; ++i) {
    auto at = [&](double s) {
      Vec3 q = p;
      q[i] += s * h;
      return ev.value(q);
    };
    g[i] = (45 * (at(1) - at(-1)) - 9 * (at(2) - at(-2)) + (at(3) - at(-3))) / (60 * h);
  }
  return g;
}

}  // namespace asperity::test
