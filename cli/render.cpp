// asperity render scene.toml [-o out.exr]: the surface through asperity's own tracers, every
// AOV in one image; with --volume, the scene's medium through the volume renderer.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "asperity/image/image.h"
#include "asperity/render/renderer.h"
#include "asperity/render/volume.h"
#include "cli/commands.h"

namespace asperity::cli {

namespace {

struct RenderArgs {
  std::string scene, out, field, tracer, aov, stats;
  std::vector<int> size;
  int spp = 0;
  double step = 0;
  bool quiet = false, no_packets = false, no_pruning = false, volume = false, shadow_rays = false;
};

int render_volume_cmd(const RenderArgs& a, const Scene& scene) {
  if (!a.field.empty() || !a.tracer.empty() || !a.aov.empty() || a.spp || a.no_packets ||
      a.no_pruning)
    throw UsageError(
        "--volume renders the scene's [volume] medium: --field, --tracer, --aov, --spp, "
        "--no-packets and --no-pruning are for surfaces");
  if (a.step < 0) throw UsageError("--step must be > 0");
  Medium medium;
  try {
    medium = scene_medium(scene);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  VolumeRenderOptions o;
  o.width = scene.render.width, o.height = scene.render.height;
  check_size(a.size);
  if (!a.size.empty()) o.width = a.size[0], o.height = a.size[1];
  o.step = a.step > 0 ? a.step : volume_step(scene);
  o.progress = !a.quiet;
  o.light_grid = !a.shadow_rays;
  const std::string out =
      a.out.empty() ? std::filesystem::path(a.scene).stem().string() + ".exr" : a.out;
  check_image_path(out);
  RenderResult r;
  try {
    r = render_volume(medium, scene.view(), o);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  write_image(r.image, out);
  const long pixels = long(o.width) * o.height;
  std::fprintf(stderr,
               "render: %s, %dx%d volume, step %.4g, %.2f s on %d threads, %.1f "
               "evaluations/pixel, %ld pixels with medium -> %s\n",
               a.scene.c_str(), o.width, o.height, o.step, r.stats.seconds, r.stats.threads,
               r.stats.evaluations_per_pixel(pixels), r.stats.hits, out.c_str());
  write_stats(a.stats, {{"renderer", "volume"},
                        {"width", o.width},
                        {"height", o.height},
                        {"step", o.step},
                        {"seconds", r.stats.seconds},
                        {"threads", r.stats.threads},
                        {"field_evaluations", r.stats.evaluations},
                        {"evaluations_per_pixel", r.stats.evaluations_per_pixel(pixels)},
                        {"pixels_with_medium", r.stats.hits}});
  return 0;
}

int render_cmd(const RenderArgs& a) {
  const std::string& path = a.scene;
  std::string out = a.out;
  const Scene scene = load_cli_scene(path);
  if (a.volume) return render_volume_cmd(a, scene);
  if (a.step > 0 || a.shadow_rays) throw UsageError("--step and --shadow-rays are for --volume");
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  if (a.field.empty() && !scene.surface)
    throw UsageError("the scene has no surface to render; name one with --field");
  const Field& surface = named_field(scene, field_name);
  RenderOptions o = render_options(scene, surface);
  check_size(a.size);
  if (!a.size.empty()) o.width = a.size[0], o.height = a.size[1];
  try {
    if (!a.tracer.empty()) o.tracer.kind = parse_tracer_kind(a.tracer);
    if (!a.aov.empty()) o.display = parse_mode(a.aov, kAllModes, "AOV");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (a.no_packets) o.tracer.packets = false;
  if (a.no_pruning) o.prune_tiles = false;
  if (a.spp) {
    try {
      check_spp(a.spp);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--") + e.what());
    }
    o.spp = a.spp;
  }
  if (o.tracer.kind == TracerKind::Hierarchy && !o.tracer.system)
    throw UsageError(
        "--tracer hierarchy needs a surface of the form ifs_distance(system) or "
        "ifs_distance(system) - c");
  if (o.tracer.kind == TracerKind::Sphere && !std::isfinite(o.tracer.lipschitz))
    throw UsageError("field '" + field_name +
                     "' has no finite Lipschitz bound over the scene bounds, so it cannot be "
                     "sphere traced; use --tracer segment (local bounds), march or pov");
  o.progress = !a.quiet;
  if (out.empty()) out = std::filesystem::path(path).stem().string() + ".exr";
  check_image_path(out);  // before the render, which may take minutes
  const RenderResult r = render(surface, scene.view(), o);
  write_image(r.image, out);
  const long pixels = long(o.width) * o.height;
  std::fprintf(stderr,
               "render: %s, %dx%d, %s tracer, lambda %.4g, %.2f s on %d threads, %ld rays, %.1f "
               "evaluations/pixel, "
               "%ld hit pixels, %ld step-cap pixels -> %s\n",
               path.c_str(), o.width, o.height, tracer_name(o.tracer.kind), r.stats.lipschitz,
               r.stats.seconds, r.stats.threads, r.stats.rays,
               r.stats.evaluations_per_pixel(pixels), r.stats.hits, r.stats.step_cap_pixels,
               out.c_str());
  write_stats(a.stats, {{"tracer", tracer_name(o.tracer.kind)},
                        {"width", o.width},
                        {"height", o.height},
                        {"seconds", r.stats.seconds},
                        {"threads", r.stats.threads},
                        {"rays", r.stats.rays},
                        {"field_evaluations", r.stats.evaluations},
                        {"evaluations_per_pixel", r.stats.evaluations_per_pixel(pixels)},
                        {"hits", r.stats.hits},
                        {"step_cap_pixels", r.stats.step_cap_pixels},
                        {"lipschitz", r.stats.lipschitz}});
  if (r.stats.step_cap_pixels > 0)
    std::fprintf(
        stderr,
        "render: warning: %ld pixels reached the step cap (%d steps; drawn magenta, status 2)\n",
        r.stats.step_cap_pixels, o.tracer.max_steps);
  return 0;
}

}  // namespace

std::vector<Command> add_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd =
      app.add_subcommand("render", "render the scene's surface with asperity's own tracer");
  cmd->add_option("scene", a->scene, "scene file (.toml)")->required();
  cmd->add_option("-o,--output", a->out,
                  ".exr: every AOV (R G B A N.X N.Y N.Z Z evals status); .png: 16-bit "
                  "linear RGBA (default: <scene>.exr)");
  cmd->add_option("--field", a->field, "field to render (default: the scene's render.field)");
  cmd->add_option("--size", a->size, "image size in pixels: W H")->expected(2);
  cmd->add_option(
      "--tracer", a->tracer,
      "sphere (Lipschitz sphere tracing), segment (with local bounds), march (fixed step), "
      "pov (POV-Ray's root finder), hierarchy (ball hierarchy of an ifs_distance surface); "
      "default: the scene's [render] tracer, else sphere, or march for a field without a "
      "finite Lipschitz bound");
  cmd->add_option("--aov", a->aov,
                  "what R G B show: shaded (default), normal, depth, evals, status");
  cmd->add_option("--spp", a->spp, "samples per pixel, a square number (antialiasing)");
  cmd->add_flag("--no-packets", a->no_packets,
                "sphere tracer: trace every ray on its own in double "
                "(by default a tile's rays march together through the SIMD "
                "float evaluator, then each is finished in double)");
  cmd->add_flag("--no-pruning", a->no_pruning,
                "trace every tile on the whole field (by default each tile's rays read a copy "
                "pruned to what can matter where they cross the bounds, and the march tracer "
                "culls a tile's rays together by intervals: the same values, faster on big "
                "CSG models and fractals)");
  cmd->add_flag("--volume", a->volume,
                "render the scene's medium ([volume]; without one, a soft shell of the "
                "surface): R G B its light, A = 1 - transmittance, Z the "
                "transmittance-weighted depth");
  cmd->add_option("--step", a->step,
                  "--volume: the march step along camera and shadow rays (default: [volume] "
                  "step, else the bounds' longest side / 512)");
  cmd->add_flag("--shadow-rays", a->shadow_rays,
                "--volume: a shadow ray from every sample even for a directional light (by "
                "default its transmittance is read from a grid of shadow rays, one per "
                "column across the light at twice the step: much faster, slightly blurred)");
  cmd->add_flag("-q,--quiet", a->quiet, "no progress line");
  cmd->add_option("--stats", a->stats,
                  "also write the run's numbers (time, evaluations, hits) to this JSON file");
  return {{cmd, [a] { return render_cmd(*a); }}};
}

}  // namespace asperity::cli
