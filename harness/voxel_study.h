// How Blender's render of the VDB export approaches asperity's as the voxel shrinks: the
// scene exported and rendered in Blender (Volume to Mesh) at several voxel sizes, each
// compared with asperity's sphere-traced normals.
#pragma once

#include <functional>
#include <vector>

#include "asperity/image/compare.h"
#include "asperity/scene/scene.h"

namespace asperity::harness {

struct VoxelStudyRow {
  double voxel = 0;
  long active_voxels = 0;
  double export_seconds = 0, blender_seconds = 0;
  NormalAgreement agreement;
};

// The voxel sizes by default: the bounds' longest side / 64, 128, 256.
std::vector<double> default_study_voxels(const Scene& scene);
// Calls `row` as each voxel size finishes (they take seconds to minutes each). Throws
// std::invalid_argument for a scene without a surface or a voxel size that is not positive.
std::vector<VoxelStudyRow> voxel_study(const Scene& scene, const std::vector<double>& voxels,
                                       int width, int height,
                                       const std::function<void(const VoxelStudyRow&)>& row = {});

}  // namespace asperity::harness
