// Scene files: TOML with named fields in the expression language (scene/expr.h), plus the
// camera, light, material, bounds, render and plot settings. Every key is checked: unknown
// keys, wrong types and out-of-range values are errors with file:line:column.
//
//   title = "Hypertexture sphere"
//   [fields]
//   body    = "sphere(radius = 1)"
//   surface = "body + fbm(octaves = 4, H = 0.5, frequency = 4, amplitude = 0.08)"
//   [render]                     # field = "surface" by default
//   [camera]
//   eye = [0, 0, 4]
//   look_at = [0, 0, 0]
//   fov = 40                     # full horizontal field of view, degrees
//   [bounds]
//   min = [-1.5, -1.5, -1.5]
//   max = [1.5, 1.5, 1.5]
#pragma once

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/math/vec.h"
#include "asperity/render/plot.h"
#include "asperity/render/renderer.h"
#include "asperity/render/view.h"
#include "asperity/render/volume.h"
#include "asperity/scene/error.h"

namespace asperity {

struct RenderSettings {
  std::string field = "surface";
  int width = 256, height = 256;
  TracerKind tracer =
      TracerKind::Sphere;       // resolved here once: sphere | segment | march | pov | hierarchy
  bool tracer_given = false;    // [render] tracer was set (else render_options may march)
  double hit_tolerance = 1e-5;  // sphere: f/λ below this is the surface
  int max_steps = 2048;         // sphere: steps per ray before it counts as step-capped
  double relaxation = 1;        // sphere: over-relaxation ω in [1, 2)
  double march_step = 1e-3;     // march: step length
  double accuracy = 1e-3;       // pov: POV-Ray's isosurface accuracy
  double max_gradient = 0;      // pov: POV-Ray's max_gradient; 0 = the Lipschitz bound
  int spp = 1;                  // samples per pixel: a square number
};

// [expect.RENDERER] in a scene file: what the harness must measure between asperity's render
// and RENDERER's (povray or blender), one line per metric, e.g.
//   [expect.povray]
//   coverage_iou = ">= 0.999"       # silhouettes agree
//   normal_mean_degrees = "<= 0.5"
// A violated expectation fails the harness run.
struct Expectation {
  std::string renderer, metric, op;  // op: >=, <=, >, <
  double value = 0;
  std::string where;  // file:line:column of the line, for messages
  bool holds(double measured) const;
};

// The metrics an expectation may name (harness/compare: asperity against one renderer);
// covered_percent_a is asperity's covered share of the image, covered_percent_b the other's.
inline constexpr const char* kComparisonMetrics[] = {"coverage_iou",
                                                     "coverage_differ_percent",
                                                     "covered_percent_a",
                                                     "covered_percent_b",
                                                     "normal_mean_degrees",
                                                     "normal_p99_degrees",
                                                     "normal_max_degrees",
                                                     "depth_rel_mean",
                                                     "depth_rel_max",
                                                     "rmse",
                                                     "psnr",
                                                     "fail_percent",
                                                     "volume_alpha_mean_abs",
                                                     "volume_psnr",
                                                     "volume_rmse"};
inline constexpr const char* kComparedRenderers[] = {"povray", "blender", "blender-mesh"};

// [harness]: how the comparison harness exports this scene, where its defaults would be too
// slow (a fractal distance costs microseconds per sample) or too coarse. 0: the default.
struct HarnessSettings {
  int voxel_divisions = 0;  // Blender: voxel size = the bounds' longest side / this
  int pov_samples = 0;  // POV-Ray df3 samples along the longest side (fields with no function form)
  int media_samples = 0;  // volume mode: POV-Ray's media samples per ray
  // volume mode: POV-Ray's media read the density from a df3 file of this many samples along
  // the longest side (POV-Ray's functions of noise cost it ~100× more per media sample)
  int media_sampled = 0;
  std::vector<Mode> modes;  // the modes to compare this scene in (empty: all the run asks for)
};

// [volume]: the medium the volume renders show (render/volume.h, docs/volumes.md).
//   [volume]
//   density = "clamp(-surface / 0.05, 0, 1)"  # an expression; clamped to [0, 1] when used
//   scale = 40                  # extinction per unit length at density 1
//   color = [0.8, 0.6, 0.4]     # scattering colour (default: the material's)
//   absorption_color = [0, 0, 0], emission_color = [1, 1, 1], emission = 0
//   step = 0.005                # asperity's march step
// Without a density, a soft shell of the surface, clamp(−surface / shell, 0, 1); the other
// defaults follow the bounds: shell = their longest side / 64, scale = 8 / shell (the shell's
// ramp then stops 98 % of the light that crosses it), step = shell / 8.
struct VolumeSettings {
  bool given = false;  // the scene has a [volume] table (the harness compares its volumes)
  std::optional<Field> density;
  double shell = 0, scale = 0, step = 0;  // 0: the defaults above
  std::optional<Vec3> color;
  Vec3 absorption_color{0, 0, 0}, emission_color{1, 1, 1};
  double emission = 0;
};

class Rifs;

// [params]: named numbers that expressions use by name, each a number or a table with an
// optional range, e.g.
//   [params]
//   octaves = 4
//   amplitude = { value = 0.12, min = 0, max = 0.5 }
// A value set from outside (--set, the Python module, sweeps) replaces the file's and must
// lie in the range.
struct SceneParam {
  std::string name;
  double value;       // in effect: the file's, or the one set
  double file_value;  // as the file gives it
  std::optional<double> min, max;
  int line = 0, column = 0;  // where the file declares it
};
using ParamValues = std::map<std::string, double>;

// [sweep]: the parameter values the harness runs the scene at, each point a scene instance:
//   [sweep]
//   octaves = [1, 2, 3, 4]                          # listed values
//   amplitude = { from = 0, to = 0.2, steps = 5 }   # evenly spaced, both ends included
//   t = { from = 0, to = 1, frames = 24 }           # time: an animation, shown as a video
//   zip = true                                      # the lists taken side by side, not
//                                                   # their product (equal lengths)
// Every key but zip names a parameter of [params]; its values must lie in its range. A
// parameter set from outside (--set) is fixed: the sweep leaves it out.
struct SceneSweep {
  std::vector<std::string> names;           // the swept parameters, by name
  std::vector<std::vector<double>> values;  // per name
  bool zip = false;
  int line = 0, column = 0;  // the [sweep] table
  // Each point's values: the product (the first name varies slowest) or, zipped, the i-th of
  // each list.
  std::vector<ParamValues> points() const;
  bool animation() const;  // it sweeps the time t
};
inline constexpr std::size_t kMaxSweepPoints = 4096;
// A point as it names its scene instance: "p=2", "octaves=1,amplitude=0.05"; each number in
// its shortest form that reads back exactly.
std::string sweep_point_label(const std::vector<std::string>& names, const ParamValues& point);
// The shortest decimal text that reads back as exactly v.
std::string exact_number_text(double v);

struct Scene {
  std::string path, title, description;
  std::map<std::string, std::shared_ptr<const Rifs>> systems;  // [ifs.NAME]
  std::vector<SceneParam> params;                              // by name
  std::optional<SceneSweep> sweep;      // [sweep], less what --set fixed; none when nothing is left
  std::map<std::string, Field> fields;  // every named field
  std::vector<std::string> field_order;  // sorted by name (TOML tables are unordered)
  std::optional<Field> surface;          // render.field, if the scene has one
  Box bounds{{-2, -2, -2}, {2, 2, 2}};
  Camera camera;
  Light light;
  Material material;
  RenderSettings render;
  std::optional<PlotSettings> plot;
  std::vector<Expectation> expectations;
  HarnessSettings harness;
  VolumeSettings volume;

  // What a render needs of the scene besides the field.
  View view() const { return {camera, light, material, bounds}; }
};

// The render options the scene asks for, for one of its fields: its size, spp and tracer
// settings, with the field's Lipschitz bound over the bounds (scene/render_options.cpp).
RenderOptions render_options(const Scene& scene, const Field& surface);

// The scene's medium with the defaults filled in, and asperity's march step for it. Throws
// std::invalid_argument when the scene has neither a density nor a surface to shell.
Medium scene_medium(const Scene& scene);
double volume_step(const Scene& scene);

// Throws SceneError for anything wrong with the file, or with the parameter values `set`
// (a name the scene has not, or a value outside its range).
Scene load_scene(const std::string& path, const ParamValues& set = {});
Scene parse_scene(const std::string& text, const std::string& path, const ParamValues& set = {});
// "name=value" as --set gives it; throws std::invalid_argument naming what is wrong.
std::pair<std::string, double> parse_param_assignment(const std::string& text);

// Default limits that protect the machine; a scene cannot exceed them.
inline constexpr int kMaxImageSide = 16384;
inline constexpr std::size_t kMaxSceneBytes = std::size_t(16) << 20;  // a scene file's size

}  // namespace asperity
