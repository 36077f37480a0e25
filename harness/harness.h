// The comparison harness: every scene rendered by asperity, POV-Ray (from the POV-Ray export)
// and Blender (from the VDB export) in the shaded, normal and depth modes; the images compared
// pairwise; each scene's [expect.*] lines checked; a report (report.h) written.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "asperity/scene/scene.h"
#include "harness/jobs.h"
#include "harness/slurm.h"

namespace asperity::harness {

// Where the jobs run: as processes on this machine, or as tasks of Slurm job arrays.
enum class Executor { Local, Slurm };

struct HarnessOptions {
  std::vector<std::string> scenes;  // scene files, in report order
  ParamValues params;               // set in every scene (the jobs get them in child_options)
  std::string output = "report";
  std::vector<Renderer> renderers{std::begin(kRenderers), std::end(kRenderers)};
  std::vector<Mode> modes{std::begin(kHarnessModes), std::end(kHarnessModes)};
  JobSettings job;
  Executor executor = Executor::Local;
  SlurmOptions slurm;            // for Executor::Slurm
  int parallel = 0;              // jobs at a time (on Slurm: tasks at once); 0: the core count
  double timeout_seconds = 600;  // per job
  bool rerun = false;            // run every job even when an unchanged result is on disk
  bool sweeps = true;            // false: a scene with a [sweep] runs once, at its [params]
  bool progress = true;
};

// Two renderers' images of one scene, compared in each mode both ran.
struct PairResult {
  Renderer a = Renderer::Asperity, b = Renderer::Povray;
  std::map<std::string, double> metrics;        // kComparisonMetrics names
  std::map<std::string, std::string> heatmaps;  // mode name → PNG path inside the report
};

struct ExpectationResult {
  Expectation expectation;
  bool skipped = false;   // the run was not asked for that renderer or mode: not checked
  bool measured = false;  // false (and not skipped): a job it needs failed
  double value = 0;
  bool holds = false;  // true when skipped
};

struct SceneResult {
  std::string path, stem, title;
  std::string sweep;              // the sweep it is a point of (SweepResult::id), or empty
  ParamValues point;              // that point's parameter values
  std::vector<std::size_t> jobs;  // indices into HarnessResult::jobs
  std::vector<PairResult> pairs;
  std::vector<ExpectationResult> expectations;     // the scene's, then the implicit ones
  std::optional<double> asperity_covered_percent;  // of asperity's image, when it rendered
  bool passed() const;                             // every expectation was measured and holds
};

// A scene with a [sweep]: each point is a scene instance of its own (SceneResult), its id
// the scene's and the point's label ("blend-degree-study/p=2"), its jobs given the point's
// values by --set, so each point has its own cache entries.
struct SweepResult {
  std::string id, path, title;
  std::vector<std::string> names;   // the swept parameters
  bool animation = false;           // it sweeps the time t
  std::vector<std::size_t> points;  // indices into HarnessResult::scenes, in sweep order
};

struct HarnessResult {
  Versions versions;
  std::vector<Job> jobs;
  std::vector<SceneResult> scenes;
  std::vector<SweepResult> sweeps;
  double wall_seconds = 0;
  bool interrupted = false;
  int failed_jobs() const;
  int failed_expectations() const;
};

// Throws SceneError for a bad scene file (before any job runs).
HarnessResult run_harness(const HarnessOptions& options);

// The metrics of one mode's comparison, named as in kComparisonMetrics.
std::map<std::string, double> mode_metrics(const Image& a, const Image& b, Mode mode);

}  // namespace asperity::harness
