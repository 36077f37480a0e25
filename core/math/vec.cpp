#include "asperity/math/vec.h"

#include <numbers>

namespace asperity {

Mat3 operator*(const Mat3& a, const Mat3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return r;
}

Mat3 transpose(const Mat3& a) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(j, i);
  return r;
}

double determinant(const Mat3& a) { return dot(a.row(0), cross(a.row(1), a.row(2))); }

Mat3 inverse(const Mat3& a) {
  const Vec3 r0 = a.row(0), r1 = a.row(1), r2 = a.row(2);
  const Vec3 c0 = cross(r1, r2), c1 = cross(r2, r0), c2 = cross(r0, r1);
  const double inv_det = 1.0 / dot(r0, c0);
  Mat3 r;
  for (int i = 0; i < 3; ++i) {
    r(i, 0) = c0[i] * inv_det;
    r(i, 1) = c1[i] * inv_det;
    r(i, 2) = c2[i] * inv_det;
  }
  return r;
}

Mat3 rotation(Vec3 axis, double angle) {
  const Vec3 k = normalize(axis);
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  Mat3 r;
  r.m = {t * k.x * k.x + c,       t * k.x * k.y - s * k.z, t * k.x * k.z + s * k.y,
         t * k.x * k.y + s * k.z, t * k.y * k.y + c,       t * k.y * k.z - s * k.x,
         t * k.x * k.z - s * k.y, t * k.y * k.z + s * k.x, t * k.z * k.z + c};
  return r;
}

double spectral_norm(const Mat3& a) {
  // Largest eigenvalue of the symmetric positive semi-definite S = AᵀA (Smith 1961).
  const Mat3 s = transpose(a) * a;
  const double p1 = s(0, 1) * s(0, 1) + s(0, 2) * s(0, 2) + s(1, 2) * s(1, 2);
  const double q = (s(0, 0) + s(1, 1) + s(2, 2)) / 3;
  double largest;
  if (p1 <= 1e-30 * (q * q + 1e-300)) {
    largest = std::max({s(0, 0), s(1, 1), s(2, 2)});
  } else {
    const double p2 = (s(0, 0) - q) * (s(0, 0) - q) + (s(1, 1) - q) * (s(1, 1) - q) +
                      (s(2, 2) - q) * (s(2, 2) - q) + 2 * p1;
    const double p = std::sqrt(p2 / 6);
    Mat3 b = s;
    for (int i = 0; i < 3; ++i) b(i, i) -= q;
    for (double& v : b.m) v /= p;
    const double r = std::clamp(determinant(b) / 2, -1.0, 1.0);
    const double phi = std::acos(r) / 3;
    largest = q + 2 * p * std::cos(phi);
  }
  // A relative margin covers the rounding of the closed form: the result bounds, never
  // underestimates, the norm.
  return std::sqrt(std::max(largest, 0.0)) * (1 + 1e-12);
}

}  // namespace asperity
