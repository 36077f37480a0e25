#include "povray/pov_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>
#include <vector>

namespace asperity {

PovStats parse_pov_stats(const std::string& log) {
  // POV-Ray word-wraps its statistics at 80 columns: words are separated by \s+.
  PovStats s;
  std::smatch m;
  if (std::regex_search(log, m, std::regex(R"(Function\s+VM\s+calls:\s+(\d+))"))) s.function_vm_calls = std::stol(m[1]);
  if (std::regex_search(log, m, std::regex(R"(Isosurface\s+roots:\s+(\d+))"))) s.isosurface_roots = std::stol(m[1]);
  if (std::regex_search(log, m, std::regex(R"(Trace\s+Time:[\s\S]*?\(([\d.]+)\s+seconds\)\s+using\s+(\d+)\s+thread\(s\)\s+with\s+([\d.]+)\s+CPU-seconds)"))) {
    s.trace_seconds = std::stod(m[1]);
    s.threads = std::stoi(m[2]);
    s.cpu_seconds = std::stod(m[3]);
  }
  s.holes_warning = std::regex_search(log, std::regex(R"(may\s+contain\s+holes)"));
  if (std::regex_search(log, m, std::regex(R"(maximum\s+gradient\s+found\s+was\s+([\d.]+),\s+but\s+max_gradient\s+of\s+the\s+isosurface\s+was\s+set\s+to\s+([\d.]+))"))) {
    s.found_gradient = std::stod(m[1]);
    s.set_gradient = std::stod(m[2]);
  }
  return s;
}

namespace {

std::string last_lines(const std::string& text, int n) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::string out;
  for (std::size_t i = lines.size() > std::size_t(n) ? lines.size() - n : 0; i < lines.size(); ++i) out += "\n  " + lines[i];
  return out;
}

}  // namespace

PovRun run_povray(const std::string& pov_file, const std::string& png_file, int width, int height,
                  double timeout_seconds, const std::string& executable) {
  namespace fs = std::filesystem;
  const fs::path pov = fs::absolute(pov_file), png = fs::absolute(png_file);
  const fs::path log_path = png.parent_path() / ("." + png.filename().string() + ".povray.log");
  std::vector<std::string> args = {executable, "+I" + pov.string(), "+O" + png.string(), "+W" + std::to_string(width),
                                   "+H" + std::to_string(height), "-D", "-A", "+FN16", "File_Gamma=1.0", "+UA"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw PovError("cannot start POV-Ray: fork failed");
  if (pid == 0) {
    // The child: POV-Ray's file restrictions allow the current folder, so run there.
    if (chdir(pov.parent_path().c_str()) != 0) _exit(126);
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 2);
      dup2(fd, 1);
    }
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  bool timed_out = false;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_seconds) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  PovRun run;
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  {
    std::ifstream in(log_path);
    std::ostringstream ss;
    ss << in.rdbuf();
    run.log = ss.str();
  }
  std::error_code ec;
  fs::remove(log_path, ec);
  if (timed_out) throw PovError("POV-Ray did not finish within " + std::to_string(int(timeout_seconds)) + " s" + last_lines(run.log, 5));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
    throw PovError("POV-Ray ('" + executable + "') is not installed or not on PATH; scripts/install-deps.sh installs it");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw PovError("POV-Ray failed (" + (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                                            : "signal " + std::to_string(WTERMSIG(status))) +
                   ") on " + pov.string() + ":" + last_lines(run.log, 8));
  run.stats = parse_pov_stats(run.log);
  run.image = read_image(png.string());
  return run;
}

}  // namespace asperity
