// Fidget's and MPR's `.vm` model files as fields: one instruction per line,
//   <id> <opcode> <operand>...      e.g.  _3 mul _1 _2      _4 const 0.25      _5 var-x
// where operands name earlier lines' ids, '#' starts a comment, and the last instruction is
// the model's value. (The format of mkeeter/fidget's models/*.vm; read for its meaning only.)
#pragma once

#include <string>

#include "asperity/field/field.h"

namespace asperity {

// The field of the .vm file at `path`. Throws SceneError at the file, line and column of the
// first problem (an unknown opcode or id, a missing operand, a bad number), or for a file
// that cannot be read.
Field read_vm_file(const std::string& path);
// The same for text already read (`path` names it in errors).
Field parse_vm(const std::string& text, const std::string& path);

}  // namespace asperity
