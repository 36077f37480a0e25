#include "asperity/field/shapes.h"

#include <cmath>

namespace asperity {

namespace {

// Σ_j m_j · coord_j + c, skipping zero terms so that axis-aligned maps stay small.
Field affine_row(Vec3 m, double c) {
  const Field coords[3] = {Field::x(), Field::y(), Field::z()};
  Field acc = 0.0;
  for (int j = 0; j < 3; ++j)
    if (m[j] != 0) acc = acc + (m[j] == 1 ? coords[j] : coords[j] * m[j]);
  return acc + c;
}

Field dot(Vec3 n, const Field& x, const Field& y, const Field& z) {
  return x * n.x + y * n.y + z * n.z;
}

}  // namespace

// ---- coordinate remapping -----------------------------------------------------------------

Field transform(const Field& f, const Mat3& m, Vec3 t) {
  const Mat3 inv = inverse(m);
  const Vec3 c = -(inv * t);
  return remap(f, affine_row(inv.row(0), c.x), affine_row(inv.row(1), c.y),
               affine_row(inv.row(2), c.z));
}

Field translate(const Field& f, Vec3 t) { return transform(f, Mat3{}, t); }

Field scale(const Field& f, Vec3 s) {
  Mat3 m;
  m.m = {s.x, 0, 0, 0, s.y, 0, 0, 0, s.z};
  return transform(f, m, {});
}

Field rotate(const Field& f, Vec3 axis, double angle) {
  return transform(f, rotation(axis, angle), {});
}

Field stretch(const Field& f, Vec3 axis, double factor) {
  const Vec3 a = normalize(axis);
  Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) += (factor - 1) * a[i] * a[j];
  return transform(f, m, {});
}

Field orient(const Field& f, Vec3 axis, Vec3 center) {
  const Vec3 a = normalize(axis), up{0, 1, 0};
  const Vec3 k = cross(up, a);
  const double s = length(k), c = dot(up, a);
  Mat3 m;
  if (s > 1e-12)
    m = rotation(k, std::atan2(s, c));
  else if (c < 0)
    m = rotation({1, 0, 0}, std::acos(-1.0));
  return transform(f, m, center);
}

// ---- shapes -------------------------------------------------------------------------------

Field sphere(double radius, Vec3 center) {
  return length(Field::x() - center.x, Field::y() - center.y, Field::z() - center.z) - radius;
}

Field box(Vec3 size, Vec3 center) {
  const Field qx = abs(Field::x() - center.x) - size.x * 0.5;
  const Field qy = abs(Field::y() - center.y) - size.y * 0.5;
  const Field qz = abs(Field::z() - center.z) - size.z * 0.5;
  const Field outside = length(max(qx, 0.0), max(qy, 0.0), max(qz, 0.0));
  const Field inside = min(max(qx, max(qy, qz)), 0.0);
  return lipschitz_hint(outside + inside, 1.0);
}

Field plane(Vec3 normal, double offset) {
  return dot(normalize(normal), Field::x(), Field::y(), Field::z()) - offset;
}

Field cylinder(double radius, Vec3 axis, Vec3 center) {
  return orient(length(Field::x(), Field::z()) - radius, axis, center);
}

Field capped_cylinder(double radius, Vec3 a, Vec3 b) {
  // A 2-D box in (radial distance, height along the axis), around the y axis.
  const double half = 0.5 * length(b - a);
  const Field dr = length(Field::x(), Field::z()) - radius;
  const Field dh = abs(Field::y()) - half;
  const Field d = length(max(dr, 0.0), max(dh, 0.0)) + min(max(dr, dh), 0.0);
  return orient(lipschitz_hint(d, 1.0), b - a, (a + b) * 0.5);
}

Field torus(double major, double minor, Vec3 axis, Vec3 center) {
  const Field d = length(length(Field::x(), Field::z()) - major, Field::y()) - minor;
  return orient(lipschitz_hint(d, 1.0), axis, center);
}

Field capsule(Vec3 a, Vec3 b, double radius) {
  // Around the y axis: the distance to the segment from (0, −h, 0) to (0, h, 0).
  const double half = 0.5 * length(b - a);
  const Field along = max(min(Field::y(), half), -half);
  const Field d = length(Field::x(), Field::y() - along, Field::z()) - radius;
  return orient(lipschitz_hint(d, 1.0), b - a, (a + b) * 0.5);
}

// ---- CSG and blends -----------------------------------------------------------------------

Field csg_union(const Field& a, const Field& b) { return min(a, b); }
Field csg_intersection(const Field& a, const Field& b) { return max(a, b); }
Field csg_difference(const Field& a, const Field& b) { return max(a, -b); }

Field blend_term(const Field& a, const Field& b, const BlendParams& p) {
  return Field::make(Op::Blend, {a, b}, {p.ra, p.rb, p.p});
}
Field blended_union(const Field& a, const Field& b, const BlendParams& p) {
  return Field::make(Op::BlendUnion, {a, b}, {p.ra, p.rb, p.p});
}
Field round_union(const Field& a, const Field& b, double radius) {
  return Field::make(Op::RoundUnion, {a, b}, {radius, 0, 0});
}
Field smooth_union(const Field& a, const Field& b, double width) {
  return Field::make(Op::SmoothUnion, {a, b}, {width, 0, 0});
}

}  // namespace asperity
