// Global Lipschitz bounds (Hart 1995, §4.2): λ with |f(p) − f(q)| ≤ λ‖p − q‖ for p, q in a
// domain box, so that f/λ underestimates the distance to the surface (sphere tracing).
//
// The bound is computed per subexpression by the paper's rules, in world coordinates:
//   sums add; a constant factor scales; min/max take the larger child; a primitive is its
//   own bound (Primitive::lipschitz) times the norm of its coordinate map; transforms scale by the
//   matrix norm (affine subexpressions are tracked exactly, so a rotation costs nothing); nonlinear
//   ops use the ranges of their operands over the domain (interval arithmetic): |a·b| ≤ sup|a|·λ_b
//   + sup|b|·λ_a, sqrt by 1/(2·sqrt(inf a)), and so on; the blended union by the rule in
//   blend_lipschitz below.
// A bound may be infinite (floor, or sqrt near zero): the tracer then cannot sphere trace.
#pragma once

#include <vector>

#include "asperity/field/blend.h"
#include "asperity/field/field.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

double lipschitz_bound(const Field& f, const Box& domain);

// The blend's rule, derived by the chain rule through (g_A, g_B): with u = g_A, v = g_B,
//   ∂f_AB/∂f_A = −(1/r_A)·(R_u·(1 − N) − R·N_u),  R_u = (r_A − r_B)·v/(u + v)²,
//   N_u = (u/N)^(p−1),
// and likewise for B, so |∇f_AB| ≤ |∂f_AB/∂f_A|·λ_A + |∂f_AB/∂f_B|·λ_B. The supremum of the
// right side is taken over the (u, v) that the operand ranges allow, on a grid dense near
// the blend's edge, with a 5 % margin for the grid; for the blended union only where f_AB
// is the minimum (elsewhere the union follows f_A or f_B). The bare blend term f_AB jumps
// at g_A = g_B = 0 when r_A ≠ r_B (its weighted radius has no limit there), so its bound
// is infinite when that corner lies in the domain.
double blend_lipschitz(const BlendParams& b, double lambda_a, double lambda_b, Interval fa,
                       Interval fb, bool union_only);

}  // namespace asperity
