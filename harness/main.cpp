// asperity: rough implicit surfaces after Hart 1995.
//
//   asperity info scene.toml               the fields: size, Lipschitz bound, range over bounds
//   asperity plot scene.toml -o out.png    2-D slices with contour lines (Figure 1), rays
//                                          with their sphere-tracing steps (Figure 3)
//   asperity render scene.toml -o out.exr  asperity's own tracer: every AOV in one EXR
//
// Exit status: 0 on success, 2 for bad input (the message says file:line:column), 1 when a
// run fails for another reason, 128 + the signal when interrupted (SIGINT, SIGTERM).
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "asperity/eval/evaluator.h"
#include "asperity/fractal/rifs.h"
#include "harness/harness.h"
#include "harness/report.h"
#include "asperity/util/process.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/tape.h"
#include "asperity/blender/blender_export.h"
#include "asperity/povray/df3.h"
#include "asperity/vdb/vdb_writer.h"
#include "asperity/povray/pov_runner.h"
#include "asperity/povray/pov_writer.h"
#include "asperity/image/image.h"
#include "asperity/image/compare.h"
#include "asperity/render/plot.h"
#include "asperity/render/renderer.h"
#include "asperity/scene/scene.h"
#include "asperity/util/files.h"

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

void check_size(const std::vector<int>& size) {
  if (!size.empty() &&
      (size.size() != 2 || size[0] < 1 || size[1] < 1 || size[0] > kMaxImageSide || size[1] > kMaxImageSide))
    throw UsageError("--size takes a width and a height from 1 to " + std::to_string(kMaxImageSide));
}

// --stats FILE: the run's numbers as JSON, for the harness (and anyone scripting asperity).
void write_stats(const std::string& path, const nlohmann::json& stats) {
  if (!path.empty()) write_file_atomically(path, stats.dump(2) + "\n");
}

nlohmann::json vdb_stats_json(const VdbExportStats& s) {
  return {{"active_voxels", s.active_voxels}, {"file_bytes", s.file_bytes}, {"seconds", s.seconds},
          {"field_evaluations", s.samples}, {"blocks_skipped", s.blocks_skipped}, {"blocks_sampled", s.blocks_sampled}};
}

const Field& named_field(const Scene& scene, const std::string& name) {
  auto it = scene.fields.find(name);
  if (it == scene.fields.end()) throw UsageError("--field: the scene has no field named '" + name + "'");
  return it->second;
}

int plot(const std::string& path, std::string out, const std::vector<std::string>& field_names,
         const std::vector<int>& size, const std::vector<double>& rays, const std::vector<double>& region) {
  const Scene scene = load_scene(path);
  PlotSettings settings;
  if (scene.plot) settings = *scene.plot;
  else settings.fields = {scene.render.field};
  if (!field_names.empty()) settings.fields = field_names;
  check_size(size);
  if (!size.empty()) settings.width = size[0], settings.height = size[1];
  if (!region.empty()) {
    if (!(region[0] < region[2] && region[1] < region[3]))
      throw UsageError("--region takes X0 Y0 X1 Y1 with X0 < X1 and Y0 < Y1");
    settings.min[0] = region[0], settings.min[1] = region[1], settings.max[0] = region[2], settings.max[1] = region[3];
  }
  for (std::size_t i = 0; i + 3 < rays.size(); i += 4) settings.rays.push_back({rays[i], rays[i + 1], rays[i + 2], rays[i + 3]});
  std::vector<Field> fields;
  for (const std::string& n : settings.fields) fields.push_back(named_field(scene, n));
  if (out.empty()) out = std::filesystem::path(path).stem().string() + ".png";
  write_image(plot_fields(fields, settings, scene.bounds), out);
  std::fprintf(stderr, "plot: %s (%zu panel%s, %dx%d each)\n", out.c_str(), fields.size(),
               fields.size() == 1 ? "" : "s", settings.width, settings.height);
  return 0;
}

struct RenderArgs {
  std::string field, tracer, aov, stats;
  std::vector<int> size;
  int spp = 0;
  bool quiet = false, no_packets = false;
};

int render_cmd(const std::string& path, std::string out, const RenderArgs& a) {
  const Scene scene = load_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  if (a.field.empty() && !scene.surface) throw UsageError("the scene has no surface to render; name one with --field");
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
  if (a.spp) {
    const int n = int(std::lround(std::sqrt(double(a.spp))));
    if (n * n != a.spp || a.spp > 256) throw UsageError("--spp must be a square number from 1 to 256");
    o.spp = a.spp;
  }
  if (o.tracer.kind == TracerKind::Hierarchy && !o.tracer.system)
    throw UsageError("--tracer hierarchy needs a surface of the form ifs_distance(system) or ifs_distance(system) - c");
  if ((o.tracer.kind == TracerKind::Sphere || o.tracer.kind == TracerKind::Segment) && !std::isfinite(o.tracer.lipschitz))
    throw UsageError("field '" + field_name + "' has no finite Lipschitz bound over the scene bounds, so it cannot be "
                     "sphere traced; use --tracer march or --tracer pov");
  o.progress = !a.quiet;
  if (out.empty()) out = std::filesystem::path(path).stem().string() + ".exr";
  const RenderResult r = render(surface, scene.view(), o);
  write_image(r.image, out);
  const long pixels = long(o.width) * o.height;
  std::fprintf(stderr,
               "render: %s, %dx%d, %s tracer, lambda %.4g, %.2f s on %d threads, %ld rays, %.1f evaluations/pixel, "
               "%ld hit pixels, %ld step-cap pixels -> %s\n",
               path.c_str(), o.width, o.height, tracer_name(o.tracer.kind), r.stats.lipschitz, r.stats.seconds,
               r.stats.threads, r.stats.rays, r.stats.evaluations_per_pixel(pixels), r.stats.hits,
               r.stats.step_cap_pixels, out.c_str());
  write_stats(a.stats, {{"tracer", tracer_name(o.tracer.kind)}, {"width", o.width}, {"height", o.height},
                        {"seconds", r.stats.seconds}, {"threads", r.stats.threads}, {"rays", r.stats.rays},
                        {"field_evaluations", r.stats.evaluations},
                        {"evaluations_per_pixel", r.stats.evaluations_per_pixel(pixels)}, {"hits", r.stats.hits},
                        {"step_cap_pixels", r.stats.step_cap_pixels}, {"lipschitz", r.stats.lipschitz}});
  if (r.stats.step_cap_pixels > 0)
    std::fprintf(stderr, "render: warning: %ld pixels reached the step cap (%d steps; drawn magenta, status 2)\n",
                 r.stats.step_cap_pixels, o.tracer.max_steps);
  return 0;
}

struct ExportArgs {
  std::string field, mode = "shaded", blender_mode = "surface", stats;
  std::string reuse_df3, reuse_vdb;  // samples of an earlier export to use instead of sampling again
  // A deliberately broken export, for the harness's own test that it catches one:
  // mirror-camera (POV-Ray: the handedness bug), half-voxel (Blender: the offset bug).
  std::string fault;
  std::vector<int> size;
  bool render = false;
  int sampled = 0;
  double voxel = 0.01;
};


void print_vdb_stats(const std::string& path, const VdbExportStats& s) {
  std::fprintf(stderr, "export: %s: %ld active voxels, %.1f MB, %.2f s (%ld field evaluations; %ld of %ld blocks skipped)\n",
               path.c_str(), s.active_voxels, s.file_bytes / 1e6, s.seconds, s.samples, s.blocks_skipped,
               s.blocks_skipped + s.blocks_sampled);
}

// The scene as a broken volume export would see it (--fault half-voxel: the field moved by half
// a voxel along every axis, the offset bug the Blender side must undo), or as it is.
Scene with_voxel_fault(const Scene& scene, const std::string& field_name, const ExportArgs& a) {
  if (a.fault.empty()) return scene;
  if (a.fault != "half-voxel") throw UsageError("--fault for a volume export: half-voxel, not '" + a.fault + "'");
  Scene s = scene;
  const double d = a.voxel / 2;
  s.fields[field_name] = remap(scene.fields.at(field_name), Field::x() - d, Field::y() - d, Field::z() - d);
  return s;
}

int export_vdb_cmd(const std::string& path, std::string out_dir, const ExportArgs& a) {
  const Scene scene = load_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  named_field(scene, field_name);
  const Field f = with_voxel_fault(scene, field_name, a).fields.at(field_name);
  if (out_dir.empty()) out_dir = ".";
  std::filesystem::create_directories(out_dir);
  const std::string vdb = (std::filesystem::path(out_dir) / (safe_file_stem(path) + ".vdb")).string();
  VdbExportOptions o;
  o.voxel_size = a.voxel;
  o.scene = path;
  o.field = field_name;
  try {
    const VdbExportStats st = export_vdb(f, scene.bounds, o, vdb);
    print_vdb_stats(vdb, st);
    write_stats(a.stats, {{"export", vdb_stats_json(st)}, {"voxel_size", a.voxel}, {"vdb", vdb}});
  } catch (const std::invalid_argument& e) {
    throw UsageError(path + ": " + e.what());
  }
  return 0;
}

int export_blender_cmd(const std::string& path, std::string out_dir, const ExportArgs& a) {
  const Scene scene = load_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  named_field(scene, field_name);
  check_size(a.size);
  BlenderExportOptions o;
  o.voxel_size = a.voxel;
  o.vdb_file = a.reuse_vdb;
  if (!a.reuse_vdb.empty() && !a.fault.empty()) throw UsageError("--fault changes the field: it cannot reuse a --vdb");
  o.blender_mode = a.blender_mode;
  try {
    o.mode = parse_mode(a.mode);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--mode: ") + e.what());
  }
  o.width = a.size.empty() ? scene.render.width : a.size[0];
  o.height = a.size.empty() ? scene.render.height : a.size[1];
  if (out_dir.empty()) out_dir = ".";
  const Scene exported = with_voxel_fault(scene, field_name, a);
  BlenderExport e;
  try {
    e = export_blender(exported, field_name, o, out_dir, safe_file_stem(path));
  } catch (const std::invalid_argument& err) {
    throw UsageError(path + ": " + err.what());
  }
  if (a.reuse_vdb.empty()) print_vdb_stats(e.vdb, e.vdb_stats);
  std::fprintf(stderr, "export: %s and %s\nrender: blender -b --factory-startup --python-exit-code 1 --python %s -- %s\n",
               e.script.c_str(), e.params.c_str(), e.script.c_str(), e.params.c_str());
  nlohmann::json stats = {{"voxel_size", a.voxel}, {"image", e.output}};
  if (a.reuse_vdb.empty()) stats["export"] = vdb_stats_json(e.vdb_stats);
  if (a.render) {
    const BlenderRun r = run_blender(e);
    std::fprintf(stderr, "blender: %s in %.2f s\n", e.output.c_str(), r.wall_seconds);
    stats["blender"] = {{"wall_seconds", r.wall_seconds}, {"cpu_seconds", r.cpu_seconds}};
  }
  write_stats(a.stats, stats);
  return 0;
}

int export_pov(const std::string& path, std::string out_dir, const ExportArgs& a) {
  const Scene scene = load_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  named_field(scene, field_name);
  PovExportOptions o;
  try {
    o.mode = parse_mode(a.mode);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--mode: ") + e.what());
  }
  check_size(a.size);
  o.width = a.size.empty() ? scene.render.width : a.size[0];
  o.height = a.size.empty() ? scene.render.height : a.size[1];
  const std::string stem = safe_file_stem(path);
  o.sampled_resolution = a.sampled;
  o.df3_file = stem + ".df3";
  std::string text;
  DensityGrid grid, earlier;
  if (!a.reuse_df3.empty()) {
    if (!a.sampled) throw UsageError("--df3 goes with --sampled N (the resolution it was sampled at)");
    try {
      earlier = read_df3(a.reuse_df3);
    } catch (const std::runtime_error& e) {
      throw UsageError("--df3: " + std::string(e.what()));
    }
    o.samples = &earlier;
  }
  try {
    text = export_pov_scene(scene, field_name, o, &grid);
  } catch (const std::invalid_argument& e) {
    throw UsageError(path + ": cannot export field '" + field_name + "': " + e.what());
  }
  if (a.fault == "mirror-camera") {
    // asperity's scenes are right-handed; POV-Ray's camera is left-handed unless `right` is
    // negated. Dropping the sign is the classic mirrored export.
    const std::size_t at = text.find(" right -x*");
    if (at != std::string::npos) text.replace(at, 10, " right x*");
  } else if (!a.fault.empty()) {
    throw UsageError("--fault for pov: mirror-camera, not '" + a.fault + "'");
  }
  if (out_dir.empty()) out_dir = ".";
  std::filesystem::create_directories(out_dir);
  const std::filesystem::path pov = std::filesystem::path(out_dir) / (stem + ".pov");
  if (a.sampled) {
    write_df3(grid, (std::filesystem::path(out_dir) / o.df3_file).string());
    std::fprintf(stderr, "export: %s (%dx%dx%d samples, %ld evaluated)\n", o.df3_file.c_str(), grid.nx, grid.ny, grid.nz,
                 grid.evaluated);
  }
  write_file_atomically(pov.string(), text);
  std::fprintf(stderr, "export: %s (%s mode, %dx%d)\n", pov.c_str(), a.mode.c_str(), o.width, o.height);
  nlohmann::json stats = {{"export", a.sampled ? "sampled" : "functions"}, {"mode", a.mode}};
  if (a.sampled) stats["df3"] = {{"samples", {grid.nx, grid.ny, grid.nz}}, {"field_evaluations", grid.evaluated}};
  if (a.render) {
    const std::filesystem::path png = std::filesystem::path(out_dir) / (stem + ".png");
    const PovRun run = run_povray(pov.string(), png.string(), o.width, o.height);
    std::fprintf(stderr, "povray: %s, trace %.2f s, %.2f CPU-s on %d threads, %ld function VM calls%s\n", png.c_str(),
                 run.stats.trace_seconds, run.stats.cpu_seconds, run.stats.threads, run.stats.function_vm_calls,
                 run.stats.holes_warning ? "; WARNING: POV-Ray says the isosurface may contain holes" : "");
    stats["image"] = png.string();
    stats["povray"] = {{"wall_seconds", run.wall_seconds}, {"trace_seconds", run.stats.trace_seconds},
                       {"cpu_seconds", run.stats.cpu_seconds}, {"threads", run.stats.threads},
                       {"function_vm_calls", run.stats.function_vm_calls},
                       {"isosurface_roots", run.stats.isosurface_roots}, {"holes_warning", run.stats.holes_warning}};
  }
  write_stats(a.stats, stats);
  return 0;
}

// Renders the scene in Blender from exports at several voxel sizes and reports how the
// difference from asperity's own render falls.
int voxel_study(const std::string& path, std::vector<double> voxels, const std::vector<int>& size) {
  const Scene scene = load_scene(path);
  if (!scene.surface) throw UsageError("the scene has no surface");
  check_size(size);
  const int w = size.empty() ? 128 : size[0], h = size.empty() ? 128 : size[1];
  if (voxels.empty()) {
    const double side = std::max({scene.bounds.size().x, scene.bounds.size().y, scene.bounds.size().z});
    voxels = {side / 64, side / 128, side / 256};
  }
  RenderOptions ro = render_options(scene, *scene.surface);
  ro.width = w, ro.height = h;
  const RenderResult ours = render(*scene.surface, scene.view(), ro);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("asperity-voxel-study-" + std::to_string(getpid()));
  std::printf("%s: Blender (Volume to Mesh) against asperity's sphere tracer, %dx%d\n", path.c_str(), w, h);
  std::printf("%10s %14s %9s %10s %12s %14s %14s\n", "voxel", "active voxels", "export s", "blender s", "coverage %",
              "normal mean deg", "normal median");
  for (double v : voxels) {
    if (!(v > 0)) throw UsageError("--voxels must be positive");
    BlenderExportOptions o;
    o.voxel_size = v;
    o.mode = Mode::Normal;
    o.width = w, o.height = h;
    const BlenderExport e = export_blender(scene, scene.render.field, o, dir.string(), "study");
    const BlenderRun b = run_blender(e);
    const NormalAgreement a = compare_normals(ours.image, b.image);
    std::printf("%10.5f %14ld %9.2f %10.2f %12.3f %14.3f %14.3f\n", v, e.vdb_stats.active_voxels, e.vdb_stats.seconds,
                b.wall_seconds, 100 * a.coverage_mismatch, a.mean_degrees, a.median_degrees);
    std::fflush(stdout);
  }
  std::filesystem::remove_all(dir);
  return 0;
}

struct CompareArgs {
  std::string a, b, diff, normals_a = "auto", normals_b = "auto";
  CompareThresholds thresholds;
  bool json = false;
};

NormalSource parse_normal_source(const std::string& s, const Image& img) {
  if (s == "auto") return normal_source_of(img);
  if (s == "aov") return NormalSource::Aov;
  if (s == "rgb") return NormalSource::Rgb;
  if (s == "none") return NormalSource::None;
  throw UsageError("normals must be auto, aov, rgb or none, not '" + s + "'");
}

// Exit status like idiff's: 0 when the images agree within the thresholds, 1 when not.
int compare_cmd(const CompareArgs& a) {
  Image ia, ib;
  try {
    ia = read_image(a.a);
    ib = read_image(a.b);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  ImageComparison c;
  try {
    c = compare_images(ia, ib, a.thresholds, parse_normal_source(a.normals_a, ia), parse_normal_source(a.normals_b, ib));
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!a.diff.empty()) write_image(difference_image(ia, ib), a.diff);
  if (a.json) {
    nlohmann::json j = {{"a", a.a}, {"b", a.b}, {"pixels", c.pixels}, {"coverage_iou", c.coverage_iou},
                        {"coverage_differ", c.coverage_differ}, {"rmse", c.rmse}, {"psnr", c.psnr},
                        {"max_error", c.max_error}, {"fail_pixels", c.fail_pixels}, {"fail_percent", c.fail_percent},
                        {"passed", c.passed}};
    if (c.has_normals) j["normal_degrees"] = {{"mean", c.normal_mean}, {"median", c.normal_median}, {"p99", c.normal_p99}, {"max", c.normal_max}};
    if (c.has_depth) j["depth_relative"] = {{"mean", c.depth_rel_mean}, {"max", c.depth_rel_max}};
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("coverage   IoU %.6f, %ld of %ld pixels differ (a covers %ld, b %ld)\n", c.coverage_iou, c.coverage_differ,
                c.pixels, c.covered_a, c.covered_b);
    std::printf("colour     RMSE %.6g, PSNR %.2f dB, max %.6g; %ld pixels (%.3f %%) over failthresh %g\n", c.rmse, c.psnr,
                c.max_error, c.fail_pixels, c.fail_percent, a.thresholds.failthresh);
    if (c.has_normals)
      std::printf("normals    mean %.4f deg, median %.4f, p99 %.4f, max %.4f (pixels both cover)\n", c.normal_mean,
                  c.normal_median, c.normal_p99, c.normal_max);
    if (c.has_depth) std::printf("depth      relative error mean %.3g, max %.3g\n", c.depth_rel_mean, c.depth_rel_max);
    std::printf("%s\n", c.passed ? "PASS" : "FAIL");
  }
  return c.passed ? 0 : 1;
}

struct HarnessArgs {
  std::vector<std::string> scenes;
  std::string output = "report";
  std::vector<std::string> renderers, modes;
  int size = 96, jobs = 0, voxel_divisions = 256, pov_samples = 128;
  double timeout = 600;
  bool rerun = false, quiet = false;
  std::string fault;
  std::vector<std::string> child_options;  // the global options given, for the jobs
};

// The harness on Ctrl-C or a TERM: running renderers are killed, nothing new starts, and it
// goes on to write the report, which says which jobs did not finish.
extern "C" void on_harness_interrupt(int) { request_interrupt(); }

// Every other command on Ctrl-C or a TERM: the renderer it runs is killed and the file being
// written removed before the process ends; earlier outputs stay as they were (every file is
// replaced whole).
extern "C" void on_command_interrupt(int signal_number) {
  kill_running_processes();
  remove_temporary_files();
  static const char message[] = "asperity: interrupted: the command did not finish; files it had not finished were removed\n";
  (void)!write(STDERR_FILENO, message, sizeof message - 1);
  _exit(128 + signal_number);
}

// Exit status: 0 when every job ran and every expectation holds, 1 when not, 2 for bad input.
int harness_cmd(const HarnessArgs& a) {
  harness::HarnessOptions o;
  o.scenes = a.scenes;
  o.output = a.output;
  o.job.longest_side = a.size;
  try {
    if (!a.renderers.empty()) {
      o.renderers.clear();
      for (const std::string& r : a.renderers) o.renderers.push_back(harness::parse_renderer(r));
    }
    if (!a.modes.empty()) {
      o.modes.clear();
      for (const std::string& m : a.modes) o.modes.push_back(parse_mode(m));
    }
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!a.fault.empty()) {
    const std::size_t colon = a.fault.find(':');
    const std::string renderer = a.fault.substr(0, colon), fault = colon == std::string::npos ? "" : a.fault.substr(colon + 1);
    if (renderer == "povray") o.job.povray_fault = fault;
    else if (renderer == "blender") o.job.blender_fault = fault;
    else throw UsageError("--fault takes povray:mirror-camera or blender:half-voxel");
  }
  o.job.voxel_divisions = a.voxel_divisions;
  o.job.pov_samples = a.pov_samples;
  o.job.executable = std::filesystem::read_symlink("/proc/self/exe").string();
  o.job.child_options = a.child_options;
  o.parallel = a.jobs;
  o.timeout_seconds = a.timeout;
  o.rerun = a.rerun;
  o.progress = !a.quiet;
  std::signal(SIGINT, on_harness_interrupt);
  std::signal(SIGTERM, on_harness_interrupt);
  harness::HarnessResult r;
  try {
    r = harness::run_harness(o);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  harness::write_report(r, o);
  harness::print_summary(r, stdout);
  std::fprintf(stderr, "harness: report in %s/index.html, numbers in %s/summary.json%s\n", o.output.c_str(),
               o.output.c_str(), r.interrupted ? " (interrupted: some jobs did not finish)" : "");
  return r.failed_jobs() == 0 && r.failed_expectations() == 0 && !r.interrupted ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"asperity: rough implicit surfaces (Hart 1995) - evaluate, plot, inspect and render fields"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "worker threads for rendering and sampling (default: one per core)")
      ->check(CLI::Range(1, 1024));
  FractalCostLimits& limits = fractal_cost_limits();
  app.add_option("--fractal-cells", limits.distance_cells, "most cells one ifs_distance evaluation may examine")
      ->capture_default_str()->check(CLI::Range(1L, 1L << 30));
  app.add_option("--escape-steps", limits.escape_visits, "most inverse-map steps one escape evaluation may take")
      ->capture_default_str()->check(CLI::Range(1L, 1L << 30));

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
  std::vector<double> rays, region;
  plot_cmd->add_option("--region", region, "the slice's region instead of the scene's: X0 Y0 X1 Y1 (a blow-up)")->expected(4);
  plot_cmd->add_option("--ray", rays, "sphere trace a ray across the slice and draw its steps: X Y DX DY "
                                      "(plot coordinates; repeatable)")->expected(4)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);

  RenderArgs ra;
  auto* render_sub = app.add_subcommand("render", "render the scene's surface with asperity's own tracer");
  render_sub->add_option("scene", scene_path, "scene file (.toml)")->required();
  render_sub->add_option("-o,--output", out, ".exr: every AOV (R G B A N.X N.Y N.Z Z evals status); .png: 16-bit "
                                             "linear RGBA (default: <scene>.exr)");
  render_sub->add_option("--field", ra.field, "field to render (default: the scene's render.field)");
  render_sub->add_option("--size", ra.size, "image size in pixels: W H")->expected(2);
  render_sub->add_option("--tracer", ra.tracer, "sphere (Lipschitz sphere tracing), segment (with local bounds), march (fixed step), "
                                                "pov (POV-Ray's root finder), hierarchy (ball hierarchy of an ifs_distance surface)");
  render_sub->add_option("--aov", ra.aov, "what R G B show: shaded (default), normal, depth, evals, status");
  render_sub->add_option("--spp", ra.spp, "samples per pixel, a square number (antialiasing)");
  render_sub->add_flag("--no-packets", ra.no_packets, "sphere tracer: trace every ray on its own in double "
                                                     "(by default a tile's rays march together through the SIMD "
                                                     "float evaluator, then each is finished in double)");
  render_sub->add_flag("-q,--quiet", ra.quiet, "no progress line");
  render_sub->add_option("--stats", ra.stats, "also write the run's numbers (time, evaluations, hits) to this JSON file");

  ExportArgs ea;
  auto* export_cmd = app.add_subcommand("export", "write the scene for another renderer");
  export_cmd->require_subcommand(1);
  auto* export_pov_cmd = export_cmd->add_subcommand("pov", "a POV-Ray 3.7 scene whose isosurface functions compute "
                                                           "asperity's values bit for bit");
  export_pov_cmd->add_option("scene", scene_path, "scene file (.toml)")->required();
  export_pov_cmd->add_option("-o,--output", out, "folder to write <scene>.pov into (default: .)");
  export_pov_cmd->add_option("--field", ea.field, "field to export as the surface (default: render.field)");
  export_pov_cmd->add_option("--mode", ea.mode, "shaded (light and material), normal or depth (flat, for comparison)");
  export_pov_cmd->add_option("--size", ea.size, "image size the export is set up for: W H")->expected(2);
  export_pov_cmd->add_flag("--render", ea.render, "also run POV-Ray on it (writes <scene>.png next to it)");
  export_pov_cmd->add_option("--sampled", ea.sampled, "sample the field into <scene>.df3 with N samples along the "
                                                      "longest side instead of writing functions (any field, "
                                                      "fractals included)")->check(CLI::Range(8, 1024));
  export_pov_cmd->add_option("--df3", ea.reuse_df3, "with --sampled: use the samples in this df3 file (from an earlier "
                                                   "export at the same resolution) instead of sampling again");
  export_pov_cmd->add_option("--stats", ea.stats, "also write the export's and POV-Ray's numbers to this JSON file");
  export_pov_cmd->add_option("--fault", ea.fault)->group("");  // hidden: the harness's self-test

  auto* export_vdb_sub = export_cmd->add_subcommand("vdb", "an OpenVDB file: a level set named 'surface' and a fog "
                                                          "volume named 'density'");
  export_vdb_sub->add_option("scene", scene_path, "scene file (.toml)")->required();
  export_vdb_sub->add_option("-o,--output", out, "folder to write <scene>.vdb into (default: .)");
  export_vdb_sub->add_option("--field", ea.field, "field to export (default: render.field)");
  export_vdb_sub->add_option("--voxel", ea.voxel, "voxel size in scene units (default 0.01)")->check(CLI::PositiveNumber);
  export_vdb_sub->add_option("--stats", ea.stats, "also write the export's numbers to this JSON file");
  export_vdb_sub->add_option("--fault", ea.fault)->group("");  // hidden: the harness's self-test
  auto* export_blender_sub = export_cmd->add_subcommand("blender", "the VDB plus a Blender 3.4 script that renders it "
                                                                  "headless with asperity's camera");
  export_blender_sub->add_option("scene", scene_path, "scene file (.toml)")->required();
  export_blender_sub->add_option("-o,--output", out, "folder to write into (default: .)");
  export_blender_sub->add_option("--field", ea.field, "field to export (default: render.field)");
  export_blender_sub->add_option("--voxel", ea.voxel, "voxel size in scene units (default 0.01)")->check(CLI::PositiveNumber);
  export_blender_sub->add_option("--blender-mode", ea.blender_mode, "surface (mesh of the level set) or volume (fog)");
  export_blender_sub->add_option("--mode", ea.mode, "shaded, normal or depth");
  export_blender_sub->add_option("--size", ea.size, "image size: W H")->expected(2);
  export_blender_sub->add_flag("--render", ea.render, "also run Blender (writes <scene>-blender.exr)");
  export_blender_sub->add_option("--vdb", ea.reuse_vdb, "render this VDB (from `asperity export vdb` at the same "
                                                       "--voxel) instead of sampling the field again");
  export_blender_sub->add_option("--stats", ea.stats, "also write the export's and Blender's numbers to this JSON file");
  export_blender_sub->add_option("--fault", ea.fault)->group("");  // hidden: the harness's self-test

  CompareArgs ca;
  auto* compare_sub = app.add_subcommand("compare", "compare two images: coverage, colour (OpenImageIO's compare), "
                                                    "normals and depth; exit 1 when they differ beyond the thresholds");
  compare_sub->add_option("a", ca.a, "first image (.exr or .png)")->required();
  compare_sub->add_option("b", ca.b, "second image")->required();
  compare_sub->add_option("-o,--diff", ca.diff, "write a difference picture (.png or .exr)");
  compare_sub->add_option("--failthresh", ca.thresholds.failthresh, "a channel differing by more fails its pixel (0.02)");
  compare_sub->add_option("--failpercent", ca.thresholds.failpercent, "fail when more than this % of pixels fail (1)");
  compare_sub->add_option("--hardfail", ca.thresholds.hardfail, "fail when any channel differs by more (off)");
  compare_sub->add_option("--normals-a", ca.normals_a, "where a keeps normals: auto (N.X.. if present, else RGB), aov, rgb, none");
  compare_sub->add_option("--normals-b", ca.normals_b, "the same for b");
  compare_sub->add_flag("--json", ca.json, "machine-readable output");

  std::vector<double> study_voxels;
  auto* study_cmd = app.add_subcommand("voxel-study", "render the scene in Blender at several voxel sizes and report "
                                                      "how its difference from asperity's render falls");
  study_cmd->add_option("scene", scene_path, "scene file (.toml)")->required();
  study_cmd->add_option("--voxels", study_voxels, "voxel sizes (default: the bounds' longest side / 64, 128, 256)");
  study_cmd->add_option("--size", size, "image size: W H (default 128 128)")->expected(2);

  HarnessArgs ha;
  auto* harness_sub = app.add_subcommand(
      "harness", "render every scene with asperity, POV-Ray and Blender in the shaded, normal and depth modes, compare "
                 "them, check each scene's [expect.*] lines and write report/index.html and report/summary.json");
  harness_sub->add_option("scenes", ha.scenes, "scene files or folders of them (*.toml, searched recursively)")->required();
  harness_sub->add_option("-o,--output", ha.output, "report folder (default: report)");
  harness_sub->add_option("--size", ha.size, "pixels on the longer side of each image; a scene keeps the aspect ratio "
                                             "of its [render] size (default 96)")->check(CLI::Range(8, 4096));
  harness_sub->add_option("--renderers", ha.renderers, "asperity, povray, blender (default: all three)");
  harness_sub->add_option("--modes", ha.modes, "shaded, normal, depth (default: all three)");
  harness_sub->add_option("-j,--jobs", ha.jobs, "jobs at a time (default: the core count)")->check(CLI::Range(1, 256));
  harness_sub->add_option("--timeout", ha.timeout, "seconds a job may take before it is killed (default 600)")
      ->check(CLI::PositiveNumber);
  harness_sub->add_option("--voxel-divisions", ha.voxel_divisions,
                          "Blender: voxel size = the bounds' longest side / this (default 256)")->check(CLI::Range(8, 2048));
  harness_sub->add_option("--pov-samples", ha.pov_samples,
                          "POV-Ray: df3 samples along the longest side for fields that have no function form "
                          "(a Julia escape count; default 128)")->check(CLI::Range(8, 1024));
  harness_sub->add_flag("--rerun", ha.rerun, "run every job, even those whose inputs have not changed");
  harness_sub->add_flag("-q,--quiet", ha.quiet, "no progress lines");
  harness_sub->add_option("--fault", ha.fault)->group("");  // hidden: break an exporter on purpose (self-test)

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // The harness's jobs are asperity processes too: they get the same global options.
  if (threads > 0) ha.child_options.insert(ha.child_options.end(), {"--threads", std::to_string(threads)});
  if (app.count("--fractal-cells") > 0)
    ha.child_options.insert(ha.child_options.end(), {"--fractal-cells", std::to_string(limits.distance_cells)});
  if (app.count("--escape-steps") > 0)
    ha.child_options.insert(ha.child_options.end(), {"--escape-steps", std::to_string(limits.escape_visits)});
  std::signal(SIGINT, on_command_interrupt);  // the harness sets its own
  std::signal(SIGTERM, on_command_interrupt);
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  try {
    if (*info_cmd) return info(scene_path, as_json);
    if (*plot_cmd) return plot(scene_path, out, fields, size, rays, region);
    if (*render_sub) return render_cmd(scene_path, out, ra);
    if (*export_pov_cmd) return export_pov(scene_path, out, ea);
    if (*export_vdb_sub) return export_vdb_cmd(scene_path, out, ea);
    if (*study_cmd) return voxel_study(scene_path, study_voxels, size);
    if (*compare_sub) return compare_cmd(ca);
    if (*export_blender_sub) return export_blender_cmd(scene_path, out, ea);
    if (*harness_sub) return harness_cmd(ha);
  } catch (const SceneError& e) {
    std::cerr << e.what() << '\n';
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return 2;
  } catch (const BlenderError& e) {
    std::cerr << "asperity: blender: " << e.what() << '\n';
    return 1;
  } catch (const PovError& e) {
    std::cerr << "asperity: povray: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "asperity: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
