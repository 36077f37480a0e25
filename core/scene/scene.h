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

#include "field/field.h"
#include "math/vec.h"
#include "scene/error.h"

namespace asperity {

struct Camera {
  Vec3 eye{0, 0, 4}, look_at{0, 0, 0}, up{0, 1, 0};
  double fov_degrees = 40;    // full horizontal field of view (POV-Ray's angle)
  bool orthographic = false;
  double ortho_width = 2;     // horizontal extent of an orthographic view
};

struct Light {
  bool directional = true;
  Vec3 direction{-1, -1, -1};  // travel direction of a directional light
  Vec3 position{4, 4, 4};      // of a point light
  double intensity = 1;
  double ambient = 0.1;
  bool shadows = false;
};

struct Material {
  Vec3 color{0.8, 0.8, 0.8};
};

struct RenderSettings {
  std::string field = "surface";
  int width = 256, height = 256;
  std::string tracer = "sphere";  // sphere | march | pov | hierarchy
  double hit_tolerance = 1e-5;    // sphere: f/λ below this is the surface
  int max_steps = 2048;           // sphere: steps per ray before it counts as step-capped
  double relaxation = 1;          // sphere: over-relaxation ω in [1, 2)
  double march_step = 1e-3;       // march: step length
  double accuracy = 1e-3;         // pov: POV-Ray's isosurface accuracy
  double max_gradient = 0;        // pov: POV-Ray's max_gradient; 0 = the Lipschitz bound
  int spp = 1;                    // samples per pixel: a square number
};

struct PlotSettings {
  std::vector<std::string> fields;  // panels, side by side
  std::string plane = "xy";         // the two world axes of the slice: xy, xz or yz
  double slice = 0;                 // the third coordinate
  double min[2] = {-2, -2}, max[2] = {2, 2};
  int width = 256, height = 256;    // of one panel; without `size`, height keeps pixels square
  double contour_spacing = 0.1;
  // Rays to sphere trace across the slice, drawn with their steps (Figure 3): origin and
  // direction in the plot's two coordinates.
  std::vector<std::array<double, 4>> rays;
  // A point whose membership test against a fractal panel's ball hierarchy is drawn: every
  // ball the depth-first search examines, green if it holds the point (Figure 2).
  std::optional<std::array<double, 2>> membership;
  int membership_depth = 5;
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
  std::string where;                 // file:line:column of the line, for messages
  bool holds(double measured) const;
};

// The metrics an expectation may name (harness/compare: asperity against one renderer).
inline constexpr const char* kComparisonMetrics[] = {
    "coverage_iou",        "coverage_differ_percent", "normal_mean_degrees", "normal_p99_degrees",
    "normal_max_degrees",  "depth_rel_mean",          "depth_rel_max",       "rmse",
    "psnr",                "fail_percent"};
inline constexpr const char* kComparedRenderers[] = {"povray", "blender"};

// [harness]: how the comparison harness exports this scene, where its defaults would be too
// slow (a fractal distance costs microseconds per sample) or too coarse. 0: the default.
struct HarnessSettings {
  int voxel_divisions = 0;  // Blender: voxel size = the bounds' longest side / this
  int pov_samples = 0;      // POV-Ray df3 samples along the longest side (fields with no function form)
};

class Rifs;

struct Scene {
  std::string path, title, description;
  std::map<std::string, std::shared_ptr<const Rifs>> systems;  // [ifs.NAME]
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
};

// Throws SceneError for anything wrong with the file.
Scene load_scene(const std::string& path);
Scene parse_scene(const std::string& text, const std::string& path);

// Default limits that protect the machine; a scene cannot exceed them.
inline constexpr int kMaxImageSide = 16384;
inline constexpr std::size_t kMaxSceneBytes = std::size_t(16) << 20;  // a scene file's size

}  // namespace asperity
