#include "harness/voxel_study.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "asperity/blender/blender_export.h"
#include "asperity/render/renderer.h"

namespace asperity::harness {

std::vector<double> default_study_voxels(const Scene& scene) {
  const double side =
      std::max({scene.bounds.size().x, scene.bounds.size().y, scene.bounds.size().z});
  return {side / 64, side / 128, side / 256};
}

std::vector<VoxelStudyRow> voxel_study(const Scene& scene, const std::vector<double>& voxels,
                                       int width, int height,
                                       const std::function<void(const VoxelStudyRow&)>& row) {
  if (!scene.surface) throw std::invalid_argument("the scene has no surface");
  for (double v : voxels)
    if (!(v > 0)) throw std::invalid_argument("voxel sizes must be positive");
  RenderOptions ro = render_options(scene, *scene.surface);
  ro.width = width, ro.height = height;
  const RenderResult ours = render(*scene.surface, scene.view(), ro);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("asperity-voxel-study-" + std::to_string(getpid()));
  std::vector<VoxelStudyRow> rows;
  for (double v : voxels) {
    BlenderExportOptions o;
    o.voxel_size = v;
    o.modes = {Mode::Normal};
    o.width = width, o.height = height;
    const BlenderExport e = export_blender(scene, scene.render.field, o, dir.string(), "study");
    const BlenderRun b = run_blender(e);
    rows.push_back({v, e.vdb_stats.active_voxels, e.vdb_stats.seconds, b.wall_seconds,
                    compare_normals(ours.image, b.images.at(Mode::Normal))});
    if (row) row(rows.back());
  }
  std::filesystem::remove_all(dir);
  return rows;
}

}  // namespace asperity::harness
