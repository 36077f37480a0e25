#include "asperity/noise/fbm.h"

#include <algorithm>
#include <cmath>

#include "asperity/field/shapes.h"

namespace asperity {

Field fbm(const FbmParams& p) {
  Field sum = 0.0;
  const double gain = std::pow(p.lacunarity, -p.H);
  double amplitude = p.amplitude, frequency = p.frequency;
  for (int i = 0; i < p.octaves; ++i) {
    sum = sum + noise(frequency, p.seed) * amplitude;
    amplitude *= gain;
    frequency *= p.lacunarity;
  }
  return sum;
}

Field bark(const BarkParams& p) {
  // Around the y axis: angle in the xz plane.
  const Field theta = atan2(Field::z(), Field::x());
  const Field r = length(Field::x(), Field::z());
  const Field fade = min(r * (1.0 / p.inner_radius), 1.0);
  Field ridges = 0.0;
  double amplitude = p.amplitude, bound = 0;
  double frequency = p.frequency;
  for (int i = 0; i < p.octaves; ++i) {
    ridges = ridges + sin(theta * frequency) * amplitude;
    // |∇(a·sin(fθ)·min(r/r0, 1))| ≤ a·max(f, 1)/r0 (radial and angular parts, Hart 1995, §6)
    bound += std::abs(amplitude) * std::max(frequency, 1.0) / p.inner_radius;
    amplitude *= p.gain;
    frequency *= 2;
  }
  return orient(lipschitz_hint(ridges * fade, bound), p.axis, p.center);
}

}  // namespace asperity
