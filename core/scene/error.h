// Errors in scene files: where (file:line:column), what, and a hint at the fix.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace asperity {

struct SourcePos {
  std::string file;
  int line = 0;    // 1-based; 0 = unknown
  int column = 0;  // 1-based
};

class SceneError : public std::runtime_error {
 public:
  SceneError(SourcePos pos, std::string message, std::string hint = {},
             std::string source_line = {});

  const SourcePos& pos() const { return pos_; }
  const std::string& message() const { return message_; }
  const std::string& hint() const { return hint_; }

 private:
  static std::string format(const SourcePos& pos, const std::string& message,
                            const std::string& hint, const std::string& source_line);
  SourcePos pos_;
  std::string message_, hint_;
};

// The character that starts at s[at], for a message: 'c', or 'ü' (U+00FC) beyond ASCII, or
// U+0007 (a control character), never the raw byte.
std::string describe_character(std::string_view s, std::size_t at);
// The text with control characters written as \u{7}, for quoting a user's string.
std::string printable(std::string_view s);
// A name a field or system may have: ASCII letters, digits and '_', not starting with a digit
// (what expressions can refer to, and what POV-Ray identifiers can hold).
bool is_name(std::string_view s);

}  // namespace asperity
