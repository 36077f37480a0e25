#include "harness/slurm.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "asperity/util/files.h"
#include "asperity/util/process.h"

namespace asperity::harness {

namespace fs = std::filesystem;

TaskState parse_task_state(const std::string& s) {
  // (sacct may add a reason: "CANCELLED by 0")
  const std::string state = s.substr(0, s.find(' '));
  if (state == "COMPLETED") return TaskState::Completed;
  if (state == "FAILED") return TaskState::Failed;
  if (state == "CANCELLED") return TaskState::Cancelled;
  if (state == "TIMEOUT" || state == "DEADLINE") return TaskState::TimedOut;
  if (state == "NODE_FAIL" || state == "BOOT_FAIL" || state == "PREEMPTED")
    return TaskState::NodeFailed;
  if (state == "OUT_OF_MEMORY") return TaskState::OutOfMemory;
  return TaskState::Waiting;  // PENDING, RUNNING, REQUEUED, COMPLETING, CONFIGURING, SUSPENDED…
}

std::vector<int> parse_task_ids(const std::string& text) {
  std::vector<int> ids;
  const std::string list = text.substr(0, text.find('%'));  // "%2": the throttle
  std::istringstream in(list);
  for (std::string part; std::getline(in, part, ',');) {
    if (part.empty()) continue;
    const std::size_t dash = part.find('-');
    try {
      const int lo = std::stoi(part.substr(0, dash));
      const int hi = dash == std::string::npos ? lo : std::stoi(part.substr(dash + 1));
      for (int i = lo; i <= hi; ++i) ids.push_back(i);
    } catch (const std::exception&) {
      return {};  // not a task list (an array's summary line has none)
    }
  }
  return ids;
}

namespace {

// One task of an array: a job's argv run in its folder, taken from the NUL-separated list of
// folders given as $1. task.json, written last, records how the job's process ended.
const char* kTaskScript = R"SH(#!/usr/bin/env bash
# One task of an asperity harness job array (written by `asperity harness --executor slurm`).
# $1: the array's job folders, NUL-separated; this task's is entry SLURM_ARRAY_TASK_ID.
# The job's argv is in its folder's argv file (NUL-separated), its output goes to log.txt and
# task.json records how it ended.
set -u
mapfile -d '' dirs < "$1"
dir=${dirs[$SLURM_ARRAY_TASK_ID]}
cd "$dir" || { echo "asperity task: cannot enter $dir" >&2; exit 111; }
rm -f task.json
mapfile -d '' argv < argv
start=$(date +%s.%N)
"${argv[@]}" > log.txt 2>&1 < /dev/null
status=$?
end=$(date +%s.%N)
times > times.txt
printf '{"exit_status": %d, "start": %s, "end": %s, "host": "%s"}\n' \
  "$status" "$start" "$end" "$(hostname)" > task.json.partial && mv task.json.partial task.json
exit "$status"
)SH";

struct Task {
  std::size_t job;
  std::string array;       // Slurm's id of its array
  int index = 0;           // its task id in the array
  int requeues = 0;        // by the harness, after a node failure Slurm left as it was
  int slurm_restarts = 0;  // as Slurm counts them (its own re-queues included)
  bool finished = false;
};

// "Key=value" out of one line of `scontrol show job -o` (values of the keys read here have no
// spaces; a WorkDir may, and is not read).
std::string field_of(const std::string& line, const std::string& key) {
  std::size_t at = 0;
  while ((at = line.find(key + "=", at)) != std::string::npos) {
    if (at == 0 || line[at - 1] == ' ') {
      const std::size_t from = at + key.size() + 1, to = line.find(' ', from);
      return line.substr(from, to == std::string::npos ? std::string::npos : to - from);
    }
    at += key.size();
  }
  return "";
}

// seconds of `times` output ("0m1.250s"), summed over the children's line (the second).
double cpu_seconds_of(const std::string& times) {
  std::istringstream in(times);
  std::string line;
  std::getline(in, line);
  if (!std::getline(in, line)) return 0;
  double total = 0;
  std::istringstream parts(line);
  for (std::string p; parts >> p;) {
    const std::size_t m = p.find('m');
    if (m == std::string::npos) continue;
    try {
      total += 60 * std::stod(p.substr(0, m)) + std::stod(p.substr(m + 1));
    } catch (const std::exception&) {}
  }
  return total;
}

class SlurmRun {
 public:
  SlurmRun(std::vector<Job>& jobs, const std::vector<const Scene*>& scene_of_job, bool rerun,
           double timeout_seconds, const SlurmOptions& options, const std::string& report_dir,
           const std::function<void(const Job&, int, int)>& on_finish)
      : jobs_(jobs),
        scene_of_job_(scene_of_job),
        rerun_(rerun),
        options_(options),
        dir_(fs::absolute(fs::path(report_dir) / "slurm")),
        on_finish_(on_finish),
        concluded_(jobs.size(), false) {
    time_limit_ = options.time_limit;
    if (time_limit_.empty())  // whole minutes, as Slurm counts them
      time_limit_ = std::to_string(std::max(1L, long(std::ceil(timeout_seconds / 60))));
    fs::create_directories(dir_);
    write_file_atomically((dir_ / "task.sh").string(), kTaskScript);
    fs::permissions(dir_ / "task.sh", fs::perms::owner_all | fs::perms::group_read |
                                          fs::perms::group_exec | fs::perms::others_read |
                                          fs::perms::others_exec);
  }

  void run() {
    try {
      for (;;) {
        if (interrupt_requested()) return interrupt();
        submit_ready();
        if (std::all_of(concluded_.begin(), concluded_.end(), [](bool c) { return c; })) break;
        wait_a_poll();
        if (interrupt_requested()) return interrupt();
        follow();
      }
    } catch (...) {
      cancel_arrays();  // a later sbatch refused: what was submitted must not run unattended
      write_manifest();
      throw;
    }
    write_manifest();
  }

 private:
  void finish(std::size_t i) {
    concluded_[i] = true;
    on_finish_(jobs_[i], ++done_, int(jobs_.size()));
  }

  // Jobs whose predecessors have all concluded: failed or reused at once, the rest submitted
  // together as one array (in pieces of at most 1000 tasks, Slurm's default MaxArraySize).
  void submit_ready() {
    std::vector<std::size_t> batch;
    for (std::size_t i = 0; i < jobs_.size(); ++i) {
      if (concluded_[i] || submitted(i)) continue;
      Job& j = jobs_[i];
      if (!std::all_of(j.after.begin(), j.after.end(),
                       [&](std::size_t k) { return concluded_[k]; }))
        continue;
      if (fail_after_predecessors(j, jobs_) || (!rerun_ && reuse_result(j))) {
        finish(i);
        continue;
      }
      if (j.image_from) {  // its image is already on disk, from the run it shares
        conclude_from_shared_run(j, *scene_of_job_[i], jobs_);
        finish(i);
        continue;
      }
      prepare_job_folder(j);
      std::string argv;
      for (const std::string& a : j.argv) argv += a + '\0';
      write_file_atomically((fs::path(j.dir) / "argv").string(), argv);
      fs::remove(fs::path(j.dir) / "task.json");
      batch.push_back(i);
    }
    for (std::size_t from = 0; from < batch.size(); from += 1000)
      submit(std::vector<std::size_t>(batch.begin() + long(from),
                                      batch.begin() + long(std::min(batch.size(), from + 1000))));
    if (!batch.empty()) write_manifest();
  }

  bool submitted(std::size_t job) const {
    return std::any_of(tasks_.begin(), tasks_.end(), [&](const Task& t) { return t.job == job; });
  }

  void submit(const std::vector<std::size_t>& batch) {
    const std::string list = (dir_ / ("array-" + std::to_string(++arrays_) + ".dirs")).string();
    std::string dirs;
    for (std::size_t i : batch) dirs += fs::absolute(jobs_[i].dir).string() + '\0';
    write_file_atomically(list, dirs);
    std::string range = "0-" + std::to_string(batch.size() - 1);
    if (options_.max_parallel > 0) range += "%" + std::to_string(options_.max_parallel);
    std::vector<std::string> argv = {"sbatch",
                                     "--parsable",
                                     "--array=" + range,
                                     "--job-name=" + options_.job_name,
                                     "--chdir=" + dir_.string(),
                                     "--output=" + (dir_ / "%A_%a.out").string(),
                                     "--requeue",
                                     "--cpus-per-task=" + std::to_string(options_.cpus_per_task),
                                     "--time=" + time_limit_};
    if (!options_.partition.empty()) argv.push_back("--partition=" + options_.partition);
    argv.insert(argv.end(), {(dir_ / "task.sh").string(), list});
    const ProcessResult p = run_process(argv, dir_.string(), 120);
    std::string id = p.output.substr(0, p.output.find_first_of(";\n"));
    if (p.not_found)
      throw std::runtime_error("the Slurm executor needs sbatch, which is not installed here");
    if (p.exit_status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
      throw std::runtime_error("sbatch refused the job array:" + last_lines(p.output, 4));
    for (std::size_t k = 0; k < batch.size(); ++k) tasks_.push_back({batch[k], id, int(k)});
    std::fprintf(stderr, "harness: Slurm job array %s: %zu tasks\n", id.c_str(), batch.size());
  }

  void wait_a_poll() const {
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration<double>(std::max(0.05, options_.poll_seconds));
    while (std::chrono::steady_clock::now() < until && !interrupt_requested())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }

  struct Seen {
    std::string state, reason, exit_code;
    int restarts = 0;
  };

  // Every task of the array Slurm still reports: from scontrol while the controller keeps
  // the array, from sacct (accounting) after.
  std::map<int, Seen> query(const std::string& array) const {
    std::map<int, Seen> out;
    const ProcessResult s =
        run_process({"scontrol", "show", "job", "--oneliner", array}, dir_.string(), 60);
    if (s.exit_status == 0) {
      std::istringstream lines(s.output);
      for (std::string line; std::getline(lines, line);) {
        if (field_of(line, "ArrayJobId") != array) continue;
        Seen seen{field_of(line, "JobState"), field_of(line, "Reason"), field_of(line, "ExitCode")};
        try {
          seen.restarts = std::stoi(field_of(line, "Restarts"));
        } catch (const std::exception&) {}
        for (int id : parse_task_ids(field_of(line, "ArrayTaskId"))) out[id] = seen;
      }
      return out;
    }
    const ProcessResult a =
        run_process({"sacct", "--noheader", "--parsable2", "--allocations", "--jobs", array,
                     "--format", "JobID,State,ExitCode,Reason"},
                    dir_.string(), 60);
    if (a.exit_status != 0) return out;
    std::istringstream lines(a.output);
    for (std::string line; std::getline(lines, line);) {
      std::vector<std::string> f;
      std::istringstream cells(line);
      for (std::string c; std::getline(cells, c, '|');) f.push_back(c);
      if (f.size() < 3 || f[0].rfind(array + "_", 0) != 0) continue;
      std::string ids = f[0].substr(array.size() + 1);
      if (!ids.empty() && ids.front() == '[') ids = ids.substr(1, ids.size() - 2);
      for (int id : parse_task_ids(ids)) out[id] = {f[1], f.size() > 3 ? f[3] : "", f[2]};
    }
    return out;
  }

  // The arrays with tasks not yet concluded.
  std::vector<std::string> active_arrays() const {
    std::vector<std::string> arrays;
    for (const Task& t : tasks_)
      if (!t.finished && std::find(arrays.begin(), arrays.end(), t.array) == arrays.end())
        arrays.push_back(t.array);
    return arrays;
  }

  void follow() {
    for (const std::string& array : active_arrays()) {
      const std::map<int, Seen> seen = query(array);
      // The controller may be too busy to answer: ask again, twice, before deciding on
      // records of our own.
      if (seen.empty() && ++unseen_polls_[array] < 3) continue;
      if (!seen.empty()) unseen_polls_[array] = 0;
      for (Task& t : tasks_) {
        if (t.finished || t.array != array) continue;
        const auto it = seen.find(t.index);
        if (it != seen.end()) t.slurm_restarts = std::max(t.slurm_restarts, it->second.restarts);
        if (it == seen.end()) {
          // Slurm has forgotten it (no accounting, and past MinJobAge): its own record decides.
          if (fs::exists(fs::path(jobs_[t.job].dir) / "task.json"))
            conclude(t, {"COMPLETED", "", ""});
          else
            conclude(t, {"LOST", "Slurm has no record of the task", ""});
          continue;
        }
        if (parse_task_state(it->second.state) != TaskState::Waiting) conclude(t, it->second);
      }
    }
  }

  void conclude(Task& t, const Seen& seen) {
    Job& j = jobs_[t.job];
    const TaskState state = seen.state == "LOST" ? TaskState::Failed : parse_task_state(seen.state);
    if (state == TaskState::NodeFailed && t.requeues < options_.max_requeues) {
      const std::string task = t.array + "_" + std::to_string(t.index);
      const ProcessResult p = run_process({"scontrol", "requeue", task}, dir_.string(), 60);
      if (p.exit_status == 0) {
        ++t.requeues;
        std::fprintf(stderr, "harness: Slurm task %s (%s) re-queued after %s\n", task.c_str(),
                     j.label().c_str(), seen.state.c_str());
        return;
      }
    }
    t.finished = true;
    // Slurm's own output file for the task holds only the task script's errors, if any.
    const fs::path slurm_out = dir_ / (t.array + "_" + std::to_string(t.index) + ".out");
    std::error_code ec;
    if (fs::exists(slurm_out, ec) && fs::file_size(slurm_out, ec) == 0) fs::remove(slurm_out, ec);
    ProcessResult p;
    p.output = read_text_if_exists((fs::path(j.dir) / "log.txt").string());
    p.cpu_seconds = cpu_seconds_of(read_text_if_exists((fs::path(j.dir) / "times.txt").string()));
    bool recorded = false;
    try {
      const nlohmann::json r =
          nlohmann::json::parse(read_text((fs::path(j.dir) / "task.json").string()));
      const int status = r.at("exit_status");
      p.exit_status = status > 128 && status < 192 ? -1 : status;
      p.signal = status > 128 && status < 192 ? status - 128 : 0;
      p.wall_seconds = r.at("end").get<double>() - r.at("start").get<double>();
      recorded = true;
    } catch (const std::exception&) {}
    const std::string where = " (Slurm task " + t.array + "_" + std::to_string(t.index) + ")";
    switch (state) {
      case TaskState::Completed:
      case TaskState::Failed:
        if (recorded) {
          conclude_job(j, *scene_of_job_[t.job], p, "Slurm's time limit of " + time_limit_);
          if (!j.ok()) j.failure += where;
        } else {
          fail(j,
               (seen.state == "LOST" ? seen.reason : "ended " + seen.state + " without a record") +
                   where,
               p);
        }
        break;
      case TaskState::Cancelled:
        fail(j,
             "cancelled in Slurm (scancel or an administrator" +
                 (seen.reason.empty() || seen.reason == "None" ? "" : "; " + seen.reason) + ")" +
                 where,
             p);
        break;
      case TaskState::TimedOut:
        fail(j, "timed out: Slurm's time limit of " + time_limit_ + " min" + where, p);
        break;
      case TaskState::NodeFailed:
        fail(j,
             "its node failed (" + seen.state + ") " + std::to_string(t.requeues + 1) + " times" +
                 where,
             p);
        break;
      case TaskState::OutOfMemory: fail(j, "out of memory in Slurm" + where, p); break;
      case TaskState::Waiting: break;
    }
    finish(t.job);
  }

  static void fail(Job& j, const std::string& why, const ProcessResult& p) {
    j.status = Job::Status::Failed;
    j.failure = why + last_lines(p.output, 4);
    j.cpu_seconds = p.cpu_seconds;
  }

  static std::string read_text_if_exists(const std::string& path) {
    std::error_code ec;
    return fs::exists(path, ec) ? read_text(path) : "";
  }

  void cancel_arrays() const {
    for (const std::string& a : active_arrays()) run_process({"scancel", a}, dir_.string(), 60);
  }

  // Ctrl-C: the arrays are cancelled; a job keeps its earlier result if it had one.
  void interrupt() {
    cancel_arrays();
    for (std::size_t i = 0; i < jobs_.size(); ++i) {
      if (concluded_[i]) continue;
      Job& j = jobs_[i];
      if (!reuse_result(j))
        j.status = Job::Status::Interrupted,
        j.failure = submitted(i) ? "interrupted (its Slurm task was cancelled)"
                                 : "not started: interrupted";
      finish(i);
    }
    write_manifest();
  }

  void write_manifest() const {
    nlohmann::json m = {{"time_limit", time_limit_},
                        {"partition", options_.partition},
                        {"cpus_per_task", options_.cpus_per_task},
                        {"task_script", (dir_ / "task.sh").string()}};
    m["jobs"] = nlohmann::json::array();
    for (std::size_t i = 0; i < jobs_.size(); ++i) {
      nlohmann::json e = {{"label", jobs_[i].label()},
                          {"scene", jobs_[i].scene_id},
                          {"dir", fs::absolute(jobs_[i].dir).string()},
                          {"argv", jobs_[i].argv},
                          {"key", jobs_[i].key},
                          {"status", name_of(jobs_[i].status)}};
      for (const Task& t : tasks_)
        if (t.job == i)
          e["slurm"] = {{"array", t.array},
                        {"task", t.index},
                        {"requeues", t.requeues},
                        {"restarts", t.slurm_restarts}};
      m["jobs"].push_back(e);
    }
    write_file_atomically((dir_ / "manifest.json").string(), m.dump(2) + "\n");
  }

  std::vector<Job>& jobs_;
  const std::vector<const Scene*>& scene_of_job_;
  bool rerun_;
  SlurmOptions options_;
  fs::path dir_;
  const std::function<void(const Job&, int, int)>& on_finish_;
  std::vector<bool> concluded_;
  std::vector<Task> tasks_;
  std::map<std::string, int> unseen_polls_;
  std::string time_limit_;
  int arrays_ = 0, done_ = 0;
};

}  // namespace

void run_jobs_on_slurm(std::vector<Job>& jobs, const std::vector<const Scene*>& scene_of_job,
                       bool rerun, double timeout_seconds, const SlurmOptions& options,
                       const std::string& report_dir,
                       const std::function<void(const Job&, int, int)>& on_finish) {
  SlurmRun(jobs, scene_of_job, rerun, timeout_seconds, options, report_dir, on_finish).run();
}

}  // namespace asperity::harness
