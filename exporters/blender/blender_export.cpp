#include "asperity/blender/blender_export.h"

#include <algorithm>
#include <functional>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>

#include "asperity/render/camera.h"
#include "asperity/util/files.h"
#include "asperity/util/process.h"
#include "blender/render_script.h"  // generated

namespace asperity {

namespace {

nlohmann::json vec(Vec3 v) { return {v.x, v.y, v.z}; }

}  // namespace

BlenderExport export_blender(const Scene& scene, const std::string& field_name,
                             const BlenderExportOptions& o, const std::string& dir,
                             const std::string& stem) {
  namespace fs = std::filesystem;
  if (o.blender_mode != "surface" && o.blender_mode != "mesh" && o.blender_mode != "volume")
    throw std::invalid_argument("blender mode must be surface, mesh or volume, not '" +
                                o.blender_mode + "'");
  if (o.modes.empty()) throw std::invalid_argument("no mode to render in Blender");
  for (Mode m : o.modes)
    if (m == Mode::Evals || m == Mode::Status || m == Mode::Volume)
      throw std::invalid_argument(std::string("Blender has no ") + mode_name(m) +
                                  " mode (shaded, normal or depth)");
  for (std::size_t i = 0; i < o.modes.size(); ++i)
    if (std::find(o.modes.begin(), o.modes.begin() + long(i), o.modes[i]) !=
        o.modes.begin() + long(i))
      throw std::invalid_argument(std::string("the mode ") + mode_name(o.modes[i]) +
                                  " is asked for twice");
  fs::create_directories(dir);
  const fs::path base = fs::absolute(dir);
  BlenderExport e;
  e.vdb = (base / (stem + ".vdb")).string();
  e.script = (base / "render.py").string();
  e.params = (base / (stem + ".blender.json")).string();
  // (a volume render is the medium's light: the one image, named for the volume mode)
  const std::vector<Mode> modes =
      o.blender_mode == "volume" ? std::vector<Mode>{Mode::Volume} : o.modes;
  for (Mode m : modes)
    e.outputs.push_back({m, (base / (stem + "-blender-" + mode_name(m) + ".exr")).string()});

  // The volume mode's medium, for the VDB's density grid and the script's shader.
  const std::optional<Medium> medium =
      o.blender_mode == "volume" ? std::optional(scene_medium(scene)) : std::nullopt;
  if (o.blender_mode == "mesh") {
    e.vdb.clear();
    if (!o.mesh_file.empty()) {
      if (!fs::is_regular_file(o.mesh_file))
        throw std::invalid_argument("no mesh file '" + o.mesh_file + "'");
      e.mesh = fs::absolute(o.mesh_file).string();
    } else {
      e.mesh = (base / (stem + ".ply")).string();
      MeshOptions mo;
      mo.cell = o.cell > 0 ? o.cell : o.voxel_size;
      e.mesh_stats = export_mesh(scene.fields.at(field_name), scene.bounds, mo, e.mesh);
    }
  } else if (!o.vdb_file.empty()) {
    if (!fs::is_regular_file(o.vdb_file))
      throw std::invalid_argument("no VDB file '" + o.vdb_file + "'");
    e.vdb = fs::absolute(o.vdb_file).string();
  } else {
    VdbExportOptions vo;
    vo.voxel_size = o.voxel_size;
    vo.scene = scene.path;
    vo.field = field_name;
    if (medium) vo.medium = *medium;
    e.vdb_stats = export_vdb(scene.fields.at(field_name), scene.bounds, vo, e.vdb);
  }

  const Camera& c = scene.camera;
  const Light& l = scene.light;
  nlohmann::json p = {
      {"vdb", e.vdb},
      {"mesh", e.mesh},
      {"grid", o.blender_mode == "surface" ? "surface" : "density"},
      {"outputs",
       [&] {
         nlohmann::json paths = nlohmann::json::array();
         for (const auto& out : e.outputs) paths.push_back(out.second);
         return paths;
       }()},
      {"width", o.width},
      {"height", o.height},
      {"samples", o.samples},
      {"modes",
       [&] {
         nlohmann::json names = nlohmann::json::array();
         for (const auto& out : e.outputs) names.push_back(mode_name(out.first));
         return names;
       }()},
      {"blender_mode", o.blender_mode},
      {"voxel_size", o.voxel_size},
      {"camera",
       {{"eye", vec(c.eye)},
        {"look_at", vec(c.look_at)},
        {"up", vec(c.up)},
        {"fov_degrees", c.fov_degrees},
        {"orthographic", c.orthographic},
        {"ortho_width", c.ortho_width},
        // asperity's primary rays' frame (render/camera.h), as Blender's camera matrix.
        {"matrix", camera_to_world(c)}}},
      {"light",
       {{"directional", l.directional},
        {"direction", vec(l.direction)},
        {"position", vec(l.position)},
        {"intensity", l.intensity},
        {"ambient", l.ambient},
        {"shadows", l.shadows}}},
      {"material", {{"color", vec(scene.material.color)}}},
  };
  if (medium) {
    const Medium& m = *medium;
    p["medium"] = {{"scale", m.scale},
                   {"color", vec(m.color)},
                   {"absorption_color", vec(m.absorption_color)},
                   {"emission_color", vec(m.emission_color)},
                   {"emission", m.emission}};
  }
  write_file_atomically(e.params, p.dump(2) + "\n");
  write_file_atomically(e.script, kBlenderScript);
  return e;
}

BlenderRun run_blender(const BlenderExport& e, double timeout_seconds,
                       const std::string& executable) {
  namespace fs = std::filesystem;
  // Blender renders to temporary names (the script's arguments after the parameters), each
  // renamed into place when it has succeeded: a render killed or failed mid-way leaves the
  // earlier images intact.
  ProcessResult p;
  std::vector<std::string> temporaries;
  const std::function<void(std::size_t)> through = [&](std::size_t k) {
    if (k < e.outputs.size()) {
      write_through_temporary(e.outputs[k].second, [&](const std::string& temporary) {
        temporaries.push_back(temporary);
        through(k + 1);
      });
      return;
    }
    std::vector<std::string> argv = {
        executable, "-b",    "--factory-startup", "--python-exit-code", "1", "--python", e.script,
        "--",       e.params};
    argv.insert(argv.end(), temporaries.begin(), temporaries.end());
    p = run_process(argv, fs::path(e.script).parent_path().string(), timeout_seconds);
    if (const std::string failure =
            renderer_failure(p, "Blender", executable, e.script, timeout_seconds, 10);
        !failure.empty())
      throw BlenderError(failure);
  };
  through(0);
  BlenderRun r;
  r.wall_seconds = p.wall_seconds;
  r.cpu_seconds = p.cpu_seconds;
  r.log = p.output;
  for (const auto& [mode, path] : e.outputs) r.images.emplace(mode, read_image(path));
  return r;
}

}  // namespace asperity
