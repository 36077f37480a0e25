#include "asperity/eval/summary.h"

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/tape.h"

namespace asperity {

FieldSummary summarize_field(const Field& f, const Box& box) {
  const Tape tape = compile(f);
  PointEvaluator ev(tape);
  return {f.node_count(), tape.code.size(), tape.registers, lipschitz_bound(f, box),
          ev.interval(box)};
}

}  // namespace asperity
