// Running a renderer: argv (never a shell), in a given folder, stdout and stderr captured,
// killed at a time limit.
#pragma once

#include <string>
#include <vector>

namespace asperity {

struct ProcessResult {
  int exit_status = -1;  // when it exited
  int signal = 0;        // when a signal ended it
  bool timed_out = false;
  bool not_found = false;  // the executable could not be started
  double wall_seconds = 0;
  std::string output;  // stdout and stderr, interleaved
};

ProcessResult run_process(const std::vector<std::string>& argv, const std::string& cwd, double timeout_seconds);

// The last n lines of a log, indented, for error messages.
std::string last_lines(const std::string& text, int n);

}  // namespace asperity
