// A progress report on stderr for long work (renders, sampling): on a terminal one line
// rewritten in place twice a second; in a log (CI, the harness's job logs) a plain line at
// most every kLogInterval seconds, so a long render writes a handful of lines, not hundreds
// of carriage returns. Nothing is printed for work that ends within the first second.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace asperity {

class Progress {
 public:
  static constexpr double kLogInterval = 10;  // seconds between lines when stderr is no terminal

  // what: the line's prefix ("render"); unit: what total counts ("tiles").
  Progress(bool enabled, std::string what, long total, std::string unit);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void advance(long n = 1) { done_ += n; }

 private:
  void run();

  std::string what_, unit_;
  long total_;
  bool terminal_;
  std::atomic<long> done_{0};
  std::mutex m_;
  std::condition_variable cv_;
  bool finished_ = false;
  std::thread thread_;
};

}  // namespace asperity
