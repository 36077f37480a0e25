// The iterative distance of Hart 1995, §1 (Figure 1) by iteration: the number of steps of
// q(z) = z² + c, z = x + iy, until |qⁿ(z)| < ε or |qⁿ(z)| > 1/ε, at most kJuliaDepth. For
// c = 0 the attractor of the inverse maps is the unit circle, and the count is the paper's
// iterative distance to it; other c give the escape times of Julia sets.
#pragma once

#include <cmath>

namespace asperity {

inline constexpr int kJuliaDepth = 64;

inline int julia_escape(double x, double y, double c_re, double c_im, double epsilon) {
  const double lo = epsilon * epsilon, hi = 1 / lo;
  for (int n = 0; n < kJuliaDepth; ++n) {
    const double r2 = x * x + y * y;
    if (r2 < lo || r2 > hi) return n;
    const double nx = x * x - y * y + c_re;
    y = 2 * x * y + c_im;
    x = nx;
  }
  return kJuliaDepth;
}

}  // namespace asperity
