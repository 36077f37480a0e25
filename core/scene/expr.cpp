#include "asperity/scene/expr.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

namespace asperity {

SceneError::SceneError(SourcePos pos, std::string message, std::string hint,
                       std::string source_line)
    : std::runtime_error(format(pos, message, hint, source_line)),
      pos_(std::move(pos)),
      message_(std::move(message)),
      hint_(std::move(hint)) {}

std::string SceneError::format(const SourcePos& pos, const std::string& message,
                               const std::string& hint, const std::string& source_line) {
  std::ostringstream os;
  os << pos.file;
  if (pos.line > 0) os << ':' << pos.line << ':' << pos.column;
  os << ": error: " << message;
  if (!source_line.empty()) {
    os << "\n  " << source_line << "\n  ";
    for (int i = 1; i < pos.column; ++i) os << (source_line[i - 1] == '\t' ? '\t' : ' ');
    os << '^';
  }
  if (!hint.empty()) os << "\n  hint: " << hint;
  return os.str();
}

namespace {

// The code point of the UTF-8 sequence at s[at] and its length (1 for a stray byte).
std::pair<unsigned, std::size_t> decode_utf8(std::string_view s, std::size_t at) {
  const unsigned char c = static_cast<unsigned char>(s[at]);
  const std::size_t n = c < 0x80         ? 1
                        : (c >> 5) == 6  ? 2
                        : (c >> 4) == 14 ? 3
                        : (c >> 3) == 30 ? 4
                                         : 1;
  if (n == 1 || at + n > s.size()) return {c, 1};
  unsigned cp = c & (0x7f >> n);
  for (std::size_t k = 1; k < n; ++k) {
    const unsigned char t = static_cast<unsigned char>(s[at + k]);
    if ((t >> 6) != 2) return {c, 1};
    cp = (cp << 6) | (t & 0x3f);
  }
  return {cp, n};
}

std::string code_point_name(unsigned cp) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "U+%04X", cp);
  return buf;
}

}  // namespace

std::string describe_character(std::string_view s, std::size_t at) {
  const auto [cp, n] = decode_utf8(s, at);
  if (cp < 0x20 || cp == 0x7f) return code_point_name(cp) + " (a control character)";
  if (cp < 0x80) return "'" + std::string(1, char(cp)) + "'";
  return "'" + std::string(s.substr(at, n)) + "' (" + code_point_name(cp) + ")";
}

std::string printable(std::string_view s) {
  std::string out;
  for (char c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char buf[12];
      std::snprintf(buf, sizeof buf, "\\u{%x}", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

bool is_name(std::string_view s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_') ||
        static_cast<unsigned char>(c) >= 0x80)
      return false;
  return true;
}

[[noreturn]] void CallContext::fail(std::size_t at, const std::string& message,
                                    const std::string& hint) const {
  const SourcePos pos = source.locate(at);
  throw SceneError(pos, message, hint, source.source_line ? source.source_line(pos.line) : "");
}

namespace {

// Deep nesting is an error, not a stack overflow.
constexpr int kMaxNesting = 200;

class Parser {
 public:
  Parser(const ExprSource& src, const NameResolver& resolve)
      : src_(src), s_(src.text), resolve_(resolve) {}

  Value parse() {
    Value v = expr();
    skip_space();
    if (pos_ < s_.size())
      fail(pos_, "unexpected " + describe_character(s_, pos_) + " after the expression",
           "is an operator or a comma missing?");
    return v;
  }

 private:
  [[noreturn]] void fail(std::size_t at, const std::string& message, const std::string& hint = {}) {
    CallContext{src_, "", at}.fail(at, message, hint);
  }

  void skip_space() {
    while (pos_ < s_.size()) {
      if (std::isspace(static_cast<unsigned char>(s_[pos_])))
        ++pos_;
      else if (s_[pos_] == '#') {  // comment to the end of the line
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
      } else
        break;
    }
  }
  bool accept(char c) {
    skip_space();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expect(char c, const char* what) {
    if (!accept(c)) {
      if (pos_ >= s_.size())
        fail(pos_,
             std::string("expected '") + c + "' " + what + ", found the end of the expression");
      fail(pos_, std::string("expected '") + c + "' " + what + ", found '" + s_[pos_] + "'");
    }
  }

  struct Depth {
    Parser& p;
    explicit Depth(Parser& parser, std::size_t at) : p(parser) {
      if (++p.depth_ > kMaxNesting)
        p.fail(at, "expression nested deeper than " + std::to_string(kMaxNesting) + " levels",
               "split it into named fields");
    }
    ~Depth() { --p.depth_; }
  };

  Field as_field(const Value& v, const char* role) {
    if (v.is_system())
      fail(v.offset, std::string("a fractal system cannot be ") + role,
           "make a field of it with escape(system) or ifs_distance(system)");
    if (v.is_word())
      fail(v.offset, std::string("a quoted word cannot be ") + role,
           "words are arguments such as kind = \"f1\"");
    if (!v.is_field())
      fail(v.offset, std::string("a vector cannot be ") + role,
           "vectors are arguments of functions such as translate(f, [x, y, z])");
    return v.field();
  }

  Value expr() {
    Depth d(*this, pos_);
    Value lhs = term();
    for (;;) {
      skip_space();
      const std::size_t at = pos_;
      if (accept('+'))
        lhs = {as_field(lhs, "added") + as_field(term(), "added"), lhs.offset};
      else if (accept('-'))
        lhs = {as_field(lhs, "subtracted") - as_field(term(), "subtracted"), lhs.offset};
      else
        break;
      (void)at;
    }
    return lhs;
  }

  Value term() {
    Value lhs = unary();
    for (;;) {
      if (accept('*'))
        lhs = {as_field(lhs, "multiplied") * as_field(unary(), "multiplied"), lhs.offset};
      else if (accept('/'))
        lhs = {as_field(lhs, "divided") / as_field(unary(), "divided"), lhs.offset};
      else
        break;
    }
    return lhs;
  }

  Value unary() {
    skip_space();
    const std::size_t at = pos_;
    if (accept('-')) {
      Depth d(*this, at);
      return {-as_field(unary(), "negated"), at};
    }
    return power();
  }

  Value power() {
    Value base = primary();
    skip_space();
    const std::size_t at = pos_;
    if (!accept('^')) return base;
    const Value e = primary();
    if (!e.is_field() || !e.field().is_const() ||
        e.field().value() != std::floor(e.field().value()) || e.field().value() < 0 ||
        e.field().value() > 16)
      fail(at + 1, "the exponent of '^' must be an integer constant from 0 to 16",
           "POV-Ray has no general power; use exp(b * log(a)) for others");
    const Field b = as_field(base, "raised to a power");
    Field r = 1.0;
    for (int i = 0; i < static_cast<int>(e.field().value()); ++i) r = i == 0 ? b : r * b;
    return {r, base.offset};
  }

  Value primary() {
    skip_space();
    const std::size_t at = pos_;
    if (pos_ >= s_.size()) fail(pos_, "expected a value, found the end of the expression");
    const char c = s_[pos_];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (c == '(') {
      ++pos_;
      Value v = expr();
      expect(')', "to close '('");
      v.offset = at;
      return v;
    }
    if (c == '[') return vector();
    if (c == '"' || c == '\'') return word();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return name();
    fail(at, "unexpected " + describe_character(s_, at), "expected a number, a name, '(' or '['");
  }

  Value number() {
    const std::size_t at = pos_;
    double v = 0;
    const auto [end, ec] = std::from_chars(s_.data() + pos_, s_.data() + s_.size(), v);
    if (ec == std::errc::result_out_of_range)
      fail(at, "number out of range", "numbers must be finite doubles (below 1.8e308)");
    if (ec != std::errc()) fail(at, "malformed number");
    pos_ = end - s_.data();
    if (!std::isfinite(v)) fail(at, "number out of range", "numbers must be finite doubles");
    if (pos_ < s_.size() && (std::isalpha(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
      fail(pos_, "a name cannot follow a number directly", "write '2 * x', not '2x'");
    return {Field(v), at};
  }

  // A quoted word (either quote, so that a TOML string of either kind can hold one): letters,
  // digits and - _ . / only, which is all an argument such as kind = "f2-f1" or a relative
  // file path needs.
  Value word() {
    const std::size_t at = pos_;
    const char quote = s_[pos_++];
    const std::size_t start = pos_;
    while (pos_ < s_.size() && s_[pos_] != quote) {
      const unsigned char ch = static_cast<unsigned char>(s_[pos_]);
      if (!(std::isalnum(ch) || ch == '-' || ch == '_' || ch == '.' || ch == '/'))
        fail(pos_, "a quoted word holds only letters, digits, '-', '_', '.' and '/'");
      ++pos_;
    }
    if (pos_ >= s_.size())
      fail(at, "unterminated quoted word", std::string("close it with ") + quote);
    ++pos_;
    return {std::string(s_.substr(start, pos_ - 1 - start)), at};
  }

  Value vector() {
    const std::size_t at = pos_;
    ++pos_;
    Depth d(*this, at);
    std::vector<Value> items;
    if (!accept(']')) {
      do items.push_back(expr());
      while (accept(','));
      expect(']', "to close the vector");
    }
    if (items.size() != 3)
      fail(at, "a vector has 3 components, this one has " + std::to_string(items.size()));
    Vec3 r;
    for (int i = 0; i < 3; ++i) {
      if (!items[i].is_field() || !items[i].field().is_const())
        fail(items[i].offset, "vector components must be constant numbers");
      r[i] = items[i].field().value();
    }
    return {r, at};
  }

  std::string identifier() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() &&
           (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
      ++pos_;
    if (pos_ < s_.size() && static_cast<unsigned char>(s_[pos_]) >= 0x80)
      fail(pos_, "unexpected " + describe_character(s_, pos_) + " in a name",
           "names are ASCII letters, digits and '_'");
    return std::string(s_.substr(start, pos_ - start));
  }

  Value name() {
    const std::size_t at = pos_;
    const std::string id = identifier();
    skip_space();
    if (pos_ < s_.size() && s_[pos_] == '(') {
      ++pos_;
      Depth d(*this, at);
      if (!is_builtin(id)) {
        const std::string near = closest_name(id, builtin_names());
        fail(at, "unknown function '" + id + "'",
             near.empty() ? "" : "did you mean '" + near + "'?");
      }
      std::vector<CallArg> args;
      if (!accept(')')) {
        do args.push_back(argument());
        while (accept(','));
        expect(')', ("to close the arguments of " + id).c_str());
      }
      return call_builtin(CallContext{src_, id, at}, args);
    }
    if (id == "x") return {Field::x(), at};
    if (id == "y") return {Field::y(), at};
    if (id == "z") return {Field::z(), at};
    if (id == "pi") return {Field(std::numbers::pi), at};
    if (auto v = resolve_(id, at)) {
      v->offset = at;
      return *v;
    }
    if (is_builtin(id)) fail(at, "'" + id + "' is a function", "call it: " + id + "(...)");
    std::vector<std::string> candidates = src_.known_names;
    candidates.insert(candidates.end(), {"x", "y", "z", "pi"});
    const std::string near = closest_name(id, candidates);
    fail(at, "unknown name '" + id + "'",
         near.empty() ? "names are x, y, z, pi, [params], [ifs] systems and [fields]"
                      : "did you mean '" + near + "'?");
  }

  CallArg argument() {
    skip_space();
    const std::size_t at = pos_;
    // name '=' expr, told apart from an expression by looking ahead for a lone '='.
    if (pos_ < s_.size() &&
        (std::isalpha(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) {
      const std::size_t save = pos_;
      const std::string id = identifier();
      skip_space();
      if (pos_ < s_.size() && s_[pos_] == '=') {
        ++pos_;
        return {id, expr(), at};
      }
      pos_ = save;
    }
    return {"", expr(), at};
  }

  const ExprSource& src_;
  std::string_view s_;
  const NameResolver& resolve_;
  std::size_t pos_ = 0;
  int depth_ = 0;
};

}  // namespace

Value evaluate_expression(const ExprSource& source, const NameResolver& resolve) {
  return Parser(source, resolve).parse();
}

std::string closest_name(const std::string& name, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, name.size() / 3) + 1;
  for (const std::string& c : candidates) {
    std::vector<std::size_t> row(c.size() + 1);
    for (std::size_t j = 0; j <= c.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= name.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= c.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (name[i - 1] == c[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    if (row[c.size()] < best_d) {
      best_d = row[c.size()];
      best = c;
    }
  }
  return best;
}

}  // namespace asperity
