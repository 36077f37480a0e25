#include "harness/harness.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "asperity/eval/lipschitz.h"
#include "asperity/image/compare.h"
#include "asperity/util/files.h"
#include "asperity/util/process.h"

namespace asperity::harness {

namespace fs = std::filesystem;

bool SceneResult::passed() const {
  return std::all_of(expectations.begin(), expectations.end(),
                     [](const ExpectationResult& e) { return e.holds; });
}

int HarnessResult::failed_jobs() const {
  return int(std::count_if(jobs.begin(), jobs.end(), [](const Job& j) { return !j.ok(); }));
}

int HarnessResult::failed_expectations() const {
  int n = 0;
  for (const SceneResult& s : scenes)
    for (const ExpectationResult& e : s.expectations) n += !e.holds;
  return n;
}

// The volume mode's: the transmittance's mean absolute difference (alpha = 1 − T), and the
// colour's RMSE and PSNR over every pixel (peak 1), the medium having no silhouette.
std::map<std::string, double> volume_metrics(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("the two volume images differ in size");
  double alpha = 0, squared = 0;
  for (int j = 0; j < a.height; ++j)
    for (int i = 0; i < a.width; ++i) {
      const float *p = a.at(i, j), *q = b.at(i, j);
      alpha += std::abs(double(p[3]) - q[3]);
      for (int k = 0; k < 3; ++k) squared += (double(p[k]) - q[k]) * (double(p[k]) - q[k]);
    }
  const double n = double(a.width) * a.height, mse = squared / (3 * n);
  return {{"volume_alpha_mean_abs", alpha / n},
          {"volume_rmse", std::sqrt(mse)},
          {"volume_psnr", mse > 0 ? 10 * std::log10(1 / mse) : 200.0}};
}

std::map<std::string, double> mode_metrics(const Image& a, const Image& b, Mode mode) {
  if (mode == Mode::Volume) return volume_metrics(a, b);
  const bool normal = mode == Mode::Normal;
  const ImageComparison c =
      compare_images(a, b, {}, normal ? NormalSource::Aov : NormalSource::None,
                     normal ? NormalSource::Aov : NormalSource::None);
  std::map<std::string, double> m = {
      {"coverage_iou", c.coverage_iou},
      {"coverage_differ_percent", 100.0 * double(c.coverage_differ) / double(c.pixels)},
      {"covered_percent_a", 100.0 * c.covered_share_a},
      {"covered_percent_b", 100.0 * c.covered_share_b}};
  if (mode == Mode::Shaded)
    m.insert({{"rmse", c.rmse}, {"psnr", c.psnr}, {"fail_percent", c.fail_percent}});
  if (normal && c.has_normals)
    m.insert({{"normal_mean_degrees", c.normal_mean},
              {"normal_p99_degrees", c.normal_p99},
              {"normal_max_degrees", c.normal_max}});
  if (mode == Mode::Depth && c.has_depth)
    m.insert({{"depth_rel_mean", c.depth_rel_mean}, {"depth_rel_max", c.depth_rel_max}});
  return m;
}

namespace {

// Scene files from the arguments: files as given, folders searched for *.toml. The id names
// the report's section and folder: the path below the folder, '/' turned into '-'.
std::vector<std::pair<std::string, std::string>> expand_scenes(
    const std::vector<std::string>& args) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& a : args) {
    if (!fs::is_directory(a)) {
      out.push_back({a, fs::path(a).stem().string()});
      continue;
    }
    std::vector<std::string> found;
    for (const auto& e : fs::recursive_directory_iterator(a))
      if (e.is_regular_file() && e.path().extension() == ".toml")
        found.push_back(e.path().string());
    std::sort(found.begin(), found.end());
    for (const std::string& f : found) {
      std::string id = fs::relative(f, a).replace_extension().string();
      std::replace(id.begin(), id.end(), '/', '-');
      out.push_back({f, id});
    }
  }
  return out;
}

// Which mode's comparison gives the coverage metrics (the flat modes have exact alpha).
int coverage_rank(Mode m) { return m == Mode::Normal ? 0 : m == Mode::Depth ? 1 : 2; }
bool measures_coverage(Mode m) { return m != Mode::Volume; }

double heat_full_scale(Mode m) {
  switch (m) {
    case Mode::Shaded: return 0.1;  // |ΔRGB| of 0.1: a clearly visible shading difference
    case Mode::Normal: return 5;    // degrees
    case Mode::Depth: return 0.01;  // 1 % of the ray length
    case Mode::Volume: return 0.1;  // as shaded
    case Mode::Evals:
    case Mode::Status: break;  // not compared
  }
  return 1;
}

void compare_scene(SceneResult& s, const std::vector<Job>& jobs, const std::string& report_dir) {
  auto find = [&](Renderer r, Mode m) -> const Job* {
    for (std::size_t i : s.jobs)
      if (jobs[i].renderer == r && jobs[i].mode == m && !jobs[i].is_export && jobs[i].ok())
        return &jobs[i];
    return nullptr;
  };
  // asperity's own coverage, from the mode with exact alpha: an image that covers nothing would
  // pass every comparison with another empty one.
  for (Mode m : {Mode::Normal, Mode::Depth, Mode::Shaded, Mode::Volume})
    if (const Job* j = find(Renderer::Asperity, m)) {
      const Image image = read_image(j->image);
      // A medium covers a pixel where it takes any light away (1 % or more).
      s.asperity_covered_percent =
          100.0 * (m == Mode::Volume ? covered_share(image, 0.01f) : covered_share(image));
      break;
    }
  for (auto [ra, rb] : kComparedPairs) {
    PairResult p;
    p.a = ra, p.b = rb;
    int coverage_from = 99;
    for (Mode m : kHarnessModes) {
      const Job *ja = find(ra, m), *jb = find(rb, m);
      if (!ja || !jb) continue;
      const Image ia = read_image(ja->image), ib = read_image(jb->image);
      std::map<std::string, double> metrics = mode_metrics(ia, ib, m);
      // Every surface mode measures coverage: the pair keeps the figures of the best-ranked.
      const bool better_coverage = measures_coverage(m) && coverage_rank(m) < coverage_from;
      for (const char* name :
           {"coverage_iou", "coverage_differ_percent", "covered_percent_a", "covered_percent_b"}) {
        if (better_coverage) p.metrics[name] = metrics[name];
        metrics.erase(name);
      }
      if (better_coverage) coverage_from = coverage_rank(m);
      p.metrics.insert(metrics.begin(), metrics.end());
      const std::string rel = "scenes/" + s.stem + "/diff-" + name_of(ra) + "-" + name_of(rb) +
                              "-" + mode_name(m) + ".png";
      write_image(difference_image(ia, ib, m, heat_full_scale(m)),
                  (fs::path(report_dir) / rel).string());
      p.heatmaps[mode_name(m)] = rel;
    }
    if (!p.heatmaps.empty()) s.pairs.push_back(std::move(p));
  }
}

// The mode a metric comes from (coverage: any of them).
std::optional<Mode> mode_of_metric(const std::string& metric) {
  if (metric.rfind("normal_", 0) == 0) return Mode::Normal;
  if (metric.rfind("depth_", 0) == 0) return Mode::Depth;
  if (metric == "rmse" || metric == "psnr" || metric == "fail_percent") return Mode::Shaded;
  if (metric.rfind("volume_", 0) == 0) return Mode::Volume;
  return std::nullopt;
}

bool asked(const HarnessOptions& o, Renderer r) {
  return std::find(o.renderers.begin(), o.renderers.end(), r) != o.renderers.end();
}

void check_expectations(SceneResult& s, const Scene& scene, const HarnessOptions& o) {
  for (const Expectation& e : scene.expectations) {
    ExpectationResult r;
    r.expectation = e;
    const std::optional<Mode> mode = mode_of_metric(e.metric);
    if (!asked(o, Renderer::Asperity) || !asked(o, parse_renderer(e.renderer)) ||
        (mode && std::find(o.modes.begin(), o.modes.end(), *mode) == o.modes.end())) {
      r.skipped = r.holds = true;
      s.expectations.push_back(r);
      continue;
    }
    for (const PairResult& p : s.pairs)
      if (p.a == Renderer::Asperity && e.renderer == name_of(p.b))
        if (auto it = p.metrics.find(e.metric); it != p.metrics.end())
          r.measured = true, r.value = it->second;
    r.holds = r.measured && e.holds(r.value);
    s.expectations.push_back(r);
  }
  // Every scene, whatever it expects: asperity's image shows something.
  if (asked(o, Renderer::Asperity)) {
    ExpectationResult r;
    r.expectation = {"asperity", "covered_percent", ">", 0,
                     s.path + " (every scene: asperity's image must cover some pixels)"};
    r.measured = s.asperity_covered_percent.has_value();
    r.value = s.asperity_covered_percent.value_or(0);
    r.holds = r.measured && r.expectation.holds(r.value);
    s.expectations.push_back(r);
  }
}

}  // namespace

HarnessResult run_harness(const HarnessOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  HarnessResult result;
  // Every scene is loaded first: a bad file stops the run before anything is rendered. A
  // scene with a sweep becomes one instance per point.
  struct Instance {
    Scene scene;
    std::string id, sweep;
    ParamValues point;
  };
  std::vector<Instance> instances;
  auto add = [&](Scene scene, std::string id, std::string sweep, ParamValues point) {
    for (const Instance& i : instances)
      if (i.id == id)
        throw std::invalid_argument("two scenes would share the report section '" + id +
                                    "': " + scene.path);
    instances.push_back({std::move(scene), std::move(id), std::move(sweep), std::move(point)});
  };
  for (const auto& [path, id] : expand_scenes(o.scenes)) {
    Scene scene = load_scene(path, o.params);
    if (!scene.sweep || !o.sweeps) {
      add(std::move(scene), id, "", {});
      continue;
    }
    SweepResult sweep;
    sweep.id = id, sweep.path = path, sweep.title = scene.title;
    sweep.names = scene.sweep->names;
    sweep.animation = scene.sweep->animation();
    for (const ParamValues& point : scene.sweep->points()) {
      ParamValues values = o.params;
      values.insert(point.begin(), point.end());
      add(load_scene(path, values), id + "/" + sweep_point_label(sweep.names, point), id, point);
    }
    result.sweeps.push_back(std::move(sweep));
  }
  if (instances.empty()) throw std::invalid_argument("no scene files (*.toml) found");
  result.versions = detect_versions();
  std::vector<const Scene*> scene_of_job;
  for (const Instance& instance : instances) {
    const Scene& scene = instance.scene;
    SceneResult s;
    s.path = scene.path, s.stem = instance.id, s.title = scene.title;
    s.sweep = instance.sweep, s.point = instance.point;
    if (!scene.surface) continue;  // nothing to render
    // A point's values reach its jobs as --set options, which are part of their keys.
    JobSettings settings = o.job;
    for (const auto& [name, value] : instance.point)
      settings.child_options.insert(settings.child_options.end(),
                                    {"--set", name + "=" + exact_number_text(value)});
    // A voxel that aliases the detail: the Blender columns would measure that more than the
    // renderer.
    if (asked(o, Renderer::Blender) || asked(o, Renderer::BlenderMesh)) {
      const double voxel = blender_voxel(scene, settings),
                   step = resolving_step(*scene.surface, scene.bounds);
      if (voxel > step) {
        const Vec3 size = scene.bounds.size();
        std::fprintf(stderr,
                     "harness: warning: %s: Blender's voxel %.4g cannot resolve the finest detail "
                     "(wavelength %.4g); [harness] voxel_divisions = %d or more would\n",
                     instance.id.c_str(), voxel, 2 * step,
                     int(std::ceil(std::max({size.x, size.y, size.z}) / step)));
      }
    }
    const std::size_t first = result.jobs.size();
    for (Job& j : plan_jobs(scene, instance.id, read_text(scene.path), o.output, o.renderers,
                            o.modes, settings, result.versions)) {
      for (std::size_t& a : j.after) a += first;
      if (j.image_from) *j.image_from += first;
      s.jobs.push_back(result.jobs.size());
      result.jobs.push_back(std::move(j));
      scene_of_job.push_back(&scene);
    }
    for (SweepResult& sweep : result.sweeps)
      if (sweep.id == s.sweep) sweep.points.push_back(result.scenes.size());
    result.scenes.push_back(std::move(s));
  }
  const int parallel =
      o.parallel > 0 ? o.parallel : int(std::max(1u, std::thread::hardware_concurrency()));
  if (o.progress)
    std::fprintf(stderr, "harness: %zu scenes, %zu jobs, %s, %d px on the longer side -> %s\n",
                 result.scenes.size(), result.jobs.size(),
                 o.executor == Executor::Slurm ? "as Slurm tasks"
                                               : (std::to_string(parallel) + " at a time").c_str(),
                 o.job.longest_side, o.output.c_str());
  const auto on_finish = [&](const Job& j, int done, int total) {
    if (!o.progress) return;
    std::fprintf(stderr, "[%3d/%d] %-20s %-28s %-11s %7.2f s%s%s\n", done, total, j.label().c_str(),
                 j.scene_id.c_str(), name_of(j.status), j.wall_seconds, j.ok() ? "" : "  ",
                 j.ok() ? "" : j.failure.c_str());
  };
  if (o.executor == Executor::Slurm) {
    SlurmOptions slurm = o.slurm;
    if (o.parallel > 0) slurm.max_parallel = o.parallel;
    run_jobs_on_slurm(result.jobs, scene_of_job, o.rerun, o.timeout_seconds, slurm, o.output,
                      on_finish);
  } else {
    run_jobs(result.jobs, scene_of_job, parallel, o.rerun, o.timeout_seconds, on_finish);
  }
  result.interrupted = interrupt_requested();
  for (std::size_t k = 0; k < result.scenes.size(); ++k) {
    SceneResult& s = result.scenes[k];
    compare_scene(s, result.jobs, o.output);
    const Scene* scene = nullptr;
    for (const Instance& i : instances)
      if (i.id == s.stem) scene = &i.scene;
    check_expectations(s, *scene, o);
  }
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace asperity::harness
