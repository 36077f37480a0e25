// What each operation computes, written once as templates over the number type.
//
// The exact evaluator (double), the fast batch evaluator (float) and the builder's constant
// folding all use these definitions, so they cannot drift apart. The order of operations is
// part of the definition: the POV-Ray exporter writes the same sequence.
#pragma once

#include <cmath>

#include "asperity/field/field.h"

namespace asperity::semantics {

template <class T>
T min(T a, T b) {
  return a < b ? a : b;
}
template <class T>
T max(T a, T b) {
  return a > b ? a : b;
}
template <class T>
T select(T c, T a, T b) {
  return c < T(0) ? a : b;
}  // NaN takes b
// Unqualified calls: ADL finds the overloads of Dual and Interval (core/eval).
using std::abs, std::atan2, std::cos, std::exp, std::floor, std::log, std::sin, std::sqrt;

template <class T>
T length(T a, T b) {
  return sqrt(a * a + b * b);
}
template <class T>
T length(T a, T b, T c) {
  return sqrt((a * a + b * b) + c * c);
}

template <class T>
T unary(Op op, T a) {
  switch (op) {
    case Op::Neg: return -a;
    case Op::Abs: return abs(a);
    case Op::Sqrt: return sqrt(a);
    case Op::Square: return a * a;
    case Op::Sin: return sin(a);
    case Op::Cos: return cos(a);
    case Op::Exp: return exp(a);
    case Op::Log: return log(a);
    case Op::Floor: return floor(a);
    default: return a;
  }
}

template <class T>
T binary(Op op, T a, T b) {
  switch (op) {
    case Op::Add: return a + b;
    case Op::Sub: return a - b;
    case Op::Mul: return a * b;
    case Op::Div: return a / b;
    case Op::Min: return min(a, b);
    case Op::Max: return max(a, b);
    case Op::Atan2: return atan2(a, b);
    default: return a;
  }
}

inline bool is_unary(Op op) { return op >= Op::Neg && op <= Op::Floor; }
inline bool is_binary(Op op) { return op >= Op::Add && op <= Op::Atan2; }

}  // namespace asperity::semantics
