#include "harness/jobs.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <toml++/toml.h>

#include "asperity/povray/pov_writer.h"
#include "asperity/util/files.h"
#include "asperity/util/process.h"

namespace asperity::harness {

namespace fs = std::filesystem;

const char* name_of(Renderer r) {
  switch (r) {
    case Renderer::Asperity: return "asperity";
    case Renderer::Povray: return "povray";
    case Renderer::Blender: return "blender";
    case Renderer::BlenderMesh: return "blender-mesh";
  }
  return "?";
}

const char* title_of(Renderer r) {
  switch (r) {
    case Renderer::Asperity: return "asperity";
    case Renderer::Povray: return "POV-Ray";
    case Renderer::Blender: return "Blender";
    case Renderer::BlenderMesh: return "Blender mesh";
  }
  return "?";
}

const char* name_of(Job::Status s) {
  switch (s) {
    case Job::Status::Pending: return "pending";
    case Job::Status::Done: return "done";
    case Job::Status::Reused: return "reused";
    case Job::Status::Failed: return "failed";
    case Job::Status::Interrupted: return "interrupted";
  }
  return "?";
}

Renderer parse_renderer(const std::string& n) {
  for (Renderer r : kRenderers)
    if (n == name_of(r)) return r;
  throw std::invalid_argument("renderer must be asperity, povray, blender or blender-mesh, not '" +
                              n + "'");
}

namespace {

// FNV-1a, 64 bits: a cache key, not a defence against anyone.
struct Hash {
  std::uint64_t h = 1469598103934665603ull;
  Hash& add(const std::string& s) {
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xff) * 1099511628211ull;  // a separator, so ("ab","c") differs from ("a","bc")
    return *this;
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

std::string version_line(const std::string& executable, const std::string& prefix) {
  const ProcessResult p =
      run_process({executable, "--version"}, fs::temp_directory_path().string(), 60);
  if (p.exit_status != 0) return "";
  std::istringstream in(p.output);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) return line;
  return "";
}

// A field with no POV-Ray function form (a Julia escape count) goes through a df3 file.
bool pov_needs_samples(const Scene& scene) {
  try {
    export_pov_scene(scene, scene.render.field, PovExportOptions{});
    return false;
  } catch (const std::invalid_argument&) {
    return true;
  }
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// What of a scene file can change an image: everything but its expectations and comments
// (editing a threshold must not re-render the scene).
std::string render_inputs(const std::string& scene_text) {
  try {
    toml::table t = toml::parse(scene_text);
    t.erase("expect");
    std::ostringstream os;
    os << t;
    return os.str();
  } catch (const toml::parse_error&) {
    return scene_text;  // not reached: the scene was loaded before
  }
}

}  // namespace

Versions detect_versions() {
  Versions v;
  // asperity's build: every loaded file of the project (the binary and libasperity), so
  // any rebuild invalidates the cache.
  Hash h;
  std::ifstream maps("/proc/self/maps");
  std::vector<std::string> files;
  for (std::string line; std::getline(maps, line);) {
    const std::size_t slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    if (fs::path(path).filename().string().find("asperity") != std::string::npos)
      files.push_back(path);
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  std::error_code ec;
  for (const std::string& f : files)
    if (fs::is_regular_file(f, ec))
      h.add(f).add(read_text(f));  // a rebuilt library's old mapping is gone
  v.asperity = "asperity " ASPERITY_VERSION " build " + h.hex();
  v.povray = version_line("povray", "POV-Ray");
  v.blender = version_line("blender", "Blender");
  return v;
}

double blender_voxel(const Scene& scene, const JobSettings& s) {
  const Vec3 size = scene.bounds.size();
  return std::max({size.x, size.y, size.z}) /
         (scene.harness.voxel_divisions ? scene.harness.voxel_divisions : s.voxel_divisions);
}

std::vector<Job> plan_jobs(const Scene& scene, const std::string& scene_id,
                           const std::string& scene_text, const std::string& report_dir,
                           const std::vector<Renderer>& renderers, const std::vector<Mode>& modes,
                           const JobSettings& s, const Versions& versions) {
  std::vector<Job> jobs;
  const double aspect = double(scene.render.width) / scene.render.height;
  const int width =
      aspect >= 1 ? s.longest_side : std::max(1, int(std::lround(s.longest_side * aspect)));
  const int height =
      aspect >= 1 ? std::max(1, int(std::lround(s.longest_side / aspect))) : s.longest_side;
  const std::string size_w = std::to_string(width), size_h = std::to_string(height);
  const double voxel = blender_voxel(scene, s);
  const int pov_samples = scene.harness.pov_samples ? scene.harness.pov_samples : s.pov_samples;
  const int media_samples =
      scene.harness.media_samples ? scene.harness.media_samples : s.media_samples;
  const std::string file_stem = safe_file_stem(scene.path);  // the exporters' file names
  const bool sampled =
      std::find(renderers.begin(), renderers.end(), Renderer::Povray) != renderers.end() &&
      pov_needs_samples(scene);
  const std::string scene_file = fs::absolute(scene.path).string();
  auto base_key = [&](Renderer r) {
    Hash key;
    key.add(render_inputs(scene_text))
        .add(name_of(r))
        .add(size_w)
        .add(size_h)
        .add(versions.asperity);
    for (const std::string& option : s.child_options) key.add(option);
    if (r == Renderer::Povray)
      key.add(versions.povray).add(std::to_string(sampled ? pov_samples : 0)).add(s.povray_fault);
    if (r == Renderer::Blender)
      key.add(versions.blender).add(number_text(voxel)).add(s.blender_fault);
    if (r == Renderer::BlenderMesh)
      key.add(versions.blender).add(number_text(voxel)).add(s.blender_mesh_fault);
    return key;
  };
  auto job_dir = [&](const std::string& name) {
    return (fs::path(report_dir) / "scenes" / scene_id / name).string();
  };
  // The modes each renderer runs: the volume mode for scenes that have a medium (asperity's
  // mesh has none), and only those the scene chose, if it did.
  auto modes_of = [&](Renderer r) {
    std::vector<Mode> out;
    const auto& only = scene.harness.modes;
    for (Mode m : modes)
      if (!(m == Mode::Volume && (!scene.volume.given || r == Renderer::BlenderMesh)) &&
          (only.empty() || std::find(only.begin(), only.end(), m) != only.end()))
        out.push_back(m);
    return out;
  };
  // POV-Ray is the slowest, Blender next: start them first so the matrix ends sooner.
  for (Renderer r :
       {Renderer::Povray, Renderer::Blender, Renderer::BlenderMesh, Renderer::Asperity}) {
    if (std::find(renderers.begin(), renderers.end(), r) == renderers.end()) continue;
    if (modes_of(r).empty()) continue;  // nor its export
    // Sampling a field costs the same for every mode: one export job, shared.
    std::string shared;
    std::vector<std::size_t> after;
    const std::vector<Mode> own = modes_of(r);
    const bool surface_modes =
        std::any_of(own.begin(), own.end(), [](Mode m) { return m != Mode::Volume; });
    // (POV-Ray's volume mode writes the density as functions: no df3)
    if (r == Renderer::Blender || r == Renderer::BlenderMesh ||
        (r == Renderer::Povray && sampled && surface_modes)) {
      Job e;
      e.scene_path = scene.path, e.scene_id = scene_id, e.renderer = r, e.is_export = true;
      e.dir = job_dir(std::string(name_of(r)) + "-export");
      const std::string dir = fs::absolute(e.dir).string(),
                        stats = (fs::path(dir) / "stats.json").string();
      if (r == Renderer::Blender) {
        e.argv = {s.executable, "export",           "vdb",     scene_file, "-o", dir,
                  "--voxel",    number_text(voxel), "--stats", stats};
        // (density-x2 breaks the volume render's scale, not the samples)
        if (!s.blender_fault.empty() && s.blender_fault != "density-x2")
          e.argv.insert(e.argv.end(), {"--fault", s.blender_fault});
        e.method = "VDB, voxel " + number_text(voxel);
        shared = (fs::path(dir) / (file_stem + ".vdb")).string();
      } else if (r == Renderer::BlenderMesh) {
        shared = (fs::path(dir) / (file_stem + ".ply")).string();
        e.argv = {s.executable, "export",           "mesh", scene_file, "-o", shared,
                  "--cell",     number_text(voxel), "-q",   "--stats",  stats};
        if (!s.blender_mesh_fault.empty())
          e.argv.insert(e.argv.end(), {"--fault", s.blender_mesh_fault});
        e.method = "dual contouring, cell " + number_text(voxel);
      } else {
        e.argv = {s.executable, "export", "pov",       scene_file,
                  "-o",         dir,      "--sampled", std::to_string(pov_samples),
                  "--stats",    stats};
        e.method = "df3, " + std::to_string(pov_samples) + " samples";
        shared = (fs::path(dir) / (file_stem + ".df3")).string();
      }
      e.product = shared;
      e.key = base_key(r).add("export").hex();
      after = {jobs.size()};
      jobs.push_back(std::move(e));
    }
    // Blender's surface modes: one run renders them all (its first job's).
    std::vector<std::string> blender_modes;
    for (Mode m : own)
      if (m != Mode::Volume) blender_modes.push_back(mode_name(m));
    std::optional<std::size_t> blender_run;
    for (Mode m : own) {
      const bool volume = m == Mode::Volume;
      Job j;
      j.scene_path = scene.path;
      j.scene_id = scene_id;
      j.renderer = r;
      j.mode = m;
      j.after = after;
      j.dir = job_dir(std::string(name_of(r)) + "-" + mode_name(m));
      const std::string dir = fs::absolute(j.dir).string(),
                        stats = (fs::path(dir) / "stats.json").string();
      switch (r) {
        case Renderer::Asperity:
          j.argv = {
              s.executable, "render", scene_file, "-o", (fs::path(dir) / "render.exr").string(),
              "--size",     size_w,   size_h,     "-q", "--stats",
              stats};
          if (volume) {
            j.argv.push_back("--volume");
            j.method = "volume march, step " + number_text(volume_step(scene));
          } else {
            // One sample per pixel at its centre, like the other two, so coverage is 0 or 1.
            j.argv.insert(j.argv.end(), {"--aov", mode_name(m), "--spp", "1"});
            // The tracer the render takes (a field without a global bound is marched).
            const TracerKind kind = scene.surface
                                        ? render_options(scene, *scene.surface).tracer.kind
                                        : scene.render.tracer;
            j.method = std::string(tracer_name(kind)) + " tracer";
          }
          break;
        case Renderer::Povray:
          // One POV-Ray thread: only then is its image the same on every run (its ray cache
          // carries between blocks in the order its threads take them). Jobs run side by
          // side, so the machine's cores stay busy.
          j.argv = {s.executable,    "export",     "pov",     scene_file, "-o",   dir,
                    "--mode",        mode_name(m), "--size",  size_w,     size_h, "--render",
                    "--pov-threads", "1",          "--stats", stats};
          if (volume) {  // the density as functions or the scene's df3, whatever the surface needs
            j.argv.insert(j.argv.end(), {"--media-samples", std::to_string(media_samples)});
            j.method = "media, " + std::to_string(media_samples) + " samples";
            if (const int n = scene.harness.media_sampled) {
              j.argv.insert(j.argv.end(), {"--sampled", std::to_string(n)});
              j.method += ", density from a df3 of " + std::to_string(n) + " samples";
            } else {
              j.method += ", density as functions";
            }
          } else if (sampled) {
            j.argv.insert(j.argv.end(),
                          {"--sampled", std::to_string(pov_samples), "--df3", shared});
            j.method = "df3, " + std::to_string(pov_samples) + " samples";
          } else {
            j.method = "isosurface functions";
          }
          // The faults: the mirrored camera in every mode, a density fault in the volume's.
          if (!s.povray_fault.empty() && (volume || s.povray_fault.rfind("density", 0) != 0))
            j.argv.insert(j.argv.end(), {"--fault", s.povray_fault});
          break;
        case Renderer::Blender:
          j.argv = {s.executable, "export",   "blender",          scene_file,
                    "-o",         dir,        "--size",           size_w,
                    size_h,       "--voxel",  number_text(voxel), "--vdb",
                    shared,       "--render", "--stats",          stats};
          if (volume) {
            j.argv.insert(j.argv.end(), {"--blender-mode", "volume", "--samples",
                                         std::to_string(s.volume_samples)});
            if (s.blender_fault == "density-x2")
              j.argv.insert(j.argv.end(), {"--fault", s.blender_fault});
            j.method = "Principled Volume of the VDB's density, voxel " + number_text(voxel) +
                       ", " + std::to_string(s.volume_samples) + " samples";
          } else {
            j.argv.push_back("--mode");
            j.argv.insert(j.argv.end(), blender_modes.begin(), blender_modes.end());
            j.method = "mesh of the VDB, voxel " + number_text(voxel);
          }
          break;
        case Renderer::BlenderMesh:
          j.argv = {s.executable, "export", "blender", scene_file, "-o",
                    dir,          "--size", size_w,    size_h,     "--blender-mode",
                    "mesh",       "--mesh", shared,    "--render", "--stats",
                    stats,        "--mode"};
          j.argv.insert(j.argv.end(), blender_modes.begin(), blender_modes.end());
          j.method = "asperity's mesh, cell " + number_text(voxel);
          break;
      }
      const bool blender = r == Renderer::Blender || r == Renderer::BlenderMesh;
      if (blender && !volume && blender_modes.size() > 1) {
        if (blender_run) {  // the first surface mode's job renders this one too
          j.argv.clear();
          j.image_from = *blender_run;
          j.after.push_back(*blender_run);
          j.method += " (rendered by the " + std::string(title_of(r)) + " " +
                      jobs[*blender_run].label().substr(std::strlen(title_of(r)) + 1) + " job)";
        } else {
          blender_run = jobs.size();
          j.method += " (one Blender run for";
          for (const std::string& bm : blender_modes) j.method += " " + bm;
          j.method += ")";
        }
      }
      j.image = j.product = (fs::path(dir) / "image.exr").string();
      Hash key = base_key(r).add(mode_name(m));
      if (blender_run && *blender_run == jobs.size())  // the run: which modes it renders
        for (const std::string& bm : blender_modes) key.add(bm);
      if (volume) key.add(std::to_string(media_samples)).add(std::to_string(s.volume_samples));
      j.key = key.hex();
      jobs.push_back(std::move(j));
    }
  }
  for (Job& j : jobs)
    if (!j.argv.empty())
      j.argv.insert(j.argv.begin() + 1, s.child_options.begin(), s.child_options.end());
  return jobs;
}

std::string Job::label() const {
  return std::string(title_of(renderer)) + " " + (is_export ? "export" : mode_name(mode));
}

namespace {

// The job's record in its folder: written last, so its presence means the job finished.
nlohmann::json job_record(const Job& j) {
  return {{"key", j.key},
          {"status", name_of(j.status)},
          {"wall_seconds", j.wall_seconds},
          {"cpu_seconds", j.cpu_seconds},
          {"stats", j.stats},
          {"product", j.product},
          {"method", j.method}};
}

}  // namespace

bool reuse_result(Job& j) {
  const fs::path record = fs::path(j.dir) / "job.json";
  std::error_code ec;
  if (!fs::exists(record, ec) || !fs::exists(j.product, ec)) return false;
  try {
    const nlohmann::json r = nlohmann::json::parse(read_text(record.string()));
    if (r.at("key") != j.key || r.at("status") != "done" || r.at("product") != j.product)
      return false;
    j.wall_seconds = r.at("wall_seconds");
    j.cpu_seconds = r.at("cpu_seconds");
    j.stats = r.at("stats");
    j.status = Job::Status::Reused;
    return true;
  } catch (const std::exception&) {
    return false;  // unreadable: run it again
  }
}

void prepare_job_folder(const Job& j) {
  fs::create_directories(j.dir);
  fs::remove(fs::path(j.dir) / "stats.json");
}

void conclude_job(Job& j, const Scene& scene, const ProcessResult& p,
                  const std::string& timeout_text) {
  j.wall_seconds = p.wall_seconds;
  j.cpu_seconds = p.cpu_seconds;
  write_file_atomically((fs::path(j.dir) / "log.txt").string(), p.output);
  if (p.interrupted) {
    // The previous result for the same inputs is still intact (outputs are only ever
    // replaced whole): the report keeps it rather than a hole.
    if (!reuse_result(j)) j.status = Job::Status::Interrupted, j.failure = "interrupted";
    return;
  }
  if (p.timed_out || p.not_found || p.exit_status != 0) {
    j.status = Job::Status::Failed;
    j.failure = p.timed_out   ? "timed out after " + timeout_text
                : p.not_found ? "could not start " + j.argv[0]
                : p.signal    ? "killed by signal " + std::to_string(p.signal)
                              : "exit status " + std::to_string(p.exit_status);
    // asperity's own error line says what went wrong; the renderer's last lines follow it.
    std::istringstream lines(p.output);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("asperity: ", 0) == 0 || line.find(": error: ") != std::string::npos) {
        j.failure += ": " + line;
        break;
      }
    j.failure += last_lines(p.output, 4);
    return;
  }
  try {
    j.stats = nlohmann::json::parse(read_text((fs::path(j.dir) / "stats.json").string()));
    if (!j.is_export) write_image(canonical_image(j, scene), j.image);
    if (!fs::exists(j.product)) throw std::runtime_error(j.product + " was not written");
    j.status = Job::Status::Done;
    write_file_atomically((fs::path(j.dir) / "job.json").string(), job_record(j).dump(2) + "\n");
  } catch (const std::exception& e) {
    j.status = Job::Status::Failed;
    j.failure = std::string("its output could not be read: ") + e.what();
  }
}

void conclude_from_shared_run(Job& j, const Scene& scene, const std::vector<Job>& jobs) {
  const Job& run = jobs.at(*j.image_from);
  fs::create_directories(j.dir);
  j.wall_seconds = j.cpu_seconds = 0;  // counted in the run's job
  try {
    j.stats = run.stats;
    write_image(canonical_image(j, scene), j.image);
    j.status = Job::Status::Done;
    write_file_atomically((fs::path(j.dir) / "job.json").string(), job_record(j).dump(2) + "\n");
  } catch (const std::exception& e) {
    j.status = Job::Status::Failed;
    j.failure = "its image from the " + run.label() + " job could not be read: " + e.what();
  }
}

bool fail_after_predecessors(Job& j, const std::vector<Job>& jobs) {
  const auto failed_before =
      std::find_if(j.after.begin(), j.after.end(), [&](std::size_t k) { return !jobs[k].ok(); });
  if (failed_before == j.after.end()) return false;
  j.status = jobs[*failed_before].status == Job::Status::Interrupted ? Job::Status::Interrupted
                                                                     : Job::Status::Failed;
  j.failure = "not run: " + jobs[*failed_before].label() + " did not succeed";
  return true;
}

void run_jobs(std::vector<Job>& jobs, const std::vector<const Scene*>& scene_of_job, int parallel,
              bool rerun, double timeout_seconds,
              const std::function<void(const Job&, int, int)>& on_finish) {
  std::mutex m;
  std::condition_variable changed;
  std::vector<bool> taken(jobs.size(), false), completed(jobs.size(), false);  // under m
  int done = 0;
  const int total = int(jobs.size());
  // The first job not yet taken whose predecessors have all finished; jobs.size() when every
  // job is taken; std::nullopt when the rest wait for running ones.
  auto next_ready = [&]() -> std::optional<std::size_t> {
    bool any_left = false;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (taken[i]) continue;
      any_left = true;
      if (std::all_of(jobs[i].after.begin(), jobs[i].after.end(),
                      [&](std::size_t k) { return bool(completed[k]); }))
        return i;
    }
    return any_left ? std::nullopt : std::optional<std::size_t>(jobs.size());
  };
  auto worker = [&] {
    for (;;) {
      std::size_t i;
      {
        std::unique_lock lock(m);
        std::optional<std::size_t> ready;
        changed.wait(lock, [&] { return (ready = next_ready()).has_value(); });
        if (*ready == jobs.size()) return;
        i = *ready;
        taken[i] = true;
      }
      Job& j = jobs[i];
      if (fail_after_predecessors(j, jobs)) {
      } else if (interrupt_requested()) {
        if (!reuse_result(j))
          j.status = Job::Status::Interrupted, j.failure = "not started: interrupted";
      } else if (j.image_from) {
        if (rerun || !reuse_result(j)) conclude_from_shared_run(j, *scene_of_job[i], jobs);
      } else if (rerun || !reuse_result(j)) {
        prepare_job_folder(j);
        conclude_job(j, *scene_of_job[i], run_process(j.argv, j.dir, timeout_seconds),
                     number_text(timeout_seconds) + " s");
      }
      std::lock_guard lock(m);
      completed[i] = true;
      on_finish(j, ++done, total);
      changed.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::max(1, parallel); ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
}

Image canonical_image(const Job& j, const Scene& scene) {
  const bool normal = j.mode == Mode::Normal, depth = j.mode == Mode::Depth,
             volume = j.mode == Mode::Volume;
  std::vector<std::string> names = {
      "R", "G", "B", "A"};  // the channels of render_channel_names() a comparison needs
  if (normal) names.insert(names.end(), {"N.X", "N.Y", "N.Z"});
  if (depth) names.push_back("Z");
  std::string raw_path;
  switch (j.renderer) {
    case Renderer::Asperity: raw_path = (fs::path(j.dir) / "render.exr").string(); break;
    case Renderer::Povray: raw_path = j.stats.at("image").get<std::string>(); break;
    case Renderer::Blender:
    case Renderer::BlenderMesh:
      // (a volume render has the one image)
      raw_path = (j.stats.at("images").size() == 1 ? j.stats.at("images").begin().value()
                                                   : j.stats.at("images").at(mode_name(j.mode)))
                     .get<std::string>();
      break;
  }
  const Image raw = read_image(raw_path);
  auto channel = [&](const char* n) {
    for (int c = 0; c < raw.channels; ++c)
      if (raw.channel_names[c] == n) return c;
    throw std::runtime_error(raw_path + " has no channel " + n);
  };
  Image out(raw.width, raw.height, names);
  const int alpha = channel("A");
  const auto& render = render_channel_names();
  const int status =
      j.renderer == Renderer::Asperity ? channel(render[render_channel::Status].c_str()) : -1;
  const int nx =
      j.renderer == Renderer::Asperity && normal ? channel(render[render_channel::NX].c_str()) : -1;
  const int z =
      j.renderer == Renderer::Asperity && depth ? channel(render[render_channel::Z].c_str()) : -1;
  const double depth_scale = pov_depth_scale(scene);
  for (int y = 0; y < raw.height; ++y)
    for (int x = 0; x < raw.width; ++x) {
      const float* p = raw.at(x, y);
      float* q = out.at(x, y);
      if (volume) {  // the medium's light and 1 − transmittance, as each renderer gives them
        for (int c = 0; c < 3; ++c) q[c] = p[c];
        q[3] = p[alpha];
        continue;
      }
      const bool hit = status >= 0 ? p[status] == 1 : p[alpha] > 0.5f;
      q[3] = hit ? 1.f : 0.f;
      if (!hit) continue;
      if (normal) {
        Vec3 n;
        if (j.renderer == Renderer::Asperity)
          n = {p[nx], p[nx + 1], p[nx + 2]};
        else if (j.renderer == Renderer::Povray)
          n = decode_pov_normal(p[0], p[1], p[2]);
        else
          n = Vec3{2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1};
        const double l = length(n);
        if (l > 0) n = normalize(n);
        for (int c = 0; c < 3; ++c) q[4 + c] = float(n[c]), q[c] = float(0.5 * n[c] + 0.5);
      } else if (depth) {
        const double t = j.renderer == Renderer::Asperity ? p[z]
                         : j.renderer == Renderer::Povray
                             ? decode_pov_depth(p[0], p[1], depth_scale)
                             : p[0];
        q[4] = float(t);
        q[0] = q[1] = q[2] = float(t);
      } else {
        for (int c = 0; c < 3; ++c) q[c] = p[c];
      }
    }
  return out;
}

}  // namespace asperity::harness
