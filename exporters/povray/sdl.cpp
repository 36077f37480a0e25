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
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return v < 0 || std::signbit(v) ? "(" + std::string(buf) + ")" : buf;
}

std::string pov_identifier(const std::string& name) {
  std::string id = "F_";
  for (char c : name) id += (std::isalnum(static_cast<unsigned char>(c)) ? c : '_');
  return id;
}

}  // namespace asperity
