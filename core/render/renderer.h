// Renders a scene's surface with one of the tracers: tiles over all cores, Lambert shading
// with one light and optional hard shadows, flat normal and depth modes, supersampling, and
// every AOV in one image: R G B A, N.X N.Y N.Z (world normal), Z (ray distance), evals
// (field evaluations for the pixel), status (0 miss, 1 hit, 2 step cap).
#pragma once

#include <string>

#include "asperity/image/image.h"
#include "asperity/image/pixels.h"
#include "asperity/render/tracer.h"
#include "asperity/render/view.h"

namespace asperity {

// Samples per pixel: a square number (an n×n grid of subpixel samples) from 1 to 256. Throws
// std::invalid_argument with the one message every caller shows.
void check_spp(int spp);

struct RenderOptions {
  int width = 256, height = 256;
  int spp = 1;  // a square number: an n×n grid of subpixel samples
  TracerSettings tracer;
  Mode display = Mode::Shaded;  // what R G B show (any of kAllModes)
  bool progress = false;        // a progress line on stderr for renders longer than a second
  bool prune_tiles = true;      // each tile on its own pruned tape (eval/prune.h)
};

struct RenderStats {
  double seconds = 0;
  long rays = 0, hits = 0, step_cap_pixels = 0;
  long evaluations = 0;
  double lipschitz = 0;
  int threads = 0;
  double evaluations_per_pixel(long pixels) const {
    return pixels ? double(evaluations) / pixels : 0;
  }
};

struct RenderResult {
  Image image;
  RenderStats stats;
};

RenderResult render(const Field& surface, const View& view, const RenderOptions& options);

}  // namespace asperity
