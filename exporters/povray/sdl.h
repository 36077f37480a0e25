// The smallest pieces of POV-Ray scene text, shared by the function writer and the density
// file's pattern.
#pragma once

#include <string>

namespace asperity {

// A double as SDL text that parses to the same double (17 significant digits; negative
// numbers parenthesised). Throws std::invalid_argument for a non-finite one.
std::string pov_number(double v);
// A legal SDL identifier for a scene's field name (prefix F_, other characters → _).
std::string pov_identifier(const std::string& name);

}  // namespace asperity
