#include "asperity/util/progress.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace asperity {

Progress::Progress(bool enabled, std::string what, long total, std::string unit)
    : what_(std::move(what)),
      unit_(std::move(unit)),
      total_(total > 0 ? total : 1),
      terminal_(isatty(STDERR_FILENO) == 1) {
  if (enabled) thread_ = std::thread([this] { run(); });
}

Progress::~Progress() {
  {
    std::lock_guard lock(m_);
    finished_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Progress::run() {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  double last_line = 0;
  bool printed = false;
  std::unique_lock lock(m_);
  while (!cv_.wait_for(lock, std::chrono::milliseconds(500), [this] { return finished_; })) {
    const double s = std::chrono::duration<double>(clock::now() - start).count();
    if (s < 1 || (!terminal_ && printed && s - last_line < kLogInterval)) continue;
    const long percent = done_.load() * 100 / total_;
    if (terminal_)
      std::fprintf(stderr, "\r%s: %3ld%% of %ld %s, %.1f s", what_.c_str(), percent, total_,
                   unit_.c_str(), s);
    else
      std::fprintf(stderr, "%s: %ld%% of %ld %s, %.0f s\n", what_.c_str(), percent, total_,
                   unit_.c_str(), s);
    std::fflush(stderr);
    printed = true, last_line = s;
  }
  if (printed && terminal_) std::fprintf(stderr, "\r%70s\r", "");
}

}  // namespace asperity
