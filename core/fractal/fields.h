// Linear fractals as field nodes: they take part in everything else (CSG, blends, export).
#pragma once

#include <memory>

#include "field/field.h"
#include "fractal/rifs.h"

namespace asperity {

// Escape time of the attractor (continuous by Eq. 14, or the discrete count), at most
// depth + 1 (+ a fraction). Its level set {e = k} is a fattened attractor: use e.g.
// 1/escape − 1/k, which is negative on the attractor's side.
Field escape_field(std::shared_ptr<const Rifs> system, int depth, bool continuous);
// Distance to the attractor within ε (fractal/rifs.h): a 1-Lipschitz underestimate that can
// be sphere traced and blended; subtract a thickness to fatten it.
Field distance_field(std::shared_ptr<const Rifs> system, double epsilon, int max_depth = 40);

// The system of a field that is escape(...) or ifs_distance(...) up to arithmetic with
// constants (d − c, 8.5 − e, 1/e − c); nullptr for any other field.
const Rifs* fractal_system_of(const Field& f);

}  // namespace asperity
