// asperity harness scenes/ [-o report]: every scene through asperity, POV-Ray and Blender in
// every mode, compared, checked against its expectations, reported (harness/harness.h).
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "asperity/util/files.h"
#include "asperity/util/process.h"
#include "cli/commands.h"
#include "harness/harness.h"
#include "harness/report.h"

namespace asperity::cli {

namespace {

// The harness on Ctrl-C or a TERM: running renderers are killed, nothing new starts, and it
// goes on to write the report, which says which jobs did not finish.
extern "C" void on_harness_interrupt(int) { request_interrupt(); }

struct HarnessArgs {
  std::vector<std::string> scenes;
  std::string output = "report";
  std::vector<std::string> renderers, modes;
  int size = 96, jobs = 0, voxel_divisions = 256, pov_samples = 128;
  int media_samples = 64, volume_samples = 64;
  double timeout = 600;
  bool rerun = false, quiet = false, wait = false, no_sweep = false;
  std::string fault;
  std::string executor = "local";
  harness::SlurmOptions slurm;
};

// Exit status: 0 when every job ran and every expectation holds, 1 when not, 2 for bad input.
int harness_cmd(const HarnessArgs& a, const GlobalOptions& globals) {
  harness::HarnessOptions o;
  o.scenes = a.scenes;
  o.output = a.output;
  o.job.longest_side = a.size;
  o.job.media_samples = a.media_samples;
  o.job.volume_samples = a.volume_samples;
  try {
    if (!a.renderers.empty()) {
      o.renderers.clear();
      for (const std::string& r : a.renderers) o.renderers.push_back(harness::parse_renderer(r));
    }
    if (!a.modes.empty()) {
      o.modes.clear();
      for (const std::string& m : a.modes) o.modes.push_back(parse_mode(m, kHarnessModes));
    }
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!a.fault.empty()) {
    const std::size_t colon = a.fault.find(':');
    const std::string renderer = a.fault.substr(0, colon),
                      fault = colon == std::string::npos ? "" : a.fault.substr(colon + 1);
    if (renderer == "povray")
      o.job.povray_fault = fault;
    else if (renderer == "blender")
      o.job.blender_fault = fault;
    else if (renderer == "blender-mesh")
      o.job.blender_mesh_fault = fault;
    else
      throw UsageError(
          "--fault takes povray:mirror-camera, blender:half-voxel or blender-mesh:half-voxel");
  }
  o.job.voxel_divisions = a.voxel_divisions;
  o.job.pov_samples = a.pov_samples;
  o.job.executable = std::filesystem::read_symlink("/proc/self/exe").string();
  o.job.child_options = globals.for_children;
  o.params = scene_parameters();
  o.parallel = a.jobs;
  o.executor = a.executor == "slurm" ? harness::Executor::Slurm : harness::Executor::Local;
  o.slurm = a.slurm;
  o.timeout_seconds = a.timeout;
  o.rerun = a.rerun;
  o.sweeps = !a.no_sweep;
  o.progress = !a.quiet;
  // The report folder belongs to this run until it ends: two runs would overwrite each
  // other's job images and reports.
  std::unique_ptr<FolderLock> lock;
  try {
    lock = std::make_unique<FolderLock>(o.output, a.wait, [&](long pid) {
      std::fprintf(stderr, "harness: waiting for process %ld, which is running in %s\n", pid,
                   o.output.c_str());
    });
  } catch (const FolderBusy& e) {
    throw UsageError(e.what());
  }
  std::signal(SIGINT, on_harness_interrupt);
  std::signal(SIGTERM, on_harness_interrupt);
  harness::HarnessResult r;
  try {
    r = harness::run_harness(o);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  } catch (const std::runtime_error& e) {  // sbatch missing or refusing
    std::fprintf(stderr, "asperity: error: %s\n", e.what());
    return 1;
  }
  harness::write_report(r, o);
  harness::print_summary(r, stdout);
  std::fprintf(stderr, "harness: report in %s/index.html, numbers in %s/summary.json%s\n",
               o.output.c_str(), o.output.c_str(),
               r.interrupted ? " (interrupted: some jobs did not finish)" : "");
  return r.failed_jobs() == 0 && r.failed_expectations() == 0 && !r.interrupted ? 0 : 1;
}

}  // namespace

std::vector<Command> add_harness(CLI::App& app, const GlobalOptions& globals) {
  auto a = std::make_shared<HarnessArgs>();
  CLI::App* cmd = app.add_subcommand("harness",
                                     "render every scene with asperity, POV-Ray and Blender in the "
                                     "shaded, normal and depth modes (and the volume mode for "
                                     "scenes with a [volume]), compare "
                                     "them, check each scene's [expect.*] lines and write "
                                     "report/index.html and report/summary.json");
  cmd->add_option("scenes", a->scenes,
                  "scene files or folders of them (*.toml, searched recursively)")
      ->required();
  cmd->add_option("-o,--output", a->output, "report folder (default: report)");
  cmd->add_option("--size", a->size,
                  "pixels on the longer side of each image; a scene keeps the aspect ratio "
                  "of its [render] size (default 96)")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--renderers", a->renderers,
                  "asperity, povray, blender (Volume to Mesh of the VDB), blender-mesh "
                  "(asperity's mesh in Blender) (default: all four)");
  cmd->add_option("--modes", a->modes,
                  "shaded, normal, depth, volume (default: all; volume for scenes with a "
                  "[volume])");
  cmd->add_option("-j,--jobs", a->jobs, "jobs at a time (default: the core count)")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--timeout", a->timeout,
                  "seconds a job may take before it is killed (default 600)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--voxel-divisions", a->voxel_divisions,
                  "Blender: voxel size = the bounds' longest side / this (default 256)")
      ->check(CLI::Range(8, 2048));
  cmd->add_option(
         "--pov-samples", a->pov_samples,
         "POV-Ray: df3 samples along the longest side for fields that have no function form "
         "(a Julia escape count; default 128)")
      ->check(CLI::Range(8, 1024));
  cmd->add_option("--media-samples", a->media_samples,
                  "volume mode: POV-Ray's media samples along each ray (default 64; its light "
                  "errs by about 2.5/samples on a constant slab, and costs grow as samples²)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--volume-samples", a->volume_samples,
                  "volume mode: Blender's Cycles samples per pixel (default 64)")
      ->check(CLI::Range(1, 65536));
  cmd->add_option("--executor", a->executor,
                  "local: jobs as processes on this machine (default); slurm: jobs as tasks of "
                  "Slurm job arrays (sbatch), the report folder on a path the nodes share "
                  "(docs/slurm.md)")
      ->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_option("--partition", a->slurm.partition,
                  "slurm: the partition to submit to (default: the cluster's)");
  cmd->add_option("--time", a->slurm.time_limit,
                  "slurm: each task's time limit, as sbatch --time takes it (minutes, "
                  "HH:MM:SS, D-HH:MM; default: --timeout in whole minutes)");
  cmd->add_option("--cpus-per-task", a->slurm.cpus_per_task,
                  "slurm: cores each task asks for (default 1)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--poll", a->slurm.poll_seconds,
                  "slurm: seconds between looks at the queue (default 5)")
      ->check(CLI::Range(0.1, 600.0));
  cmd->add_flag("--no-sweep", a->no_sweep,
                "run a scene that has a [sweep] once, at its [params] values, not at every "
                "point of the sweep");
  cmd->add_flag("--rerun", a->rerun, "run every job, even those whose inputs have not changed");
  cmd->add_flag("--wait", a->wait,
                "if another run holds the report folder, wait for it to end (default: exit 2)");
  cmd->add_flag("-q,--quiet", a->quiet, "no progress lines");
  cmd->add_option("--fault", a->fault)
      ->group("");  // hidden: break an exporter on purpose (self-test)
  return {{cmd, [a, &globals] { return harness_cmd(*a, globals); }}};
}

}  // namespace asperity::cli
