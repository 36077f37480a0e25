#include "asperity/fractal/fields.h"

#include "asperity/field/primitive.h"

namespace asperity {

namespace {

const Rifs* system_of_primitive(const Field& f, std::string_view name) {
  if (f.op() != Op::Primitive) return nullptr;
  if (!name.empty() && f.primitive()->name() != name) return nullptr;
  const auto s = f.primitive()->arguments().any_system();
  return s ? s->get() : nullptr;
}

}  // namespace

const Rifs* fractal_system_of(const Field& field) {
  // Peel arithmetic with constants: d − c, 8.5 − e, 1/e − c, 2·d, −d.
  const Field* f = &field;
  for (;;) {
    const Op op = f->op();
    if (op == Op::Neg) {
      f = &f->child(0);
      continue;
    }
    if (op == Op::Add || op == Op::Sub || op == Op::Mul || op == Op::Div) {
      if (f->child(1).is_const()) {
        f = &f->child(0);
        continue;
      }
      if (f->child(0).is_const()) {
        f = &f->child(1);
        continue;
      }
    }
    break;
  }
  return system_of_primitive(*f, {});
}

const Rifs* distance_system_of(const Field& f) {
  if (f.op() == Op::Sub && f.child(1).is_const())
    return system_of_primitive(f.child(0), "ifs_distance");
  return system_of_primitive(f, "ifs_distance");
}

}  // namespace asperity
