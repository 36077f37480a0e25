// Field graph → POV-Ray 3.7 SDL: isosurface functions that compute the exact evaluator's
// numbers bit for bit, and a scene (camera, light, material, container) that renders them
// with asperity's primary rays. See docs/renderers.md for the rules this follows:
//   - every binary operation parenthesised; constants printed with 17 significant digits
//     (the builder already folded them, merged runs and turned division by a constant into
//     multiplication by its reciprocal, as POV-Ray's compiler would);
//   - min, max, square, length and the blend as small helper functions, so that operands
//     are evaluated once (arguments are POV-Ray's only local variables) and ties and NaN
//     resolve as in core/field/semantics.h;
//   - primitives by their writers (povray/pov_primitives.cpp): gradient noise as the twin of
//     core/noise/noise.h, fractals as chains of functions;
//   - named fields of the scene as named functions, shared subgraphs declared once, and a
//     remapped child as a function called at the remapped coordinates.
// Strings from the scene reach the file only as sanitised comments and identifiers.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/field/primitive.h"
#include "asperity/image/pixels.h"
#include "asperity/povray/sdl.h"
#include "asperity/scene/scene.h"

namespace asperity {

struct DensityGrid;

struct PovExportOptions {
  Mode mode = Mode::Shaded;  // one of kComparedModes, or Volume (the scene's medium as media)
  int width = 256, height = 256;
  double max_gradient = 0;  // 0: the Lipschitz bound over the scene bounds (or regions')
  // Functions (not sampled) without a max_gradient: 1 writes one isosurface over the bounds
  // (what the `pov` tracer twins pixel for pixel); N > 1 splits the bounds into at most N
  // boxes (eval/prune.h: surface_regions), each an isosurface with the surface's tape pruned
  // over it and the bound proved there; 0 is 1 unless the field has no finite global bound.
  int regions = 0;
  double accuracy = 0;     // 0: the scene's render.accuracy
  int media_samples = 64;  // Volume: samples along each ray's span in the container
  // Sampled export (povray/df3.h): the field on a grid of this many samples along the
  // bounds' longest side, read back by POV-Ray from `df3_file` (a plain file name, written
  // next to the .pov). 0: export the field as functions.
  int sampled_resolution = 0;
  std::string df3_file;
  // Samples taken before at the same resolution (read back from an earlier export's df3 file):
  // used instead of sampling the field again, so that several modes share one sampling.
  const DensityGrid* samples = nullptr;
  // For the harness's self-test only: the classic mirrored export (POV-Ray's camera is
  // left-handed unless `right` is negated; this drops the sign), which it must catch.
  bool test_mirror_camera = false;
};

class PovFunctionWriter {
 public:
  // Names a node: wherever it is needed it becomes a function of that name (an SDL
  // identifier). Call for every named field before declaring anything.
  void name(const Field& f, const std::string& identifier);
  // Declares f as a function of (x, y, z), with everything it needs declared before it (and
  // with the roots' sharing known up front: pass every root to count first). Returns its
  // identifier. Throws std::invalid_argument for a node that cannot be exported.
  void count(const Field& root);
  std::string declare(const Field& f);
  // The SDL text so far: the helper library (if used), the primitives' requirements and the
  // declarations, in order.
  std::string text() const;

  // ---- for the primitives' writers (povray/pov_primitives.cpp) ----
  // SDL that declares helpers (by `key`, once per file, after the library and before the
  // declarations); the library's helpers may be used once something is required.
  void require(const std::string& key, const std::string& sdl);
  // The library's helpers (asp_min, asp_len3, ...) will be in the file.
  void use_library() { uses_library_ = true; }
  // Whether a requirement of this key is in the file.
  bool required(const std::string& key) const;
  // An identifier no other declaration of this file has: the prefix and a number.
  std::string fresh_name(const std::string& prefix);
  // A fresh name the first time, the same name for the same key after.
  std::string shared_name(const std::string& key, const std::string& prefix);
  // A declaration, after those made so far.
  void add_declaration(std::string sdl);

 private:
  std::string expr(const Field& f);
  void count_parents(const Field& f);
  std::string blend_helper(const Field& f);
  std::string fillet_helper(const Field& f);  // a round or smooth union's
  std::string primitive_call(const Primitive& p);

  std::map<const Node*, int> parents_;
  std::map<const Node*, std::string> names_;
  std::map<const Node*, std::string> declared_;
  std::map<const Node*, std::string> blend_helpers_;
  std::map<const Primitive*, std::string>
      primitive_calls_;  // the text that evaluates each at (x, y, z)
  std::vector<std::pair<std::string, std::string>> requirements_;
  std::map<std::string, std::string> shared_names_;
  std::vector<std::string> declarations_;
  bool uses_library_ = false;
  int next_id_ = 0;
  const Node* defining_ = nullptr;
};

// The whole .pov file for a scene's surface (named fields become functions). For a sampled
// export, `grid` receives the samples that the caller writes to options.df3_file.
std::string export_pov_scene(const Scene& scene, const std::string& surface_name,
                             const PovExportOptions& options, DensityGrid* grid = nullptr);

// The scene's medium (render/volume.h) as POV-Ray media: a hollow box where the density may be
// nonzero whose interior's density is the clamped density function (or, sampled, its df3 file
// in `grid`), scattering, absorption and emission as asperity's, lit by the scene's light
// through the medium.
std::string export_pov_volume(const Scene& scene, const PovExportOptions& options,
                              DensityGrid* grid = nullptr);

// Depth in the PNG's R and G channels (Mode::Depth): v = t / depth_scale split into a
// high and a low 16-bit part; decode_pov_depth inverts it.
double pov_depth_scale(const Scene& scene);
double decode_pov_depth(float r, float g, double depth_scale);
// The normal from the three slope channels (Mode::Normal).
Vec3 decode_pov_normal(float r, float g, float b);

}  // namespace asperity
