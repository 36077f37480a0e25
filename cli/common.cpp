#include <cmath>
#include <cstdio>

#include "asperity/util/files.h"
#include "cli/commands.h"

namespace asperity::cli {

void check_size(const std::vector<int>& size) {
  if (!size.empty() && (size.size() != 2 || size[0] < 1 || size[1] < 1 || size[0] > kMaxImageSide ||
                        size[1] > kMaxImageSide))
    throw UsageError("--size takes a width and a height from 1 to " +
                     std::to_string(kMaxImageSide));
}

void write_stats(const std::string& path, const nlohmann::json& stats) {
  if (!path.empty()) write_file_atomically(path, stats.dump(2) + "\n");
}

nlohmann::json vdb_stats_json(const VdbExportStats& s) {
  return {{"active_voxels", s.active_voxels},
          {"file_bytes", s.file_bytes},
          {"seconds", s.seconds},
          {"field_evaluations", s.samples},
          {"blocks_skipped", s.blocks_skipped},
          {"blocks_sampled", s.blocks_sampled},
          {"density_voxels", s.density_voxels},
          {"density_evaluations", s.density_samples}};
}

const Field& named_field(const Scene& scene, const std::string& name) {
  auto it = scene.fields.find(name);
  if (it == scene.fields.end())
    throw UsageError("--field: the scene has no field named '" + name + "'");
  return it->second;
}

void print_vdb_stats(const std::string& path, const VdbExportStats& s) {
  std::fprintf(stderr,
               "export: %s: %ld active voxels, %.1f MB, %.2f s (%ld field evaluations; %ld of %ld "
               "blocks skipped)%s\n",
               path.c_str(), s.active_voxels, s.file_bytes / 1e6, s.seconds, s.samples,
               s.blocks_skipped, s.blocks_skipped + s.blocks_sampled,
               s.density_voxels
                   ? (", density: " + std::to_string(s.density_voxels) + " voxels").c_str()
                   : "");
}

nlohmann::json mesh_stats_json(double cell, const MeshExportStats& s) {
  const MeshStats& m = s.mesher;
  return {
      {"cell", cell},
      {"grid", {m.grid[0], m.grid[1], m.grid[2]}},
      {"surface_cells", m.surface_cells},
      {"vertices", s.file.vertices},
      {"triangles", s.file.triangles},
      {"feature_vertices", m.feature_vertices},
      {"field_evaluations", m.evaluations},
      {"lipschitz", std::isfinite(m.lipschitz) ? nlohmann::json(m.lipschitz) : nlohmann::json()},
      {"seconds", m.seconds},
      {"file_bytes", s.file.bytes}};
}

void print_mesh_stats(const std::string& path, double cell, const MeshExportStats& s) {
  const MeshStats& m = s.mesher;
  std::fprintf(stderr,
               "mesh: %s: cell %.4g (%ldx%ldx%ld grid), %ld surface cells, %ld vertices, %ld "
               "triangles (%ld vertices on sharp features), %.1f MB, %.2f s (%ld field "
               "evaluations)\n",
               path.c_str(), cell, m.grid[0], m.grid[1], m.grid[2], m.surface_cells,
               s.file.vertices, s.file.triangles, m.feature_vertices, s.file.bytes / 1e6, m.seconds,
               m.evaluations);
}

ParamValues& scene_parameters() {
  static ParamValues values;
  return values;
}

Scene load_cli_scene(const std::string& path) { return load_scene(path, scene_parameters()); }

}  // namespace asperity::cli
