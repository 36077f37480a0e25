// Errors in scene files: where (file:line:column), what, and a hint at the fix.
#pragma once

#include <stdexcept>
#include <string>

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

}  // namespace asperity
