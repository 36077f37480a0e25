// asperity export pov|vdb|blender scene.toml -o DIR: the scene for POV-Ray (isosurface
// functions or a sampled df3), as an OpenVDB file, or as the VDB and a script for Blender; with
// --render, the renderer run on it. asperity export mesh scene.toml -o FILE: the surface as a
// dual-contoured mesh file.
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "asperity/blender/blender_export.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/mesh/dual_contour.h"
#include "asperity/mesh_formats/mesh_writer.h"
#include "asperity/noise/fbm.h"
#include "asperity/povray/df3.h"
#include "asperity/povray/pov_runner.h"
#include "asperity/povray/pov_writer.h"
#include "asperity/util/files.h"
#include "asperity/vdb/vdb_writer.h"
#include "cli/commands.h"

namespace asperity::cli {

namespace {

struct ExportArgs {
  std::string scene, out, field, mode = "shaded", blender_mode = "surface", stats;
  std::vector<std::string> blender_modes{"shaded"};  // rendered in one Blender run
  // samples or a mesh of an earlier export to use instead of sampling again
  std::string reuse_df3, reuse_vdb, reuse_mesh;
  // A deliberately broken export, for the harness's own test that it catches one:
  // mirror-camera (POV-Ray: the handedness bug), half-voxel (Blender: the offset bug).
  std::string fault;
  std::vector<int> size;
  bool render = false;
  int pov_threads = 0;  // POV-Ray's +WT; 0 = its default
  int sampled = 0;
  int samples = 0;          // Blender: Cycles samples; 0 = 1 for surfaces, 64 for volumes
  int media_samples = 0;    // POV-Ray: media samples per ray (--mode volume); 0 = 64
  int regions = 0;          // POV-Ray: PovExportOptions::regions
  double max_gradient = 0;  // POV-Ray: given instead of (or where there is no) proved bound
  double voxel = 0.01;
  double cell = 0;       // mesh: 0 = the bounds' longest side / 256
  double max_error = 0;  // mesh: instead of a cell, the distance its vertices may stray
  bool quiet = false;
};

// The scene as a broken volume export would see it (--fault half-voxel: the field moved by half
// a voxel along every axis, the offset bug the Blender side must undo), or as it is.
// Every gradient noise of f with its lattice shifted by 101 cells along x: the pattern of
// another seed.
Field reseeded(const Field& f, std::map<const Node*, Field>& done) {
  if (auto it = done.find(f.id()); it != done.end()) return it->second;
  Field r = f;
  if (const Primitive* p = f.primitive(); p && p->name() == "gradient_noise") {
    const Vec3 shift = p->arguments().vector("shift");
    r = gradient_noise_field({(int(shift.x) + 101) % 289, int(shift.y), int(shift.z)});
  } else if (!f.children().empty()) {
    std::vector<Field> children;
    for (const Field& c : f.children()) children.push_back(reseeded(c, done));
    r = Field::make(f.op(), children, f.params());
  }
  return done[f.id()] = r;
}

// Broken volume exports: --fault density-x2, the medium twice as dense as the scene says;
// --fault density-seed, its noise of another seed.
bool is_density_fault(const std::string& fault) {
  return fault == "density-x2" || fault == "density-seed";
}
Scene with_density_fault(const Scene& scene, const std::string& fault) {
  Scene s = scene;
  if (fault == "density-x2") {
    s.volume.scale = 2 * scene_medium(scene).scale;
  } else {
    std::map<const Node*, Field> done;
    if (s.volume.density)
      s.volume.density = reseeded(*s.volume.density, done);
    else if (s.surface)
      s.surface = reseeded(*s.surface, done);  // the default density is a shell of it
  }
  return s;
}

Scene with_voxel_fault(const Scene& scene, const std::string& field_name, const ExportArgs& a) {
  if (a.fault.empty()) return scene;
  if (is_density_fault(a.fault)) return with_density_fault(scene, a.fault);
  if (a.fault != "half-voxel")
    throw UsageError("--fault for a volume export: half-voxel, not '" + a.fault + "'");
  Scene s = scene;
  const double d = a.voxel / 2;
  const auto shifted = [d](const Field& f) {
    return remap(f, Field::x() - d, Field::y() - d, Field::z() - d);
  };
  s.fields[field_name] = shifted(scene.fields.at(field_name));
  if (field_name == scene.render.field) s.surface = s.fields[field_name];
  if (s.volume.density) s.volume.density = shifted(*s.volume.density);  // the medium moves too
  return s;
}

int export_vdb_cmd(const ExportArgs& a) {
  const std::string& path = a.scene;
  std::string out_dir = a.out;
  const Scene scene = load_cli_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  named_field(scene, field_name);
  const Scene exported = with_voxel_fault(scene, field_name, a);
  const Field f = exported.fields.at(field_name);
  if (out_dir.empty()) out_dir = ".";
  std::filesystem::create_directories(out_dir);
  const std::string vdb =
      (std::filesystem::path(out_dir) / (safe_file_stem(path) + ".vdb")).string();
  VdbExportOptions o;
  o.voxel_size = a.voxel;
  o.scene = path;
  o.field = field_name;
  try {
    o.medium = scene_medium(exported);  // the density grid: [volume]'s, or a soft shell
  } catch (const std::invalid_argument&) {
    // a scene without a surface or a density: the level set alone
  }
  try {
    const VdbExportStats st = export_vdb(f, scene.bounds, o, vdb);
    print_vdb_stats(vdb, st);
    write_stats(a.stats, {{"export", vdb_stats_json(st)}, {"voxel_size", a.voxel}, {"vdb", vdb}});
  } catch (const std::invalid_argument& e) {
    throw UsageError(path + ": " + e.what());
  }
  return 0;
}

int export_mesh_cmd(const ExportArgs& a) {
  const std::string& path = a.scene;
  const Scene scene = load_cli_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  named_field(scene, field_name);
  const std::string out = a.out.empty() ? safe_file_stem(path) + ".ply" : a.out;
  const Field& surface = scene.fields.at(field_name);
  MeshOptions o;
  o.cell = a.cell > 0        ? a.cell
           : a.max_error > 0 ? a.max_error / kMeshReachInCells
                             : default_mesh_cell(surface, scene.bounds);
  if (const double step = resolving_step(surface, scene.bounds); o.cell > step)
    std::fprintf(stderr,
                 "mesh: warning: cell %.4g cannot resolve the field's finest detail (wavelength "
                 "%.4g); --cell %.4g or less would\n",
                 o.cell, 2 * step, step);
  ExportArgs shifted = a;
  shifted.voxel = o.cell;  // --fault half-voxel: half a cell
  const Field f = with_voxel_fault(scene, field_name, shifted).fields.at(field_name);
  o.progress = !a.quiet;
  MeshExportStats st;
  try {
    st = export_mesh(f, scene.bounds, o, out);
  } catch (const std::invalid_argument& e) {
    throw UsageError(path + ": " + e.what());
  } catch (const MeshWriteError& e) {
    throw UsageError(e.what());
  }
  print_mesh_stats(out, o.cell, st);
  write_stats(a.stats, {{"mesh", out}, {"export", mesh_stats_json(o.cell, st)}});
  return 0;
}

int export_blender_cmd(const ExportArgs& a) {
  const std::string& path = a.scene;
  std::string out_dir = a.out;
  const Scene scene = load_cli_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  named_field(scene, field_name);
  check_size(a.size);
  BlenderExportOptions o;
  o.voxel_size = a.voxel;
  o.vdb_file = a.reuse_vdb;
  o.mesh_file = a.reuse_mesh;
  o.cell = a.cell;
  if ((!a.reuse_vdb.empty() || !a.reuse_mesh.empty()) && !a.fault.empty() &&
      !is_density_fault(a.fault))
    throw UsageError("--fault changes the field: it cannot reuse a --vdb or --mesh");
  o.blender_mode = a.blender_mode;
  if (!a.reuse_mesh.empty() && o.blender_mode != "mesh")
    throw UsageError("--mesh is for --blender-mode mesh");
  if (!a.reuse_vdb.empty() && o.blender_mode == "mesh")
    throw UsageError("--vdb is for --blender-mode surface or volume");
  try {
    o.modes.clear();
    for (const std::string& m : a.blender_modes) o.modes.push_back(parse_mode(m, kComparedModes));
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--mode: ") + e.what());
  }
  if (o.blender_mode == "volume" && o.modes != std::vector<Mode>{Mode::Shaded})
    throw UsageError("--blender-mode volume renders the medium's light alone: no --mode");
  o.width = a.size.empty() ? scene.render.width : a.size[0];
  o.height = a.size.empty() ? scene.render.height : a.size[1];
  o.samples = a.samples > 0 ? a.samples : o.blender_mode == "volume" ? 64 : 1;
  if (out_dir.empty()) out_dir = ".";
  const Scene exported = with_voxel_fault(scene, field_name, a);
  BlenderExport e;
  try {
    e = export_blender(exported, field_name, o, out_dir, safe_file_stem(path));
  } catch (const std::invalid_argument& err) {
    throw UsageError(path + ": " + err.what());
  }
  const bool meshed = o.blender_mode == "mesh" && a.reuse_mesh.empty(),
             sampled = o.blender_mode != "mesh" && a.reuse_vdb.empty();
  if (meshed) print_mesh_stats(e.mesh, o.cell > 0 ? o.cell : o.voxel_size, e.mesh_stats);
  if (sampled) print_vdb_stats(e.vdb, e.vdb_stats);
  std::fprintf(stderr,
               "export: %s and %s\nrender: blender -b --factory-startup --python-exit-code 1 "
               "--python %s -- %s\n",
               e.script.c_str(), e.params.c_str(), e.script.c_str(), e.params.c_str());
  nlohmann::json images;
  for (const auto& [mode, image] : e.outputs) images[mode_name(mode)] = image;
  nlohmann::json stats = {{"voxel_size", a.voxel}, {"images", images}};
  if (meshed) stats["export"] = mesh_stats_json(o.cell > 0 ? o.cell : o.voxel_size, e.mesh_stats);
  if (sampled) stats["export"] = vdb_stats_json(e.vdb_stats);
  if (a.render) {
    const BlenderRun r = run_blender(e);
    for (const auto& out : e.outputs) std::fprintf(stderr, "blender: %s\n", out.second.c_str());
    std::fprintf(stderr, "blender: %zu image%s in %.2f s\n", e.outputs.size(),
                 e.outputs.size() == 1 ? "" : "s", r.wall_seconds);
    stats["blender"] = {{"wall_seconds", r.wall_seconds}, {"cpu_seconds", r.cpu_seconds}};
  }
  write_stats(a.stats, stats);
  return 0;
}

int export_pov(const ExportArgs& a) {
  const std::string& path = a.scene;
  std::string out_dir = a.out;
  const Scene scene = load_cli_scene(path);
  const std::string field_name = a.field.empty() ? scene.render.field : a.field;
  named_field(scene, field_name);
  PovExportOptions o;
  try {
    o.mode = parse_mode(a.mode, kPovModes);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--mode: ") + e.what());
  }
  check_size(a.size);
  o.width = a.size.empty() ? scene.render.width : a.size[0];
  o.height = a.size.empty() ? scene.render.height : a.size[1];
  const std::string stem = safe_file_stem(path);
  o.sampled_resolution = a.sampled;
  if (a.regions > 0 && (a.sampled || o.mode == Mode::Volume))
    throw UsageError("--regions is for a surface exported as functions");
  o.regions = a.regions;
  o.max_gradient = a.max_gradient;
  if (a.media_samples > 0) {
    if (o.mode != Mode::Volume) throw UsageError("--media-samples is for --mode volume");
    o.media_samples = a.media_samples;
  }
  if (a.fault == "mirror-camera")
    o.test_mirror_camera = true;
  else if (is_density_fault(a.fault) && o.mode != Mode::Volume)
    throw UsageError("--fault " + a.fault + " is for --mode volume");
  else if (!a.fault.empty() && !is_density_fault(a.fault))
    throw UsageError("--fault for pov: mirror-camera, density-x2 or density-seed, not '" + a.fault +
                     "'");
  o.df3_file = stem + ".df3";
  std::string text;
  DensityGrid grid, earlier;
  if (!a.reuse_df3.empty()) {
    if (!a.sampled)
      throw UsageError("--df3 goes with --sampled N (the resolution it was sampled at)");
    if (o.mode == Mode::Volume) throw UsageError("--df3 is for surfaces; a volume samples its own");
    try {
      earlier = read_df3(a.reuse_df3);
    } catch (const std::runtime_error& e) {
      throw UsageError("--df3: " + std::string(e.what()));
    }
    o.samples = &earlier;
  }
  try {
    text = export_pov_scene(is_density_fault(a.fault) ? with_density_fault(scene, a.fault) : scene,
                            field_name, o, &grid);
  } catch (const std::invalid_argument& e) {
    throw UsageError(path + ": cannot export field '" + field_name + "': " + e.what());
  }
  if (out_dir.empty()) out_dir = ".";
  std::filesystem::create_directories(out_dir);
  const std::filesystem::path pov = std::filesystem::path(out_dir) / (stem + ".pov");
  if (a.sampled) {
    write_df3(grid, (std::filesystem::path(out_dir) / o.df3_file).string());
    std::fprintf(stderr, "export: %s (%dx%dx%d samples, %ld evaluated)\n", o.df3_file.c_str(),
                 grid.nx, grid.ny, grid.nz, grid.evaluated);
  }
  write_file_atomically(pov.string(), text);
  std::fprintf(stderr, "export: %s (%s mode, %dx%d)\n", pov.c_str(), mode_name(o.mode), o.width,
               o.height);
  nlohmann::json stats = {{"export", a.sampled ? "sampled" : "functions"},
                          {"mode", mode_name(o.mode)}};
  if (a.sampled)
    stats["df3"] = {{"samples", {grid.nx, grid.ny, grid.nz}},
                    {"field_evaluations", grid.evaluated}};
  if (a.render) {
    const std::filesystem::path png = std::filesystem::path(out_dir) / (stem + ".png");
    const PovRun run =
        run_povray(pov.string(), png.string(), o.width, o.height, {.threads = a.pov_threads});
    std::fprintf(
        stderr, "povray: %s, trace %.2f s, %.2f CPU-s on %d threads, %ld function VM calls%s\n",
        png.c_str(), run.stats.trace_seconds, run.stats.cpu_seconds, run.stats.threads,
        run.stats.function_vm_calls,
        run.stats.holes_warning ? "; WARNING: POV-Ray says the isosurface may contain holes" : "");
    stats["image"] = png.string();
    stats["povray"] = {{"wall_seconds", run.wall_seconds},
                       {"trace_seconds", run.stats.trace_seconds},
                       {"cpu_seconds", run.stats.cpu_seconds},
                       {"threads", run.stats.threads},
                       {"function_vm_calls", run.stats.function_vm_calls},
                       {"isosurface_roots", run.stats.isosurface_roots},
                       {"holes_warning", run.stats.holes_warning}};
  }
  write_stats(a.stats, stats);
  return 0;
}

}  // namespace

std::vector<Command> add_export(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* export_cmd = app.add_subcommand("export", "write the scene for another renderer");
  export_cmd->require_subcommand(1);
  CLI::App* pov =
      export_cmd->add_subcommand("pov",
                                 "a POV-Ray 3.7 scene whose isosurface functions compute "
                                 "asperity's values bit for bit");
  pov->add_option("scene", a->scene, "scene file (.toml)")->required();
  pov->add_option("-o,--output", a->out, "folder to write <scene>.pov into (default: .)");
  pov->add_option("--field", a->field, "field to export as the surface (default: render.field)");
  pov->add_option("--mode", a->mode,
                  "shaded (light and material), normal or depth (flat, for comparison), or "
                  "volume (the scene's [volume] medium as POV-Ray media)");
  pov->add_option("--size", a->size, "image size the export is set up for: W H")->expected(2);
  pov->add_option("--media-samples", a->media_samples,
                  "--mode volume: POV-Ray media samples along each ray's span in the bounds "
                  "(default 64; the error falls as 1/samples)")
      ->check(CLI::Range(1, 100000));
  pov->add_option("--regions", a->regions,
                  "split the bounds into at most N boxes, each an isosurface holding only the "
                  "part of the field that can matter there and stepping by the gradient bound "
                  "proved there (faster in POV-Ray; the root finder's steps then differ from "
                  "--tracer pov's). 1: one isosurface over the bounds; default: 1 unless the "
                  "field has no finite global bound")
      ->check(CLI::Range(1, 4096));
  pov->add_option("--max-gradient", a->max_gradient,
                  "POV-Ray's max_gradient where asperity proves no Lipschitz bound (with "
                  "regions: only in the regions without one). A value you give is not a bound: "
                  "where the field is steeper POV-Ray can miss the surface")
      ->check(CLI::PositiveNumber);
  pov->add_flag("--render", a->render, "also run POV-Ray on it (writes <scene>.png next to it)");
  pov->add_option("--pov-threads", a->pov_threads,
                  "POV-Ray's render threads (default: one per core). Its isosurface ray cache "
                  "carries between the blocks each thread takes, so only --pov-threads 1 gives "
                  "the same image on every run, the one --tracer pov predicts pixel for pixel")
      ->check(CLI::Range(1, 512));
  pov->add_option("--sampled", a->sampled,
                  "sample the field (with --mode volume: the medium's density) into "
                  "<scene>.df3 with N samples along the longest side instead of writing "
                  "functions (any field, fractals included; POV-Ray reads it back trilinearly)")
      ->check(CLI::Range(8, 1024));
  pov->add_option("--df3", a->reuse_df3,
                  "with --sampled: use the samples in this df3 file (from an earlier "
                  "export at the same resolution) instead of sampling again");
  pov->add_option("--stats", a->stats,
                  "also write the export's and POV-Ray's numbers to this JSON file");
  pov->add_option("--fault", a->fault)->group("");  // hidden: the harness's self-test

  CLI::App* vdb =
      export_cmd->add_subcommand("vdb",
                                 "an OpenVDB file: a level set named 'surface' and a fog "
                                 "volume named 'density' (the scene's [volume] density, "
                                 "sampled; without one a soft shell of the surface)");
  vdb->add_option("scene", a->scene, "scene file (.toml)")->required();
  vdb->add_option("-o,--output", a->out, "folder to write <scene>.vdb into (default: .)");
  vdb->add_option("--field", a->field, "field to export (default: render.field)");
  vdb->add_option("--voxel", a->voxel, "voxel size in scene units (default 0.01)")
      ->check(CLI::PositiveNumber);
  vdb->add_option("--stats", a->stats, "also write the export's numbers to this JSON file");
  vdb->add_option("--fault", a->fault)->group("");  // hidden: the harness's self-test

  CLI::App* blender =
      export_cmd->add_subcommand("blender",
                                 "the VDB plus a Blender 3.4 script that renders it "
                                 "headless with asperity's camera");
  blender->add_option("scene", a->scene, "scene file (.toml)")->required();
  blender->add_option("-o,--output", a->out, "folder to write into (default: .)");
  blender->add_option("--field", a->field, "field to export (default: render.field)");
  blender->add_option("--voxel", a->voxel, "voxel size in scene units (default 0.01)")
      ->check(CLI::PositiveNumber);
  blender->add_option("--blender-mode", a->blender_mode,
                      "surface (Blender's Volume to Mesh of the VDB's level set), mesh "
                      "(asperity's dual-contoured mesh with its exact normals) or volume (fog)");
  blender
      ->add_option("--samples", a->samples,
                   "Cycles samples per pixel (default: 1 for surfaces, whose sample 0 is "
                   "the pixel centre; 64 for volumes, whose scattering is sampled)")
      ->check(CLI::Range(1, 65536));
  blender->add_option("--cell", a->cell, "mesh: cell size in scene units (default: --voxel)")
      ->check(CLI::PositiveNumber);
  blender->add_option("--mesh", a->reuse_mesh,
                      "mesh: render this .ply (from `asperity export mesh`) instead of "
                      "meshing the field again");
  blender
      ->add_option("--mode", a->blender_modes,
                   "shaded, normal or depth; several (--mode shaded normal depth) render "
                   "in one Blender run (default: shaded)")
      ->expected(1, 3);
  blender->add_option("--size", a->size, "image size: W H")->expected(2);
  blender->add_flag("--render", a->render, "also run Blender (writes <scene>-blender-<mode>.exr)");
  blender->add_option("--vdb", a->reuse_vdb,
                      "render this VDB (from `asperity export vdb` at the same "
                      "--voxel) instead of sampling the field again");
  blender->add_option("--stats", a->stats,
                      "also write the export's and Blender's numbers to this JSON file");
  blender->add_option("--fault", a->fault)->group("");  // hidden: the harness's self-test
  CLI::App* mesh = export_cmd->add_subcommand(
      "mesh",
      "a closed, manifold triangle mesh of the surface by dual contouring, with sharp edges "
      "kept and the field's exact normals (binary PLY, OBJ, binary STL, glTF .glb or 3MF by "
      "the file's extension)");
  mesh->add_option("scene", a->scene, "scene file (.toml)")->required();
  mesh->add_option("-o,--output", a->out, "mesh file to write (default: <scene>.ply)");
  mesh->add_option("--field", a->field, "field to mesh (default: render.field)");
  mesh->add_option("--cell", a->cell,
                   "cell size in scene units (default: the bounds' longest side / 256, or a "
                   "quarter of the finest noise wavelength down to / 1024); every vertex lies "
                   "within a cell's diagonal of the surface, much closer where it is smooth")
      ->check(CLI::PositiveNumber);
  mesh->add_option("--max-error", a->max_error,
                   "instead of --cell: the largest distance a vertex or a triangle's centre may "
                   "lie from the surface; the cell is this / (1.5·√3), the most a cell's "
                   "triangles can stray")
      ->check(CLI::PositiveNumber)
      ->excludes(mesh->get_option("--cell"));
  mesh->add_flag("-q,--quiet", a->quiet, "no progress line");
  mesh->add_option("--stats", a->stats, "also write the mesher's numbers to this JSON file");
  mesh->add_option("--fault", a->fault)->group("");  // hidden: the harness's self-test
  return {{pov, [a] { return export_pov(*a); }},
          {mesh, [a] { return export_mesh_cmd(*a); }},
          {vdb, [a] { return export_vdb_cmd(*a); }},
          {blender, [a] { return export_blender_cmd(*a); }}};
}

}  // namespace asperity::cli
