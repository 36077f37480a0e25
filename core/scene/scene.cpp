#include "asperity/scene/scene.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#define TOML_EXCEPTIONS 1
#include <toml++/toml.h>

#include "asperity/field/primitive.h"
#include "asperity/fractal/rifs.h"
#include "asperity/scene/expr.h"

namespace asperity {

namespace {

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

class Loader {
 public:
  Loader(const std::string& text, const std::string& path, const ParamValues& set)
      : path_(path), lines_(split_lines(text)), set_(set) {
    try {
      root_ = toml::parse(text, path);
    } catch (const toml::parse_error& e) {
      const auto& b = e.source().begin;
      fail_at(int(b.line), int(b.column), std::string(e.description()));
    }
  }

  Scene load() {
    Scene s;
    s.path = path_;
    check_keys(root_, "",
               {"title", "description", "params", "ifs", "fields", "render", "camera", "light",
                "material", "bounds", "plot", "expect", "harness", "volume", "sweep"});
    s.title = get_line(root_, "title");
    s.description = get_string(root_, "description", "");
    load_params(table(root_, "params"), s);
    if (auto* t = table(root_, "sweep")) load_sweep(*t, s);
    if (auto* t = table(root_, "ifs")) load_systems(*t, s);
    load_fields(s);
    if (auto* t = table(root_, "bounds")) load_bounds(*t, s.bounds);
    if (auto* t = table(root_, "camera")) load_camera(*t, s.camera);
    if (auto* t = table(root_, "light")) load_light(*t, s.light);
    if (auto* t = table(root_, "material")) {
      check_keys(*t, "material", {"color"});
      s.material.color = get_vector(*t, "color", s.material.color);
      const Vec3& c = s.material.color;
      if (!(c.x >= 0 && c.x <= 1 && c.y >= 0 && c.y <= 1 && c.z >= 0 && c.z <= 1))
        fail(*t->get("color"), "'color' components must be from 0 to 1 (a reflectance)");
    }
    const toml::table* render = table(root_, "render");
    if (render) load_render(*render, s.render);
    if (auto* t = table(root_, "plot")) s.plot = load_plot(*t, s);
    if (auto* t = table(root_, "expect")) load_expectations(*t, s);
    if (auto* t = table(root_, "harness")) {
      check_keys(*t, "harness",
                 {"voxel_divisions", "pov_samples", "media_samples", "media_sampled", "modes"});
      if (const toml::node* m = t->get("modes")) {
        if (!m->is_array() || m->as_array()->empty())
          fail(*m, "'modes' must be a non-empty array of mode names");
        for (const toml::node& e : *m->as_array()) {
          if (!e.is_string()) fail(e, "'modes' entries must be strings");
          try {
            s.harness.modes.push_back(parse_mode(e.as_string()->get(), kHarnessModes));
          } catch (const std::invalid_argument& err) {
            fail(e, err.what());
          }
        }
      }
      s.harness.voxel_divisions = get_int(*t, "voxel_divisions", 0, 8, 2048);
      s.harness.pov_samples = get_int(*t, "pov_samples", 0, 8, 1024);
      s.harness.media_samples = get_int(*t, "media_samples", 0, 1, 4096);
      s.harness.media_sampled = get_int(*t, "media_sampled", 0, 8, 1024);
    }
    if (auto* t = table(root_, "volume")) load_volume(*t, s.volume);
    const toml::node* field_key = render ? render->get("field") : nullptr;
    if (auto it = s.fields.find(s.render.field); it != s.fields.end()) {
      s.surface = it->second;
    } else if (field_key || !s.plot) {
      std::vector<std::string> names(s.field_order);
      const std::string near = closest_name(s.render.field, names);
      fail(field_key ? *field_key : static_cast<const toml::node&>(root_),
           "no field named '" + s.render.field + "' to render",
           near.empty() ? "name one of [fields] in render.field" : "did you mean '" + near + "'?");
    }
    return s;
  }

 private:
  // ---- errors -----------------------------------------------------------------------------
  [[noreturn]] void fail_at(int line, int column, const std::string& message,
                            const std::string& hint = {}) const {
    const std::string src = (line >= 1 && line <= int(lines_.size())) ? lines_[line - 1] : "";
    throw SceneError({path_, line, column}, message, hint, src);
  }
  [[noreturn]] void fail(const toml::node& n, const std::string& message,
                         const std::string& hint = {}) const {
    fail_at(int(n.source().begin.line), int(n.source().begin.column), message, hint);
  }

  void check_keys(const toml::table& t, const std::string& where,
                  std::initializer_list<const char*> allowed) const {
    std::vector<std::string> names(allowed.begin(), allowed.end());
    for (const auto& [key, node] : t) {
      const std::string k(key.str());
      if (std::find(names.begin(), names.end(), k) != names.end()) continue;
      const std::string near = closest_name(k, names);
      const auto& b = key.source().begin;
      fail_at(int(b.line), int(b.column),
              "unknown key '" + k + "'" + (where.empty() ? "" : " in [" + where + "]"),
              near.empty() ? "allowed keys: " + join(names) : "did you mean '" + near + "'?");
    }
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  }

  // ---- typed getters ----------------------------------------------------------------------
  const toml::table* table(const toml::table& t, const char* key) const {
    const toml::node* n = t.get(key);
    if (!n) return nullptr;
    if (!n->is_table()) fail(*n, std::string("'") + key + "' must be a table: [" + key + "]");
    return n->as_table();
  }
  std::string get_string(const toml::table& t, const char* key, std::string fallback) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_string()) fail(*n, std::string("'") + key + "' must be a string");
    return n->as_string()->get();
  }
  // Field and system names are what expressions refer to and exporters write as identifiers.
  void check_name(const toml::key& key, const char* what) const {
    if (is_name(key.str())) return;
    const auto& b = key.source().begin;
    fail_at(
        int(b.line), int(b.column),
        std::string("the ") + what + " name \"" + printable(key.str()) + "\" is not a name",
        std::string(what) + " names are ASCII letters, digits and '_', not starting with a digit");
  }
  // A one-line string: no control characters (a description may have line breaks).
  std::string get_line(const toml::table& t, const char* key) const {
    const std::string v = get_string(t, key, "");
    for (unsigned char c : v)
      if (c < 0x20 || c == 0x7f)
        fail(*t.get(key),
             std::string("'") + key + "' holds a control character: \"" + printable(v) + "\"",
             "a title is one line of text");
    return v;
  }
  double number_of(const toml::node& n, const char* key) const {
    double v;
    if (n.is_integer())
      v = double(n.as_integer()->get());
    else if (n.is_floating_point())
      v = n.as_floating_point()->get();
    else
      fail(n, std::string("'") + key + "' must be a number");
    if (!std::isfinite(v))
      fail(n, std::string("'") + key + "' must be finite, got " + (std::isnan(v) ? "nan" : "inf"));
    return v;
  }
  double get_number(const toml::table& t, const char* key, double fallback) const {
    const toml::node* n = t.get(key);
    return n ? number_of(*n, key) : fallback;
  }
  double get_positive(const toml::table& t, const char* key, double fallback) const {
    const double v = get_number(t, key, fallback);
    if (!(v > 0)) fail(*t.get(key), std::string("'") + key + "' must be > 0");
    return v;
  }
  int get_int(const toml::table& t, const char* key, int fallback, int lo, int hi) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_integer()) fail(*n, std::string("'") + key + "' must be an integer");
    const auto v = n->as_integer()->get();
    if (v < lo || v > hi)
      fail(*n, std::string("'") + key + "' must be from " + std::to_string(lo) + " to " +
                   std::to_string(hi) + ", got " + std::to_string(v));
    return int(v);
  }
  bool get_bool(const toml::table& t, const char* key, bool fallback) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_boolean()) fail(*n, std::string("'") + key + "' must be true or false");
    return n->as_boolean()->get();
  }
  std::vector<double> get_numbers(const toml::table& t, const char* key, std::size_t count) const {
    const toml::node* n = t.get(key);
    if (!n->is_array() || n->as_array()->size() != count)
      fail(*n,
           std::string("'") + key + "' must be an array of " + std::to_string(count) + " numbers");
    std::vector<double> v;
    for (const toml::node& e : *n->as_array()) v.push_back(number_of(e, key));
    return v;
  }
  Vec3 get_vector(const toml::table& t, const char* key, Vec3 fallback) const {
    if (!t.get(key)) return fallback;
    const auto v = get_numbers(t, key, 3);
    return {v[0], v[1], v[2]};
  }
  void get_size(const toml::table& t, int& w, int& h) const {
    if (!t.get("size")) return;
    const auto v = get_numbers(t, "size", 2);
    for (double d : v)
      if (d != std::floor(d) || d < 1 || d > kMaxImageSide)
        fail(*t.get("size"),
             "'size' must be two integers from 1 to " + std::to_string(kMaxImageSide),
             "larger images need an explicit limit on the command line");
    w = int(v[0]), h = int(v[1]);
  }
  std::string get_choice(const toml::table& t, const char* key, std::string fallback,
                         const std::vector<std::string>& choices) const {
    const std::string v = get_string(t, key, fallback);
    if (std::find(choices.begin(), choices.end(), v) == choices.end())
      fail(*t.get(key),
           std::string("'") + key + "' must be one of: " + join(choices) + "; got '" + v + "'");
    return v;
  }

  // ---- sections ---------------------------------------------------------------------------
  void load_fields(Scene& s) {
    const toml::table* fields = table(root_, "fields");
    if (!fields) return;
    fields_ = fields;
    for (const auto& [key, node] : *fields) {
      const std::string name(key.str());
      if (systems_.count(name)) {
        const auto& b = key.source().begin;
        fail_at(int(b.line), int(b.column),
                "'" + name + "' already names a fractal system in [ifs]");
      }
      check_name(key, "field");
      check_not_a_param(key, "field");
      if (name == "x" || name == "y" || name == "z" || name == "pi" || is_builtin(name)) {
        const auto& b = key.source().begin;
        fail_at(int(b.line), int(b.column), "the field name '" + name + "' is reserved",
                "x, y, z, pi and function names cannot name fields");
      }
      s.field_order.push_back(name);
    }
    for (const std::string& name : s.field_order) s.fields[name] = resolve(name);
  }

  // [params]: name = number, or name = { value = v, min = a, max = b } (either bound
  // optional). Values from `set_` replace the file's, within the range.
  void load_params(const toml::table* t, Scene& s) {
    if (t)
      for (const auto& [key, node] : *t) {
        const std::string name(key.str());
        check_name(key, "parameter");
        const auto& b = key.source().begin;
        if (name == "x" || name == "y" || name == "z" || name == "pi" || is_builtin(name))
          fail_at(int(b.line), int(b.column), "the parameter name '" + name + "' is reserved",
                  "x, y, z, pi and function names cannot name parameters");
        SceneParam p{name, 0, 0, std::nullopt, std::nullopt, int(b.line), int(b.column)};
        if (const toml::table* range = node.as_table()) {
          check_keys(*range, "params." + name, {"value", "min", "max"});
          const toml::node* v = range->get("value");
          if (!v) fail(node, "parameter '" + name + "' needs a 'value'");
          p.value = number_of(*v, "value");
          if (const toml::node* lo = range->get("min")) p.min = number_of(*lo, "min");
          if (const toml::node* hi = range->get("max")) p.max = number_of(*hi, "max");
          if (p.min && p.max && *p.min > *p.max)
            fail(node, "parameter '" + name + "': min exceeds max");
          if (!in_range(p, p.value))
            fail(*v, "parameter '" + name + "' = " + format_number(p.value) + " is outside " +
                         range_text(p));
        } else {
          p.value = number_of(node, name.c_str());
        }
        p.file_value = p.value;
        s.params.push_back(p);
      }
    std::sort(s.params.begin(), s.params.end(),
              [](const SceneParam& a, const SceneParam& b) { return a.name < b.name; });
    for (const auto& assignment : set_) {
      // (not a structured binding: clang 14 cannot capture those in lambdas)
      const std::string& name = assignment.first;
      const double value = assignment.second;
      const auto it = std::find_if(s.params.begin(), s.params.end(),
                                   [&](const SceneParam& p) { return p.name == name; });
      if (it == s.params.end()) {
        std::vector<std::string> names;
        for (const SceneParam& p : s.params) names.push_back(p.name);
        const std::string near = closest_name(name, names);
        const toml::source_position at = t ? t->source().begin : toml::source_position{1, 1};
        fail_at(int(at.line), int(at.column), "no parameter '" + name + "' to set",
                near.empty() ? (names.empty() ? std::string("the scene has no [params]")
                                              : "its parameters: " + join(names))
                             : "did you mean '" + near + "'?");
      }
      if (!std::isfinite(value) || !in_range(*it, value))
        fail_at(it->line, it->column,
                "parameter '" + name + "' set to " + format_number(value) + ", outside " +
                    range_text(*it));
      it->value = value;
    }
    for (const SceneParam& p : s.params) params_[p.name] = p.value;
  }
  // [sweep]: name = [values] or { from, to, steps } (frames for t), and zip; names that
  // --set fixed are left out.
  void load_sweep(const toml::table& t, Scene& s) {
    SceneSweep sweep;
    sweep.line = int(t.source().begin.line), sweep.column = int(t.source().begin.column);
    sweep.zip = get_bool(t, "zip", false);
    std::size_t product = 1;
    std::optional<std::size_t> zip_length;
    for (const auto& [key, node] : t) {
      const std::string name(key.str());
      if (name == "zip") continue;
      const auto& b = key.source().begin;
      const auto param = std::find_if(s.params.begin(), s.params.end(),
                                      [&](const SceneParam& p) { return p.name == name; });
      if (param == s.params.end()) {
        std::vector<std::string> names;
        for (const SceneParam& p : s.params) names.push_back(p.name);
        const std::string near = closest_name(name, names);
        fail_at(int(b.line), int(b.column), "the sweep's '" + name + "' is not a parameter",
                near.empty() ? "declare it in [params] (" + name + " = 0), or sweep zip and " +
                                   (names.empty() ? std::string("parameters") : join(names))
                             : "did you mean '" + near + "'?");
      }
      std::vector<double> values;
      if (const toml::array* list = node.as_array()) {
        if (list->empty()) fail(node, "the sweep's '" + name + "' lists no values");
        for (const toml::node& v : *list) values.push_back(number_of(v, name.c_str()));
      } else if (const toml::table* range = node.as_table()) {
        const bool time = name == "t";
        check_keys(*range, "sweep." + name,
                   time ? std::initializer_list<const char*>{"from", "to", "steps", "frames"}
                        : std::initializer_list<const char*>{"from", "to", "steps"});
        for (const char* k : {"from", "to"})
          if (!range->get(k)) fail(node, "the sweep's '" + name + "' needs '" + k + "'");
        const char* count_key = range->get("frames") ? "frames" : "steps";
        if (range->get("frames") && range->get("steps"))
          fail(node, "the sweep's '" + name + "' has both 'steps' and 'frames'",
               "they mean the same: the number of values, both ends included");
        if (!range->get(count_key))
          fail(node, "the sweep's '" + name + "' needs '" + count_key + "'",
               "the number of values from 'from' to 'to', both ends included");
        const double from = number_of(*range->get("from"), "from"),
                     to = number_of(*range->get("to"), "to");
        const int n = get_int(*range, count_key, 0, 1, int(kMaxSweepPoints));
        for (int i = 0; i < n; ++i)
          values.push_back(n == 1 ? from : i == n - 1 ? to : from + (to - from) * i / (n - 1));
      } else {
        fail(node, "the sweep's '" + name + "' must be a list of numbers or a table",
             name + " = [1, 2, 3], or " + name + " = { from = 0, to = 1, steps = 5 }");
      }
      for (double v : values)
        if (!in_range(*param, v))
          fail(node, "the sweep's '" + name + "' reaches " + format_number(v) + ", outside " +
                         range_text(*param));
      if (set_.count(name)) continue;  // fixed from outside
      if (sweep.zip && zip_length && *zip_length != values.size())
        fail(node, "zipped sweep lists must have equal lengths: '" + name + "' has " +
                       std::to_string(values.size()) + ", '" + sweep.names.front() + "' " +
                       std::to_string(*zip_length));
      zip_length = values.size();
      product *= values.size();
      if (!sweep.zip && product > kMaxSweepPoints)
        fail(node, "the sweep has more than " + std::to_string(kMaxSweepPoints) + " points");
      sweep.names.push_back(name);
      sweep.values.push_back(std::move(values));
    }
    if (t.size() == (t.get("zip") ? 1u : 0u))
      fail_at(sweep.line, sweep.column, "the sweep names no parameter",
              "e.g. octaves = [1, 2, 3] under [sweep]");
    if (sweep.names.empty()) return;  // every swept parameter was set from outside
    s.sweep = std::move(sweep);
  }
  static bool in_range(const SceneParam& p, double v) {
    return (!p.min || v >= *p.min) && (!p.max || v <= *p.max);
  }
  static std::string range_text(const SceneParam& p) {
    return "its range [" + (p.min ? format_number(*p.min) : std::string("-inf")) + ", " +
           (p.max ? format_number(*p.max) : std::string("inf")) + "]";
  }
  void check_not_a_param(const toml::key& key, const char* what) const {
    if (!params_.count(std::string(key.str()))) return;
    const auto& b = key.source().begin;
    fail_at(int(b.line), int(b.column),
            "the " + std::string(what) + " name '" + std::string(key.str()) +
                "' already names a parameter in [params]");
  }

  // [ifs.NAME]: maps as rows of the paper's a b c d e f (2-D) or 12 numbers m00 m01 m02 tx
  // m10 m11 m12 ty m20 m21 m22 tz (3-D); edges [i, j] (A_i feeds A_j), all pairs if absent.
  void load_systems(const toml::table& ifs, Scene& s) {
    for (const auto& [key, node] : ifs) {
      const std::string name(key.str());
      check_name(key, "system");
      check_not_a_param(key, "system");
      if (!node.is_table()) fail(node, "[ifs." + name + "] must be a table with 'maps'");
      const toml::table& t = *node.as_table();
      check_keys(t, "ifs." + name, {"maps", "edges"});
      const toml::node* maps = t.get("maps");
      if (!maps || !maps->is_array() || maps->as_array()->empty())
        fail(maps ? *maps : static_cast<const toml::node&>(t),
             "[ifs." + name + "] needs 'maps': an array of rows",
             "2-D rows are the paper's [a, b, c, d, e, f]");
      // The escape-time search branches over every map at every level; the bundled systems
      // have at most 20 maps, and thousands would make one evaluation cost seconds.
      constexpr std::size_t kMaxMaps = 1024;
      if (maps->as_array()->size() > kMaxMaps)
        fail(*maps,
             "[ifs." + name + "] has " + std::to_string(maps->as_array()->size()) +
                 " maps; at most " + std::to_string(kMaxMaps) + " are allowed",
             "a system of many maps is better written as fewer maps under a digraph");
      std::vector<AffineMap> list;
      int dimension = 0;
      for (const toml::node& row : *maps->as_array()) {
        if (!row.is_array()) fail(row, "each map is an array of 6 (2-D) or 12 (3-D) numbers");
        const auto& arr = *row.as_array();
        std::vector<double> v;
        for (const toml::node& e : arr) v.push_back(number_of(e, "maps"));
        const int dim = v.size() == 6 ? 2 : v.size() == 12 ? 3 : 0;
        if (!dim)
          fail(row,
               "a map has 6 numbers (2-D: a b c d e f) or 12 (3-D: a 3x4 matrix by rows), this "
               "one " +
                   std::to_string(v.size()));
        if (dimension && dim != dimension)
          fail(row, "all maps of a system have the same dimension");
        dimension = dim;
        if (dim == 2) {
          list.push_back(affine_2d(v[0], v[1], v[2], v[3], v[4], v[5]));
        } else {
          AffineMap w;
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) w.m(r, c) = v[r * 4 + c];
            w.t[r] = v[r * 4 + 3];
          }
          list.push_back(w);
        }
      }
      std::vector<std::pair<int, int>> edges;
      if (const toml::node* e = t.get("edges")) {
        if (!e->is_array() || e->as_array()->empty())
          fail(*e, "'edges' must be a non-empty array of [i, j] pairs",
               "leave it out for a plain IFS (every map follows every map)");
        for (const toml::node& pair : *e->as_array()) {
          if (!pair.is_array() || pair.as_array()->size() != 2 ||
              !pair.as_array()->get(0)->is_integer() || !pair.as_array()->get(1)->is_integer())
            fail(pair, "an edge is a pair of map indices [i, j]: A_i feeds A_j");
          edges.emplace_back(int(pair.as_array()->get(0)->as_integer()->get()),
                             int(pair.as_array()->get(1)->as_integer()->get()));
        }
      }
      try {
        s.systems[name] =
            std::make_shared<const Rifs>(name, dimension, std::move(list), std::move(edges));
      } catch (const std::invalid_argument& err) {
        // Point at the map the message names, if it names one.
        const std::string msg = err.what();
        const toml::node* at = maps;
        if (msg.rfind("map ", 0) == 0) {
          const std::size_t index = std::stoul(msg.substr(4));
          if (index < maps->as_array()->size()) at = maps->as_array()->get(index);
        } else if (msg.rfind("edge", 0) == 0 && t.get("edges")) {
          at = t.get("edges");
        }
        fail(*at, "[ifs." + name + "] " + msg);
      }
      systems_[name] = s.systems[name];
    }
  }

  // Where each character of a string value sits in the file: walk the raw source from the
  // value's opening quote, so that positions inside an expression are exact.
  ExprSource source_of(const toml::node& n, const std::string& text) const {
    const auto begin = n.source().begin;
    std::vector<std::pair<int, int>> pos;  // (line, column) of each character of the value
    int line = int(begin.line), col = int(begin.column);
    const auto raw = [&](int l, int c) -> char {
      if (l < 1 || l > int(lines_.size())) return '\0';
      const std::string& s = lines_[l - 1];
      return c >= 1 && c <= int(s.size()) ? s[c - 1] : '\n';
    };
    const char quote = raw(line, col);
    const bool multiline = raw(line, col + 1) == quote && raw(line, col + 2) == quote;
    col += multiline ? 3 : 1;
    if (multiline && raw(line, col) == '\n') {
      ++line;
      col = 1;
    }  // TOML trims that newline
    for (std::size_t i = 0; i < text.size(); ++i) {
      pos.emplace_back(line, col);
      if (text[i] == '\n') {
        ++line;
        col = 1;
        continue;
      }
      if (quote == '"' && raw(line, col) == '\\')
        col += 2;  // an escape: close enough
      else
        ++col;
    }
    pos.emplace_back(line, col);
    ExprSource src;
    src.text = text;
    for (const auto& [name, value] : params_) src.known_names.push_back(name);
    for (const auto& [name, system] : systems_) src.known_names.push_back(name);
    if (fields_)
      for (const auto& [key, node] : *fields_) src.known_names.emplace_back(key.str());
    src.locate = [this, pos](std::size_t offset) {
      const auto& p = pos[std::min(offset, pos.size() - 1)];
      return SourcePos{path_, p.first, p.second};
    };
    src.source_line = [this](int l) {
      return (l >= 1 && l <= int(lines_.size())) ? lines_[l - 1] : std::string();
    };
    return src;
  }

  Field resolve(const std::string& name) {
    if (auto it = done_.find(name); it != done_.end()) return it->second;
    const toml::node* n = fields_->get(name);
    if (!n->is_string()) {
      if (n->is_integer() || n->is_floating_point()) {
        done_[name] = Field(number_of(*n, name.c_str()));
        return done_[name];
      }
      fail(*n, "field '" + name + "' must be an expression in a string",
           "e.g. " + name + " = \"sphere(radius = 1)\"");
    }
    active_.push_back(name);
    const Field f = expression_field(*n, "field '" + name + "'");
    active_.pop_back();
    done_[name] = f;
    return f;
  }

  // The string node's expression as a field (`what` names it in errors); names in it refer to
  // [ifs] systems and [fields].
  Field expression_field(const toml::node& n, const std::string& what) {
    const ExprSource src = source_of(n, n.as_string()->get());
    const NameResolver resolver = [&](const std::string& ref,
                                      std::size_t offset) -> std::optional<Value> {
      if (auto sys = systems_.find(ref); sys != systems_.end()) return Value{sys->second, offset};
      if (auto par = params_.find(ref); par != params_.end())
        return Value{Field(par->second), offset};
      if (!fields_ || !fields_->get(ref)) return std::nullopt;
      if (std::find(active_.begin(), active_.end(), ref) != active_.end()) {
        std::string cycle;
        for (auto it = std::find(active_.begin(), active_.end(), ref); it != active_.end(); ++it)
          cycle += *it + " -> ";
        const SourcePos p = src.locate(offset);
        throw SceneError(p, "fields refer to each other in a cycle: " + cycle + ref,
                         "a field cannot depend on itself", src.source_line(p.line));
      }
      return Value{resolve(ref), offset};
    };
    const Value v = evaluate_expression(src, resolver);
    if (!v.is_field()) {
      const SourcePos p = src.locate(0);
      throw SceneError(
          p, what + " is " + (v.is_word() ? "a quoted word" : "a vector") + ", not a field", "",
          src.source_line(p.line));
    }
    return v.field();
  }

  void load_bounds(const toml::table& t, Box& b) {
    check_keys(t, "bounds", {"min", "max"});
    b.lo = get_vector(t, "min", b.lo);
    b.hi = get_vector(t, "max", b.hi);
    if (!(b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z))
      fail(t.get("max") ? *t.get("max") : static_cast<const toml::node&>(t),
           "bounds: max must exceed min on every axis");
  }

  void load_camera(const toml::table& t, Camera& c) {
    check_keys(t, "camera", {"eye", "look_at", "up", "fov", "projection", "width"});
    c.eye = get_vector(t, "eye", c.eye);
    c.look_at = get_vector(t, "look_at", c.look_at);
    c.up = get_vector(t, "up", c.up);
    c.fov_degrees = get_number(t, "fov", c.fov_degrees);
    if (!(c.fov_degrees > 0 && c.fov_degrees < 180))
      fail(*t.get("fov"), "'fov' must be between 0 and 180 degrees");
    c.orthographic = get_choice(t, "projection", "perspective", {"perspective", "orthographic"}) ==
                     "orthographic";
    c.ortho_width = get_positive(t, "width", c.ortho_width);
    const Vec3 d = c.look_at - c.eye;
    if (length(d) == 0)
      fail(t.get("look_at") ? *t.get("look_at") : static_cast<const toml::node&>(t),
           "camera: look_at equals eye");
    if (length(cross(d, c.up)) < 1e-9 * length(d) * length(c.up))
      fail(t.get("up") ? *t.get("up") : static_cast<const toml::node&>(t),
           "camera: 'up' is parallel to the view direction");
  }

  void load_light(const toml::table& t, Light& l) {
    check_keys(t, "light", {"direction", "position", "intensity", "ambient", "shadows"});
    if (t.get("direction") && t.get("position"))
      fail(*t.get("position"), "a light has a direction or a position, not both");
    if (t.get("position")) {
      l.directional = false;
      l.position = get_vector(t, "position", l.position);
    }
    l.direction = get_vector(t, "direction", l.direction);
    if (length(l.direction) == 0)
      fail(*t.get("direction"), "light direction must not be the zero vector");
    l.intensity = get_number(t, "intensity", l.intensity);
    l.ambient = get_number(t, "ambient", l.ambient);
    l.shadows = get_bool(t, "shadows", l.shadows);
  }

  void load_volume(const toml::table& t, VolumeSettings& v) {
    v.given = true;
    check_keys(t, "volume",
               {"density", "shell", "scale", "color", "absorption_color", "emission_color",
                "emission", "step"});
    if (const toml::node* n = t.get("density")) {
      if (!n->is_string())
        fail(*n, "'density' must be an expression in a string",
             "e.g. density = \"clamp(-surface / 0.05, 0, 1)\"");
      v.density = expression_field(*n, "the density");
    }
    if (t.get("density") && t.get("shell"))
      fail(*t.get("shell"), "'shell' is the default density's width; this scene names a density");
    v.shell = get_number(t, "shell", 0);
    if (t.get("shell") && !(v.shell > 0)) fail(*t.get("shell"), "'shell' must be > 0");
    v.scale = get_number(t, "scale", 0);
    if (t.get("scale") && !(v.scale > 0)) fail(*t.get("scale"), "'scale' must be > 0");
    v.step = get_number(t, "step", 0);
    if (t.get("step") && !(v.step > 0)) fail(*t.get("step"), "'step' must be > 0");
    auto colour = [&](const char* key, Vec3 fallback) {
      const Vec3 c = get_vector(t, key, fallback);
      if (!(c.x >= 0 && c.x <= 1 && c.y >= 0 && c.y <= 1 && c.z >= 0 && c.z <= 1))
        fail(*t.get(key), std::string("'") + key + "' components must be from 0 to 1");
      return c;
    };
    if (t.get("color")) v.color = colour("color", {});
    v.absorption_color = colour("absorption_color", v.absorption_color);
    v.emission_color = colour("emission_color", v.emission_color);
    v.emission = get_number(t, "emission", 0);
    if (v.emission < 0) fail(*t.get("emission"), "'emission' must be >= 0");
  }

  void load_render(const toml::table& t, RenderSettings& r) {
    check_keys(t, "render",
               {"field", "size", "tracer", "hit_tolerance", "max_steps", "relaxation", "march_step",
                "accuracy", "max_gradient", "spp"});
    r.field = get_string(t, "field", r.field);
    get_size(t, r.width, r.height);
    std::vector<std::string> tracers;
    for (TracerKind k : kTracerKinds) tracers.push_back(tracer_name(k));
    r.tracer = parse_tracer_kind(get_choice(t, "tracer", tracer_name(r.tracer), tracers));
    r.tracer_given = t.contains("tracer");
    r.hit_tolerance = get_positive(t, "hit_tolerance", r.hit_tolerance);
    r.max_steps = get_int(t, "max_steps", r.max_steps, 1, 1 << 20);
    r.relaxation = get_number(t, "relaxation", r.relaxation);
    if (!(r.relaxation >= 1 && r.relaxation < 2))
      fail(*t.get("relaxation"), "'relaxation' must be in [1, 2)");
    r.march_step = get_positive(t, "march_step", r.march_step);
    r.accuracy = get_positive(t, "accuracy", r.accuracy);
    r.max_gradient = get_number(t, "max_gradient", r.max_gradient);
    if (r.max_gradient < 0)
      fail(*t.get("max_gradient"), "'max_gradient' must be >= 0 (0: the Lipschitz bound)");
    r.spp = get_int(t, "spp", r.spp, 1, 256);
    try {
      check_spp(r.spp);
    } catch (const std::invalid_argument& e) {
      fail(*t.get("spp"), e.what());
    }
  }

  void load_expectations(const toml::table& expect, Scene& s) const {
    const std::vector<std::string> renderers(std::begin(kComparedRenderers),
                                             std::end(kComparedRenderers));
    const std::vector<std::string> metrics(std::begin(kComparisonMetrics),
                                           std::end(kComparisonMetrics));
    for (const auto& [key, node] : expect) {
      const std::string renderer(key.str());
      if (std::find(renderers.begin(), renderers.end(), renderer) == renderers.end()) {
        const auto& b = key.source().begin;
        fail_at(
            int(b.line), int(b.column),
            "[expect." + renderer + "]: no such renderer to compare with",
            "expectations are for " + join(renderers) + " (each against asperity's own render)");
      }
      if (!node.is_table())
        fail(node, "'expect." + renderer + "' must be a table: [expect." + renderer + "]");
      for (const auto& [mkey, value] : *node.as_table()) {
        const std::string metric(mkey.str());
        const auto& b = mkey.source().begin;
        if (std::find(metrics.begin(), metrics.end(), metric) == metrics.end()) {
          const std::string near = closest_name(metric, metrics);
          fail_at(int(b.line), int(b.column),
                  "unknown metric '" + metric + "' in [expect." + renderer + "]",
                  near.empty() ? "metrics: " + join(metrics) : "did you mean '" + near + "'?");
        }
        Expectation e;
        e.renderer = renderer, e.metric = metric;
        e.where = path_ + ":" + std::to_string(b.line) + ":" + std::to_string(b.column);
        const std::string hint =
            "write a comparison and a number, e.g. " + metric + " = \">= 0.999\"";
        if (!value.is_string())
          fail(value, "'" + metric + "' must be a string such as \">= 0.999\"", hint);
        std::string text = value.as_string()->get();
        std::size_t i = text.find_first_not_of(' ');
        for (const char* op : {">=", "<=", ">", "<"})
          if (i != std::string::npos && text.compare(i, std::strlen(op), op) == 0) {
            e.op = op;
            i += e.op.size();
            break;
          }
        if (e.op.empty())
          fail(value, "'" + metric + "': the expectation must start with >=, <=, > or <", hint);
        const std::string number = text.substr(i);
        char* end = nullptr;
        e.value = std::strtod(number.c_str(), &end);
        while (end && *end == ' ') ++end;
        if (number.find_first_not_of(' ') == std::string::npos || !end || *end != '\0' ||
            !std::isfinite(e.value))
          fail(value, "'" + metric + "': '" + text + "' does not end in a finite number", hint);
        s.expectations.push_back(e);
      }
    }
  }

  PlotSettings load_plot(const toml::table& t, const Scene& s) {
    check_keys(t, "plot",
               {"fields", "plane", "slice", "min", "max", "size", "contour_spacing", "rays",
                "membership", "membership_depth"});
    PlotSettings p;
    if (const toml::node* f = t.get("fields")) {
      if (!f->is_array() || f->as_array()->empty())
        fail(*f, "'fields' must be a non-empty array of field names");
      for (const toml::node& e : *f->as_array()) {
        if (!e.is_string()) fail(e, "'fields' entries must be strings");
        const std::string name = e.as_string()->get();
        if (!s.fields.count(name)) {
          const std::string near = closest_name(name, s.field_order);
          fail(e, "no field named '" + name + "'",
               near.empty() ? "" : "did you mean '" + near + "'?");
        }
        p.fields.push_back(name);
      }
    } else {
      p.fields = {s.render.field};
    }
    p.plane = get_choice(t, "plane", p.plane, {"xy", "xz", "yz"});
    p.slice = get_number(t, "slice", p.slice);
    if (t.get("min")) {
      auto v = get_numbers(t, "min", 2);
      p.min[0] = v[0], p.min[1] = v[1];
    }
    if (t.get("max")) {
      auto v = get_numbers(t, "max", 2);
      p.max[0] = v[0], p.max[1] = v[1];
    }
    if (!(p.min[0] < p.max[0] && p.min[1] < p.max[1]))
      fail(t.get("max") ? *t.get("max") : static_cast<const toml::node&>(t),
           "plot: max must exceed min on both axes");
    get_size(t, p.width, p.height);
    if (!t.get("size"))  // square pixels: the height follows the region's aspect
      p.height =
          std::clamp(int(std::lround(p.width * (p.max[1] - p.min[1]) / (p.max[0] - p.min[0]))), 1,
                     kMaxImageSide);
    p.contour_spacing = get_positive(t, "contour_spacing", p.contour_spacing);
    if (t.get("membership")) {
      const auto v = get_numbers(t, "membership", 2);
      p.membership = std::array<double, 2>{v[0], v[1]};
    }
    p.membership_depth = get_int(t, "membership_depth", p.membership_depth, 1, 12);
    if (const toml::node* rays = t.get("rays")) {
      if (!rays->is_array()) fail(*rays, "'rays' must be an array of [x, y, dx, dy]");
      for (const toml::node& r : *rays->as_array()) {
        if (!r.is_array() || r.as_array()->size() != 4) fail(r, "each ray is [x, y, dx, dy]");
        std::array<double, 4> v;
        for (int i = 0; i < 4; ++i) v[i] = number_of(*r.as_array()->get(i), "rays");
        if (v[2] == 0 && v[3] == 0) fail(r, "a ray's direction must not be zero");
        p.rays.push_back(v);
      }
    }
    return p;
  }

  std::string path_;
  std::vector<std::string> lines_;
  toml::table root_;
  const toml::table* fields_ = nullptr;
  std::map<std::string, Field> done_;
  std::map<std::string, std::shared_ptr<const Rifs>> systems_;
  std::vector<std::string> active_;
  const ParamValues& set_;
  std::map<std::string, double> params_;
};

}  // namespace

Scene parse_scene(const std::string& text, const std::string& path, const ParamValues& set) {
  if (text.size() > kMaxSceneBytes)
    throw SceneError({path, 1, 1},
                     "the scene is larger than " + std::to_string(kMaxSceneBytes >> 20) + " MiB");
  return Loader(text, path, set).load();
}

bool Expectation::holds(double v) const {
  if (op == ">=") return v >= value;
  if (op == "<=") return v <= value;
  if (op == ">") return v > value;
  return v < value;
}

Scene load_scene(const std::string& path, const ParamValues& set) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError({path, 0, 0}, "cannot open the scene file", "check the path");
  // Checked before reading: a scene is text a person writes, never this big.
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxSceneBytes)
    throw SceneError({path, 1, 1},
                     "the scene file is larger than " + std::to_string(kMaxSceneBytes >> 20) +
                         " MiB (" + std::to_string(bytes) + " bytes)",
                     "scene files hold fields as expressions, not data");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), path, set);
}

std::pair<std::string, double> parse_param_assignment(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("'" + text + "' is not name=value");
  const std::string name = text.substr(0, eq), number = text.substr(eq + 1);
  char* end = nullptr;
  const double v = std::strtod(number.c_str(), &end);
  if (number.empty() || end != number.c_str() + number.size() || !std::isfinite(v))
    throw std::invalid_argument("'" + number + "' (for " + name + ") is not a finite number");
  return {name, v};
}

std::string exact_number_text(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round trip
  return std::string(buf, r.ptr);
}

std::string sweep_point_label(const std::vector<std::string>& names, const ParamValues& point) {
  std::string label;
  for (const std::string& n : names)
    label += (label.empty() ? "" : ",") + n + "=" + exact_number_text(point.at(n));
  return label;
}

std::vector<ParamValues> SceneSweep::points() const {
  std::vector<ParamValues> out;
  if (names.empty()) return out;
  if (zip) {
    for (std::size_t i = 0; i < values.front().size(); ++i) {
      ParamValues p;
      for (std::size_t k = 0; k < names.size(); ++k) p[names[k]] = values[k][i];
      out.push_back(std::move(p));
    }
    return out;
  }
  std::vector<std::size_t> index(names.size(), 0);  // an odometer, the last name fastest
  for (;;) {
    ParamValues p;
    for (std::size_t k = 0; k < names.size(); ++k) p[names[k]] = values[k][index[k]];
    out.push_back(std::move(p));
    std::size_t k = names.size();
    while (k > 0 && ++index[k - 1] == values[k - 1].size()) index[--k] = 0;
    if (k == 0) return out;
  }
}

bool SceneSweep::animation() const {
  return std::find(names.begin(), names.end(), "t") != names.end();
}

}  // namespace asperity
