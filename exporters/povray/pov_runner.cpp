#include "asperity/povray/pov_runner.h"

#include <unistd.h>

#include <filesystem>
#include <regex>
#include <sstream>
#include <vector>

#include "asperity/util/files.h"
#include "asperity/util/process.h"

namespace asperity {

PovStats parse_pov_stats(const std::string& log) {
  // POV-Ray word-wraps its statistics at 80 columns: words are separated by \s+.
  PovStats s;
  std::smatch m;
  if (std::regex_search(log, m, std::regex(R"(Function\s+VM\s+calls:\s+(\d+))")))
    s.function_vm_calls = std::stol(m[1]);
  if (std::regex_search(log, m, std::regex(R"(Isosurface\s+roots:\s+(\d+))")))
    s.isosurface_roots = std::stol(m[1]);
  if (std::regex_search(
          log, m,
          std::regex(
              R"(Trace\s+Time:[\s\S]*?\(([\d.]+)\s+seconds\)\s+using\s+(\d+)\s+thread\(s\)\s+with\s+([\d.]+)\s+CPU-seconds)"))) {
    s.trace_seconds = std::stod(m[1]);
    s.threads = std::stoi(m[2]);
    s.cpu_seconds = std::stod(m[3]);
  }
  s.holes_warning = std::regex_search(log, std::regex(R"(may\s+contain\s+holes)"));
  if (std::regex_search(
          log, m,
          std::regex(
              R"(maximum\s+gradient\s+found\s+was\s+([\d.]+),\s+but\s+max_gradient\s+of\s+the\s+isosurface\s+was\s+set\s+to\s+([\d.]+))"))) {
    s.found_gradient = std::stod(m[1]);
    s.set_gradient = std::stod(m[2]);
  }
  return s;
}

PovRun run_povray(const std::string& pov_file, const std::string& png_file, int width, int height,
                  const PovRunOptions& options) {
  const double timeout_seconds = options.timeout_seconds;
  const std::string& executable = options.executable;
  namespace fs = std::filesystem;
  const fs::path pov = fs::absolute(pov_file), png = fs::absolute(png_file);
  // POV-Ray splits its command line at spaces and reads quotes, ';' and a leading '-' its own
  // way, and no quoting survives every character a folder may hold. So POV-Ray runs in the
  // .pov's folder (its file restrictions allow the current folder anyway) and gets only
  // names of our making, relative to it: a symbolic link to the scene and an output name
  // (letters, digits, '.', '-'). The image is then moved to its temporary name beside
  // png_file and renamed into place when POV-Ray succeeds, so a render killed or failed
  // mid-way leaves an earlier image intact.
  const fs::path folder = pov.parent_path();
  remove_files_of_ended_processes(folder.string(), ".asperity-povray-");
  const std::string own = ".asperity-povray-" + std::to_string(getpid());
  const TemporaryFile input((folder / (own + ".pov")).string());
  const TemporaryFile output((folder / (own + ".png")).string());
  // POV-Ray keeps its render state for +C (continue) beside the image until it finishes.
  const TemporaryFile render_state((folder / (own + ".pov-state")).string());
  std::error_code ec;
  fs::remove(input.path(), ec);
  fs::create_symlink(pov.filename(), input.path(), ec);
  if (ec) throw PovError("cannot link " + pov.string() + " for POV-Ray: " + ec.message());
  ProcessResult p;
  write_through_temporary(png.string(), [&](const std::string& temporary) {
    std::vector<std::string> argv = {executable,
                                     "+I" + own + ".pov",
                                     "+O" + own + ".png",
                                     "+W" + std::to_string(width),
                                     "+H" + std::to_string(height),
                                     "-D",
                                     "-A",
                                     "+FN16",
                                     "File_Gamma=1.0",
                                     "+UA"};
    if (options.threads > 0) argv.push_back("+WT" + std::to_string(options.threads));
    p = run_process(argv, folder.string(), timeout_seconds);
    if (std::string failure =
            renderer_failure(p, "POV-Ray", executable, pov.string(), timeout_seconds, 8);
        !failure.empty()) {
      // POV-Ray's messages name the link: the user knows the scene's own name.
      for (std::size_t at; (at = failure.find(own + ".pov")) != std::string::npos;)
        failure.replace(at, own.size() + 4, pov.filename().string());
      throw PovError(failure);
    }
    move_file(output.path(), temporary);
  });
  PovRun run;
  run.wall_seconds = p.wall_seconds;
  run.log = p.output;
  run.stats = parse_pov_stats(run.log);
  run.image = read_image(png.string());
  return run;
}

}  // namespace asperity
