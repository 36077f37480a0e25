#include "fractal/fields.h"

namespace asperity {

Field escape_field(std::shared_ptr<const Rifs> system, int depth, bool continuous) {
  return Field::make(Op::Escape, {}, {double(depth), continuous ? 1.0 : 0.0, 0}, std::move(system));
}

Field distance_field(std::shared_ptr<const Rifs> system, double epsilon, int max_depth) {
  return Field::make(Op::IfsDistance, {}, {epsilon, double(max_depth), 0}, std::move(system));
}

const Rifs* fractal_system_of(const Field& field) {
  const Field* f = &field;
  if (f->op() == Op::Sub && f->child(1).is_const()) f = &f->child(0);
  if (f->op() == Op::Add && f->child(1).is_const()) f = &f->child(0);
  return (f->op() == Op::IfsDistance || f->op() == Op::Escape) ? f->system().get() : nullptr;
}

}  // namespace asperity
