// The harness's job matrix: every scene × renderer × mode is one job, a run of the asperity
// binary itself (`render`, `export pov --render`, `export blender --render`) in its own folder
// and process group, with a time limit. A crash, a missing renderer or a time-out fails that
// job alone. A job whose inputs (scene text, settings, asperity's build, the renderer's
// version) are unchanged since its last success is reused, not run again.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "asperity/image/image.h"
#include "asperity/image/pixels.h"
#include "asperity/scene/scene.h"
#include "asperity/util/process.h"

namespace asperity::harness {

// Blender renders the field two ways: Volume to Mesh of the VDB's level set (Blender), and
// asperity's dual-contoured mesh with its exact normals (BlenderMesh).
enum class Renderer { Asperity, Povray, Blender, BlenderMesh };
inline constexpr Renderer kRenderers[] = {Renderer::Asperity, Renderer::Povray, Renderer::Blender,
                                          Renderer::BlenderMesh};
// The renderers compared with asperity, and the pairs the harness measures.
inline constexpr Renderer kOtherRenderers[] = {Renderer::Povray, Renderer::Blender,
                                               Renderer::BlenderMesh};
inline constexpr std::pair<Renderer, Renderer> kComparedPairs[] = {
    {Renderer::Asperity, Renderer::Povray},
    {Renderer::Asperity, Renderer::Blender},
    {Renderer::Asperity, Renderer::BlenderMesh},
    {Renderer::Povray, Renderer::Blender}};
const char* name_of(Renderer r);  // as on the command line: asperity, povray, blender, blender-mesh
const char* title_of(Renderer r);  // as people write it: asperity, POV-Ray, Blender, Blender mesh
Renderer parse_renderer(const std::string& name);  // throw std::invalid_argument

struct JobSettings {
  int longest_side = 96;      // pixels; each scene keeps the aspect ratio of its [render] size
  int voxel_divisions = 256;  // Blender: voxel size = the bounds' longest side / this
  int pov_samples =
      128;  // POV-Ray: df3 samples along the longest side, for fields with no function form
  // The volume mode (scenes with a [volume]): POV-Ray's media samples per ray, Blender's
  // Cycles samples per pixel.
  int media_samples = 64;
  int volume_samples = 64;
  std::string executable;  // the asperity binary the jobs run
  // Global options every asperity job gets before its subcommand (--threads,
  // --fractal-cells, --escape-steps as the harness was given them); part of the jobs' keys.
  std::vector<std::string> child_options;
  // Deliberate breakage, for the harness's self-test.
  std::string povray_fault, blender_fault, blender_mesh_fault;
};

struct Job {
  // What to run. An export job samples the field once (VDB for Blender, df3 for POV-Ray) for
  // the mode jobs that come after it.
  std::string scene_path, scene_id;  // id: names its folder and report section
  Renderer renderer = Renderer::Asperity;
  Mode mode = Mode::Normal;
  bool is_export = false;
  std::vector<std::size_t> after;  // jobs (indices in the same list) that must succeed first
  // Blender renders every surface mode in one start-up: the first mode's job runs it, and
  // the others take their images from that job's run (this index, also in `after`) and run
  // nothing themselves.
  std::optional<std::size_t> image_from;
  std::string dir;                // its folder; everything it writes stays inside
  std::vector<std::string> argv;  // never through a shell
  std::string key;                // hash of every input; equal key, equal result
  std::string method;  // e.g. "sphere tracer", "isosurface functions", "df3 128", "voxel 0.0117"
  // What happened.
  enum class Status { Pending, Done, Reused, Failed, Interrupted } status = Status::Pending;
  std::string failure;  // why, with the job's last lines
  double wall_seconds = 0, cpu_seconds = 0;
  nlohmann::json stats;       // the job's own numbers (its --stats file)
  std::string image;          // the canonical EXR (see canonical_image); none for an export
  std::string product;        // what it must leave behind: the image, or the export's file
  std::string label() const;  // e.g. "POV-Ray normal", "Blender export"
  bool ok() const { return status == Status::Done || status == Status::Reused; }
};
const char* name_of(Job::Status s);

// Versions that key the cache: asperity's build (a hash of its loaded binaries) and each
// renderer's version line (empty when it is not installed).
struct Versions {
  std::string asperity, povray, blender;
};
Versions detect_versions();

// The jobs for one scene, in the order they should start (slowest first); `after` and
// `image_from` indices count from the first of them.
// Blender's voxel (and the mesh's cell) for the scene: its bounds' longest side over its own
// [harness] voxel_divisions, or the settings'.
double blender_voxel(const Scene& scene, const JobSettings& s);

std::vector<Job> plan_jobs(const Scene& scene, const std::string& scene_id,
                           const std::string& scene_text, const std::string& report_dir,
                           const std::vector<Renderer>& renderers, const std::vector<Mode>& modes,
                           const JobSettings& settings, const Versions& versions);

// The steps of one job that every executor shares. reuse_result: the job's folder holds a
// successful result with the same key (the job is then Reused). prepare_job_folder: before it
// runs. conclude_job: from what its process did, its status, failure text (with the job's own
// error line and last lines), statistics and canonical image; job.json is written last, on
// success. fail_after_predecessors: when a job it comes after did not succeed, it fails (or is
// interrupted) without running; returns whether it did.
bool reuse_result(Job& job);
void prepare_job_folder(const Job& job);
void conclude_job(Job& job, const Scene& scene, const ProcessResult& process,
                  const std::string& timeout_text);
bool fail_after_predecessors(Job& job, const std::vector<Job>& jobs);
// A job with image_from, once that job has succeeded: its statistics and its mode's image
// from that run (Done), or Failed when they cannot be read.
void conclude_from_shared_run(Job& job, const Scene& scene, const std::vector<Job>& jobs);

// Runs the jobs, `parallel` at a time, each once those it comes after have succeeded (when one
// of them failed, it fails too); `on_finish` is called (serialised) as each ends.
// Reuses a job whose folder holds a successful result with the same key, unless `rerun`.
// Stops starting jobs once interrupt_requested() (process.h); running ones are killed and
// marked Interrupted.
void run_jobs(std::vector<Job>& jobs, const std::vector<const Scene*>& scene_of_job, int parallel,
              bool rerun, double timeout_seconds,
              const std::function<void(const Job&, int done, int total)>& on_finish);

// A job's output in one form for every renderer: R G B A (A = coverage, 0 or 1), plus N.X N.Y
// N.Z in normal mode and Z (ray distance) in depth mode; R G B show the normal as n·½ + ½ and
// the depth as it is.
Image canonical_image(const Job& job, const Scene& scene);

}  // namespace asperity::harness
