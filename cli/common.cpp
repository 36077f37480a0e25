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
          {"blocks_sampled", s.blocks_sampled}};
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
               "blocks skipped)\n",
               path.c_str(), s.active_voxels, s.file_bytes / 1e6, s.seconds, s.samples,
               s.blocks_skipped, s.blocks_skipped + s.blocks_sampled);
}

}  // namespace asperity::cli
