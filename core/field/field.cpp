#include "asperity/field/field.h"

#include <bit>
#include <cstring>
#include <functional>
#include <mutex>
#include <unordered_map>
#include <unordered_set>

#include "asperity/field/primitive.h"
#include "asperity/field/semantics.h"

namespace asperity {

std::string_view op_name(Op op) {
  switch (op) {
    case Op::X: return "x";
    case Op::Y: return "y";
    case Op::Z: return "z";
    case Op::Const: return "const";
    case Op::Neg: return "neg";
    case Op::Abs: return "abs";
    case Op::Sqrt: return "sqrt";
    case Op::Square: return "square";
    case Op::Sin: return "sin";
    case Op::Cos: return "cos";
    case Op::Exp: return "exp";
    case Op::Log: return "log";
    case Op::Floor: return "floor";
    case Op::Add: return "add";
    case Op::Sub: return "sub";
    case Op::Mul: return "mul";
    case Op::Div: return "div";
    case Op::Min: return "min";
    case Op::Max: return "max";
    case Op::Atan2: return "atan2";
    case Op::Select: return "select";
    case Op::Length: return "length";
    case Op::Remap: return "remap";
    case Op::Blend: return "blend";
    case Op::BlendUnion: return "blend_union";
    case Op::RoundUnion: return "round_union";
    case Op::SmoothUnion: return "smooth_union";
    case Op::LipschitzHint: return "lipschitz_hint";
    case Op::Primitive: return "primitive";
  }
  return "?";
}

// ---- hash-consing -------------------------------------------------------------------------

namespace {

std::size_t mix(std::size_t h, std::size_t v) {
  return h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2));
}

std::size_t hash_of(Op op, double value, const std::array<double, 3>& params,
                    const std::vector<Field>& children, const Primitive* primitive) {
  std::size_t h = std::hash<int>{}(static_cast<int>(op));
  h = mix(h, std::bit_cast<std::uint64_t>(value));
  for (double p : params) h = mix(h, std::bit_cast<std::uint64_t>(p));
  for (const Field& c : children) h = mix(h, std::hash<const void*>{}(c.id()));
  return primitive ? mix(h, primitive->hash()) : h;
}

// Doubles compare by bit pattern so that -0 and 0 stay distinct nodes and NaN equals itself.
bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool same_primitive(const Primitive* a, const Primitive* b) {
  return a == b || (a && b && a->equals(*b));
}

}  // namespace

class NodeTable {
 public:
  static Field intern(Op op, double value, std::array<double, 3> params,
                      std::vector<Field> children,
                      std::shared_ptr<const Primitive> primitive = nullptr) {
    static NodeTable table;
    const std::size_t h = hash_of(op, value, params, children, primitive.get());
    std::lock_guard lock(table.mutex_);
    auto [first, last] = table.nodes_.equal_range(h);
    auto dead = table.nodes_.end();
    for (auto it = first; it != last; ++it) {
      auto existing = it->second.lock();
      if (!existing) {
        dead = it;
        continue;
      }
      if (existing->op == op && same_bits(existing->value, value) &&
          same_bits(existing->params[0], params[0]) && same_bits(existing->params[1], params[1]) &&
          same_bits(existing->params[2], params[2]) && existing->children == children &&
          same_primitive(existing->primitive.get(), primitive.get()))
        return Field(std::move(existing));
    }
    auto node = std::make_shared<Node>(
        Node{op, value, params, std::move(children), std::move(primitive), h});
    // A node that dies and is made again (a constant a builder makes in passing) takes its
    // own dead entry back: entries of one hash would otherwise pile up between purges
    // (1 800 dead ones under one hash, measured, made a 7 866-line model load in 90 ms).
    if (dead != table.nodes_.end()) {
      dead->second = node;
      return Field(std::move(node));
    }
    table.nodes_.emplace(h, node);
    // Drop entries of nodes that died, amortised over insertions.
    if (table.nodes_.size() > 2 * table.live_after_purge_ + 1024) {
      std::erase_if(table.nodes_, [](const auto& kv) { return kv.second.expired(); });
      table.live_after_purge_ = table.nodes_.size();
    }
    return Field(std::move(node));
  }

 private:
  std::mutex mutex_;
  std::unordered_multimap<std::size_t, std::weak_ptr<const Node>> nodes_;
  std::size_t live_after_purge_ = 0;
};

Field::Field(double constant) : Field(NodeTable::intern(Op::Const, constant, {}, {})) {}
Field Field::x() { return NodeTable::intern(Op::X, 0, {}, {}); }
Field Field::y() { return NodeTable::intern(Op::Y, 0, {}, {}); }
Field Field::z() { return NodeTable::intern(Op::Z, 0, {}, {}); }
Field Field::make(Op op, std::vector<Field> children, std::array<double, 3> params) {
  return NodeTable::intern(op, 0, params, std::move(children));
}

Field primitive_field(std::shared_ptr<const Primitive> primitive) {
  return NodeTable::intern(Op::Primitive, 0, {}, {}, std::move(primitive));
}

Op Field::op() const { return node_->op; }
double Field::value() const { return node_->value; }
const std::array<double, 3>& Field::params() const { return node_->params; }
const std::vector<Field>& Field::children() const { return node_->children; }
const Primitive* Field::primitive() const { return node_->primitive.get(); }
const std::shared_ptr<const Primitive>& Field::shared_primitive() const { return node_->primitive; }

std::size_t Field::node_count() const {
  std::unordered_set<const Node*> seen;
  std::vector<const Field*> stack{this};
  while (!stack.empty()) {
    const Field* f = stack.back();
    stack.pop_back();
    if (!seen.insert(f->id()).second) continue;
    for (const Field& c : f->children()) stack.push_back(&c);
  }
  return seen.size();
}

// ---- builders with simplification ---------------------------------------------------------

namespace {

Field unary(Op op, const Field& a) {
  if (a.is_const()) return semantics::unary(op, a.value());
  return Field::make(op, {a});
}

bool commutative(Op op) { return op == Op::Add || op == Op::Mul || op == Op::Min || op == Op::Max; }

Field binary(Op op, Field a, Field b) {
  if (a.is_const() && b.is_const()) return semantics::binary(op, a.value(), b.value());
  if (commutative(op) && a.is_const()) std::swap(a, b);  // constants go right
  // (q ∘ c1) ∘ c2 → q ∘ (c1 ∘ c2) for + and ×, as POV-Ray folds runs of constants.
  if ((op == Op::Add || op == Op::Mul) && b.is_const() && a.op() == op && a.child(1).is_const())
    return binary(op, a.child(0), semantics::binary(op, a.child(1).value(), b.value()));
  return Field::make(op, {std::move(a), std::move(b)});
}

}  // namespace

Field operator+(const Field& a, const Field& b) {
  if (b.is_const(0)) return a;
  if (a.is_const(0)) return b;
  return binary(Op::Add, a, b);
}
Field operator-(const Field& a, const Field& b) {
  if (b.is_const(0)) return a;
  return binary(Op::Sub, a, b);
}
Field operator*(const Field& a, const Field& b) {
  if (b.is_const(1)) return a;
  if (a.is_const(1)) return b;
  return binary(Op::Mul, a, b);
}
Field operator/(const Field& a, const Field& b) {
  if (b.is_const() && b.value() != 0 && !a.is_const()) return a * Field(1.0 / b.value());
  return binary(Op::Div, a, b);
}
Field operator-(const Field& a) {
  if (a.op() == Op::Neg) return a.child(0);
  return unary(Op::Neg, a);
}

Field abs(const Field& a) { return unary(Op::Abs, a); }
namespace {

// u when f is u² (square(u) or u·u), else nothing.
const Field* squared(const Field& f) {
  if (f.op() == Op::Square) return &f.child(0);
  if (f.op() == Op::Mul && f.child(0) == f.child(1)) return &f.child(0);
  return nullptr;
}

}  // namespace

// √(u² + v²) and √((u² + v²) + w²), however the sum is written, are lengths: the same value
// bit for bit (length rounds as (u·u + v·v) + w·w, and IEEE addition commutes), and a length
// is 1-Lipschitz in (u, v, w), which the rules for √ and the squares cannot see (their bound
// is ∞ where the sum reaches 0).
Field sqrt(const Field& a) {
  if (a.op() == Op::Add) {
    const Field &l = a.child(0), &r = a.child(1);
    const Field *u = squared(l), *v = squared(r);
    if (u && v) return length(*u, *v);
    // (u² + v²) + w² or w² + (u² + v²)
    for (const auto& [pair, single] : {std::pair{&l, &r}, std::pair{&r, &l}}) {
      const Field* w = squared(*single);
      if (!w || pair->op() != Op::Add) continue;
      const Field *p = squared(pair->child(0)), *q = squared(pair->child(1));
      if (p && q) return length(*p, *q, *w);
    }
  }
  return unary(Op::Sqrt, a);
}
Field square(const Field& a) { return unary(Op::Square, a); }
Field sin(const Field& a) { return unary(Op::Sin, a); }
Field cos(const Field& a) { return unary(Op::Cos, a); }
Field exp(const Field& a) { return unary(Op::Exp, a); }
Field log(const Field& a) { return unary(Op::Log, a); }
Field floor(const Field& a) { return unary(Op::Floor, a); }
Field min(const Field& a, const Field& b) { return a == b ? a : binary(Op::Min, a, b); }
Field max(const Field& a, const Field& b) { return a == b ? a : binary(Op::Max, a, b); }
Field atan2(const Field& y, const Field& x) { return binary(Op::Atan2, y, x); }

Field select(const Field& cond, const Field& if_negative, const Field& otherwise) {
  if (cond.is_const())
    return semantics::select(cond.value(), 0.0, 1.0) == 0.0 ? if_negative : otherwise;
  if (if_negative == otherwise) return otherwise;
  return Field::make(Op::Select, {cond, if_negative, otherwise});
}

Field length(const Field& a, const Field& b) {
  if (a.is_const() && b.is_const()) return semantics::length(a.value(), b.value());
  return Field::make(Op::Length, {a, b});
}
Field length(const Field& a, const Field& b, const Field& c) {
  if (a.is_const() && b.is_const() && c.is_const())
    return semantics::length(a.value(), b.value(), c.value());
  return Field::make(Op::Length, {a, b, c});
}

namespace {

// Affine combinations of the coordinates: what coordinate maps are made of.
bool is_affine_expression(const Field& f, int depth = 0) {
  if (depth > 16) return false;
  switch (f.op()) {
    case Op::X:
    case Op::Y:
    case Op::Z:
    case Op::Const: return true;
    case Op::Neg: return is_affine_expression(f.child(0), depth + 1);
    case Op::Add:
    case Op::Sub:
      return is_affine_expression(f.child(0), depth + 1) &&
             is_affine_expression(f.child(1), depth + 1);
    case Op::Mul:
      return (f.child(1).is_const() && is_affine_expression(f.child(0), depth + 1)) ||
             (f.child(0).is_const() && is_affine_expression(f.child(1), depth + 1));
    default: return false;
  }
}

}  // namespace

Field remap(const Field& f, const Field& u, const Field& v, const Field& w) {
  // Remapping a leaf, a constant or an affine expression is substitution (so composed
  // transforms stay one affine map); remapping a remap composes the maps.
  switch (f.op()) {
    case Op::Const: return f;
    case Op::X: return u;
    case Op::Y: return v;
    case Op::Z: return w;
    default: break;
  }
  if (is_affine_expression(f)) {
    const auto sub = [&](const Field& c) { return remap(c, u, v, w); };
    switch (f.op()) {
      case Op::Neg: return -sub(f.child(0));
      case Op::Add: return sub(f.child(0)) + sub(f.child(1));
      case Op::Sub: return sub(f.child(0)) - sub(f.child(1));
      default: return sub(f.child(0)) * sub(f.child(1));
    }
  }
  if (u.op() == Op::X && v.op() == Op::Y && w.op() == Op::Z) return f;
  if (f.op() == Op::Remap)
    return remap(f.child(0), remap(f.child(1), u, v, w), remap(f.child(2), u, v, w),
                 remap(f.child(3), u, v, w));
  return Field::make(Op::Remap, {f, u, v, w});
}

Field lipschitz_hint(const Field& f, double bound) {
  if (f.is_const()) return f;
  return Field::make(Op::LipschitzHint, {f}, {bound, 0, 0});
}

}  // namespace asperity
