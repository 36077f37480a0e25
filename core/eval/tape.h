// A field compiled to a tape: straight-line code in topological order over numbered
// registers. Registers 0, 1, 2 hold x, y, z. Remap nodes disappear in compilation: a child
// under a remap is compiled against the registers holding the remapped coordinates, so the
// tape reads only world coordinates and evaluators never recurse.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/field/primitive.h"

namespace asperity {

struct Instr {
  Op op;
  std::uint8_t arity;  // operands used in `in`
  std::uint32_t out;
  std::array<std::uint32_t, 4> in;       // operand registers
  std::array<double, 3> imm;             // Const: value; Blend*: r_A, r_B, p; LipschitzHint: bound
  const Primitive* primitive = nullptr;  // Op::Primitive (kept alive by Tape::primitives)
};

struct Tape {
  static constexpr std::uint32_t kX = 0, kY = 1, kZ = 2;

  std::vector<Instr> code;
  std::uint32_t registers = 3;
  std::uint32_t result = kX;
  // In SSA form every instruction writes a register of its own and LipschitzHint
  // instructions remain (operands: the hinted value and the coordinate registers at the
  // hint); the Lipschitz analysis reads this form. Evaluation tapes reuse registers.
  bool ssa = false;
  std::vector<std::shared_ptr<const Primitive>> primitives;  // those the code refers to

  std::string listing() const;
};

// SSA tape of a field (for analysis).
Tape compile_ssa(const Field& f);
// Evaluation tape: SSA with hints dropped and registers reused by liveness.
Tape compile(const Field& f);
Tape allocate_registers(const Tape& ssa);
// The field an SSA tape computes, node for node (no builder simplification, so
// compile(tape_field(t)) evaluates exactly as t does): what exporters that write fields
// use to write a pruned tape (eval/prune.h). Primitives not at the world coordinates come
// back under a remap; Lipschitz hints are dropped (take bounds from the tape itself:
// lipschitz_bound(ssa, box)).
Field tape_field(const Tape& ssa);

}  // namespace asperity
