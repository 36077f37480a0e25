// asperity info scene.toml [--json] [--blends]: each field's graph size, tape length, Lipschitz
// bound and range over the bounds; with --blends, what each blend of the surface adds
// (eval/bulge.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "asperity/eval/bulge.h"
#include "asperity/eval/summary.h"
#include "asperity/field/primitive.h"
#include "asperity/image/image.h"
#include "asperity/render/blend_views.h"
#include "asperity/render/renderer.h"
#include "cli/commands.h"
#include "harness/report.h"

namespace asperity::cli {

namespace {

struct BlendOptions {
  bool measure = false;
  int grid = 128;
  std::string images;  // folder for the pictures (and the seam check); none: numbers only
  int size = 512;      // of the render they are made from, on its longer side
};

// The surface rendered at `size` pixels on its longer side (the scene's aspect), the
// pictures of where each blend adds material, and each seam's continuity.
void blend_pictures(const Scene& scene, const std::string& path, const BlendOptions& o,
                    const std::vector<BlendSite>& sites, const std::vector<BulgeMeasure>& measures,
                    nlohmann::json& blends) {
  std::filesystem::create_directories(o.images);
  RenderOptions ro = render_options(scene, *scene.surface);
  const double scale = double(o.size) / std::max(ro.width, ro.height);
  ro.width = std::max(1, int(std::lround(ro.width * scale)));
  ro.height = std::max(1, int(std::lround(ro.height * scale)));
  const Image render_image = render(*scene.surface, scene.view(), ro).image;
  RenderOptions antialiased = ro;
  antialiased.spp = kCrossHatchSamples;
  const Image normal_map = render(*scene.surface, scene.view(), antialiased).image;
  const std::string stem = std::filesystem::path(path).stem().string();
  const std::string heat = (std::filesystem::path(o.images) / (stem + "-blends-heat.png")).string();
  const SurfaceHits hits(*scene.surface, scene.view(), render_image);
  write_image(bulge_heat(sites, measures, hits, render_image), heat);
  for (std::size_t k = 0; k < sites.size(); ++k) {
    const SeamMeasure seam = seam_continuity(*scene.surface, sites[k], hits);
    nlohmann::json& b = blends[k];
    b["seam"] = harness::seam_json(seam);
    b["seam"]["render_size"] = {ro.width, ro.height};
    // The window holds a period or two of bark at 512 px (Figure 6's ridges are ~20 px apart).
    const double sigma = std::max(ro.width, ro.height) / 64.0;
    const CrossHatch hatch = cross_hatch(sites[k], hits, normal_map, sigma);
    b["cross_hatch"] = {{"share", hatch.share},
                        {"pixels", hatch.pixels},
                        {"mean_coherence", hatch.mean_coherence},
                        {"sigma_pixels", sigma},
                        {"threshold", 0.5}};
    const std::string base =
        (std::filesystem::path(o.images) / (stem + "-blend" + std::to_string(k + 1))).string();
    b["heat_image"] = heat;
    write_image(cross_hatch_picture(render_image, hatch), base + "-hatch.png");
    b["cross_hatch"]["image"] = base + "-hatch.png";
    if (scene.plot) {
      write_image(bulge_slice(sites[k], measures[k], *scene.plot), base + "-slice.png");
      b["slice_image"] = base + "-slice.png";
    }
  }
}

int info(const std::string& path, bool as_json, const BlendOptions& blend_options) {
  const Scene scene = load_cli_scene(path);
  const bool blends = blend_options.measure;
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
  if (blends) {
    if (!scene.surface) throw std::runtime_error(path + ": --blends needs a surface to look in");
    j["blends"] = nlohmann::json::array();
    const std::vector<BlendSite> sites = find_blends(*scene.surface);
    std::vector<BulgeMeasure> measures;
    for (const BlendSite& site : sites) {
      if (!as_json) std::fprintf(stderr, "measuring %s ...\n", site.description.c_str());
      measures.push_back(measure_bulge(site, scene.bounds, {.resolution = blend_options.grid}));
      j["blends"].push_back(harness::blend_json(site, measures.back()));
    }
    if (!blend_options.images.empty())
      blend_pictures(scene, path, blend_options, sites, measures, j["blends"]);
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
  if (blends) {
    std::printf(
        "\nwhat the surface's blends add (M: f <= 0 outside both operands; docs/blends.md)\n");
    std::printf("%-36s %9s %9s %9s %9s %10s %9s %7s%s\n", "blend", "depth T", "fillet r", "bulge B",
                "thick B", "volume", "spacing", "time",
                blend_options.images.empty() ? "" : "  seam jump; grain");
    if (j["blends"].empty()) std::printf("(the surface has no blend)\n");
    for (const auto& b : j["blends"]) {
      std::printf("%-36s %9.4g %9.4g %9.4g %9.4g %10.4g %9.3g %6.1fs",
                  b["blend"].get<std::string>().c_str(), b["depth"].get<double>(),
                  b["fillet_radius"].get<double>(), b["bulge"].get<double>(),
                  b["thick_bulge"].get<double>(), b["added_volume"].get<double>(),
                  b["spacing"].get<double>(), b["seconds"].get<double>());
      if (b.contains("seam"))
        std::printf("  max %.3g° (%zu crossings at %dx%d); cross-hatched %.1f%% of %zu px",
                    b["seam"]["max_degrees"].get<double>(),
                    b["seam"]["crossings"].get<std::size_t>(),
                    b["seam"]["render_size"][0].get<int>(), b["seam"]["render_size"][1].get<int>(),
                    100 * b["cross_hatch"]["share"].get<double>(),
                    b["cross_hatch"]["pixels"].get<std::size_t>());
      std::printf("\n");
    }
    if (!blend_options.images.empty())
      std::printf(
          "pictures in %s (blue: within the contact region; yellow to red: beyond it, "
          "up to the bulge)\n",
          blend_options.images.c_str());
  }
  return 0;
}

}  // namespace

std::vector<Command> add_info(CLI::App& app) {
  struct Args {
    std::string scene;
    bool json = false;
    BlendOptions blends;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("info", "print each field's graph size, Lipschitz bound and range");
  cmd->add_option("scene", a->scene, "scene file (.toml)")->required();
  cmd->add_flag("--json", a->json, "machine-readable output");
  cmd->add_flag("--blends", a->blends.measure,
                "measure what each blend of the surface adds: its depth, fillet radius, bulge "
                "(distance beyond the contact region) and volume, sampled where it can act");
  cmd->add_option("--blend-grid", a->blends.grid,
                  "lattice points along the longest side of each blend's region (default 128)")
      ->check(CLI::Range(8, 1024));
  cmd->add_option(
      "--blend-images", a->blends.images,
      "with --blends: render the surface and write the surface coloured by where its blends "
      "add material (<scene>-blends-heat.png) and, per blend, the [plot] slice "
      "(<scene>-blendN-slice.png) into this folder; measure how smoothly each fillet meets the "
      "surfaces (the normal's jump across its seam) and how much of its region is "
      "cross-hatched (two grains crossing in the normal map; <scene>-blendN-hatch.png: red "
      "where they cross, green where one grain runs)");
  cmd->add_option("--blend-size", a->blends.size,
                  "pixels on the longer side of that render (default 512)")
      ->check(CLI::Range(16, 4096));
  return {{cmd, [a] {
             if (!a->blends.measure && !a->blends.images.empty())
               throw UsageError("--blend-images needs --blends");
             return info(a->scene, a->json, a->blends);
           }}};
}

}  // namespace asperity::cli
