// A regression baseline that cannot fail says nothing. For every bundled rough or fractal
// scene, mutated copies (the surface moved half a Blender voxel; the camera mirrored; one
// octave fewer; another noise seed) must each break at least one of the scene's [expect.povray]
// lines, while the scene itself meets all of them. POV-Ray's stand-in is asperity's pov tracer,
// which predicts POV-Ray's image pixel for pixel (tests/exporters/povray_test: 0 pixels differ on
// every scene), so the test needs no POV-Ray run per mutation; the
// images have the harness's size and tracer, and the metrics are the harness's own.
#include <gtest/gtest.h>

#include <regex>

#include "asperity/field/shapes.h"
#include "asperity/render/renderer.h"
#include "asperity/scene/scene.h"
#include "asperity/util/files.h"
#include "harness/harness.h"
#include "harness/jobs.h"
#include "support.h"

namespace asperity {
namespace {

// The scenes whose detail the baselines are meant to guard: noise or fractal systems.
std::vector<std::string> rough_or_fractal_scenes() {
  std::vector<std::string> out;
  for (const std::string& path : test::bundled_scenes()) {
    const Scene s = load_scene(path);
    const std::string text = read_text(path);
    const bool rough = std::regex_search(text, std::regex(R"((fbm|noise|cellular|bark)\()"));
    const bool fractal = !s.systems.empty();
    // Bars on POV-Ray's surface (the volume mode's are harness.volume's to test).
    const bool expects_povray =
        std::any_of(s.expectations.begin(), s.expectations.end(), [](const Expectation& e) {
          return e.renderer == "povray" && e.metric.rfind("volume_", 0) != 0;
        });
    if (s.surface && (rough || fractal) && expects_povray) out.push_back(path);
  }
  return out;
}

struct Mutation {
  std::string what;
  Field surface;
  bool mirrored = false;  // the image left for right, as a camera of the other handedness sees it
};

Image mirrored(const Image& in) {
  Image out = in;
  for (int j = 0; j < in.height; ++j)
    for (int i = 0; i < in.width; ++i)
      std::copy_n(in.at(in.width - 1 - i, j), in.channels, out.at(i, j));
  return out;
}

// The text with the last `key = N` (N ≥ lowest) changed by delta, or "" when there is none.
std::string mutate_last(const std::string& text, const std::string& key, int lowest, int delta) {
  const std::regex re(key + R"( = (\d+))");
  std::smatch last;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    if (std::stoi((*it)[1]) >= lowest) last = *it;
  if (last.empty()) return "";
  const std::size_t at = std::size_t(last.position(1));
  return text.substr(0, at) + std::to_string(std::stoi(last[1]) + delta) +
         text.substr(at + last.length(1));
}

std::vector<Mutation> mutations_of(const Scene& s, const std::string& text) {
  std::vector<Mutation> out;
  const double side = std::max({s.bounds.size().x, s.bounds.size().y, s.bounds.size().z});
  const double voxel = side / harness::JobSettings{}.voxel_divisions;
  out.push_back({"moved half a voxel", translate(*s.surface, {voxel / 2, 0, 0})});
  out.push_back({"mirrored camera", *s.surface, true});
  for (const auto& [what, mutated] :
       {std::pair{"one octave fewer", mutate_last(text, "octaves", 2, -1)},
        std::pair{"another seed", mutate_last(text, "seed", 0, 1)}}) {
    if (mutated.empty()) continue;
    const Scene m = parse_scene(mutated, s.path);
    // A key outside the surface's fields (a plotted field only) changes nothing rendered
    // (fields are hash-consed: the same expression is the same node).
    if (!(*m.surface == *s.surface)) out.push_back({what, *m.surface});
  }
  return out;
}

std::map<std::string, double> harness_metrics(const Image& a, const Image& b) {
  std::map<std::string, double> m;
  for (Mode mode : {Mode::Shaded, Mode::Depth, Mode::Normal})  // normal last: its coverage
    for (const auto& [k, v] : harness::mode_metrics(a, b, mode)) m[k] = v;
  return m;
}

// The [expect.povray] lines that fail on these metrics.
std::vector<std::string> failing(const Scene& s, const std::map<std::string, double>& metrics) {
  std::vector<std::string> out;
  for (const Expectation& e : s.expectations)
    if (e.renderer == "povray" && metrics.count(e.metric) && !e.holds(metrics.at(e.metric)))
      out.push_back(e.metric + " " + e.op + " " + std::to_string(e.value) + " (measured " +
                    std::to_string(metrics.at(e.metric)) + ")");
  return out;
}

class Baselines : public ::testing::TestWithParam<std::string> {};

TEST_P(Baselines, RejectMutatedCopiesOfTheScene) {
  const Scene s = load_scene(GetParam());
  RenderOptions o = render_options(s, *s.surface);
  const harness::JobSettings job;
  const double aspect = double(o.width) / o.height;  // the harness's image size
  o.width = aspect >= 1 ? job.longest_side : int(std::lround(job.longest_side * aspect));
  o.height = aspect >= 1 ? int(std::lround(job.longest_side / aspect)) : job.longest_side;
  const Image ours = render(*s.surface, s.view(), o).image;
  RenderOptions pov = o;
  pov.tracer.kind = TracerKind::Pov;
  const std::vector<std::string> control =
      failing(s, harness_metrics(ours, render(*s.surface, s.view(), pov).image));
  EXPECT_TRUE(control.empty()) << "the scene itself fails: " << ::testing::PrintToString(control);
  for (const Mutation& m : mutations_of(s, read_text(GetParam()))) {
    const Image theirs = render(m.surface, s.view(), pov).image;
    const std::vector<std::string> caught =
        failing(s, harness_metrics(ours, m.mirrored ? mirrored(theirs) : theirs));
    EXPECT_FALSE(caught.empty()) << m.what << ": every [expect.povray] line still holds";
    std::printf("%-26s %-20s caught by %zu: %s\n", test::scene_test_name(GetParam()).c_str(),
                m.what.c_str(), caught.size(), caught.empty() ? "-" : caught[0].c_str());
  }
}

INSTANTIATE_TEST_SUITE_P(Bundled, Baselines, ::testing::ValuesIn(rough_or_fractal_scenes()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

}  // namespace
}  // namespace asperity
