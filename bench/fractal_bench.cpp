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

// The distance at points of small boxes near the attractor, searched from the root (arg 1
// = 0) or from the box's seeds (region pruning, arg 1 = 1); arg 0 = the box edge in 1/1000
// of the bound's radius. The seeds' own cost is included, spread over 64 points a box.
void BM_DistanceInBoxes(benchmark::State& state, const std::string& scene, const std::string& name,
                        double epsilon) {
  const auto s = system(scene, name);
  const double edge = s->bound().radius * double(state.range(0)) / 1000;
  const bool seeded = state.range(1) != 0;
  const auto centres = s->chaos_game(256, 7);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::size_t box = 0;
  long visited = 0;
  for (auto _ : state) {
    const Vec3 c = centres[box++ % centres.size()];
    const Vec3 half{edge / 2, edge / 2, edge / 2};
    const auto seeds = seeded ? distance_seeds(*s, {c - half, c + half}, epsilon, 40) : nullptr;
    for (int k = 0; k < 64; ++k) {
      const Vec3 p = c + Vec3{u(rng), u(rng), u(rng)} * edge;
      visited += ifs_distance(*s, p, epsilon, 40, seeds.get()).visited;
    }
  }
  state.SetItemsProcessed(state.iterations() * 64);
  state.counters["cells_visited"] = double(visited) / double(state.iterations() * 64);
}

// The escape time at points of small boxes near the attractor, with every map tried from
// the root (arg 1 = 0) or with the box's cuts (arg 1 = 1); arg 0 as above, depth 12. The
// cuts' own cost is included, spread over 64 points a box.
void BM_EscapeInBoxes(benchmark::State& state, const std::string& scene, const std::string& name) {
  const auto s = system(scene, name);
  const double edge = s->bound().radius * double(state.range(0)) / 1000;
  const bool cut = state.range(1) != 0;
  const auto centres = s->chaos_game(256, 7);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::size_t box = 0;
  for (auto _ : state) {
    const Vec3 c = centres[box++ % centres.size()];
    const Vec3 half{edge / 2, edge / 2, edge / 2};
    const auto cuts = cut ? escape_cuts(*s, {c - half, c + half}, 12) : nullptr;
    for (int k = 0; k < 1024; ++k) {
      const Vec3 p = c + Vec3{u(rng), u(rng), u(rng)} * edge;
      benchmark::DoNotOptimize(escape_time(*s, p, 12, true, cuts.get()).value);
    }
  }
  state.SetItemsProcessed(state.iterations() * 1024);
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
BENCHMARK_CAPTURE(BM_DistanceInBoxes, sponge, "menger-sponge", "sponge", 0.006)
    ->ArgsProduct({{10, 40, 160}, {0, 1}});
BENCHMARK_CAPTURE(BM_DistanceInBoxes, leaf, "figure4-leaf-stem", "leaf", 0.008)
    ->ArgsProduct({{10, 40, 160}, {0, 1}});
BENCHMARK_CAPTURE(BM_EscapeInBoxes, gasket, "figure2-gasket", "gasket")
    ->ArgsProduct({{10, 40, 160}, {0, 1}});
BENCHMARK_CAPTURE(BM_EscapeInBoxes, leaf, "figure4-leaf-stem", "leaf")
    ->ArgsProduct({{10, 40, 160}, {0, 1}});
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
