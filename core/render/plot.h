// 2-D slices of fields as pictures: colour by sign and value, evenly spaced contour lines,
// the zero set drawn bold. Several fields become panels side by side (Figure 1).
#pragma once

#include "field/field.h"
#include "render/image.h"
#include "scene/scene.h"

namespace asperity {

// One panel per field, at the settings' slice plane, region and size; a gap between panels.
// The settings' rays are sphere traced within `bounds` and drawn with their steps: the
// unbounding circle of radius f/λ at each step, the ray, and the hit (Figure 3).
Image plot_fields(const std::vector<Field>& fields, const PlotSettings& settings, const Box& bounds);

}  // namespace asperity
