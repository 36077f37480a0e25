// Evaluators over a compiled tape. Each holds its own scratch registers: make one per
// thread. All of them read the same tape, so they compute the same function:
//   PointEvaluator  exact double values, forward-mode gradients, interval bounds over boxes
//   BatchEvaluator  float values over arrays of points (structure of arrays), the fast path
#pragma once

#include <cstddef>
#include <vector>

#include "asperity/eval/tape.h"
#include "asperity/math/dual.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

// The interval evaluator's rule for one instruction, from its operands' intervals in r (which
// the segment bounds call with operands they have tightened).
Interval interval_rule(const Instr& ins, const std::vector<Interval>& r);
// The box of three coordinate intervals.
inline Box box_of(Interval x, Interval y, Interval z) {
  return {{x.lo, y.lo, z.lo}, {x.hi, y.hi, z.hi}};
}

class PointEvaluator {
 public:
  explicit PointEvaluator(Tape tape);

  // Exact: double arithmetic in tape order, no FMA contraction (the library is built with
  // -ffp-contract=off), matching the POV-Ray export bit for bit.
  double value(Vec3 p);
  // The value of every register at p (SSA tapes: of every subexpression).
  const std::vector<double>& value_registers(Vec3 p);
  // Value and gradient by forward-mode differentiation.
  Dual gradient(Vec3 p);
  // The value and gradient of every register at p.
  const std::vector<Dual>& gradient_registers(Vec3 p);
  // An interval containing every value over the box.
  Interval interval(const Box& box);
  // The interval of every register (SSA tapes: of every subexpression) over the box.
  const std::vector<Interval>& interval_registers(const Box& box);

  const Tape& tape() const { return tape_; }

 private:
  Tape tape_;
  std::vector<double> values_;
  std::vector<Dual> duals_;
  std::vector<Interval> intervals_;
};

class BatchEvaluator {
 public:
  static constexpr std::size_t kBatch = 256;

  explicit BatchEvaluator(Tape tape);

  // out[i] = f(x[i], y[i], z[i]) for i < n, in float.
  void values(const float* x, const float* y, const float* z, float* out, std::size_t n);
  // out[i] = the value and gradient at p[i] in double, bit for bit PointEvaluator::gradient's
  // (the same operations in the same order, a lane at a time; primitives answer a batch at
  // once, the noise in SIMD lanes): the interpreter's dispatch is paid once per batch.
  void gradients(const Vec3* p, Dual* out, std::size_t n);

  const Tape& tape() const { return tape_; }

 private:
  void run_batch(const float* x, const float* y, const float* z, float* out, std::size_t n);
  void run_gradient_batch(const Vec3* p, Dual* out, std::size_t n);

  Tape tape_;
  std::vector<float> registers_;  // registers × kBatch
  std::vector<Dual> duals_;       // registers × kBatch, made on the first gradients() call
};

}  // namespace asperity
