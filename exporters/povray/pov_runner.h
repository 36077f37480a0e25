// Running POV-Ray on an export: argv (no shell), in the export's folder, with a time limit;
// its PNG read back and its statistics parsed.
#pragma once

#include <stdexcept>
#include <string>

#include "asperity/image/image.h"

namespace asperity {

struct PovStats {
  double trace_seconds = 0, cpu_seconds = 0;
  int threads = 0;
  long function_vm_calls = 0, isosurface_roots = 0;
  bool holes_warning = false;  // "The isosurface may contain holes!": max_gradient too low
  double found_gradient = 0, set_gradient = 0;  // from POV-Ray's max_gradient warning, if any
};

struct PovRun {
  Image image;  // R G B A, linear
  PovStats stats;
  double wall_seconds = 0;
  std::string log;  // POV-Ray's stderr
};

class PovError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PovRunOptions {
  double timeout_seconds = 600;
  // POV-Ray's render threads (+WT); 0 = its default, one per core. Its isosurface ray cache
  // lives per thread and carries from one 32×32 block to the next that thread takes, so
  // only with one thread is the image the same on every run (and the pov tracer's
  // prediction, which follows the one-thread block order, exact).
  int threads = 0;
  std::string executable = "povray";
};

// Renders `pov_file` to `png_file` (both paths; POV-Ray runs in the pov file's folder).
// Throws PovError with POV-Ray's last lines when it is missing, fails or times out.
PovRun run_povray(const std::string& pov_file, const std::string& png_file, int width, int height,
                  const PovRunOptions& options = {});

PovStats parse_pov_stats(const std::string& log);

}  // namespace asperity
