// Sampled export for fields that POV-Ray functions cannot express (or should not): the field
// on a grid over the scene bounds as a POV-Ray density file (df3, 16-bit), and the SDL that
// makes an isosurface of it, placed and sampled as docs/renderers.md measured: sample i of n sits
// at i/n of the unit cube, trilinear interpolation wraps at the far faces (so the grid keeps a
// border of outside values).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/math/vec.h"
#include "asperity/scene/scene.h"

namespace asperity {

struct DensityGrid {
  int nx = 0, ny = 0, nz = 0;
  Vec3 origin;         // world position of sample (0, 0, 0)
  double spacing = 0;  // between samples, world units
  double band = 0;     // field units from the surface to density 0 or 1
  // x fastest; density = value/65535 = clamp(0.5 − f/(2·band)) for a surface, ρ for a medium
  std::vector<std::uint16_t> values;
  long evaluated = 0;  // samples evaluated (the rest lay in blocks proven far from the surface)
};

// Samples f with `resolution` samples along the bounds' longest side (plus a border).
DensityGrid sample_density(const Field& f, const Box& bounds, int resolution);
// A medium's clamped density on the same grid, value = ρ·65535 (`band` 0); blocks proved 0 or 1
// (UniformDensity) are not sampled.
struct Medium;
DensityGrid sample_medium_density(const Medium& medium, const Box& bounds, int resolution);
// The same grid's sizes, placement and band, without its values.
DensityGrid density_layout(const Field& f, const Box& bounds, int resolution);
// Writes the df3 file (big-endian header and voxels) through a temporary file.
void write_df3(const DensityGrid& grid, const std::string& path);
DensityGrid read_df3(const std::string& path);  // values and sizes only
// The isosurface SDL for the grid written as `df3_name` (a file name in the .pov's folder).
std::string df3_isosurface_function(const DensityGrid& grid, const std::string& df3_name);
// The function F_sampled_density(x, y, z) of the grid's density (media), the same placement.
std::string df3_density_function(const DensityGrid& grid, const std::string& df3_name);

}  // namespace asperity
