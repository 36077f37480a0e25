#include "asperity/util/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <sstream>
#include <thread>

namespace asperity {

namespace {

std::atomic<bool> interrupt_flag{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");

// The process groups running now, for kill_running_processes(): a fixed table, because a
// signal handler may neither allocate nor lock (past kGroups at once a group is not listed,
// and only its parent's death, PR_SET_PDEATHSIG, ends it).
constexpr int kGroups = 64;
std::atomic<pid_t> running_groups[kGroups];
static_assert(std::atomic<pid_t>::is_always_lock_free, "read from a signal handler");

class ListedGroup {
 public:
  explicit ListedGroup(pid_t group) {
    for (std::atomic<pid_t>& g : running_groups) {
      pid_t expected = 0;
      if (g.compare_exchange_strong(expected, group)) {
        slot_ = &g;
        return;
      }
    }
  }
  ~ListedGroup() {
    if (slot_) slot_->store(0);
  }
  ListedGroup(const ListedGroup&) = delete;
  ListedGroup& operator=(const ListedGroup&) = delete;

 private:
  std::atomic<pid_t>* slot_ = nullptr;
};

// A renderer asked to stop gets this long to end on its own (and, when it is asperity, to
// end the renderer it runs and remove its temporary files) before it is killed.
constexpr double kTerminateGraceSeconds = 2;

}  // namespace

void request_interrupt() { interrupt_flag.store(true); }
bool interrupt_requested() { return interrupt_flag.load(); }

void kill_running_processes() {
  for (std::atomic<pid_t>& g : running_groups)
    if (const pid_t group = g.load()) kill(-group, SIGKILL);
  for (std::atomic<pid_t>& g : running_groups)
    if (const pid_t group = g.load()) waitpid(group, nullptr, 0);  // gone before the caller goes on
}

std::string last_lines(const std::string& text, int n) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::string out;
  for (std::size_t i = lines.size() > std::size_t(n) ? lines.size() - n : 0; i < lines.size(); ++i)
    out += "\n  " + lines[i];
  return out;
}

std::string renderer_failure(const ProcessResult& p, const std::string& name,
                             const std::string& executable, const std::string& input,
                             double timeout_seconds, int log_lines) {
  if (p.interrupted) return name + " was interrupted";
  if (p.timed_out)
    return name + " did not finish within " + std::to_string(int(timeout_seconds)) + " s" +
           last_lines(p.output, log_lines);
  if (p.not_found)
    return name + " ('" + executable +
           "') is not installed or not on PATH; scripts/install-deps.sh installs it";
  if (p.exit_status != 0)
    return name + " failed (" +
           (p.signal ? "signal " + std::to_string(p.signal)
                     : "exit status " + std::to_string(p.exit_status)) +
           ") on " + input + ":" + last_lines(p.output, log_lines);
  return "";
}

ProcessResult run_process(const std::vector<std::string>& args, const std::string& cwd,
                          double timeout_seconds) {
  std::vector<std::string> argv_storage = args;
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The log has no name once opened: nothing is left in /tmp however this process ends.
  char log_name[] = "/tmp/asperity-process-XXXXXX";
  const int log_fd = mkstemp(log_name);
  if (log_fd < 0) return {.not_found = true, .output = "cannot create a log file"};
  unlink(log_name);

  const pid_t parent = getpid();
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) {
    close(log_fd);
    return {.not_found = true, .output = "fork failed"};
  }
  if (pid == 0) {
    // Its own process group, so that a time-out ends the renderer and everything it started;
    // and killed if this process dies first (even by SIGKILL), so that no renderer outlives
    // the run that started it.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(126);  // the parent died before prctl
    if (chdir(cwd.c_str()) != 0) _exit(126);
    dup2(log_fd, 1);
    dup2(log_fd, 2);
    close(log_fd);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  setpgid(pid, pid);  // also here: a kill may come before the child has run
  const ListedGroup listed(pid);
  ProcessResult r;
  int status = 0;
  struct rusage usage {};
  const auto seconds_since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  for (;;) {
    if (wait4(pid, &status, WNOHANG, &usage) == pid) break;
    const bool late = seconds_since(start) > timeout_seconds;
    if (late || interrupt_flag.load()) {
      // Asked first, then killed: an asperity job ends its own renderer and cleans up.
      kill(-pid, SIGTERM);
      const auto asked = std::chrono::steady_clock::now();
      bool ended = false;
      while (!(ended = wait4(pid, &status, WNOHANG, &usage) == pid) &&
             seconds_since(asked) < kTerminateGraceSeconds)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      kill(-pid, SIGKILL);  // what is left of the group
      if (!ended) wait4(pid, &status, 0, &usage);
      r.timed_out = late;
      r.interrupted = !late;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.wall_seconds = seconds_since(start);
  // Linux reports the child's own time plus that of the children it waited for.
  r.cpu_seconds = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                  1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  char buffer[1 << 16];
  lseek(log_fd, 0, SEEK_SET);
  for (ssize_t n; (n = read(log_fd, buffer, sizeof buffer)) > 0;)
    r.output.append(buffer, std::size_t(n));
  close(log_fd);
  if (WIFEXITED(status)) r.exit_status = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.not_found = !r.timed_out && !r.interrupted && r.exit_status == 127;
  return r;
}

}  // namespace asperity
