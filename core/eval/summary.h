// What `asperity info` reports of a field: the size of its graph and tape, its Lipschitz
// bound and its range over a box.
#pragma once

#include <cstddef>

#include "asperity/field/field.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

struct FieldSummary {
  std::size_t nodes = 0;              // distinct graph nodes
  std::size_t tape_instructions = 0;  // of the evaluation tape
  std::uint32_t registers = 0;
  double lipschitz = 0;  // over the box (∞ when none is known)
  Interval range;        // the interval evaluator's enclosure over the box
};

FieldSummary summarize_field(const Field& f, const Box& box);

}  // namespace asperity
