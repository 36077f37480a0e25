// The Slurm executor: the harness's jobs as tasks of Slurm job arrays instead of local
// processes. Each task runs one job's argv in the job's own folder, which must be on a path
// every node shares with the submitting machine (the report folder); the binary, POV-Ray and
// Blender must be installed at the same paths on the nodes (docs/slurm.md).
//
// Jobs go in waves: the jobs with no predecessor first (the exports, asperity's renders),
// then those that wait for an export, each wave one `sbatch --array`. The harness follows the
// arrays with `scontrol show job` (`sacct` once the controller has forgotten them), re-queues a
// task whose node failed (up to twice), and concludes each finished task exactly as the local
// executor concludes a process: the same statuses, failure texts, job.json and cache keys, so
// either executor reuses the other's results.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "harness/jobs.h"

namespace asperity::harness {

struct SlurmOptions {
  std::string partition;   // empty: the cluster's default
  std::string time_limit;  // per task, in sbatch's --time forms; empty: from the harness timeout
  int cpus_per_task = 1;
  int max_parallel = 0;     // at most this many tasks of an array at once (%N); 0: no limit
  double poll_seconds = 5;  // between looks at the queue
  int max_requeues = 2;     // per task, after a node failure
  std::string job_name = "asperity-harness";
};

// The manifest (report/slurm/manifest.json: every job's folder, argv, key, wave, array and task)
// and the task script (report/slurm/task.sh) are written into report_dir/slurm. Throws
// std::runtime_error when sbatch cannot be run or refuses the array.
void run_jobs_on_slurm(std::vector<Job>& jobs, const std::vector<const Scene*>& scene_of_job,
                       bool rerun, double timeout_seconds, const SlurmOptions& options,
                       const std::string& report_dir,
                       const std::function<void(const Job&, int done, int total)>& on_finish);

// A state of `scontrol show job` / `sacct`, as the executor reads it.
enum class TaskState { Waiting, Completed, Failed, Cancelled, TimedOut, NodeFailed, OutOfMemory };
TaskState parse_task_state(const std::string& slurm_state);

// The array task ids in scontrol's ArrayTaskId (e.g. "3", "0-4", "1,3-5%2").
std::vector<int> parse_task_ids(const std::string& text);

}  // namespace asperity::harness
