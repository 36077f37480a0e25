// Fidget's .vm models as fields: the same graph the expression language builds, errors at the
// model's file, line and column, and import_vm() in a scene resolving paths from the scene.
#include "asperity/scene/vm_import.h"

#include <gtest/gtest.h>

#include "asperity/eval/lipschitz.h"
#include "asperity/scene/error.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

const std::string kModel = test::source_path("tests/data/models/ball-and-box.vm");

TEST(VmImport, BuildsTheSameGraphAsTheExpression) {
  const Field x = Field::x(), y = Field::y(), z = Field::z();
  const Field ball = sqrt(square(x - 0.3) + square(y) + square(z)) - 0.6;
  const Field box = max(max(abs(x + 0.4) - 0.5, abs(y) - 0.3), abs(z) - 0.3);
  const Field model = read_vm_file(kModel);
  EXPECT_TRUE(model == min(ball, box)) << "hash-consed: the same node, so the same values";
  // Its √ of squares is a length, so the model has a bound (Fidget's files write spheres so).
  EXPECT_NEAR(lipschitz_bound(model, Box{{-1, -1, -1}, {1, 1, 1}}), 1, 1e-9);
}

SourcePos error_of(const std::string& text) {
  try {
    parse_vm(text, "m.vm");
  } catch (const SceneError& e) {
    return e.pos();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return {};
}

std::string message_of(const std::string& text) {
  try {
    parse_vm(text, "m.vm");
  } catch (const SceneError& e) {
    return e.message() + " | " + e.hint();
  }
  return "";
}

TEST(VmImport, ErrorsPointAtTheLineAndColumn) {
  const struct {
    const char* text;
    int line, column;
    const char* says;
  } cases[] = {
      {"_0 var-x\n_1 sqaure _0\n", 2, 4, "did you mean 'square'"},
      {"_0 var-x\n_1 add _0 _9\n", 2, 11, "'_9' is not an earlier line's id"},
      {"_0 const 1.2.3\n", 1, 10, "not a number"},
      {"_0 var-x\n_1 add _0\n", 2, 4, "add takes 2 operands, got 1"},
      {"_0 var-x\n_0 var-y\n", 2, 1, "defined twice"},
      {"_0 var-x\n_1 mod _0 _0\n", 2, 4, "has no asperity field yet"},
      {"# nothing\n\n", 1, 1, "no instructions"},
      {"_0\n", 1, 3, "expected an opcode"},
  };
  for (const auto& c : cases) {
    const SourcePos p = error_of(c.text);
    EXPECT_EQ(p.file, "m.vm") << c.text;
    EXPECT_EQ(p.line, c.line) << c.text;
    EXPECT_EQ(p.column, c.column) << c.text;
    EXPECT_NE(message_of(c.text).find(c.says), std::string::npos)
        << c.text << " said: " << message_of(c.text);
  }
}

TEST(VmImport, ScenesImportModelsRelativeToTheirFolder) {
  const std::string folder = test::source_path("tests/data");
  const Scene s = parse_scene(R"toml(
[fields]
surface = "import_vm('models/ball-and-box.vm') - 0.01"
[bounds]
min = [-1, -1, -1]
max = [1, 1, 1]
)toml",
                              folder + "/scene.toml");
  EXPECT_TRUE(*s.surface == read_vm_file(kModel) - 0.01);
  try {
    parse_scene("[fields]\nsurface = \"import_vm('models/none.vm')\"\n", folder + "/scene.toml");
    FAIL() << "a missing model must be an error";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.pos().line, 2);
    EXPECT_EQ(e.pos().column, 22);  // the argument
    EXPECT_NE(e.message().find("cannot read the model file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace asperity
