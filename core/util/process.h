// Running a renderer: argv (never a shell), in a given folder, stdout and stderr captured,
// stopped at a time limit (with everything it started: it runs in its own process group;
// SIGTERM, then SIGKILL two seconds later), and killed if the process that started it dies.
#pragma once

#include <string>
#include <vector>

namespace asperity {

struct ProcessResult {
  int exit_status = -1;  // when it exited
  int signal = 0;        // when a signal ended it
  bool timed_out = false;
  bool interrupted = false;  // killed because request_interrupt() was called
  bool not_found = false;    // the executable could not be started
  double wall_seconds = 0;
  double cpu_seconds = 0;  // user + system, of the process and the children it waited for
  std::string output;      // stdout and stderr, interleaved
};

ProcessResult run_process(const std::vector<std::string>& argv, const std::string& cwd,
                          double timeout_seconds);

// Ends every running process (and those started later) at the next poll: what a SIGINT or
// SIGTERM handler calls. Async-signal-safe.
void request_interrupt();
bool interrupt_requested();

// Kills every process group run_process is waiting for, at once, and waits until they are
// gone: what a handler calls when this process is about to end. Async-signal-safe.
void kill_running_processes();

// Why a renderer's run did not succeed, for its error message, or "" when it exited 0:
// `name` as messages call it, `input` the file it ran on, with the log's last `log_lines`.
std::string renderer_failure(const ProcessResult& run, const std::string& name,
                             const std::string& executable, const std::string& input,
                             double timeout_seconds, int log_lines);

// The last n lines of a log, indented, for error messages.
std::string last_lines(const std::string& text, int n);

}  // namespace asperity
