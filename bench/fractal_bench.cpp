// Cost of the linear-fractal fields and tracers, and how it grows with depth:
//   escape time and distance per evaluation (points near the attractor and in its ball),
//   cells the distance's branch and bound visits, and 512² renders of the tetrahedron and
//   the sponge by sphere tracing the distance and by the hierarchy tracer.
//   build/bench/fractal_bench --benchmark_filter=Escape
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "asperity/fractal/fields.h"
#include "asperity/render/renderer.h"
#include "asperity/scene/scene.h"

namespace {

using namespace asperity;

std::shared_ptr<const Rifs> system(const std::string& scene, const std::string& name) {
  return load_scene(ASPERITY_SOURCE_DIR "/scenes/" + scene + ".toml").systems.at(name);
}

// Half the points on the attractor (jittered by 0.01), half anywhere in its ball.
std::vector<Vec3> points(const Rifs& s, int n) {
  std::vector<Vec3> out = s.chaos_game(n / 2, 5);
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1, 1);
  for (Vec3& p : out) p = p + Vec3{u(rng), u(rng), u(rng)} * 0.01;
  const Ball& b = s.bound();
  while (int(out.size()) < n) {
    const Vec3 q{u(rng), u(rng), u(rng)};
    if (length(q) <= 1) out.push_back(b.center + q * b.radius);
  }
  return out;
}

void BM_Escape(benchmark::State& state, const std::string& scene, const std::string& name) {
  const auto s = system(scene, name);
  const int depth = int(state.range(0));
  const auto pts = points(*s, 4096);
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(escape_time(*s, pts[i++ % pts.size()], depth, true).value);
  state.SetItemsProcessed(state.iterations());
}

void BM_Distance(benchmark::State& state, const std::string& scene, const std::string& name) {
  const auto s = system(scene, name);
  // ε that puts the frontier at the given depth for the largest contraction.
  double rho = 0;
  for (std::size_t j = 0; j < s->size(); ++j) rho = std::max(rho, s->contraction(j));
  const double eps = 2 * s->bound().radius * std::pow(rho, double(state.range(0)));
  const auto pts = points(*s, 4096);
  std::size_t i = 0;
  long visited = 0;
  for (auto _ : state) visited += ifs_distance(*s, pts[i++ % pts.size()], eps).visited;
  state.SetItemsProcessed(state.iterations());
  state.counters["cells_visited"] = double(visited) / double(state.iterations());
  state.counters["epsilon"] = eps;
}

void BM_Render(benchmark::State& state, const std::string& scene, TracerKind kind) {
  const Scene sc = load_scene(ASPERITY_SOURCE_DIR "/scenes/" + scene + ".toml");
  RenderOptions o = render_options(sc, *sc.surface);
  o.width = o.height = 512;
  o.tracer.kind = kind;
  RenderStats st;
  for (auto _ : state) st = render(*sc.surface, sc.view(), o).stats;
  state.counters["per_pixel"] =
      st.evaluations_per_pixel(512L * 512);  // evaluations, or balls for hierarchy
  state.counters["hit_px"] = double(st.hits);
}

BENCHMARK_CAPTURE(BM_Escape, gasket, "figure2-gasket", "gasket")->DenseRange(4, 12, 2);
BENCHMARK_CAPTURE(BM_Escape, leaf, "figure4-leaf-stem", "leaf")->DenseRange(4, 12, 2);
BENCHMARK_CAPTURE(BM_Distance, gasket, "figure2-gasket", "gasket")->DenseRange(4, 12, 2);
BENCHMARK_CAPTURE(BM_Distance, tetrahedron, "sierpinski-tetrahedron", "tetrahedron")
    ->DenseRange(4, 12, 2);
BENCHMARK_CAPTURE(BM_Distance, sponge, "menger-sponge", "sponge")->DenseRange(2, 6, 1);
BENCHMARK_CAPTURE(BM_Render, tetrahedron_sphere, "sierpinski-tetrahedron", TracerKind::Sphere)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, tetrahedron_hierarchy, "sierpinski-tetrahedron", TracerKind::Hierarchy)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, sponge_sphere, "menger-sponge", TracerKind::Sphere)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Render, sponge_hierarchy, "menger-sponge", TracerKind::Hierarchy)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
