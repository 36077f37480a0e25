// Scene files: the bundled scenes load; bad input is an error that points at the problem.
#include "asperity/scene/scene.h"

#include <gtest/gtest.h>

#include "asperity/eval/evaluator.h"
#include "support.h"

namespace asperity {
namespace {

TEST(Scene, BundledScenesLoad) {
  const auto scenes = test::bundled_scenes();
  ASSERT_GE(scenes.size(), 5u);
  for (const std::string& path : scenes) {
    const Scene s = load_scene(path);
    EXPECT_FALSE(s.title.empty()) << path;
    EXPECT_TRUE(s.surface || s.plot) << path;
  }
}

TEST(Scene, ExpressionsBuildTheExpectedField) {
  const Scene s = parse_scene(R"TOML(
[fields]
r = "0.5 * 2"
ball = "sphere(radius = r, center = [1, 0, 0])"
surface = "translate(ball, [0, 1, 0]) + 0 * x"
)TOML",
                              "t.toml");
  PointEvaluator ev(compile(*s.surface));
  EXPECT_NEAR(ev.value({1, 1, 0}), -1, 1e-15);
  EXPECT_NEAR(ev.value({3, 1, 0}), 1, 1e-15);
  EXPECT_EQ(s.render.field, "surface");
}

// [params]: numbers used by name, replaced from outside within their ranges; a name or a
// value that does not fit is an error at the parameter's declaration.
TEST(Scene, ParametersAreUsedByNameAndSetWithinTheirRanges) {
  const std::string text = R"TOML(
[params]
r = { value = 0.5, min = 0.1, max = 2 }
shift = 1

[fields]
surface = "sphere(radius = r, center = [shift, 0, 0])"
)TOML";
  const Scene s = parse_scene(text, "p.toml");
  ASSERT_EQ(s.params.size(), 2u);
  EXPECT_EQ(s.params[0].name, "r");  // by name
  EXPECT_EQ(s.params[0].value, 0.5);
  EXPECT_EQ(*s.params[0].max, 2);
  PointEvaluator ev(compile(*s.surface));
  EXPECT_NEAR(ev.value({1, 0, 0}), -0.5, 1e-15);

  const Scene set = parse_scene(text, "p.toml", {{"r", 2}, {"shift", -1}});
  EXPECT_EQ(set.params[0].value, 2);
  EXPECT_EQ(set.params[0].file_value, 0.5);
  PointEvaluator moved(compile(*set.surface));
  EXPECT_NEAR(moved.value({-1, 0, 0}), -2, 1e-15);

  const auto error = [&](const ParamValues& v) {
    try {
      parse_scene(text, "p.toml", v);
    } catch (const SceneError& e) {
      return std::to_string(e.pos().line) + ": " + e.what();
    }
    return std::string("no error");
  };
  EXPECT_NE(error({{"radius", 1}}).find("no parameter 'radius' to set"), std::string::npos);
  EXPECT_NE(error({{"rr", 1}}).find("did you mean 'r'?"), std::string::npos);
  const std::string out = error({{"r", 3}});
  EXPECT_EQ(out.rfind("3: ", 0), 0u) << out;  // at the declaration, line 3
  EXPECT_NE(out.find("set to 3, outside its range [0.1, 2]"), std::string::npos) << out;
  EXPECT_EQ(parse_param_assignment("r=0.25"), (std::pair<std::string, double>{"r", 0.25}));
  EXPECT_THROW(parse_param_assignment("r"), std::invalid_argument);
  EXPECT_THROW(parse_param_assignment("r=big"), std::invalid_argument);
  EXPECT_THROW(parse_param_assignment("r=inf"), std::invalid_argument);
}

// [sweep]: lists, ranges and time frames; their product, or zipped; a parameter set from
// outside leaves the sweep.
TEST(Scene, SweepsListTheirPointsAndLeaveOutWhatIsSet) {
  const std::string text = R"TOML(
[params]
octaves = { value = 2, min = 0, max = 8 }
amplitude = 0.1
t = 0

[sweep]
octaves = [1, 3]
amplitude = { from = 0, to = 0.2, steps = 3 }

[fields]
surface = "sphere(1) + amplitude * octaves + t"
)TOML";
  const Scene s = parse_scene(text, "s.toml");
  ASSERT_TRUE(s.sweep);
  EXPECT_EQ(s.sweep->names, (std::vector<std::string>{"amplitude", "octaves"}));
  EXPECT_FALSE(s.sweep->animation());
  const std::vector<ParamValues> points = s.sweep->points();
  ASSERT_EQ(points.size(), 6u);  // 3 × 2, the first name slowest
  EXPECT_EQ(points[0], (ParamValues{{"amplitude", 0}, {"octaves", 1}}));
  EXPECT_EQ(points[1], (ParamValues{{"amplitude", 0}, {"octaves", 3}}));
  EXPECT_EQ(points[5], (ParamValues{{"amplitude", 0.2}, {"octaves", 3}}));  // `to` exactly
  EXPECT_EQ(sweep_point_label(s.sweep->names, points[2]), "amplitude=0.1,octaves=1");

  const Scene fixed = parse_scene(text, "s.toml", {{"octaves", 4}});
  ASSERT_TRUE(fixed.sweep);
  EXPECT_EQ(fixed.sweep->names, (std::vector<std::string>{"amplitude"}));
  EXPECT_EQ(fixed.sweep->points().size(), 3u);
  // An instance (every swept parameter set) has no sweep of its own.
  EXPECT_FALSE(parse_scene(text, "s.toml", points[3]).sweep);

  std::string zipped = text;
  zipped.replace(zipped.find("[sweep]\n") + 8, 0,
                 "zip = true\nt = { from = 0, to = 1, frames = 2 }\n");
  zipped.replace(zipped.find("steps = 3"), 9, "steps = 2");
  const Scene z = parse_scene(zipped, "z.toml");
  ASSERT_TRUE(z.sweep);
  EXPECT_TRUE(z.sweep->animation());
  const std::vector<ParamValues> frames = z.sweep->points();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1], (ParamValues{{"amplitude", 0.2}, {"octaves", 3}, {"t", 1}}));
  EXPECT_EQ(exact_number_text(0.1), "0.1");
  EXPECT_EQ(exact_number_text(1.0 / 3), "0.3333333333333333");
}

// The scene file and the command line name the tracers from one list (a scene could not say
// "segment" while the command line could).
TEST(Scene, EveryTracerTheCommandLineKnowsIsAcceptedInAFile) {
  for (TracerKind k : kTracerKinds) {
    const Scene s = parse_scene(
        std::string("[fields]\nsurface = \"x\"\n[render]\ntracer = \"") + tracer_name(k) + "\"\n",
        "t.toml");
    EXPECT_EQ(s.render.tracer, k) << tracer_name(k);
  }
}

struct BadScene {
  std::string name, text;
  int line, column;
  std::string message;  // a part of the message
};

class BadSceneTest : public ::testing::TestWithParam<BadScene> {};

TEST_P(BadSceneTest, ErrorPointsAtTheProblem) {
  const BadScene& c = GetParam();
  try {
    parse_scene(c.text, "bad.toml");
    FAIL() << c.name << ": no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.pos().file, "bad.toml");
    EXPECT_EQ(e.pos().line, c.line) << e.what();
    EXPECT_EQ(e.pos().column, c.column) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    // The display names the file position first, as compilers do.
    EXPECT_EQ(std::string(e.what()).rfind("bad.toml:" + std::to_string(c.line) + ":", 0), 0u)
        << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Catalogue, BadSceneTest,
    ::testing::Values(
        BadScene{"toml_syntax", "[fields\nsurface = \"x\"\n", 1, 8, ""},
        BadScene{"unknown_top_key", "titel = \"a\"\n[fields]\nsurface = \"x\"\n", 1, 1,
                 "unknown key 'titel'"},
        BadScene{"unknown_camera_key", "[fields]\nsurface = \"x\"\n[camera]\nfvo = 40\n", 4, 1,
                 "unknown key 'fvo' in [camera]"},
        BadScene{"wrong_type", "[fields]\nsurface = \"x\"\n[camera]\nfov = \"wide\"\n", 4, 7,
                 "'fov' must be a number"},
        BadScene{"unknown_name", "[fields]\nsurface = \"sphere(1) + bump\"\n", 2, 24,
                 "unknown name 'bump'"},
        BadScene{"unknown_function", "[fields]\nsurface = \"sphre(radius = 1)\"\n", 2, 12,
                 "did you mean"},
        BadScene{"unknown_argument", "[fields]\nsurface = \"sphere(raduis = 1)\"\n", 2, 19,
                 "no parameter 'raduis'"},
        BadScene{"negative_radius", "[fields]\nsurface = \"sphere(radius = -1)\"\n", 2, 28,
                 "radius must be > 0"},
        BadScene{"blend_degree", "[fields]\nsurface = \"blend(x, y, ra = 1, rb = 1, p = 0)\"\n", 2,
                 44, "degree p must be ≥ 1, got 0"},
        // Below 1 the blend has no Lipschitz bound (its partials grow without limit).
        BadScene{"blend_degree_half",
                 "[fields]\nsurface = \"blend(x, y, ra = 1, rb = 1, p = 0.5)\"\n", 2, 44,
                 "degree p must be ≥ 1, got 0.5"},
        BadScene{"octaves", "[fields]\nsurface = \"fbm(octaves = 25)\"\n", 2, 26,
                 "octaves must be from 1 to 24"},
        BadScene{"cycle", "[fields]\na = \"b + 1\"\nb = \"sin(a)\"\nsurface = \"a\"\n", 3, 10,
                 "cycle"},
        BadScene{"syntax_in_expression", "[fields]\nsurface = \"sphere(1) +\"\n", 2, 23,
                 "expected a value"},
        BadScene{"vector_size", "[fields]\nsurface = \"translate(x, [1, 2])\"\n", 2, 25,
                 "3 components"},
        BadScene{"field_as_number", "[fields]\nsurface = \"sphere(radius = x)\"\n", 2, 28,
                 "must be a constant number"},
        BadScene{"missing_surface", "[fields]\nbody = \"x\"\n[render]\nfield = \"bod\"\n", 4, 9,
                 "no field named 'bod'"},
        BadScene{"image_too_big", "[fields]\nsurface = \"x\"\n[render]\nsize = [100000, 10]\n", 4,
                 8, "'size' must be two integers"},
        BadScene{"nan_number", "[fields]\nsurface = \"x\"\n[camera]\nfov = nan\n", 4, 7,
                 "must be finite"},
        BadScene{"bad_bounds",
                 "[fields]\nsurface = \"x\"\n[bounds]\nmin = [1, 1, 1]\nmax = [0, 2, 2]\n", 5, 7,
                 "max must exceed min"},
        BadScene{
            "deep_nesting",
            "[fields]\nsurface = \"" + std::string(300, '(') + "x" + std::string(300, ')') + "\"\n",
            2, 212, "nested deeper"},
        BadScene{"multiline_position", "[fields]\nsurface = \"\"\"\nsphere(1)\n  + oops\"\"\"\n", 4,
                 5, "unknown name 'oops'"},
        BadScene{"reserved_name", "[fields]\nsin = \"x\"\nsurface = \"x\"\n", 2, 1, "reserved"},
        BadScene{"unknown_name_near", "[fields]\nbody = \"x\"\nsurface = \"bdy + 1\"\n", 3, 12,
                 "did you mean 'body'?"},
        BadScene{"param_out_of_range",
                 "[params]\na = { value = 2, min = 0, max = 1 }\n[fields]\nsurface = \"x\"\n", 2,
                 15, "outside its range [0, 1]"},
        BadScene{"param_min_above_max",
                 "[params]\na = { value = 2, min = 3, max = 1 }\n[fields]\nsurface = \"x\"\n", 2, 5,
                 "min exceeds max"},
        BadScene{"param_no_value", "[params]\na = { min = 3 }\n[fields]\nsurface = \"x\"\n", 2, 5,
                 "needs a 'value'"},
        BadScene{"param_unknown_key",
                 "[params]\na = { value = 1, maximum = 3 }\n[fields]\nsurface = \"x\"\n", 2, 18,
                 "unknown key 'maximum'"},
        BadScene{"param_not_a_number", "[params]\na = \"one\"\n[fields]\nsurface = \"x\"\n", 2, 5,
                 "'a' must be a number"},
        BadScene{"param_reserved", "[params]\npi = 3\n[fields]\nsurface = \"x\"\n", 2, 1,
                 "reserved"},
        BadScene{"param_clashes_with_field",
                 "[params]\nr = 1\n[fields]\nr = \"x\"\nsurface = \"r\"\n", 4, 1,
                 "already names a parameter"},
        BadScene{"sweep_unknown_param",
                 "[params]\noctaves = 2\n[sweep]\noctave = [1, 2]\n[fields]\nsurface = \"x\"\n", 4,
                 1, "did you mean 'octaves'?"},
        BadScene{"sweep_outside_range",
                 "[params]\na = { value = 1, min = 0, max = 2 }\n[sweep]\na = [1, 3]\n[fields]\n"
                 "surface = \"x\"\n",
                 4, 5, "reaches 3, outside its range [0, 2]"},
        BadScene{"sweep_zip_lengths",
                 "[params]\na = 1\nb = 1\n[sweep]\nzip = true\na = [1, 2]\nb = [1, 2, 3]\n"
                 "[fields]\nsurface = \"x\"\n",
                 7, 5, "equal lengths"},
        BadScene{"sweep_no_steps",
                 "[params]\na = 1\n[sweep]\na = { from = 0, to = 1 }\n[fields]\nsurface = \"x\"\n",
                 4, 5, "needs 'steps'"},
        BadScene{"sweep_frames_not_time",
                 "[params]\na = 1\n[sweep]\na = { from = 0, to = 1, frames = 3 }\n[fields]\n"
                 "surface = \"x\"\n",
                 4, 25, "unknown key 'frames'"},
        BadScene{"sweep_empty", "[params]\na = 1\n[sweep]\n[fields]\nsurface = \"x\"\n", 3, 1,
                 "names no parameter"},
        BadScene{"sweep_too_many",
                 "[params]\na = 1\nb = 1\n[sweep]\na = { from = 0, to = 1, steps = 100 }\n"
                 "b = { from = 0, to = 1, steps = 100 }\n[fields]\nsurface = \"x\"\n",
                 6, 5, "more than 4096 points"},
        BadScene{"ifs_not_contractive",
                 "[ifs.a]\nmaps = [[0.5, 0, 0, 0, 0.5, 0],\n        [1.5, 0, 0, 0, 0.2, "
                 "0]]\n[fields]\nsurface = \"escape(a)\"\n",
                 3, 9, "map 1 is not contractive: its operator 2-norm is 1.5"},
        BadScene{
            "ifs_singular",
            "[ifs.a]\nmaps = [[0.5, 0.5, 0, 0.5, 0.5, 0]]\n[fields]\nsurface = \"escape(a)\"\n", 2,
            9, "map 0 is not invertible"},
        BadScene{"ifs_unfed_vertex",
                 "[ifs.a]\nmaps = [[0.5, 0, 0, 0, 0.5, 0], [0.5, 0, 1, 0, 0.5, 0]]\nedges = [[0, "
                 "0]]\n[fields]\nsurface = \"escape(a)\"\n",
                 2, 33, "map 1 has no incoming edge"},
        BadScene{"ifs_edge_range",
                 "[ifs.a]\nmaps = [[0.5, 0, 0, 0, 0.5, 0]]\nedges = [[0, 2]]\n[fields]\nsurface = "
                 "\"escape(a)\"\n",
                 3, 9, "does not exist"},
        BadScene{"ifs_map_size",
                 "[ifs.a]\nmaps = [[0.5, 0, 0, 0.5]]\n[fields]\nsurface = \"escape(a)\"\n", 2, 9,
                 "6 numbers"},
        BadScene{"ifs_as_field",
                 "[ifs.a]\nmaps = [[0.5, 0, 0, 0, 0.5, 0]]\n[fields]\nsurface = \"a + 1\"\n", 4, 12,
                 "a fractal system cannot be added"},
        BadScene{"ifs_depth",
                 "[ifs.a]\nmaps = [[0.5, 0, 0, 0, 0.5, 0]]\n[fields]\nsurface = \"escape(a, depth "
                 "= 100)\"\n",
                 4, 30, "depth must be from 1 to 64"},
        BadScene{"tracer_choice", "[fields]\nsurface = \"x\"\n[render]\ntracer = \"magic\"\n", 4,
                 10, "must be one of"},
        // The harness's tables.
        BadScene{"expect_renderer",
                 "[fields]\nsurface = \"x\"\n[expect.mitsuba]\ncoverage_iou = \">= 1\"\n", 3, 9,
                 "[expect.mitsuba]: no such renderer"},
        BadScene{"expect_metric",
                 "[fields]\nsurface = \"x\"\n[expect.povray]\ncoverage_iuo = \">= 1\"\n", 4, 1,
                 "did you mean 'coverage_iou'"},
        BadScene{"expect_not_string", "[fields]\nsurface = \"x\"\n[expect.povray]\npsnr = 40\n", 4,
                 8, "must be a string"},
        BadScene{"expect_operator",
                 "[fields]\nsurface = \"x\"\n[expect.blender]\npsnr = \"= 40\"\n", 4, 8,
                 "must start with >=, <=, > or <"},
        BadScene{"expect_number",
                 "[fields]\nsurface = \"x\"\n[expect.blender]\npsnr = \">= forty\"\n", 4, 8,
                 "does not end in a finite number"},
        BadScene{"expect_nan", "[fields]\nsurface = \"x\"\n[expect.blender]\npsnr = \">= nan\"\n",
                 4, 8, "does not end in a finite number"},
        BadScene{"harness_voxels",
                 "[fields]\nsurface = \"x\"\n[harness]\nvoxel_divisions = 100000\n", 4, 19,
                 "'voxel_divisions' must be from 8 to 2048"}),
    [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace asperity
