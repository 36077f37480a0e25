// The report's blend section (harness/blend_report.cpp) on the bundled side-by-side scene: a
// row per blend with the numbers eval/bulge.h measures, none for a scene without blends.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <sstream>

#include "harness/report.h"
#include "support.h"

namespace asperity {
namespace {

TEST(BlendReport, ListsEveryBlendOfTheSurfaceWithItsBulge) {
  harness::HarnessResult r;
  harness::SceneResult s;
  s.path = test::source_path("scenes/blend-fillets.toml");
  s.stem = "blend-fillets";
  harness::HarnessOptions o;
  o.output = (std::filesystem::temp_directory_path() /
              ("asperity-blend-report-" + std::to_string(getpid())))
                 .string();
  std::ostringstream html;
  const nlohmann::json b = harness::write_blend_section(html, r, s, o);
  ASSERT_EQ(b.size(), 3u) << html.str();
  EXPECT_EQ(b[0]["blend"], "blend_union(r_A=0.4, r_B=0.4, p=4)");
  EXPECT_EQ(b[1]["blend"], "round_union(r=0.223)");
  // The degree-4 blend's skin reaches beyond its contact region; the round union's does not
  // (0.139 and 0 at 192 points, 2026-12-18; the report's 64-point lattice sees less skin).
  EXPECT_GT(b[0]["bulge"].get<double>(), 0.05);
  EXPECT_LE(b[1]["bulge"].get<double>(), 2 * b[1]["spacing"].get<double>());
  EXPECT_NE(html.str().find("<h3>Blends</h3>"), std::string::npos);
  // Without asperity's render (no job ran) there is no picture and no seam figure.
  EXPECT_EQ(html.str().find("heat.png"), std::string::npos);

  s.path = test::source_path("scenes/menger-sponge.toml");
  std::ostringstream none;
  EXPECT_TRUE(harness::write_blend_section(none, r, s, o).empty());
  EXPECT_TRUE(none.str().empty());
  std::filesystem::remove_all(o.output);
}

}  // namespace
}  // namespace asperity
