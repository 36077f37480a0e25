// How far the float batch evaluator (BatchEvaluator) may lie from the exact function: a
// forward error analysis over a box, for the packet tracer's margin (render/tracer.cpp), and
// the rounding of one float step, which the eval fuzzer's float intervals use too.
//
// The batch rounds the point to float, then every step to float. For a point p in the box,
// with p_f its float rounding and b(p_f) what the batch computes, |b(p_f) − f(p)| ≤ E where E
// follows the SSA tape: each register's error is its operands' errors through the operation's
// partial derivatives (bounded over the operands' ranges on the box, widened by their errors),
// plus the step's own rounding. Where an operation may jump (floor, a select whose condition
// may change sign, a primitive without a finite Lipschitz bound) or has a pole in reach, the
// error is the jump's size or ∞.
#pragma once

#include <vector>

#include "asperity/eval/tape.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

// The rounding one float step adds to its exact result `exact` (the operation applied to its
// float operands, whose ranges are r[ins.in[k]]): 4 ulps of its magnitude (libm's float
// functions are within 2), what the primitives' and the blend's float formulas round inside,
// and float's least normal number (underflow).
double float_step_rounding(const Instr& ins, const std::vector<Interval>& r, Interval exact);

// E above, for the SSA tape `ssa` (compile_ssa) over `box`; ∞ where no bound is known.
double float_error_bound(const Tape& ssa, const Box& box);

}  // namespace asperity
