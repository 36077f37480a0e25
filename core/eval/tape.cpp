#include "asperity/eval/tape.h"

#include <algorithm>
#include <bit>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

#include "asperity/field/fillet.h"

namespace asperity {

namespace {

class Compiler {
 public:
  Tape tape;

  std::uint32_t compile(const Field& f, std::array<std::uint32_t, 3> ctx) {
    switch (f.op()) {
      case Op::X: return ctx[0];
      case Op::Y: return ctx[1];
      case Op::Z: return ctx[2];
      case Op::Const: return constant(f.value());
      default: break;
    }
    const Key key{f.id(), ctx};
    if (auto it = memo_.find(key); it != memo_.end()) return it->second;
    std::uint32_t r;
    if (f.op() == Op::Remap) {
      const std::array<std::uint32_t, 3> inner{compile(f.child(1), ctx), compile(f.child(2), ctx),
                                               compile(f.child(3), ctx)};
      r = compile(f.child(0), inner);
    } else {
      Instr ins{f.op(), 0, 0, {0, 0, 0, 0}, f.params(), nullptr};
      if (f.op() == Op::Primitive) {
        // A leaf that reads the coordinates.
        ins.arity = 3;
        ins.in = {ctx[0], ctx[1], ctx[2], 0};
        ins.primitive = f.primitive();
        if (kept_.insert(f.primitive()).second) tape.primitives.push_back(f.shared_primitive());
      } else if (f.op() == Op::LipschitzHint) {
        ins.arity = 4;
        ins.in = {compile(f.child(0), ctx), ctx[0], ctx[1], ctx[2]};
      } else {
        ins.arity = static_cast<std::uint8_t>(f.children().size());
        for (std::size_t i = 0; i < f.children().size(); ++i) ins.in[i] = compile(f.child(i), ctx);
      }
      r = emit(ins);
    }
    memo_.emplace(key, r);
    return r;
  }

 private:
  struct Key {
    const Node* node;
    std::array<std::uint32_t, 3> ctx;
    bool operator<(const Key& o) const { return std::tie(node, ctx) < std::tie(o.node, o.ctx); }
  };

  std::uint32_t emit(Instr ins) {
    ins.out = tape.registers++;
    tape.code.push_back(ins);
    return ins.out;
  }
  std::uint32_t constant(double v) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    if (auto it = constants_.find(bits); it != constants_.end()) return it->second;
    const std::uint32_t r = emit(Instr{Op::Const, 0, 0, {0, 0, 0, 0}, {v, 0, 0}, nullptr});
    constants_.emplace(bits, r);
    return r;
  }

  std::map<Key, std::uint32_t> memo_;
  std::set<const Primitive*> kept_;
  std::unordered_map<std::uint64_t, std::uint32_t> constants_;
};

}  // namespace

Tape compile_ssa(const Field& f) {
  Compiler c;
  c.tape.ssa = true;
  c.tape.result = c.compile(f, {Tape::kX, Tape::kY, Tape::kZ});
  return std::move(c.tape);
}

Tape allocate_registers(const Tape& ssa) {
  // Hints are identities for evaluation: forward their uses to the hinted value.
  std::vector<std::uint32_t> alias(ssa.registers);
  for (std::uint32_t i = 0; i < ssa.registers; ++i) alias[i] = i;
  for (const Instr& ins : ssa.code)
    if (ins.op == Op::LipschitzHint) alias[ins.out] = alias[ins.in[0]];
  const std::uint32_t result = alias[ssa.result];

  // What the result reads once hints are gone (a hint's coordinate operands are not).
  std::vector<char> live(ssa.registers, 0);
  live[result] = 1;
  for (auto it = ssa.code.rbegin(); it != ssa.code.rend(); ++it)
    if (it->op != Op::LipschitzHint && live[it->out])
      for (int k = 0; k < it->arity; ++k) live[alias[it->in[k]]] = 1;

  std::vector<std::size_t> last_use(ssa.registers, 0);
  for (std::size_t i = 0; i < ssa.code.size(); ++i) {
    const Instr& ins = ssa.code[i];
    if (ins.op == Op::LipschitzHint || !live[ins.out]) continue;
    for (int k = 0; k < ins.arity; ++k) last_use[alias[ins.in[k]]] = i;
  }

  Tape tape;
  tape.primitives = ssa.primitives;
  std::vector<std::uint32_t> slot(ssa.registers, 0);
  for (std::uint32_t i = 0; i < 3; ++i) slot[i] = i;
  std::vector<std::uint32_t> free_slots;
  for (std::size_t i = 0; i < ssa.code.size(); ++i) {
    Instr ins = ssa.code[i];
    if (ins.op == Op::LipschitzHint || !live[ins.out]) continue;
    for (int k = 0; k < ins.arity; ++k) ins.in[k] = slot[alias[ins.in[k]]];
    // Operands whose last use is this instruction free their slots before the output is
    // placed, so an output may overwrite its own operand (evaluators read operands first).
    for (int k = 0; k < ins.arity; ++k) {
      const std::uint32_t src = alias[ssa.code[i].in[k]];
      if (src >= 3 && src != result && last_use[src] == i) {
        const std::uint32_t s = slot[src];
        if (std::find(free_slots.begin(), free_slots.end(), s) == free_slots.end())
          free_slots.push_back(s);
      }
    }
    std::uint32_t out;
    if (!free_slots.empty()) {
      out = free_slots.back();
      free_slots.pop_back();
    } else {
      out = tape.registers++;
    }
    slot[ins.out] = out;
    ins.out = out;
    tape.code.push_back(ins);
  }
  tape.result = slot[result];
  return tape;
}

Tape compile(const Field& f) { return allocate_registers(compile_ssa(f)); }

Field tape_field(const Tape& ssa) {
  if (!ssa.ssa) throw std::invalid_argument("tape_field needs an SSA tape");
  std::unordered_map<const Primitive*, std::shared_ptr<const Primitive>> owner;
  for (const auto& p : ssa.primitives) owner.emplace(p.get(), p);
  std::vector<Field> reg(ssa.registers);
  reg[Tape::kX] = Field::x(), reg[Tape::kY] = Field::y(), reg[Tape::kZ] = Field::z();
  for (const Instr& ins : ssa.code) {
    Field& out = reg[ins.out];
    switch (ins.op) {
      case Op::Const: out = Field(ins.imm[0]); break;
      case Op::LipschitzHint: out = reg[ins.in[0]]; break;
      case Op::Primitive: {
        out = primitive_field(owner.at(ins.primitive));
        if (ins.in[0] != Tape::kX || ins.in[1] != Tape::kY || ins.in[2] != Tape::kZ)
          out = Field::make(Op::Remap, {out, reg[ins.in[0]], reg[ins.in[1]], reg[ins.in[2]]});
        break;
      }
      default: {
        std::vector<Field> children;
        for (int k = 0; k < ins.arity; ++k) children.push_back(reg[ins.in[k]]);
        const bool blend =
            ins.op == Op::Blend || ins.op == Op::BlendUnion || is_fillet_union(ins.op);
        out = Field::make(ins.op, std::move(children), blend ? ins.imm : std::array<double, 3>{});
      }
    }
  }
  return reg[ssa.result];
}

std::string Tape::listing() const {
  std::ostringstream os;
  os.precision(17);
  for (const Instr& ins : code) {
    os << 'r' << ins.out << " = " << op_name(ins.op);
    if (ins.op == Op::Const) os << ' ' << ins.imm[0];
    for (int k = 0; k < ins.arity; ++k) os << " r" << ins.in[k];
    if (ins.op == Op::Blend || ins.op == Op::BlendUnion)
      os << " [r_A=" << ins.imm[0] << " r_B=" << ins.imm[1] << " p=" << ins.imm[2] << ']';
    if (is_fillet_union(ins.op)) os << " [r=" << ins.imm[0] << ']';
    if (ins.primitive) os << ' ' << ins.primitive->name();
    os << '\n';
  }
  os << "result r" << result << '\n';
  return os.str();
}

}  // namespace asperity
