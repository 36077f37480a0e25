// Linear fractals as field nodes: they take part in everything else (CSG, blends, export).
// Each is a primitive (field/primitive.h) in core/primitives/.
#pragma once

#include <memory>

#include "asperity/field/field.h"
#include "asperity/field/primitive.h"
#include "asperity/fractal/rifs.h"

namespace asperity {

// Deeper hierarchies cost exponentially in overlapping systems, and levels past 64 are
// finer than double precision for any contraction below 0.57.
inline constexpr int kMaxFractalDepth = 64;

// Escape time of the attractor (continuous by Eq. 14, or the discrete count), at most
// depth + 1 (+ a fraction). Its level set {e = k} is a fattened attractor: use e.g.
// 1/escape − 1/k, which is negative on the attractor's side.
Field escape_field(std::shared_ptr<const Rifs> system, int depth, bool continuous);
// Distance to the attractor within ε (fractal/rifs.h): a 1-Lipschitz underestimate that can
// be sphere traced and blended; subtract a thickness to fatten it.
Field distance_field(std::shared_ptr<const Rifs> system, double epsilon, int max_depth = 40);
// The cells the search of a distance primitive narrowed to a box (Primitive::restricted)
// starts from, which exporters write out; nullptr for one that searches from the root.
const DistanceSeeds* distance_seeds_of(const Primitive& p);
// The iterative count of z² + c in the (x, y) plane (fractal/julia.h).
Field julia_escape_field(double c_re, double c_im, double epsilon);

// The system of a field that is escape(...) or ifs_distance(...) up to arithmetic with
// constants (d − c, 8.5 − e, 1/e − c); nullptr for any other field.
const Rifs* fractal_system_of(const Field& f);
// The system of a field ifs_distance(...) or ifs_distance(...) − c (what the hierarchy
// tracer can trace); nullptr for any other field.
const Rifs* distance_system_of(const Field& f);

}  // namespace asperity
