// asperity voxel-study scene.toml: Blender at several voxel sizes against asperity's render
// (harness/voxel_study.h), a table row as each finishes.
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "cli/commands.h"
#include "harness/voxel_study.h"

namespace asperity::cli {

std::vector<Command> add_voxel_study(CLI::App& app) {
  struct Args {
    std::string scene;
    std::vector<double> voxels;
    std::vector<int> size;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("voxel-study",
                         "render the scene in Blender at several voxel sizes and report "
                         "how its difference from asperity's render falls");
  cmd->add_option("scene", a->scene, "scene file (.toml)")->required();
  cmd->add_option("--voxels", a->voxels,
                  "voxel sizes (default: the bounds' longest side / 64, 128, 256)");
  cmd->add_option("--size", a->size, "image size: W H (default 128 128)")->expected(2);
  return {{cmd, [a] {
             const Scene scene = load_cli_scene(a->scene);
             check_size(a->size);
             const int w = a->size.empty() ? 128 : a->size[0],
                       h = a->size.empty() ? 128 : a->size[1];
             const std::vector<double> voxels =
                 a->voxels.empty() ? harness::default_study_voxels(scene) : a->voxels;
             std::printf("%s: Blender (Volume to Mesh) against asperity's sphere tracer, %dx%d\n",
                         a->scene.c_str(), w, h);
             std::printf("%10s %14s %9s %10s %12s %14s %14s\n", "voxel", "active voxels",
                         "export s", "blender s", "coverage %", "normal mean deg", "normal median");
             try {
               harness::voxel_study(scene, voxels, w, h, [](const harness::VoxelStudyRow& r) {
                 std::printf("%10.5f %14ld %9.2f %10.2f %12.3f %14.3f %14.3f\n", r.voxel,
                             r.active_voxels, r.export_seconds, r.blender_seconds,
                             100 * r.agreement.coverage_mismatch, r.agreement.mean_degrees,
                             r.agreement.median_degrees);
                 std::fflush(stdout);
               });
             } catch (const std::invalid_argument& e) {
               throw UsageError(e.what());
             }
             return 0;
           }}};
}

}  // namespace asperity::cli
