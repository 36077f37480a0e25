// Field → Blender 3.4: the VDB (vdb/vdb_writer.h), the Python script that sets up asperity's
// camera, light and material and renders it headless, and the JSON of parameters that the
// script reads (so no string from a scene is ever part of the code Blender runs).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "asperity/image/image.h"
#include "asperity/image/pixels.h"
#include "asperity/mesh_formats/mesh_writer.h"
#include "asperity/scene/scene.h"
#include "asperity/vdb/vdb_writer.h"

namespace asperity {

struct BlenderExportOptions {
  double voxel_size = 0.01;
  // surface (Volume to Mesh on the VDB's level set) | mesh (asperity's dual-contoured mesh,
  // its exact normals as custom split normals) | volume (Principled Volume on the fog)
  std::string blender_mode = "surface";
  double cell = 0;  // mesh: the cell size; 0 = the voxel size
  // The modes to render, each of shaded, normal and depth (normal and depth: flat, for
  // comparison), all in one Blender run: the scene is built once.
  std::vector<Mode> modes{Mode::Shaded};
  int width = 256, height = 256;
  int samples = 1;  // Cycles samples; sample 0 is the pixel centre
  // An existing VDB of this field (from `asperity export vdb` at the same voxel size) to render
  // instead of sampling the field again, so that several modes share one export.
  std::string vdb_file;
  std::string mesh_file;  // the same for the mesh (a .ply from `asperity export mesh`)
};

struct BlenderExport {
  // Paths: the VDB (surface and volume modes) or the mesh (mesh mode), the script, its
  // parameters, and the EXR it renders in each mode (<stem>-blender-<mode>.exr; the volume
  // mode's: <stem>-blender-volume.exr).
  std::string vdb, mesh, script, params;
  std::vector<std::pair<Mode, std::string>> outputs;  // in the order of the options' modes
  VdbExportStats vdb_stats;                           // when the VDB was written here
  MeshExportStats mesh_stats;                         // when the mesh was
};

// Writes <dir>/<stem>.vdb (or <dir>/<stem>.ply in mesh mode), <dir>/render.py and
// <dir>/<stem>.blender.json.
BlenderExport export_blender(const Scene& scene, const std::string& field_name,
                             const BlenderExportOptions& options, const std::string& dir,
                             const std::string& stem);

struct BlenderRun {
  // Per mode, R G B A: shaded colour, normal·½ + ½, or the ray length in R (depth).
  std::map<Mode, Image> images;
  double wall_seconds = 0, cpu_seconds = 0;
  std::string log;
};

class BlenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Runs `blender -b --factory-startup --python-exit-code 1 --python render.py -- params.json
// TEMPORARY...` and renames the images it writes into place (exported.outputs) once Blender
// has succeeded. Throws BlenderError with Blender's last lines when it is missing, fails or times
// out.
BlenderRun run_blender(const BlenderExport& exported, double timeout_seconds = 600,
                       const std::string& executable = "blender");

}  // namespace asperity
