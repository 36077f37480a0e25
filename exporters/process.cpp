#include "process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

namespace asperity {

namespace {
std::atomic<bool> interrupt_flag{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");
}  // namespace

void request_interrupt() { interrupt_flag.store(true); }
bool interrupt_requested() { return interrupt_flag.load(); }

std::string last_lines(const std::string& text, int n) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::string out;
  for (std::size_t i = lines.size() > std::size_t(n) ? lines.size() - n : 0; i < lines.size(); ++i) out += "\n  " + lines[i];
  return out;
}

ProcessResult run_process(const std::vector<std::string>& args, const std::string& cwd, double timeout_seconds) {
  std::vector<std::string> argv_storage = args;
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  char log_name[] = "/tmp/asperity-process-XXXXXX";
  const int log_fd = mkstemp(log_name);
  if (log_fd < 0) return {.not_found = true, .output = "cannot create a log file"};

  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) {
    close(log_fd);
    unlink(log_name);
    return {.not_found = true, .output = "fork failed"};
  }
  if (pid == 0) {
    // Its own process group, so that a time-out ends the renderer and everything it started.
    setpgid(0, 0);
    if (chdir(cwd.c_str()) != 0) _exit(126);
    dup2(log_fd, 1);
    dup2(log_fd, 2);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  setpgid(pid, pid);  // also here: a kill may come before the child has run
  close(log_fd);
  ProcessResult r;
  int status = 0;
  struct rusage usage {};
  for (;;) {
    if (wait4(pid, &status, WNOHANG, &usage) == pid) break;
    const bool late = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_seconds;
    if (late || interrupt_flag.load()) {
      kill(-pid, SIGKILL);
      wait4(pid, &status, 0, &usage);
      r.timed_out = late;
      r.interrupted = !late;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Linux reports the child's own time plus that of the children it waited for.
  r.cpu_seconds = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                  1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  {
    std::ifstream in(log_name);
    std::ostringstream ss;
    ss << in.rdbuf();
    r.output = ss.str();
  }
  unlink(log_name);
  if (WIFEXITED(status)) r.exit_status = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.not_found = !r.timed_out && !r.interrupted && r.exit_status == 127;
  return r;
}

}  // namespace asperity
