// The field graph: a deduplicated DAG of nodes behind a small value-semantics handle.
//
// Every backend (evaluators, the Lipschitz analysis, exporters) reads this one
// representation. Nodes are immutable and hash-consed: building the same expression twice
// yields the same node, so shared subgraphs are stored, compiled and exported once.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

namespace asperity {

enum class Op : unsigned char {
  // leaves: the coordinates of the current (possibly remapped) space, and constants
  X,
  Y,
  Z,
  Const,
  // unary
  Neg,
  Abs,
  Sqrt,
  Square,
  Sin,
  Cos,
  Exp,
  Log,
  Floor,
  // binary
  Add,
  Sub,
  Mul,
  Div,
  Min,
  Max,
  Atan2,
  // select(c, a, b) = a if c < 0 else b (POV-Ray's select)
  Select,
  // Euclidean length of 2 or 3 children
  Length,
  // children (f, u, v, w): f evaluated at the coordinates (u, v, w)
  Remap,
  // superelliptic blend f_AB of (f_A, f_B); params r_A, r_B, p (Hart 1995, Eq. 22)
  Blend,
  // blended union min(f_A, f_B, f_AB) (Eq. 23)
  BlendUnion,
  // fillet unions (field/fillet.h), params[0] the radius: the round union, a constant-radius
  // fillet, and the smooth union, the quadratic smooth minimum
  RoundUnion,
  SmoothUnion,
  // identity in value; params[0] is a proven Lipschitz bound of the child in the
  // coordinates where the hint sits (used by shapes whose exact distance the rules overrate)
  LipschitzHint,
  // an algorithmic leaf at the current coordinates: noise, fractals (field/primitive.h)
  Primitive,
};

std::string_view op_name(Op op);

class Node;
class Primitive;

class Field {
 public:
  Field(double constant);  // NOLINT: a number is a constant field
  Field() : Field(0.0) {}

  static Field x();
  static Field y();
  static Field z();
  static Field make(Op op, std::vector<Field> children, std::array<double, 3> params = {});

  Op op() const;
  double value() const;  // of a Const
  const std::array<double, 3>& params() const;
  const std::vector<Field>& children() const;
  const Primitive* primitive() const;  // of Op::Primitive, else nullptr
  const std::shared_ptr<const Primitive>& shared_primitive() const;
  const Field& child(std::size_t i) const { return children()[i]; }
  bool is_const() const { return op() == Op::Const; }
  bool is_const(double v) const { return is_const() && value() == v; }

  // Identity of the deduplicated node: equal fields are the same node.
  const Node* id() const { return node_.get(); }
  bool operator==(const Field& o) const { return node_ == o.node_; }

  // Number of distinct nodes reachable from this one.
  std::size_t node_count() const;

 private:
  explicit Field(std::shared_ptr<const Node> n) : node_(std::move(n)) {}
  std::shared_ptr<const Node> node_;
  friend class NodeTable;
};

class Node {
 public:
  Op op;
  double value;
  std::array<double, 3> params;
  std::vector<Field> children;
  std::shared_ptr<const Primitive> primitive;
  std::size_t hash;
};

// Arithmetic. The builder folds constants (with the same arithmetic the evaluators use),
// puts constants on the right of + and ×, merges runs of constants (q + c1) + c2 and turns
// division by a constant into multiplication by its reciprocal: POV-Ray's function compiler
// does the same rewrites, so exported text and the exact evaluator round identically.
Field operator+(const Field& a, const Field& b);
Field operator-(const Field& a, const Field& b);
Field operator*(const Field& a, const Field& b);
Field operator/(const Field& a, const Field& b);
Field operator-(const Field& a);

Field abs(const Field& a);
Field sqrt(const Field& a);
Field square(const Field& a);
Field sin(const Field& a);
Field cos(const Field& a);
Field exp(const Field& a);
Field log(const Field& a);
Field floor(const Field& a);
Field min(const Field& a, const Field& b);
Field max(const Field& a, const Field& b);
Field atan2(const Field& y, const Field& x);
Field select(const Field& cond, const Field& if_negative, const Field& otherwise);
Field length(const Field& a, const Field& b);
Field length(const Field& a, const Field& b, const Field& c);
// f evaluated at the coordinates (u, v, w), which are fields of the outer coordinates.
Field remap(const Field& f, const Field& u, const Field& v, const Field& w);
Field lipschitz_hint(const Field& f, double bound);

}  // namespace asperity
