#include "asperity/image/pixels.h"

#include <stdexcept>

namespace asperity {

const char* mode_name(Mode mode) {
  switch (mode) {
    case Mode::Shaded: return "shaded";
    case Mode::Normal: return "normal";
    case Mode::Depth: return "depth";
    case Mode::Evals: return "evals";
    case Mode::Status: return "status";
    case Mode::Volume: return "volume";
  }
  return "?";
}

Mode parse_mode(const std::string& name, std::span<const Mode> allowed, const char* what) {
  std::string choices;
  for (std::size_t i = 0; i < allowed.size(); ++i) {
    if (name == mode_name(allowed[i])) return allowed[i];
    choices += (i == 0                    ? ""
                : i + 1 == allowed.size() ? " or "
                                          : ", ") +
               std::string(mode_name(allowed[i]));
  }
  throw std::invalid_argument("unknown " + std::string(what) + " '" + name + "' (" + choices + ")");
}

const std::vector<std::string>& render_channel_names() {
  static const std::vector<std::string> names{"R",   "G",   "B", "A",     "N.X",
                                              "N.Y", "N.Z", "Z", "evals", "status"};
  return names;
}

}  // namespace asperity
