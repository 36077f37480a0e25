// Meshing a scene's surface two ways on the same grid: asperity's dual contouring
// (mesh_field, cell c) and OpenVDB's volumeToMesh on asperity's VDB of the same field at
// voxel c (what Blender's Volume to Mesh runs), the sampling timed apart from the meshing.
// Counters: triangles, and the mean angle (area-weighted) between each triangle's own normal
// and the field's gradient at its centre, the error a flat-shaded mesh shows.
//   build/bench/mesh_bench [--benchmark_filter=...]    (ASPERITY_MESH_DIVISIONS: cells along
//   the bounds' longest side, default 512; ASPERITY_SCENES: the scene folder)
#include <benchmark/benchmark.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "asperity/eval/lipschitz.h"
#include "asperity/mesh/dual_contour.h"
#include "asperity/scene/scene.h"
#include "asperity/vdb/vdb_writer.h"

namespace {

using namespace asperity;

std::string scene_path(const std::string& name) {
  const char* dir = std::getenv("ASPERITY_SCENES");
  return std::string(dir ? dir : ASPERITY_SOURCE_DIR "/scenes") + "/" + name + ".toml";
}

double cell_of(const Scene& s, double scale = 1) {
  const char* d = std::getenv("ASPERITY_MESH_DIVISIONS");
  const Vec3 size = s.bounds.size();
  return std::max({size.x, size.y, size.z}) / ((d ? std::atof(d) : 512.0) * scale);
}

void report(benchmark::State& state, const Mesh& m, const Field& f, const Box& bounds) {
  const MeshAccuracy a =
      measure_accuracy(m, clipped_to_bounds(f, bounds), lipschitz_bound(f, bounds));
  state.counters["triangles"] = double(m.triangles.size());
  state.counters["normal_error_deg"] = a.mean_triangle_normal_degrees;
}

void BM_DualContour(benchmark::State& state, const std::string& name) {
  const Scene s = load_scene(scene_path(name));
  MeshOptions o;
  o.cell = cell_of(s);
  Mesh m;
  for (auto _ : state) m = mesh_field(*s.surface, s.bounds, o);
  report(state, m, *s.surface, s.bounds);
}

// The mesher on a coarser grid, 3/4 of the cells along each side: on the hypertexture its
// normal error there about meets volumeToMesh's at the full grid (5.86° against 5.78° on
// 2026-12-18), so the two rows compare triangles at equal error.
void BM_DualContourThreeQuarters(benchmark::State& state, const std::string& name) {
  const Scene s = load_scene(scene_path(name));
  MeshOptions o;
  o.cell = cell_of(s, 0.75);
  Mesh m;
  for (auto _ : state) m = mesh_field(*s.surface, s.bounds, o);
  report(state, m, *s.surface, s.bounds);
}

// VDB sampling (asperity's exporter, sparse) and volumeToMesh, timed together; the counter
// sampling_s gives the first part.
void BM_VolumeToMesh(benchmark::State& state, const std::string& name) {
  const Scene s = load_scene(scene_path(name));
  openvdb::initialize();
  VdbExportOptions o;
  o.voxel_size = cell_of(s);
  std::string stem = name;
  std::replace(stem.begin(), stem.end(), '/', '-');
  const std::string path =
      (std::filesystem::temp_directory_path() / ("mesh_bench_" + stem + ".vdb")).string();
  Mesh m;
  double sampling = 0;
  for (auto _ : state) {
    sampling = export_vdb(*s.surface, s.bounds, o, path).seconds;
    openvdb::io::File file(path);
    file.open();
    const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("surface"));
    file.close();
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*grid, points, triangles, quads, 0.0, 0.0);
    state.PauseTiming();
    m = {};
    for (const auto& p : points) m.positions.push_back({p.x(), p.y(), p.z()});
    // OpenVDB winds its faces the other way round from asperity (outward = counter-clockwise).
    for (const auto& t : triangles) m.triangles.push_back({t[2], t[1], t[0]});
    for (const auto& q : quads)
      m.triangles.push_back({q[2], q[1], q[0]}), m.triangles.push_back({q[3], q[2], q[0]});
    state.ResumeTiming();
  }
  std::filesystem::remove(path);
  state.counters["sampling_s"] = sampling;
  report(state, m, *s.surface, s.bounds);
}

}  // namespace

// Once each: a run takes seconds, and the counters are the point.
#define MESH_BENCH(id, scene)                   \
  BENCHMARK_CAPTURE(BM_DualContour, id, scene)  \
      ->Unit(benchmark::kSecond)                \
      ->UseRealTime()                           \
      ->Iterations(1);                          \
  BENCHMARK_CAPTURE(BM_VolumeToMesh, id, scene) \
      ->Unit(benchmark::kSecond)                \
      ->UseRealTime()                           \
      ->Iterations(1)

MESH_BENCH(hypertexture_sphere, "hypertexture-sphere");
BENCHMARK_CAPTURE(BM_DualContourThreeQuarters, hypertexture_sphere, "hypertexture-sphere")
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
MESH_BENCH(figure5_ramiform, "figure5-ramiform");
MESH_BENCH(figure6_fir_branch, "figure6-fir-branch");
MESH_BENCH(box_rotated, "analytic/box-rotated");

BENCHMARK_MAIN();
