// Primitives: the algorithmic leaves of the field graph (gradient noise, cellular noise, the
// escape time and geometric distance of linear fractals, the Julia count). Arithmetic is a
// switch over the tape's opcodes; a primitive is one object that answers every evaluator's
// question about itself, in the coordinates of the space it sits in (after every remap):
//
//   value       exact, in double (the POV-Ray twin computes the same bits)
//   values      float over arrays, for the batch evaluator
//   gradient    value and gradient on dual numbers
//   interval    an enclosure of every value over a box
//   slope       value and directional-derivative enclosures over a box, for segment tracing
//   lipschitz   a proven bound of the gradient's norm over a box (∞ where it may jump)
//
// A primitive is identified by its name and its arguments (hash-consing and equality come
// from them), and its arguments are how exporters read it: each exporter keeps a table from
// primitive name to writer (exporters/povray/pov_primitives.cpp), so core never writes SDL.
//
// Adding one: a file in core/primitives/ that defines the class and registers its scene
// function (register_scene_function below), and an entry in each exporter's table.
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/math/dual.h"
#include "asperity/math/interval.h"
#include "asperity/math/vec.h"

namespace asperity {

class Rifs;

// A value of the scene language that a primitive can take: a number, a vector, a word, or
// a fractal system.
using PrimitiveValue = std::variant<double, Vec3, std::string, std::shared_ptr<const Rifs>>;

// Named values in a fixed order.
class PrimitiveArguments {
 public:
  PrimitiveArguments() = default;
  PrimitiveArguments(std::initializer_list<std::pair<std::string, PrimitiveValue>> values)
      : values_(values) {}

  void add(std::string name, PrimitiveValue value) {
    values_.emplace_back(std::move(name), std::move(value));
  }
  const std::vector<std::pair<std::string, PrimitiveValue>>& all() const { return values_; }

  // Throw std::out_of_range for a name that is not there or holds another kind.
  double number(std::string_view name) const { return get<double>(name); }
  int integer(std::string_view name) const { return static_cast<int>(get<double>(name)); }
  Vec3 vector(std::string_view name) const { return get<Vec3>(name); }
  const std::string& word(std::string_view name) const { return get<std::string>(name); }
  const std::shared_ptr<const Rifs>& system(std::string_view name) const {
    return get<std::shared_ptr<const Rifs>>(name);
  }
  std::optional<std::shared_ptr<const Rifs>> any_system() const;

  std::size_t hash() const;
  bool operator==(const PrimitiveArguments& o) const;  // systems by identity

 private:
  template <class T>
  const T& get(std::string_view name) const {
    for (const auto& [n, v] : values_)
      if (n == name && std::holds_alternative<T>(v)) return std::get<T>(v);
    throw std::out_of_range("primitive argument '" + std::string(name) + "' is missing");
  }
  std::vector<std::pair<std::string, PrimitiveValue>> values_;
};

// Enclosures of a value and of its derivative along a direction, over a box.
struct SlopeInterval {
  Interval value;  // f over the box
  Interval slope;  // ∇f·d over the box
  // sup |∇f·d| (∞ when unknown)
  double lipschitz() const { return slope.magnitude(); }
};

class Primitive {
 public:
  virtual ~Primitive() = default;

  // The key of the exporters' tables and the name in tape listings.
  virtual std::string_view name() const = 0;
  // What identifies this primitive besides its name (and what exporters read).
  virtual const PrimitiveArguments& arguments() const = 0;

  virtual double value(Vec3 p) const = 0;
  // out[i] = the value at (x[i], y[i], z[i]) in float; `out` may alias an input. The
  // default rounds value() lane by lane.
  virtual void values(const float* x, const float* y, const float* z, float* out,
                      std::size_t n) const;
  // How far values() may lie from value() at a point whose value has this magnitude (the
  // default: value() rounded once to float).
  virtual double float_error(double magnitude) const;
  virtual Dual gradient(const Dual& x, const Dual& y, const Dual& z) const = 0;
  // out[i] = gradient(x[i], y[i], z[i]) for i < n, bit for bit (the default calls it lane by
  // lane); `out` may alias an input.
  virtual void gradients(const Dual* x, const Dual* y, const Dual* z, Dual* out,
                         std::size_t n) const;
  virtual Interval interval(const Box& box) const = 0;
  // Over the box, with the coordinates' derivatives along the direction in dx, dy, dz. The
  // default: interval() and lipschitz() times the coordinates' rate.
  virtual SlopeInterval slope(const Box& box, Interval dx, Interval dy, Interval dz) const;
  // λ with |f(p) − f(q)| ≤ λ‖p − q‖ for p, q in the box: derived, not sampled; ∞ if none.
  virtual double lipschitz(const Box& box) const = 0;
  // The wavelength of the finest detail it adds, in its own coordinates (a noise lattice's
  // spacing, 1), which a sampling grid must resolve; ∞ for a primitive without such a scale
  // (a fractal's detail has none, and no grid resolves it all).
  virtual double detail_wavelength() const { return std::numeric_limits<double>::infinity(); }
  // A copy that answers every question above exactly as this one does for points of the box
  // (and for sub-boxes of it), at less cost there; nullptr when it has nothing to narrow.
  // Region pruning (eval/prune.h) puts it in the tapes it prunes over the box.
  virtual std::shared_ptr<const Primitive> restricted(const Box& box) const {
    (void)box;
    return nullptr;
  }

  std::size_t hash() const;
  bool equals(const Primitive& other) const {
    return name() == other.name() && arguments() == other.arguments();
  }
};

// The leaf node of a primitive at the coordinates of the space it is placed in.
Field primitive_field(std::shared_ptr<const Primitive> primitive);

// |∇g·d| ≤ λ·|J·d| for a λ-Lipschitz g of coordinates whose derivatives along d lie in
// d0, d1, d2: the enclosure [−λm, λm] (unknown when λ or m is not finite).
Interval lipschitz_times(double lambda, Interval d0, Interval d1, Interval d2);

// ---- the scene language's functions that build primitives -----------------------------------

enum class ArgumentKind { Number, Integer, Vector, Word, System };

struct ArgumentSpec {
  std::string name;
  ArgumentKind kind;
  std::optional<PrimitiveValue> fallback = std::nullopt;  // none: required
};

// A rejected argument: the scene loader points at it.
struct ArgumentError : std::runtime_error {
  ArgumentError(std::size_t index, const std::string& message, std::string hint = {})
      : std::runtime_error(message), index(index), hint(std::move(hint)) {}
  std::size_t index;  // into the function's parameters
  std::string hint;
};

struct SceneFunction {
  std::string name;
  std::vector<ArgumentSpec> params;
  // From the arguments in the order of `params` (fallbacks filled in); throws ArgumentError.
  std::function<Field(const PrimitiveArguments&)> build;
};

// A number as errors print it ("%g").
std::string format_number(double v);

// Called from a static initialiser in the primitive's file. libasperity is a shared library,
// so every such initialiser runs when it loads; linked as a static archive it would need
// --whole-archive, or the linker drops the primitives' objects that nothing references.
bool register_scene_function(SceneFunction function);
const SceneFunction* find_scene_function(std::string_view name);
std::vector<std::string> scene_function_names();

}  // namespace asperity
