// libFuzzer target: scene files with their expression language. Any input must either load or
// be rejected with a SceneError (file:line:column); anything else (a crash, another
// exception, a hang, a sanitizer report) is a bug.
#include <cstdint>
#include <string>

#include "asperity/fractal/rifs.h"
#include "asperity/scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  asperity::fractal_cost_limits() = {1L << 12, 1L << 14};  // as in rifs_fuzzer: cheap inputs
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    asperity::parse_scene(text, "fuzz.toml");
  } catch (const asperity::SceneError&) {}
  return 0;
}
