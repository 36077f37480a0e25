#include "asperity/scene/vm_import.h"

#include <charconv>
#include <fstream>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "asperity/scene/error.h"
#include "asperity/scene/expr.h"

namespace asperity {

namespace {

struct Opcode {
  int operands;
  Field (*build)(const Field* in);
};

const std::unordered_map<std::string_view, Opcode>& opcodes() {
  static const std::unordered_map<std::string_view, Opcode> table = {
      {"var-x", {0, [](const Field*) { return Field::x(); }}},
      {"var-y", {0, [](const Field*) { return Field::y(); }}},
      {"var-z", {0, [](const Field*) { return Field::z(); }}},
      {"add", {2, [](const Field* a) { return a[0] + a[1]; }}},
      {"sub", {2, [](const Field* a) { return a[0] - a[1]; }}},
      {"mul", {2, [](const Field* a) { return a[0] * a[1]; }}},
      {"div", {2, [](const Field* a) { return a[0] / a[1]; }}},
      {"min", {2, [](const Field* a) { return min(a[0], a[1]); }}},
      {"max", {2, [](const Field* a) { return max(a[0], a[1]); }}},
      {"atan2", {2, [](const Field* a) { return atan2(a[0], a[1]); }}},
      {"atan", {1, [](const Field* a) { return atan2(a[0], Field(1.0)); }}},
      {"neg", {1, [](const Field* a) { return -a[0]; }}},
      {"abs", {1, [](const Field* a) { return abs(a[0]); }}},
      {"square", {1, [](const Field* a) { return square(a[0]); }}},
      {"sqrt", {1, [](const Field* a) { return sqrt(a[0]); }}},
      {"sin", {1, [](const Field* a) { return sin(a[0]); }}},
      {"cos", {1, [](const Field* a) { return cos(a[0]); }}},
      {"exp", {1, [](const Field* a) { return exp(a[0]); }}},
      {"ln", {1, [](const Field* a) { return log(a[0]); }}},
      {"floor", {1, [](const Field* a) { return floor(a[0]); }}},
      {"ceil", {1, [](const Field* a) { return -floor(-a[0]); }}},
  };
  return table;
}

// Opcodes of the format that asperity's fields do not have yet.
bool known_elsewhere(std::string_view op) {
  for (std::string_view o :
       {"tan", "asin", "acos", "round", "not", "rand", "compare", "mod", "and", "or", "mix"})
    if (op == o) return true;
  return false;
}

}  // namespace

Field parse_vm(const std::string& text, const std::string& path) {
  std::unordered_map<std::string, Field> ids;
  std::optional<Field> last;
  std::vector<Field> operands;
  std::size_t line_start = 0;
  int line_number = 0;
  while (line_start <= text.size()) {
    std::size_t line_end = text.find('\n', line_start);
    if (line_end == std::string::npos) line_end = text.size();
    ++line_number;
    const std::string_view line(text.data() + line_start, line_end - line_start);
    const auto fail = [&](std::size_t column, const std::string& message,
                          const std::string& hint = {}) {
      throw SceneError({path, line_number, int(column) + 1}, message, hint, std::string(line));
    };
    // The line's words, each with its column.
    std::vector<std::pair<std::string_view, std::size_t>> words;
    for (std::size_t i = 0; i < line.size();) {
      if (line[i] == '#') break;
      if (line[i] == ' ' || line[i] == '\t' || line[i] == '\r') {
        ++i;
        continue;
      }
      const std::size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r' &&
             line[i] != '#')
        ++i;
      words.emplace_back(line.substr(start, i - start), start);
    }
    line_start = line_end + 1;
    if (words.empty()) continue;
    if (words.size() < 2)
      fail(words[0].second + words[0].first.size(), "expected an opcode after the id");
    const auto [id, id_column] = words[0];
    const auto [op, op_column] = words[1];
    if (ids.count(std::string(id)))
      fail(id_column, "the id '" + std::string(id) + "' is defined twice");
    Field value;
    if (op == "const") {
      if (words.size() != 3) fail(op_column, "const takes one number");
      const std::string_view number = words[2].first;
      double v = 0;
      const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), v);
      if (ec != std::errc() || end != number.data() + number.size())
        fail(words[2].second, "not a number: '" + std::string(number) + "'");
      value = Field(v);
    } else {
      const auto it = opcodes().find(op);
      if (it == opcodes().end()) {
        if (known_elsewhere(op))
          fail(op_column, "the opcode '" + std::string(op) + "' has no asperity field yet");
        std::vector<std::string> names{"const"};
        for (const auto& [name, _] : opcodes()) names.emplace_back(name);
        const std::string near = closest_name(std::string(op), names);
        fail(op_column, "unknown opcode '" + std::string(op) + "'",
             near.empty() ? std::string() : "did you mean '" + near + "'?");
      }
      const int n = it->second.operands;
      if (int(words.size()) - 2 != n)
        fail(op_column, std::string(op) + " takes " + std::to_string(n) + " operand" +
                            (n == 1 ? "" : "s") + ", got " + std::to_string(words.size() - 2));
      operands.clear();
      for (int k = 0; k < n; ++k) {
        const auto [name, column] = words[std::size_t(2 + k)];
        const auto found = ids.find(std::string(name));
        if (found == ids.end())
          fail(column, "'" + std::string(name) + "' is not an earlier line's id");
        operands.push_back(found->second);
      }
      value = it->second.build(operands.data());
    }
    ids.emplace(std::string(id), value);
    last = value;
  }
  if (!last) throw SceneError({path, 1, 1}, "the model has no instructions");
  return *last;
}

Field read_vm_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError({path, 0, 0}, "cannot open the model file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_vm(text.str(), path);
}

}  // namespace asperity
