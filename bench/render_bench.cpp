// Render time and field evaluations per pixel for each tracer on the hypertexture sphere at
// 512² (all cores), how the default tracer scales with pixels and threads, and the volume
// renderer on the hypertexture's medium:
//   build/bench/render_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// ASPERITY_SCENES overrides the scene folder (default: the source tree's scenes/).
#include <benchmark/benchmark.h>

#include <cstdlib>

#include <tbb/global_control.h>

#include "asperity/render/renderer.h"
#include "asperity/render/volume.h"
#include "asperity/scene/scene.h"

namespace {

using namespace asperity;

std::string scene_path(const std::string& name) {
  const char* dir = std::getenv("ASPERITY_SCENES");
  return std::string(dir ? dir : ASPERITY_SOURCE_DIR "/scenes") + "/" + name + ".toml";
}

void BM_Render(benchmark::State& state, const std::string& scene_name, TracerKind kind,
               double relaxation, bool packets) {
  const Scene scene = load_scene(scene_path(scene_name));
  RenderOptions o = render_options(scene, *scene.surface);
  o.width = o.height = 512;
  o.tracer.kind = kind;
  o.tracer.relaxation = relaxation;
  o.tracer.packets = packets;
  RenderStats stats;
  for (auto _ : state) stats = render(*scene.surface, scene.view(), o).stats;
  const long pixels = long(o.width) * o.height;
  state.counters["evals_per_pixel"] = stats.evaluations_per_pixel(pixels);
  state.counters["step_cap_px"] = double(stats.step_cap_pixels);
  state.counters["Mevals_per_s"] = benchmark::Counter(
      double(stats.evaluations) * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}

// Sphere tracing with packets (the default), per ray in double, over-relaxed (per ray);
// segment tracing; the interval-culled march; POV-Ray's root finder.
BENCHMARK_CAPTURE(BM_Render, hypertexture_sphere_packets, "hypertexture-sphere", TracerKind::Sphere,
                  1.0, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_sphere_per_ray, "hypertexture-sphere", TracerKind::Sphere,
                  1.0, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_sphere_relaxed, "hypertexture-sphere", TracerKind::Sphere,
                  1.6, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_segment, "hypertexture-sphere", TracerKind::Segment, 1.0,
                  false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_march, "hypertexture-sphere", TracerKind::March, 1.0,
                  false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_pov, "hypertexture-sphere", TracerKind::Pov, 1.0, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, ramiform_sphere_per_ray, "figure5-ramiform", TracerKind::Sphere, 1.0,
                  false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, ramiform_segment, "figure5-ramiform", TracerKind::Segment, 1.0, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

// The default tracer at N² on T threads: time should grow with N² and fall by ~T.
void BM_Scaling(benchmark::State& state) {
  const int size = int(state.range(0)), threads = int(state.range(1));
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                  std::size_t(threads));
  const Scene scene = load_scene(scene_path("hypertexture-sphere"));
  RenderOptions o = render_options(scene, *scene.surface);
  o.width = o.height = size;
  o.display = Mode::Normal;
  for (auto _ : state)
    benchmark::DoNotOptimize(render(*scene.surface, scene.view(), o).stats.evaluations);
  state.counters["us_per_pixel"] =
      benchmark::Counter(double(size) * size * double(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Scaling)
    ->ArgsProduct({{256, 512, 1024}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2);

// The volume renderer (render/volume.h) on the scene's medium, at the scene's step.
void BM_Volume(benchmark::State& state, const std::string& scene_name) {
  const Scene scene = load_scene(scene_path(scene_name));
  VolumeRenderOptions o;
  o.width = o.height = 512;
  o.step = volume_step(scene);
  const Medium medium = scene_medium(scene);
  RenderStats stats;
  for (auto _ : state) stats = render_volume(medium, scene.view(), o).stats;
  state.counters["evals_per_pixel"] = stats.evaluations_per_pixel(long(o.width) * o.height);
  state.counters["step"] = o.step;
}
BENCHMARK_CAPTURE(BM_Volume, hypertexture_sphere, "hypertexture-sphere")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
