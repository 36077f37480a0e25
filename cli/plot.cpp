// asperity plot scene.toml [-o out.png]: 2-D slices of fields with contour lines and the zero
// set (Figure 1), rays with their sphere-tracing steps (Figure 3), or only the sign (--sign).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "asperity/image/image.h"
#include "asperity/render/plot.h"
#include "cli/commands.h"

namespace asperity::cli {

namespace {

struct PlotArgs {
  std::string scene, out;
  std::vector<std::string> fields;
  std::vector<int> size;
  std::vector<double> rays, region;
  bool sign = false;
};

int plot(const PlotArgs& a) {
  const Scene scene = load_cli_scene(a.scene);
  PlotSettings settings;
  if (scene.plot)
    settings = *scene.plot;
  else
    settings.fields = {scene.render.field};
  if (!a.fields.empty()) settings.fields = a.fields;
  check_size(a.size);
  if (!a.size.empty()) settings.width = a.size[0], settings.height = a.size[1];
  if (const std::vector<double>& r = a.region; !r.empty()) {
    if (!(r[0] < r[2] && r[1] < r[3]))
      throw UsageError("--region takes X0 Y0 X1 Y1 with X0 < X1 and Y0 < Y1");
    settings.min[0] = r[0], settings.min[1] = r[1], settings.max[0] = r[2], settings.max[1] = r[3];
  }
  settings.sign = a.sign;
  if (a.sign && !a.rays.empty()) throw UsageError("--ray draws on the contour plot, not on --sign");
  for (std::size_t i = 0; i + 3 < a.rays.size(); i += 4)
    settings.rays.push_back({a.rays[i], a.rays[i + 1], a.rays[i + 2], a.rays[i + 3]});
  std::vector<Field> fields;
  for (const std::string& n : settings.fields) fields.push_back(named_field(scene, n));
  const std::string out =
      a.out.empty() ? std::filesystem::path(a.scene).stem().string() + ".png" : a.out;
  write_image(plot_fields(fields, settings, scene.bounds), out);
  std::fprintf(stderr, "plot: %s (%zu panel%s, %dx%d each)\n", out.c_str(), fields.size(),
               fields.size() == 1 ? "" : "s", settings.width, settings.height);
  return 0;
}

}  // namespace

std::vector<Command> add_plot(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  CLI::App* cmd =
      app.add_subcommand("plot", "draw 2-D slices of fields with contour lines and the zero set");
  cmd->add_option("scene", a->scene, "scene file (.toml)")->required();
  cmd->add_option("-o,--output", a->out, "image to write (.png or .exr; default: <scene>.png)");
  cmd->add_option("--field", a->fields,
                  "field(s) to plot, one panel each (default: the scene's [plot] fields)");
  cmd->add_option("--size", a->size, "panel size in pixels: W H")->expected(2);
  cmd->add_option("--region", a->region,
                  "the slice's region instead of the scene's: X0 Y0 X1 Y1 (a blow-up)")
      ->expected(4);
  cmd->add_option("--ray", a->rays,
                  "sphere trace a ray across the slice and draw its steps: X Y DX DY "
                  "(plot coordinates; repeatable)")
      ->expected(4)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_flag("--sign", a->sign,
                "only the sign: white where the field is below 0, black elsewhere (the image of "
                "the Prospero challenge); regions whose interval bound decides the sign are "
                "filled without evaluating a point");
  return {{cmd, [a] { return plot(*a); }}};
}

}  // namespace asperity::cli
