// libFuzzer target: [ifs] declarations and the fractal fields over them. The bytes choose the
// maps (2-D or 3-D, 1 to 6 of them, coefficients in [-1, 1]), the digraph, the escape depth
// and the distance's ε; the scene loader must accept or reject them with a SceneError, and
// what it accepts must evaluate at a few points without crashing or hanging.
#include <cstdint>
#include <cstdio>
#include <string>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/tape.h"
#include "asperity/fractal/rifs.h"
#include "asperity/scene/scene.h"

namespace {

struct Bytes {
  const std::uint8_t* p;
  std::size_t n;
  unsigned next() { return n ? (--n, *p++) : 0u; }
  double coefficient() { return (double(next()) - 127.5) / 127.5; }  // [-1, 1]
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Searches up to 2^9 cells and 2^11 escape steps (the defaults are 2^18 and 2^20): the same
  // code and refusals, at a cost per input that lets the fuzzer run millions of them.
  asperity::fractal_cost_limits() = {1L << 9, 1L << 11};
  Bytes in{data, size};
  const bool three_d = in.next() & 1;
  const int maps = 1 + int(in.next() % 6);
  std::string text = "[ifs.a]\nmaps = [";
  char buf[64];
  for (int m = 0; m < maps; ++m) {
    text += m ? ", [" : "[";
    for (int k = 0; k < (three_d ? 12 : 6); ++k) {
      std::snprintf(buf, sizeof buf, "%s%.6g", k ? ", " : "", in.coefficient());
      text += buf;
    }
    text += "]";
  }
  text += "]\n";
  if (in.next() & 1) {  // a recurrent system: some edges
    text += "edges = [";
    const int edges = 1 + int(in.next() % 12);
    for (int e = 0; e < edges; ++e) {
      std::snprintf(buf, sizeof buf, "%s[%u, %u]", e ? ", " : "", in.next() % (maps + 1),
                    in.next() % (maps + 1));
      text += buf;
    }
    text += "]\n";
  }
  const int depth = 1 + int(in.next() % 64);
  const double epsilon = 0.002 + 0.2 * double(in.next()) / 255;
  std::snprintf(buf, sizeof buf, "%.6g", epsilon);
  text += "[fields]\ne = \"escape(a, depth = " + std::to_string(depth) +
          ")\"\nsurface = \"ifs_distance(a, epsilon = " + buf + ") - 0.01\"\n";
  asperity::Scene scene;
  try {
    scene = asperity::parse_scene(text, "fuzz.toml");
  } catch (const asperity::SceneError&) {
    return 0;
  }
  for (const char* name : {"e", "surface"}) {
    asperity::PointEvaluator ev(asperity::compile(scene.fields.at(name)));
    for (int i = 0; i < 4; ++i) try {
        const asperity::Vec3 p{in.coefficient() * 2, in.coefficient() * 2,
                               three_d ? in.coefficient() * 2 : 0.0};
        const double v = ev.value(p);
        const asperity::Dual d = ev.gradient(p);
        // The gradient evaluator computes the same value in the same order.
        if (!(v == d.v || (v != v && d.v != d.v))) __builtin_trap();
        const asperity::Interval iv = ev.interval(
            {p - asperity::Vec3{0.01, 0.01, 0.01}, p + asperity::Vec3{0.01, 0.01, 0.01}});
        if (v == v && !iv.contains(v)) __builtin_trap();
      } catch (const asperity::FractalCostError&) {
        // The designed refusal of a search that would not end in reasonable time.
      }
  }
  return 0;
}
