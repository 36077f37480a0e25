// Sugar that expands into field nodes: transforms, shapes, CSG and the blends.
//
// Shapes are exact signed distances (f < 0 inside). Where the general Lipschitz rules would
// overrate an exact distance (box, torus, capsule, capped cylinder), the shape carries a
// LipschitzHint of 1, which the tests check by sampling like every other bound.
#pragma once

#include "asperity/field/blend.h"
#include "asperity/field/field.h"
#include "asperity/math/vec.h"

namespace asperity {

// ---- coordinate remapping -----------------------------------------------------------------
// The object f moved by p ↦ M·p + t: the result is f(M⁻¹(p − t)). M must be invertible.
Field transform(const Field& f, const Mat3& m, Vec3 t);
Field translate(const Field& f, Vec3 t);
Field scale(const Field& f, Vec3 s);
Field rotate(const Field& f, Vec3 axis, double angle_radians);
// Elongates f's features along a unit axis by a factor (noise stretched into grain).
Field stretch(const Field& f, Vec3 axis, double factor);
// Places a shape built around the y axis at the origin so that its axis becomes `axis`
// through `center`.
Field orient(const Field& f, Vec3 axis, Vec3 center);

// ---- shapes -------------------------------------------------------------------------------
Field sphere(double radius, Vec3 center = {});
Field box(Vec3 size, Vec3 center = {});                                  // full edge lengths
Field plane(Vec3 normal, double offset);                                 // n̂·p − offset
Field cylinder(double radius, Vec3 axis = {0, 1, 0}, Vec3 center = {});  // infinite
Field capped_cylinder(double radius, Vec3 a, Vec3 b);
Field torus(double major, double minor, Vec3 axis = {0, 1, 0}, Vec3 center = {});
Field capsule(Vec3 a, Vec3 b, double radius);

// ---- CSG ----------------------------------------------------------------------------------
Field csg_union(const Field& a, const Field& b);
Field csg_intersection(const Field& a, const Field& b);
Field csg_difference(const Field& a, const Field& b);

// ---- blends (field/blend.h) ---------------------------------------------------------------
Field blend_term(const Field& a, const Field& b, const BlendParams& params);     // f_AB, Eq. 22
Field blended_union(const Field& a, const Field& b, const BlendParams& params);  // Eq. 23
// ---- fillet unions (field/fillet.h): blends confined to where the surfaces meet ------------
Field round_union(const Field& a, const Field& b, double radius);  // constant-radius fillet
Field smooth_union(const Field& a, const Field& b, double width);  // quadratic smooth minimum

}  // namespace asperity
