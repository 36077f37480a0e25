// The functions of the expression language: each declares its parameters (name, kind,
// default) once; binding, type checks and the errors that point at an argument are shared.
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <optional>

#include "asperity/field/primitive.h"
#include "asperity/field/shapes.h"
#include "asperity/noise/fbm.h"
#include "asperity/scene/expr.h"
#include "asperity/scene/vm_import.h"

namespace asperity {

namespace {

enum class Kind { Field, Number, Integer, Vector, NumberOrVector, Word, System };

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::Field: return "a field";
    case Kind::Number: return "a constant number";
    case Kind::Integer: return "an integer";
    case Kind::Vector: return "a vector [x, y, z]";
    case Kind::NumberOrVector: return "a number or a vector";
    case Kind::Word: return "a quoted word";
    case Kind::System: return "a fractal system (the name of an [ifs.NAME] table)";
  }
  return "?";
}

struct Param {
  const char* name;
  Kind kind;
  std::optional<std::variant<double, Vec3, std::string>> fallback = std::nullopt;
};

class Args {
 public:
  Args(const CallContext& ctx, std::vector<std::optional<Value>> values,
       std::vector<std::size_t> offsets)
      : ctx_(ctx), values_(std::move(values)), offsets_(std::move(offsets)) {}

  const Field& field(std::size_t i) const { return values_[i]->field(); }
  double number(std::size_t i) const { return values_[i]->field().value(); }
  int integer(std::size_t i) const { return static_cast<int>(number(i)); }
  Vec3 vector(std::size_t i) const { return values_[i]->vector(); }
  bool is_vector(std::size_t i) const { return values_[i]->is_vector(); }
  const std::shared_ptr<const Rifs>& system(std::size_t i) const { return values_[i]->system(); }
  const std::string& word(std::size_t i) const { return values_[i]->word(); }
  std::size_t size() const { return values_.size(); }

  // Range checks that point at the offending argument.
  void require(bool ok, std::size_t i, const std::string& message,
               const std::string& hint = {}) const {
    if (!ok) ctx_.fail(offsets_[i], ctx_.function + ": " + message, hint);
  }
  double positive(std::size_t i, const char* what) const {
    require(number(i) > 0, i, std::string(what) + " must be > 0, got " + fmt(number(i)));
    return number(i);
  }
  double at_least(std::size_t i, double lowest, const char* what) const {
    require(number(i) >= lowest, i,
            std::string(what) + " must be ≥ " + fmt(lowest) + ", got " + fmt(number(i)));
    return number(i);
  }
  Vec3 nonzero_vector(std::size_t i, const char* what) const {
    require(length(vector(i)) > 0, i, std::string(what) + " must not be the zero vector");
    return vector(i);
  }

  // The path of a file named by argument i, relative to the scene file's folder.
  std::string file(std::size_t i) const {
    const std::filesystem::path scene = ctx_.source.locate(ctx_.offset).file;
    return (scene.parent_path() / word(i)).lexically_normal().string();
  }

  static std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }

 private:
  const CallContext& ctx_;
  std::vector<std::optional<Value>> values_;
  std::vector<std::size_t> offsets_;
};

struct Builtin {
  std::vector<Param> params;
  std::function<Field(const Args&)> build;
  bool variadic = false;  // takes two or more fields
};

Field unary_of(Field (*f)(const Field&), const Args& a) { return f(a.field(0)); }

Kind kind_of(ArgumentKind k) {
  switch (k) {
    case ArgumentKind::Number: return Kind::Number;
    case ArgumentKind::Integer: return Kind::Integer;
    case ArgumentKind::Vector: return Kind::Vector;
    case ArgumentKind::Word: return Kind::Word;
    case ArgumentKind::System: return Kind::System;
  }
  return Kind::Number;
}

// A primitive's scene function as a builtin: the same binding and checks, and its
// ArgumentError pointed at the argument it names.
Builtin from_scene_function(const SceneFunction& function) {
  Builtin b;
  for (const ArgumentSpec& spec : function.params) {
    Param p{spec.name.c_str(), kind_of(spec.kind)};
    if (spec.fallback) {
      if (const auto* d = std::get_if<double>(&*spec.fallback))
        p.fallback = *d;
      else if (const auto* v = std::get_if<Vec3>(&*spec.fallback))
        p.fallback = *v;
      else if (const auto* w = std::get_if<std::string>(&*spec.fallback))
        p.fallback = *w;
    }
    b.params.push_back(p);
  }
  b.build = [&function](const Args& a) {
    PrimitiveArguments values;
    for (std::size_t i = 0; i < function.params.size(); ++i) {
      const ArgumentSpec& spec = function.params[i];
      switch (spec.kind) {
        case ArgumentKind::Number:
        case ArgumentKind::Integer: values.add(spec.name, a.number(i)); break;
        case ArgumentKind::Vector: values.add(spec.name, a.vector(i)); break;
        case ArgumentKind::Word: values.add(spec.name, a.word(i)); break;
        case ArgumentKind::System: values.add(spec.name, a.system(i)); break;
      }
    }
    try {
      return function.build(values);
    } catch (const ArgumentError& e) {
      a.require(false, e.index, e.what(), e.hint);
      throw;  // not reached: require throws
    }
  };
  return b;
}

const std::map<std::string, Builtin>& table() {
  using K = Kind;
  static const std::map<std::string, Builtin> t = [] {
    std::map<std::string, Builtin> m;
    // ---- closed-form ---------------------------------------------------------------------
    for (const auto& entry :
         std::initializer_list<std::pair<const char*, Field (*)(const Field&)>>{{"abs", abs},
                                                                                {"sqrt", sqrt},
                                                                                {"square", square},
                                                                                {"sin", sin},
                                                                                {"cos", cos},
                                                                                {"exp", exp},
                                                                                {"log", log},
                                                                                {"floor", floor}}) {
      Field (*fn)(const Field&) =
          entry.second;  // a plain variable: clang 14 cannot capture a binding
      m[entry.first] = {{{"a", K::Field}}, [fn](const Args& a) { return unary_of(fn, a); }};
    }
    m["atan2"] = {{{"y", K::Field}, {"x", K::Field}},
                  [](const Args& a) { return atan2(a.field(0), a.field(1)); }};
    m["select"] = {{{"condition", K::Field}, {"negative", K::Field}, {"otherwise", K::Field}},
                   [](const Args& a) { return select(a.field(0), a.field(1), a.field(2)); }};
    m["length"] = {{{"a", K::Field}, {"b", K::Field}, {"c", K::Field, 0.0}}, [](const Args& a) {
                     return a.field(2).is_const(0) ? length(a.field(0), a.field(1))
                                                   : length(a.field(0), a.field(1), a.field(2));
                   }};
    const auto fold = [](Field (*op)(const Field&, const Field&)) {
      return [op](const Args& a) {
        Field r = a.field(0);
        for (std::size_t i = 1; i < a.size(); ++i) r = op(r, a.field(i));
        return r;
      };
    };
    m["clamp"] = {{{"a", K::Field}, {"lo", K::Field, 0.0}, {"hi", K::Field, 1.0}},
                  [](const Args& a) { return min(max(a.field(0), a.field(1)), a.field(2)); }};
    m["min"] = {{}, fold(min), true};
    m["max"] = {{}, fold(max), true};
    m["union"] = {{}, fold(csg_union), true};
    m["intersection"] = {{}, fold(csg_intersection), true};
    m["difference"] = {{{"a", K::Field}, {"b", K::Field}},
                       [](const Args& a) { return csg_difference(a.field(0), a.field(1)); }};
    // ---- shapes --------------------------------------------------------------------------
    m["sphere"] = {{{"radius", K::Number, 1.0}, {"center", K::Vector, Vec3{}}},
                   [](const Args& a) { return sphere(a.positive(0, "radius"), a.vector(1)); }};
    m["box"] = {{{"size", K::Vector, Vec3{1, 1, 1}}, {"center", K::Vector, Vec3{}}},
                [](const Args& a) {
                  const Vec3 s = a.vector(0);
                  a.require(s.x > 0 && s.y > 0 && s.z > 0, 0, "every edge length must be > 0");
                  return box(s, a.vector(1));
                }};
    m["plane"] = {{{"normal", K::Vector, Vec3{0, 1, 0}}, {"offset", K::Number, 0.0}},
                  [](const Args& a) { return plane(a.nonzero_vector(0, "normal"), a.number(1)); }};
    m["cylinder"] = {{{"radius", K::Number, 1.0},
                      {"axis", K::Vector, Vec3{0, 1, 0}},
                      {"center", K::Vector, Vec3{}}},
                     [](const Args& a) {
                       return cylinder(a.positive(0, "radius"), a.nonzero_vector(1, "axis"),
                                       a.vector(2));
                     }};
    m["capped_cylinder"] = {
        {{"radius", K::Number, 1.0},
         {"a", K::Vector, Vec3{0, -1, 0}},
         {"b", K::Vector, Vec3{0, 1, 0}}},
        [](const Args& a) {
          a.require(length(a.vector(2) - a.vector(1)) > 0, 2, "the end points a and b must differ");
          return capped_cylinder(a.positive(0, "radius"), a.vector(1), a.vector(2));
        }};
    m["torus"] = {{{"major", K::Number, 1.0},
                   {"minor", K::Number, 0.25},
                   {"axis", K::Vector, Vec3{0, 1, 0}},
                   {"center", K::Vector, Vec3{}}},
                  [](const Args& a) {
                    return torus(a.positive(0, "major radius"), a.positive(1, "minor radius"),
                                 a.nonzero_vector(2, "axis"), a.vector(3));
                  }};
    m["capsule"] = {{{"a", K::Vector, Vec3{0, -1, 0}},
                     {"b", K::Vector, Vec3{0, 1, 0}},
                     {"radius", K::Number, 0.5}},
                    [](const Args& a) {
                      a.require(length(a.vector(1) - a.vector(0)) > 0, 1,
                                "the end points a and b must differ");
                      return capsule(a.vector(0), a.vector(1), a.positive(2, "radius"));
                    }};
    // ---- transforms ----------------------------------------------------------------------
    m["translate"] = {{{"f", K::Field}, {"offset", K::Vector}},
                      [](const Args& a) { return translate(a.field(0), a.vector(1)); }};
    m["scale"] = {
        {{"f", K::Field}, {"factor", K::NumberOrVector}}, [](const Args& a) {
          const Vec3 s = a.is_vector(1) ? a.vector(1) : Vec3{a.number(1), a.number(1), a.number(1)};
          a.require(s.x != 0 && s.y != 0 && s.z != 0, 1, "scale factors must not be 0");
          return scale(a.field(0), s);
        }};
    m["rotate"] = {{{"f", K::Field}, {"axis", K::Vector}, {"angle", K::Number}}, [](const Args& a) {
                     return rotate(a.field(0), a.nonzero_vector(1, "axis"),
                                   a.number(2) * std::numbers::pi / 180);
                   }};
    m["stretch"] = {
        {{"f", K::Field}, {"axis", K::Vector}, {"factor", K::Number}}, [](const Args& a) {
          return stretch(a.field(0), a.nonzero_vector(1, "axis"), a.positive(2, "factor"));
        }};
    m["transform"] = {{{"f", K::Field},
                       {"row0", K::Vector},
                       {"row1", K::Vector},
                       {"row2", K::Vector},
                       {"offset", K::Vector, Vec3{}}},
                      [](const Args& a) {
                        Mat3 mt;
                        for (int r = 0; r < 3; ++r)
                          for (int c = 0; c < 3; ++c) mt(r, c) = a.vector(1 + r)[c];
                        a.require(std::abs(determinant(mt)) > 1e-12, 1, "the matrix is singular",
                                  "its rows must be linearly independent");
                        return transform(a.field(0), mt, a.vector(4));
                      }};
    // ---- blends --------------------------------------------------------------------------
    const std::vector<Param> blend_params{{"a", K::Field},
                                          {"b", K::Field},
                                          {"ra", K::Number},
                                          {"rb", K::Number},
                                          {"p", K::Number, 4.0}};
    const auto params_of = [](const Args& a) {
      return BlendParams{a.positive(2, "ra (the radius of influence of a)"),
                         a.positive(3, "rb (the radius of influence of b)"),
                         a.at_least(4, 1.0, "the degree p")};
    };
    m["blend"] = {blend_params, [params_of](const Args& a) {
                    return blended_union(a.field(0), a.field(1), params_of(a));
                  }};
    m["blend_term"] = {blend_params, [params_of](const Args& a) {
                         return blend_term(a.field(0), a.field(1), params_of(a));
                       }};
    // Fillet unions (field/fillet.h): material only near where the surfaces meet.
    m["round_union"] = {{{"a", K::Field}, {"b", K::Field}, {"r", K::Number}}, [](const Args& a) {
                          return round_union(a.field(0), a.field(1),
                                             a.positive(2, "r (the fillet's radius)"));
                        }};
    m["smooth_union"] = {{{"a", K::Field}, {"b", K::Field}, {"k", K::Number}}, [](const Args& a) {
                           return smooth_union(a.field(0), a.field(1),
                                               a.positive(2, "k (the width of the blend band)"));
                         }};
    // ---- random fractals (the noise itself is a primitive: core/primitives) -----------------
    m["fbm"] = {{{"octaves", K::Integer, 4.0},
                 {"H", K::Number, 0.5},
                 {"lacunarity", K::Number, 2.0},
                 {"frequency", K::Number, 1.0},
                 {"amplitude", K::Number, 1.0},
                 {"seed", K::Integer, 0.0}},
                [](const Args& a) {
                  a.require(a.integer(0) >= 1 && a.integer(0) <= 24, 0,
                            "octaves must be from 1 to 24, got " + Args::fmt(a.number(0)),
                            "octaves beyond 24 are finer than float precision at unit scale");
                  a.require(a.number(2) > 1, 2,
                            "lacunarity must be > 1, got " + Args::fmt(a.number(2)));
                  return fbm({a.integer(0), a.number(1), a.number(2), a.positive(3, "frequency"),
                              a.number(4), a.integer(5)});
                }};
    // ---- models from elsewhere ------------------------------------------------------------
    m["import_vm"] = {{{"path", K::Word}}, [](const Args& a) {
                        const std::string path = a.file(0);
                        a.require(std::filesystem::is_regular_file(path), 0,
                                  "cannot read the model file " + path,
                                  "the path is relative to the scene file's folder");
                        return read_vm_file(path);
                      }};
    m["bark"] = {
        {{"amplitude", K::Number, 0.05},
         {"frequency", K::Integer, 16.0},
         {"octaves", K::Integer, 1.0},
         {"gain", K::Number, 0.5},
         {"inner_radius", K::Number, 1.0},
         {"axis", K::Vector, Vec3{0, 1, 0}},
         {"center", K::Vector, Vec3{}}},
        [](const Args& a) {
          a.require(a.integer(1) >= 1, 1, "frequency (ridges around the axis) must be >= 1");
          a.require(a.integer(2) >= 0 && a.integer(2) <= 24, 2, "octaves must be from 0 to 24");
          if (a.integer(2) == 0) return Field(0.0);  // no bark (a sweep's first point)
          return bark({a.number(0), a.integer(1), a.integer(2), a.number(3),
                       a.positive(4, "inner_radius"), a.nonzero_vector(5, "axis"), a.vector(6)});
        }};
    m["junction_bark"] = {
        {{"trunk_axis", K::Vector, Vec3{0, 1, 0}},
         {"trunk_center", K::Vector, Vec3{}},
         {"trunk_frequency", K::Integer, 24.0},
         {"trunk_amplitude", K::Number, 0.03},
         {"trunk_radius", K::Number, 0.5},
         {"branch_axis", K::Vector, Vec3{1, 0, 0}},
         {"branch_center", K::Vector, Vec3{0, 0.2, 0}},
         {"branch_frequency", K::Integer, 12.0},
         {"branch_amplitude", K::Number, 0.02},
         {"branch_radius", K::Number, 0.22},
         {"bend", K::Number, 0.25},
         {"turn", K::Integer, -1.0},
         {"octaves", K::Integer, 3.0},
         {"gain", K::Number, 0.5}},
        [](const Args& a) {
          const Vec3 trunk = a.nonzero_vector(0, "trunk_axis"),
                     branch = a.nonzero_vector(5, "branch_axis");
          a.require(std::abs(dot(normalize(trunk), normalize(branch))) <=
                        std::cos(10 * std::numbers::pi / 180),
                    5, "the branch's axis must leave the trunk's at 10° or more",
                    "a branch along the trunk has no junction to turn through");
          a.require(a.integer(2) >= 1, 2, "trunk_frequency (ridges around the trunk) must be >= 1");
          a.require(a.integer(7) >= 1, 7,
                    "branch_frequency (ridges around the branch) must be >= 1");
          a.require(a.integer(11) == -1 || a.integer(11) == 1, 11,
                    "turn must be -1 (the branch's fibres run toward -trunk_axis) or 1");
          a.require(a.integer(12) >= 0 && a.integer(12) <= 24, 12, "octaves must be from 0 to 24");
          if (a.integer(12) == 0) return Field(0.0);
          return junction_bark({trunk, a.vector(1), a.integer(2), a.number(3),
                                a.positive(4, "trunk_radius"), branch, a.vector(6), a.integer(7),
                                a.number(8), a.positive(9, "branch_radius"), a.positive(10, "bend"),
                                a.integer(11), a.integer(12), a.number(13)});
        }};
    // ---- primitives (core/primitives): each registers its own function ---------------------
    for (const std::string& name : scene_function_names())
      m.emplace(name, from_scene_function(*find_scene_function(name)));
    return m;
  }();
  return t;
}

bool fits(const Value& v, Kind k) {
  switch (k) {
    case Kind::Field: return v.is_field();
    case Kind::Number: return v.is_field() && v.field().is_const();
    case Kind::Integer:
      return v.is_field() && v.field().is_const() &&
             v.field().value() == std::floor(v.field().value()) &&
             std::abs(v.field().value()) < 1e9;
    case Kind::Vector: return v.is_vector();
    case Kind::NumberOrVector: return v.is_vector() || (v.is_field() && v.field().is_const());
    case Kind::Word: return v.is_word();
    case Kind::System: return v.is_system();
  }
  return false;
}

std::string signature(const std::string& name, const Builtin& b) {
  if (b.variadic) return name + "(a, b, ...)";
  std::string s = name + "(";
  for (std::size_t i = 0; i < b.params.size(); ++i)
    s += (i ? ", " : "") + std::string(b.params[i].name);
  return s + ")";
}

}  // namespace

bool is_builtin(const std::string& name) { return table().count(name) > 0; }

std::vector<std::string> builtin_names() {
  std::vector<std::string> names;
  for (const auto& [name, b] : table()) names.push_back(name);
  return names;
}

Value call_builtin(const CallContext& ctx, const std::vector<CallArg>& args) {
  const Builtin& b = table().at(ctx.function);
  if (b.variadic) {
    if (args.size() < 2)
      ctx.fail(ctx.offset, ctx.function + " takes two or more fields", signature(ctx.function, b));
    std::vector<std::optional<Value>> values;
    std::vector<std::size_t> offsets;
    for (const CallArg& a : args) {
      if (!a.name.empty()) ctx.fail(a.name_offset, ctx.function + " takes no named arguments");
      if (!a.value.is_field()) ctx.fail(a.value.offset, ctx.function + ": expected a field");
      values.push_back(a.value);
      offsets.push_back(a.value.offset);
    }
    return {b.build(Args(ctx, std::move(values), std::move(offsets))), ctx.offset};
  }

  std::vector<std::optional<Value>> values(b.params.size());
  std::vector<std::size_t> offsets(b.params.size(), ctx.offset);
  std::size_t positional = 0;
  bool named_seen = false;
  for (const CallArg& a : args) {
    std::size_t slot;
    if (a.name.empty()) {
      if (named_seen) ctx.fail(a.value.offset, "a positional argument cannot follow a named one");
      if (positional >= b.params.size())
        ctx.fail(a.value.offset,
                 ctx.function + " takes at most " + std::to_string(b.params.size()) + " arguments",
                 signature(ctx.function, b));
      slot = positional++;
    } else {
      named_seen = true;
      slot = b.params.size();
      std::vector<std::string> names;
      for (std::size_t i = 0; i < b.params.size(); ++i) {
        names.push_back(b.params[i].name);
        if (a.name == b.params[i].name) slot = i;
      }
      if (slot == b.params.size()) {
        const std::string near = closest_name(a.name, names);
        ctx.fail(
            a.name_offset, ctx.function + " has no parameter '" + a.name + "'",
            (near.empty() ? "" : "did you mean '" + near + "'? ") + signature(ctx.function, b));
      }
      if (values[slot]) ctx.fail(a.name_offset, "argument '" + a.name + "' given twice");
    }
    if (!fits(a.value, b.params[slot].kind))
      ctx.fail(a.value.offset, ctx.function + ": argument '" + b.params[slot].name + "' must be " +
                                   kind_name(b.params[slot].kind));
    values[slot] = a.value;
    offsets[slot] = a.value.offset;
  }
  for (std::size_t i = 0; i < b.params.size(); ++i) {
    if (values[i]) continue;
    const auto& fallback = b.params[i].fallback;
    if (!fallback)
      ctx.fail(ctx.offset, ctx.function + ": missing argument '" + b.params[i].name + "'",
               signature(ctx.function, b));
    if (std::holds_alternative<double>(*fallback))
      values[i] = Value{Field(std::get<double>(*fallback)), ctx.offset};
    else if (std::holds_alternative<Vec3>(*fallback))
      values[i] = Value{std::get<Vec3>(*fallback), ctx.offset};
    else
      values[i] = Value{std::get<std::string>(*fallback), ctx.offset};
  }
  return {b.build(Args(ctx, std::move(values), std::move(offsets))), ctx.offset};
}

}  // namespace asperity
