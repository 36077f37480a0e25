// The superelliptic blend of Hart 1995, §5 (Eq. 21–23), as the reading we use:
//
//   g_A = max(1 − f_A/r_A, 0),  g_B = max(1 − f_B/r_B, 0)
//   f_AB = (r_A g_A + r_B g_B)/(g_A + g_B) · (1 − (g_A^p + g_B^p)^(1/p))
//   blended union = min(f_A, f_B, f_AB)
//
// Where both g vanish (outside both radii of influence) the weighted radius is 0/0; f_AB is
// then defined as min(f_A, f_B), which leaves the blended union unchanged there.
#pragma once

#include <cmath>

#include "asperity/field/semantics.h"

namespace asperity {

struct BlendParams {
  double ra, rb, p;
};

// g^p with the rounding the POV-Ray exporter reproduces: an integer degree is a left-to-right
// product (POV-Ray would rewrite a constant pow into products itself), any other uses pow.
template <class T>
T blend_power(T g, double p) {
  if (p == std::floor(p) && p >= 1 && p <= 16) {
    T r = g;
    for (int i = 1; i < static_cast<int>(p); ++i) r = r * g;
    return r;
  }
  using std::pow;
  return pow(g, static_cast<T>(p));
}

template <class T>
T influence(T f, double r) {
  return semantics::max(T(1) - f * static_cast<T>(1.0 / r), T(0));
}

// s^(1/p): a product too when 1/p is an integer from 2 to 8, which POV-Ray's compiler
// would otherwise rewrite into products in an order of its own.
template <class T>
T blend_root(T s, double p) {
  const double inv = 1.0 / p;
  if (inv == std::floor(inv) && inv >= 2 && inv <= 8) return blend_power(s, inv);
  using std::pow;
  return pow(s, static_cast<T>(inv));
}

template <class T>
T superelliptic_blend(T fa, T fb, const BlendParams& b) {
  const T ga = influence(fa, b.ra), gb = influence(fb, b.rb);
  const T gsum = ga + gb;
  if (!(gsum > T(0))) return semantics::min(fa, fb);
  const T radius = (static_cast<T>(b.ra) * ga + static_cast<T>(b.rb) * gb) / gsum;
  const T norm = blend_root(blend_power(ga, b.p) + blend_power(gb, b.p), b.p);
  return radius * (T(1) - norm);
}

template <class T>
T blended_union(T fa, T fb, const BlendParams& b) {
  return semantics::min(semantics::min(fa, fb), superelliptic_blend(fa, fb, b));
}

}  // namespace asperity
