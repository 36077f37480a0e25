// Render time and field evaluations per pixel for each tracer on the hypertexture sphere at
// 512² (all cores), the figure the README and the closing notes quote:
//   build/bench/render_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// ASPERITY_SCENES overrides the scene folder (default: the source tree's scenes/).
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "render/renderer.h"

namespace {

using namespace asperity;

std::string scene_path(const std::string& name) {
  const char* dir = std::getenv("ASPERITY_SCENES");
  return std::string(dir ? dir : ASPERITY_SOURCE_DIR "/scenes") + "/" + name + ".toml";
}

void BM_Render(benchmark::State& state, const std::string& scene_name, TracerKind kind, double relaxation) {
  const Scene scene = load_scene(scene_path(scene_name));
  RenderOptions o = render_options(scene, *scene.surface);
  o.width = o.height = 512;
  o.tracer.kind = kind;
  o.tracer.relaxation = relaxation;
  RenderStats stats;
  for (auto _ : state) stats = render(scene, *scene.surface, o).stats;
  const long pixels = long(o.width) * o.height;
  state.counters["evals_per_pixel"] = stats.evaluations_per_pixel(pixels);
  state.counters["step_cap_px"] = double(stats.step_cap_pixels);
  state.counters["Mevals_per_s"] = benchmark::Counter(double(stats.evaluations) * state.iterations() / 1e6,
                                                     benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_Render, hypertexture_sphere, "hypertexture-sphere", TracerKind::Sphere, 1.0)
    ->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_sphere_relaxed, "hypertexture-sphere", TracerKind::Sphere, 1.6)
    ->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_march, "hypertexture-sphere", TracerKind::March, 1.0)
    ->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, hypertexture_pov, "hypertexture-sphere", TracerKind::Pov, 1.0)
    ->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
