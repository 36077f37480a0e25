#include "fractal/fields.h"

namespace asperity {

Field escape_field(std::shared_ptr<const Rifs> system, int depth, bool continuous) {
  return Field::make(Op::Escape, {}, {double(depth), continuous ? 1.0 : 0.0, 0}, std::move(system));
}

Field distance_field(std::shared_ptr<const Rifs> system, double epsilon, int max_depth) {
  return Field::make(Op::IfsDistance, {}, {epsilon, double(max_depth), 0}, std::move(system));
}

const Rifs* fractal_system_of(const Field& field) {
  // Peel arithmetic with constants: d − c, 8.5 − e, 1/e − c, 2·d, −d.
  const Field* f = &field;
  for (;;) {
    const Op op = f->op();
    if (op == Op::Neg) { f = &f->child(0); continue; }
    if (op == Op::Add || op == Op::Sub || op == Op::Mul || op == Op::Div) {
      if (f->child(1).is_const()) { f = &f->child(0); continue; }
      if (f->child(0).is_const()) { f = &f->child(1); continue; }
    }
    break;
  }
  return (f->op() == Op::IfsDistance || f->op() == Op::Escape) ? f->system().get() : nullptr;
}

}  // namespace asperity
