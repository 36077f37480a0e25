// asperity: rough implicit surfaces after Hart 1995.
//
//   asperity info scene.toml             the fields: size, Lipschitz bound, range over bounds
//   asperity plot scene.toml -o out.png  2-D slices with contour lines (Figure 1)
//
// Exit status: 0 on success, 2 for bad input (the message says file:line:column), 1 when a
// run fails for another reason.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "eval/evaluator.h"
#include "eval/lipschitz.h"
#include "eval/tape.h"
#include "render/image.h"
#include "render/plot.h"
#include "scene/scene.h"

namespace {

using namespace asperity;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int info(const std::string& path, bool as_json) {
  const Scene scene = load_scene(path);
  nlohmann::json j;
  j["scene"] = path;
  j["title"] = scene.title;
  j["bounds"] = {{"min", {scene.bounds.lo.x, scene.bounds.lo.y, scene.bounds.lo.z}},
                 {"max", {scene.bounds.hi.x, scene.bounds.hi.y, scene.bounds.hi.z}}};
  if (scene.surface) j["surface"] = scene.render.field;
  for (const std::string& name : scene.field_order) {
    const Field& f = scene.fields.at(name);
    const Tape tape = compile(f);
    PointEvaluator ev(tape);
    const Interval range = ev.interval(scene.bounds);
    const double lambda = lipschitz_bound(f, scene.bounds);
    j["fields"].push_back({{"name", name},
                           {"nodes", f.node_count()},
                           {"tape_instructions", tape.code.size()},
                           {"registers", tape.registers},
                           {"lipschitz", std::isfinite(lambda) ? nlohmann::json(lambda) : nlohmann::json("inf")},
                           {"range", {range.lo, range.hi}}});
  }
  if (as_json) {
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::printf("%s%s%s\n", path.c_str(), scene.title.empty() ? "" : ": ", scene.title.c_str());
  std::printf("bounds  [%g, %g, %g] .. [%g, %g, %g]\n", scene.bounds.lo.x, scene.bounds.lo.y, scene.bounds.lo.z,
              scene.bounds.hi.x, scene.bounds.hi.y, scene.bounds.hi.z);
  std::printf("%-16s %7s %7s %12s  %s\n", "field", "nodes", "tape", "lipschitz", "range over bounds");
  for (const auto& f : j["fields"]) {
    const std::string lam = f["lipschitz"].is_string() ? "inf" : std::to_string(f["lipschitz"].get<double>());
    const std::string name = f["name"].get<std::string>();
    std::printf("%-16s %7zu %7zu %12s  [%.4g, %.4g]%s\n", name.c_str(), f["nodes"].get<std::size_t>(),
                f["tape_instructions"].get<std::size_t>(), lam.c_str(), f["range"][0].get<double>(),
                f["range"][1].get<double>(), scene.surface && name == scene.render.field ? "  (surface)" : "");
  }
  return 0;
}

int plot(const std::string& path, std::string out, const std::vector<std::string>& field_names,
         const std::vector<int>& size) {
  const Scene scene = load_scene(path);
  PlotSettings settings = scene.plot.value_or(PlotSettings{{scene.render.field}});
  if (!field_names.empty()) {
    for (const std::string& n : field_names)
      if (!scene.fields.count(n)) throw UsageError("--field: the scene has no field named '" + n + "'");
    settings.fields = field_names;
  }
  if (!size.empty()) {
    if (size.size() != 2 || size[0] < 1 || size[1] < 1 || size[0] > kMaxImageSide || size[1] > kMaxImageSide)
      throw UsageError("--size takes a width and a height from 1 to " + std::to_string(kMaxImageSide));
    settings.width = size[0], settings.height = size[1];
  }
  std::vector<Field> fields;
  for (const std::string& n : settings.fields) fields.push_back(scene.fields.at(n));
  if (out.empty()) out = std::filesystem::path(path).stem().string() + ".png";
  write_image(plot_fields(fields, settings), out);
  std::fprintf(stderr, "plot: %s (%zu panel%s, %dx%d each)\n", out.c_str(), fields.size(),
               fields.size() == 1 ? "" : "s", settings.width, settings.height);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"asperity: rough implicit surfaces (Hart 1995) - evaluate, plot and inspect fields"};
  app.require_subcommand(1);

  std::string scene_path, out;
  bool as_json = false;
  std::vector<std::string> fields;
  std::vector<int> size;

  auto* info_cmd = app.add_subcommand("info", "print each field's graph size, Lipschitz bound and range");
  info_cmd->add_option("scene", scene_path, "scene file (.toml)")->required();
  info_cmd->add_flag("--json", as_json, "machine-readable output");

  auto* plot_cmd = app.add_subcommand("plot", "draw 2-D slices of fields with contour lines and the zero set");
  plot_cmd->add_option("scene", scene_path, "scene file (.toml)")->required();
  plot_cmd->add_option("-o,--output", out, "image to write (.png or .exr; default: <scene>.png)");
  plot_cmd->add_option("--field", fields, "field(s) to plot, one panel each (default: the scene's [plot] fields)");
  plot_cmd->add_option("--size", size, "panel size in pixels: W H")->expected(2);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*info_cmd) return info(scene_path, as_json);
    if (*plot_cmd) return plot(scene_path, out, fields, size);
  } catch (const SceneError& e) {
    std::cerr << e.what() << '\n';
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
