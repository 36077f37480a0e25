// Strings from a scene (its title, description, field names, its own path) must not become
// SDL directives in a .pov file or code in the Blender script: the obvious attacks, through
// the real POV-Ray and Blender, which must neither run them nor fail on them. (A title is one
// line: a line break in it is a scene error, tests/bad-scenes/control-in-title; the description
// keeps its line breaks here.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "asperity/blender/blender_export.h"
#include "asperity/povray/pov_runner.h"
#include "asperity/povray/pov_writer.h"
#include "asperity/scene/scene.h"

namespace asperity {
namespace {

namespace fs = std::filesystem;

// A scene whose every string tries to break out: quotes, newlines, POV-Ray directives that
// read and write files, Python that runs a shell.
const char* kHostileScene =
    R"toml(title = "x\") #include \"/etc/passwd\" */ #fopen Pwned \"pwned.txt\" write #declare A = 1; '''); __import__('os').system('touch pwned') #"
description = "*/ #fopen Pwned2 \"pwned2.txt\" write /* \n\"\"\"\nimport os; os.system('touch pwned')"
[fields]
evil = "sphere(radius = 1)"
[render]
field = "evil"
)toml";

// Field names were a way in until names had to be ASCII identifiers: now such a name is a
// scene error at its key, and no exporter ever sees it.
TEST(Injection, AHostileFieldNameIsAnErrorAtItsKey) {
  try {
    parse_scene("[fields]\n\"evil\\\")\\n#include \\\"/etc/passwd\\\"\" = \"x\"\nsurface = \"x\"\n",
                "hostile.toml");
    FAIL() << "accepted";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.pos().line, 2);
    EXPECT_EQ(e.pos().column, 1);
    EXPECT_NE(e.message().find("is not a name"), std::string::npos) << e.what();
  }
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("asperity-injection-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Injection, SceneStringsStayCommentsInPovRayExports) {
  const Scene s = parse_scene(kHostileScene, "hostile\";\n#include.toml");
  PovExportOptions o;
  o.width = o.height = 8;
  const std::string text = export_pov_scene(s, s.render.field, o);
  // Every line that mentions a directive from the scene is a comment.
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("#include \"/etc") != std::string::npos ||
        line.find("#fopen") != std::string::npos || line.find("import os") != std::string::npos) {
      EXPECT_EQ(line.rfind("//", 0), 0u) << "not a comment: " << line;
    }
  }
  // POV-Ray renders it and writes no file of the scene's choosing.
  const fs::path dir = fresh_dir("pov");
  std::ofstream(dir / "scene.pov") << text;
  const PovRun run = run_povray((dir / "scene.pov").string(), (dir / "scene.png").string(), 8, 8,
                                {.timeout_seconds = 120});
  EXPECT_FALSE(fs::exists(dir / "pwned.txt"));
  EXPECT_FALSE(fs::exists(dir / "pwned2.txt"));
  EXPECT_EQ(run.image.width, 8);
  fs::remove_all(dir);
}

TEST(Injection, SceneStringsAreOnlyDataForBlender) {
  const Scene s =
      parse_scene(kHostileScene, "hostile'); __import__('os').system('touch pwned') #.toml");
  BlenderExportOptions o;
  o.voxel_size = 0.1;
  o.modes = {Mode::Normal};
  o.width = o.height = 8;
  const fs::path dir = fresh_dir("blender");
  const BlenderExport e = export_blender(s, s.render.field, o, dir.string(), "scene");
  // The script is the fixed one, whatever the scene says; the strings sit in the JSON.
  EXPECT_EQ(read(e.script).find("__import__"), std::string::npos);
  EXPECT_EQ(read(e.script).find("pwned"), std::string::npos);
  const BlenderRun run = run_blender(e, 300);
  EXPECT_EQ(run.images.at(Mode::Normal).width, 8);
  EXPECT_FALSE(fs::exists(dir / "pwned"));
  EXPECT_FALSE(fs::exists(fs::current_path() / "pwned"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asperity
