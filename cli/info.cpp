// asperity info scene.toml [--json]: each field's graph size, tape length, Lipschitz bound and
// range over the bounds.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "asperity/eval/summary.h"
#include "asperity/field/primitive.h"
#include "cli/commands.h"

namespace asperity::cli {

namespace {

int info(const std::string& path, bool as_json) {
  const Scene scene = load_cli_scene(path);
  nlohmann::json j;
  j["scene"] = path;
  j["title"] = scene.title;
  j["bounds"] = {{"min", {scene.bounds.lo.x, scene.bounds.lo.y, scene.bounds.lo.z}},
                 {"max", {scene.bounds.hi.x, scene.bounds.hi.y, scene.bounds.hi.z}}};
  if (scene.surface) j["surface"] = scene.render.field;
  for (const SceneParam& p : scene.params) {
    nlohmann::json q = {{"name", p.name}, {"value", p.value}, {"file_value", p.file_value}};
    if (p.min) q["min"] = *p.min;
    if (p.max) q["max"] = *p.max;
    j["params"].push_back(q);
  }
  if (scene.sweep) {
    j["sweep"] = {{"parameters", scene.sweep->names},
                  {"zip", scene.sweep->zip},
                  {"points", scene.sweep->points()}};
  }
  for (const std::string& name : scene.field_order) {
    const FieldSummary s = summarize_field(scene.fields.at(name), scene.bounds);
    j["fields"].push_back({{"name", name},
                           {"nodes", s.nodes},
                           {"tape_instructions", s.tape_instructions},
                           {"registers", s.registers},
                           {"lipschitz", std::isfinite(s.lipschitz) ? nlohmann::json(s.lipschitz)
                                                                    : nlohmann::json("inf")},
                           {"range", {s.range.lo, s.range.hi}}});
  }
  if (as_json) {
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::printf("%s%s%s\n", path.c_str(), scene.title.empty() ? "" : ": ", scene.title.c_str());
  std::printf("bounds  [%g, %g, %g] .. [%g, %g, %g]\n", scene.bounds.lo.x, scene.bounds.lo.y,
              scene.bounds.lo.z, scene.bounds.hi.x, scene.bounds.hi.y, scene.bounds.hi.z);
  for (const SceneParam& p : scene.params)
    std::printf("param   %s = %g%s%s\n", p.name.c_str(), p.value,
                p.min || p.max ? (" in [" + (p.min ? format_number(*p.min) : std::string("-inf")) +
                                  ", " + (p.max ? format_number(*p.max) : std::string("inf")) + "]")
                                     .c_str()
                               : "",
                p.value != p.file_value
                    ? (" (set; the file says " + format_number(p.file_value) + ")").c_str()
                    : "");
  if (scene.sweep) {
    const std::vector<ParamValues> points = scene.sweep->points();
    std::printf("sweep   %zu points%s:", points.size(),
                scene.sweep->animation() ? " (an animation)" : "");
    for (std::size_t i = 0; i < points.size() && i < 12; ++i)
      std::printf("%s %s", i ? "," : "", sweep_point_label(scene.sweep->names, points[i]).c_str());
    std::printf("%s\n", points.size() > 12 ? ", …" : "");
  }
  std::printf("%-16s %7s %7s %12s  %s\n", "field", "nodes", "tape", "lipschitz",
              "range over bounds");
  for (const auto& f : j["fields"]) {
    const std::string lam =
        f["lipschitz"].is_string() ? "inf" : std::to_string(f["lipschitz"].get<double>());
    const std::string name = f["name"].get<std::string>();
    std::printf("%-16s %7zu %7zu %12s  [%.4g, %.4g]%s\n", name.c_str(),
                f["nodes"].get<std::size_t>(), f["tape_instructions"].get<std::size_t>(),
                lam.c_str(), f["range"][0].get<double>(), f["range"][1].get<double>(),
                scene.surface && name == scene.render.field ? "  (surface)" : "");
  }
  return 0;
}

}  // namespace

std::vector<Command> add_info(CLI::App& app) {
  struct Args {
    std::string scene;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("info", "print each field's graph size, Lipschitz bound and range");
  cmd->add_option("scene", a->scene, "scene file (.toml)")->required();
  cmd->add_flag("--json", a->json, "machine-readable output");
  return {{cmd, [a] { return info(a->scene, a->json); }}};
}

}  // namespace asperity::cli
