#include "asperity/povray/sdl.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace asperity {

std::string pov_number(double v) {
  if (!std::isfinite(v))
    throw std::invalid_argument("a constant is not finite: POV-Ray functions cannot hold it");
  char buf[40];
  const bool negative = v < 0 || std::signbit(v);
  // Appended, not "(" + std::string(buf): GCC 12 warns falsely (-Wrestrict) on that form.
  std::snprintf(buf, sizeof buf, negative ? "(%.17g)" : "%.17g", v);
  return buf;
}

std::string pov_identifier(const std::string& name) {
  std::string id = "F_";
  for (char c : name) id += (std::isalnum(static_cast<unsigned char>(c)) ? c : '_');
  return id;
}

}  // namespace asperity
