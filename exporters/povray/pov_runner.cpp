#include "asperity/povray/pov_runner.h"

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
                  double timeout_seconds, const std::string& executable) {
  namespace fs = std::filesystem;
  const fs::path pov = fs::absolute(pov_file), png = fs::absolute(png_file);
  // POV-Ray writes its image to a temporary name, renamed into place when it succeeds: a
  // render killed or failed mid-way leaves an earlier image intact.
  ProcessResult p;
  write_through_temporary(png.string(), [&](const std::string& temporary) {
    // POV-Ray keeps its render state for +C (continue) beside the image until it finishes.
    const TemporaryFile render_state(fs::path(temporary).replace_extension(".pov-state").string());
    // POV-Ray's file restrictions allow the current folder: run it in the export's.
    p = run_process(
        {executable, "+I" + pov.string(), "+O" + temporary, "+W" + std::to_string(width),
         "+H" + std::to_string(height), "-D", "-A", "+FN16", "File_Gamma=1.0", "+UA"},
        pov.parent_path().string(), timeout_seconds);
    if (const std::string failure =
            renderer_failure(p, "POV-Ray", executable, pov.string(), timeout_seconds, 8);
        !failure.empty())
      throw PovError(failure);
  });
  PovRun run;
  run.wall_seconds = p.wall_seconds;
  run.log = p.output;
  run.stats = parse_pov_stats(run.log);
  run.image = read_image(png.string());
  return run;
}

}  // namespace asperity
