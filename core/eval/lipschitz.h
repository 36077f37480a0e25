// Global Lipschitz bounds (Hart 1995, §4.2): λ with |f(p) − f(q)| ≤ λ‖p − q‖ for p, q in a
// domain box, so that f/λ underestimates the distance to the surface (sphere tracing).
//
// The bound is computed per subexpression by the paper's rules, in world coordinates:
//   sums add; a constant factor scales; min/max take the larger child; a primitive is its
//   own bound (Primitive::lipschitz) times the norm of its coordinate map; transforms scale by the
//   matrix norm (affine subexpressions are tracked exactly, so a rotation costs nothing); nonlinear
//   ops use the ranges of their operands over the domain (interval arithmetic): |a·b| ≤ sup|a|·λ_b
//   + sup|b|·λ_a, sqrt by 1/(2·sqrt(inf a)), and so on (log(e^u + e^v) by the larger of λ_u and
//   λ_v: a soft minimum); the blended union by the rule in blend_lipschitz below.
// A bound may be infinite (floor, or sqrt near zero): the tracer then cannot sphere trace.
#pragma once

#include <vector>

#include "asperity/eval/tape.h"
#include "asperity/field/blend.h"
#include "asperity/field/field.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

double lipschitz_bound(const Field& f, const Box& domain);
// The same for an SSA tape (compile_ssa), such as one pruned over the domain (eval/prune.h):
// a local bound, often finite where the global one is not.
double lipschitz_bound(const Tape& ssa, const Box& domain);

// The shortest wavelength of detail in f over the domain, in world units: for each
// primitive with a scale of its own (Primitive::detail_wavelength), that wavelength divided
// by the Lipschitz bound of its coordinate map (an fBm octave at frequency 24: 1/24), the
// least of them; ∞ when no primitive has a scale. A lower bound: detail may be coarser.
double detail_wavelength(const Field& f, const Box& domain);
// The widest sampling step (a mesh cell, a voxel) that resolves that detail: half its
// wavelength (the sampling theorem); wider steps alias it. ∞ when f has no scale.
double resolving_step(const Field& f, const Box& domain);

// The blend's rule, a proof rather than a search. With u = g_A, v = g_B, s = u + v,
// t = v/s, c(t) = ‖(1 − t, t)‖_p, N = ‖(u, v)‖_p = s·c and R = (r_A·u + r_B·v)/s:
//   ∂f_AB/∂f_A = −(1/r_A)·(R_u·(1 − N) − R·N_u),  R_u = (r_A − r_B)·t/s,  N_u = ((1 − t)/c)^(p−1)
// and likewise for B (R_v = (r_B − r_A)·(1 − t)/s, N_v = (t/c)^(p−1)), so
//   |∇f_AB| ≤ R·(N_u·λ_A/r_A + N_v·λ_B/r_B) + |r_A − r_B|·(|1 − N|/s)·(t·λ_A/r_A + (1 −
//   t)·λ_B/r_B).
// Requires p ≥ 1 (then 0 ≤ N_u, N_v ≤ 1; below 1 they grow without limit as g → 0, and the
// scene language rejects such blends). Every factor of the first term is a function of t
// alone and monotone in it (R linear, (1 − t)/c falling, t/c rising), so splitting t ∈ [0, 1]
// into pieces and taking each factor at its worse end bounds it from above; c is convex, so
// its larger end value bounds it on a piece. For the cross term, N ≤ s gives |1 − N|/s ≤
// max(1/s − c, c − 1/s) ≤ max(1/s, c), with s ≥ u_lo + v_lo from the operand ranges. For the
// blended union, with r_A < r_B (else swap), f_AB is the minimum only where
//   f_AB < f_A:  (r_B − r_A)·(1/s − c) < r_A·h(t),  h = (c − 1 + t)/t, rising in t;
//   f_AB < f_B:  (r_B − r_A)·(c − 1/s) < r_B·k(t),  k = (c − t)/(1 − t), falling in t;
// (expand each inequality; h(t) = (‖(1, τ)‖_p − 1)/τ with τ = t/(1 − t), a convex function
// vanishing at 0 divided by τ, so rising; k(t) = h(1 − t)), bounds that hold however close to
// the blend's edge or deep inside. Equal radii have no cross term (R_u = 0), and the first term is
// then at most ‖(λ_A, λ_B)‖_p, which two aligned unit-slope operands reach
// (tests/field/blend_test). The bare blend term f_AB jumps at g_A = g_B = 0 when r_A ≠ r_B
// (its weighted radius has no limit there), so its bound is infinite when that corner lies in
// the domain (s can reach 0).
double blend_lipschitz(const BlendParams& b, double lambda_a, double lambda_b, Interval fa,
                       Interval fb, bool union_only);

}  // namespace asperity
