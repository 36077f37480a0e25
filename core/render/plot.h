// 2-D slices of fields as pictures: colour by sign and value, evenly spaced contour lines,
// the zero set drawn bold. Several fields become panels side by side (Figure 1).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>
#include "asperity/field/field.h"
#include "asperity/image/image.h"

#include "asperity/math/vec.h"

namespace asperity {

// [plot] of a scene file.
struct PlotSettings {
  std::vector<std::string> fields;  // panels, side by side
  std::string plane = "xy";         // the two world axes of the slice: xy, xz or yz
  double slice = 0;                 // the third coordinate
  double min[2] = {-2, -2}, max[2] = {2, 2};
  int width = 256, height = 256;  // of one panel; without `size`, height keeps pixels square
  double contour_spacing = 0.1;
  // Rays to sphere trace across the slice, drawn with their steps (Figure 3): origin and
  // direction in the plot's two coordinates.
  std::vector<std::array<double, 4>> rays;
  // A point whose membership test against a fractal panel's ball hierarchy is drawn: every
  // ball the depth-first search examines, green if it holds the point (Figure 2).
  std::optional<std::array<double, 2>> membership;
  int membership_depth = 5;
  // Only the sign: white where the field is below 0, black elsewhere, no contours, rays or
  // membership (the image of Fidget's renders and the Prospero challenge).
  bool sign = false;
};

// One panel per field, at the settings' slice plane, region and size; a gap between panels.
// The settings' rays are sphere traced within `bounds` and drawn with their steps: the
// unbounding circle of radius f/λ at each step, the ray, and the hit (Figure 3).
Image plot_fields(const std::vector<Field>& fields, const PlotSettings& settings,
                  const Box& bounds);

}  // namespace asperity
