// 2-D slices of fields as pictures: colour by sign and value, evenly spaced contour lines,
// the zero set drawn bold. Several fields become panels side by side (Figure 1).
#pragma once

#include "field/field.h"
#include "render/image.h"
#include "scene/scene.h"

namespace asperity {

// One panel per field, at the settings' slice plane, region and size; a gap between panels.
Image plot_fields(const std::vector<Field>& fields, const PlotSettings& settings);

}  // namespace asperity
