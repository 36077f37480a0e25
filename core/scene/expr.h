// The field expression language of scene files.
//
//   expr    := term (('+' | '-') term)*
//   term    := unary (('*' | '/') unary)*
//   unary   := '-' unary | power
//   power   := primary ('^' integer)?
//   primary := number | word | name | name '(' args ')' | '(' expr ')' | '[' expr (',' expr)* ']'
//   word    := '"' characters '"' | "'" characters "'"   (an argument such as kind = "f1")
//   args    := (arg (',' arg)*)?      arg := name '=' expr | expr
//
// Names are x, y, z, pi, the scene's named fields and fractal systems ([ifs.NAME]) and the
// functions of builtins.cpp.
// Parsing evaluates as it goes: the result is a Field (or a vector, for literals).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/math/vec.h"
#include "asperity/scene/error.h"

namespace asperity {

class Rifs;

struct Value {
  std::variant<Field, Vec3, std::shared_ptr<const Rifs>, std::string> v;
  std::size_t offset = 0;  // where it starts in the expression text, for errors

  bool is_field() const { return std::holds_alternative<Field>(v); }
  bool is_vector() const { return std::holds_alternative<Vec3>(v); }
  bool is_system() const { return std::holds_alternative<std::shared_ptr<const Rifs>>(v); }
  bool is_word() const { return std::holds_alternative<std::string>(v); }
  const std::string& word() const { return std::get<std::string>(v); }
  const Field& field() const { return std::get<Field>(v); }
  Vec3 vector() const { return std::get<Vec3>(v); }
  const std::shared_ptr<const Rifs>& system() const {
    return std::get<std::shared_ptr<const Rifs>>(v);
  }
};

// Where the expression text comes from: maps an offset in it to a file position.
struct ExprSource {
  std::string text;
  std::function<SourcePos(std::size_t offset)> locate;
  std::function<std::string(int line)> source_line;  // for the caret display
  // The names the resolver knows (fields, systems, parameters), for "did you mean".
  std::vector<std::string> known_names;
};

// Resolves a name that is not built in (a named field or fractal system); nullopt if
// unknown. May throw SceneError itself (a cycle, or an error inside the referenced field).
using NameResolver =
    std::function<std::optional<Value>(const std::string& name, std::size_t offset)>;

Value evaluate_expression(const ExprSource& source, const NameResolver& resolve);

// ---- built-in functions (builtins.cpp) ----------------------------------------------------
struct CallArg {
  std::string name;  // empty for a positional argument
  Value value;
  std::size_t name_offset = 0;
};

struct CallContext {
  const ExprSource& source;
  std::string function;
  std::size_t offset;
  [[noreturn]] void fail(std::size_t at, const std::string& message,
                         const std::string& hint = {}) const;
};

bool is_builtin(const std::string& name);
Value call_builtin(const CallContext& ctx, const std::vector<CallArg>& args);
std::vector<std::string> builtin_names();
// The closest of `candidates` to `name` within a small edit distance, for "did you mean".
std::string closest_name(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace asperity
