// Field → OpenVDB: a narrow-band level set (class GRID_LEVEL_SET, named "surface") and, given
// a medium (render/volume.h), its density sampled as a fog volume named "density" (what
// Blender's Principled Volume reads), both at one voxel size over the scene bounds. Sparse in
// work, not only in storage: for the level set, cubes of voxels (from 8³, the leaf size, down
// to 2³) whose centre is farther from the surface than the cube's reach (by the Lipschitz
// bound) are never sampled, and the signed flood fill marks them inside or outside; for the
// density, 8³ blocks whose density interval is ≤ 0 are never sampled (they hold none).
// OpenVDB places voxel (i, j, k) at index position (i, j, k) (docs/renderers.md); the file keeps
// that convention, and the Blender side corrects its half-voxel offset.
#pragma once

#include <string>

#include <optional>

#include "asperity/field/field.h"
#include "asperity/math/vec.h"
#include "asperity/render/volume.h"

namespace asperity {

struct VdbExportOptions {
  double voxel_size = 0.01;
  int half_width = 3;          // narrow band, in voxels
  long max_voxels = 1L << 31;  // of the dense equivalent grid: a guard for the machine
  std::string scene, field;    // recorded as grid metadata
  // The density grid's medium: its clamped density is sampled at the voxel centres; the
  // grid's metadata carries its scale and colours and the sampled range.
  std::optional<Medium> medium;
};

struct VdbExportStats {
  long active_voxels = 0;
  long samples = 0;                             // field evaluations
  long blocks_skipped = 0, blocks_sampled = 0;  // 8³ blocks with no voxel in the band, and the rest
  long density_voxels = 0, density_samples = 0;  // the density grid's active voxels, evaluations
  double seconds = 0;
  long file_bytes = 0;
};

// Writes `path` (through a temporary file renamed into place). Throws std::invalid_argument
// for an impossible request (voxel count, a field without a finite Lipschitz bound).
VdbExportStats export_vdb(const Field& f, const Box& bounds, const VdbExportOptions& options,
                          const std::string& path);

}  // namespace asperity
