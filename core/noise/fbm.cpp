#include "asperity/noise/fbm.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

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

namespace {

Field dot(const Field& x, const Field& y, const Field& z, Vec3 v) {
  return x * v.x + y * v.y + z * v.z;
}

// The closest points of the lines c_a + s·a and c_b + t·b (not parallel): the one on the second.
Vec3 closest_on_second(Vec3 ca, Vec3 a, Vec3 cb, Vec3 b) {
  const Vec3 w = cb - ca;
  const double aa = dot(a, a), ab = dot(a, b), bb = dot(b, b), aw = dot(a, w), bw = dot(b, w);
  const double t = (ab * aw - aa * bw) / (aa * bb - ab * ab);
  return cb + b * t;
}

}  // namespace

Field junction_bark(const JunctionBarkParams& p) {
  const Vec3 a = normalize(p.trunk_axis), b = normalize(p.branch_axis);
  if (std::abs(dot(a, b)) > std::cos(10 * std::numbers::pi / 180))
    throw std::invalid_argument("junction_bark: the branch must leave the trunk at 10° or more");
  const Field x = Field::x(), y = Field::y(), z = Field::z();
  // The trunk's angle around its axis, zero toward the branch.
  const Vec3 e = normalize(b - a * dot(a, b)), f = cross(e, a);
  const Vec3 ca = p.trunk_center;
  const Field qe = dot(x - ca.x, y - ca.y, z - ca.z, e), qf = dot(x - ca.x, y - ca.y, z - ca.z, f);
  const Field theta_a = atan2(qf, qe), r_a = length(qe, qf);
  // The skeleton lies in the plane of the branch's axis and the trunk's direction (normal f):
  // it is the set at distance `bend` outside the convex wedge between the rays r1 (along the
  // branch) and r2 (along the trunk, the way the fibres run) from the apex o, which puts its
  // straight parts on the branch's axis and on the line through X (where the branch's axis
  // passes the trunk's) along the trunk.
  const Vec3 r1 = b, r2 = a * double(p.turn);
  const Vec3 n1 = normalize(r1 * dot(r1, r2) - r2), n2 = normalize(r2 * dot(r1, r2) - r1);
  const Vec3 X = closest_on_second(ca, a, p.branch_center, b);
  const Vec3 o = X - (n1 + n2) * (p.bend / (1 + dot(n1, n2)));
  const Vec3 e2 = normalize(r2 - r1 * dot(r1, r2));  // in-plane, orthogonal to r1
  const Field qx = x - o.x, qy = y - o.y, qz = z - o.z;
  const Field s1 = dot(qx, qy, qz, n1), s2 = dot(qx, qy, qz, n2);
  const Field t1 = dot(qx, qy, qz, r1), t2 = dot(qx, qy, qz, r2);
  // The wedge's signed distance in the plane: beyond ray 1, beyond ray 2, nearest the apex;
  // inside, −A·B/(A + B) of the distances A, B to the two sides, a smooth stand-in for
  // −min(A, B) (whose crease would kink the grain) that meets the outside C¹ and is
  // 1-Lipschitz: its gradient (B²∇A + A²∇B)/(A + B)² is at most (A² + B²)/(A + B)² ≤ 1.
  const Field inside_a = max(-s1, 0.0), inside_b = max(-s2, 0.0);
  const Field inner = -(inside_a * inside_b) / (inside_a + inside_b + 1e-300);
  const Field apex = length(t1, dot(qx, qy, qz, e2));
  const Field wedge =
      select(max(s1, s2), inner, select(min(t1, s1), select(min(t2, s2), apex, s2), s1));
  const Field u = p.bend - wedge, v = dot(x - X.x, y - X.y, z - X.z, f);
  const Field theta_b = atan2(v, u), r_b = length(u, v);
  const Field phase = theta_a * double(p.trunk_frequency) + theta_b * double(p.branch_frequency);
  // The branch's amplitude on it, the trunk's from a branch radius beyond it on (smoothstep).
  const Field w = min(max(r_b * (1.0 / p.branch_radius) - 1.0, 0.0), 1.0);
  const Field amplitude =
      p.branch_amplitude + (p.trunk_amplitude - p.branch_amplitude) * (w * w * (3.0 - w * 2.0));
  const Field fade =
      min(r_a * (1.0 / p.trunk_radius), 1.0) * min(r_b * (1.0 / p.branch_radius), 1.0);
  Field ridges = 0.0;
  double weight = 1, sum = 0, slope_sum = 0, multiple = 1;
  for (int i = 0; i < p.octaves; ++i) {
    ridges = ridges + sin(phase * multiple) * weight;
    sum += std::abs(weight), slope_sum += std::abs(weight) * multiple;
    weight *= p.gain, multiple *= 2;
  }
  // The proved bound (docs/blends.md), with d_a, d_b the distances to the trunk's axis and
  // the skeleton and R_t, R_b the two radii: |∇(A·F·S(φ))| ≤ |∇A|·|S| + A·|∇F|·|S| +
  // A·F·|S'|·|∇φ|, where |S| ≤ Σ|g^i|, |S'| ≤ Σ|g^i|·2^i, |∇A| ≤ 1.5·|a_t − a_b|/R_b (the
  // smoothstep's slope), |∇F| ≤ 1/R_t + 1/R_b, and F·|∇φ| ≤ F·(f_t/d_a + f_b/d_b) ≤ f_t/R_t +
  // f_b/R_b: |∇θ_a| = 1/d_a, |∇θ_b| ≤ 1/d_b (p ↦ (u, v) is 1-Lipschitz, its rows orthogonal),
  // and each fade is d/R below its radius.
  const double a_max = std::max(std::abs(p.trunk_amplitude), std::abs(p.branch_amplitude));
  const double bound =
      1.5 * std::abs(p.trunk_amplitude - p.branch_amplitude) / p.branch_radius * sum +
      a_max * (1 / p.trunk_radius + 1 / p.branch_radius) * sum +
      a_max * slope_sum *
          (p.trunk_frequency / p.trunk_radius + p.branch_frequency / p.branch_radius);
  return lipschitz_hint(amplitude * fade * ridges, bound);
}

}  // namespace asperity
