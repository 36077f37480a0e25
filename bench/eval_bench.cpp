// Evaluation throughput: the exact (double, one point at a time) evaluator next to the
// batch (float, structure of arrays, SIMD) evaluator, for noise and 4- and 8-octave fBm,
// the batch noise kernel alone, and Fidget's Prospero model (load, sign image).
// Single-threaded, so items/s are points per second per core.
//   build/bench/eval_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <random>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/points.h"
#include "asperity/eval/prune.h"
#include "asperity/field/shapes.h"
#include "asperity/noise/fbm.h"
#include "asperity/noise/noise_batch.h"
#include "asperity/scene/scene.h"
#include "asperity/scene/vm_import.h"

namespace {

using namespace asperity;

Field field_for(int which) {
  switch (which) {
    case 0: return noise();
    case 1: return fbm({4, 0.5, 2, 1, 1, 0});
    case 2: return fbm({8, 0.5, 2, 1, 1, 0});
    default: return sphere(1.0) + fbm({4, 0.5, 2, 3, 0.12, 0});
  }
}
const char* kNames[] = {"noise", "fbm4", "fbm8", "hypertexture4"};

constexpr std::size_t kPoints = 1 << 14;

struct Points {
  std::vector<float> x, y, z;
  Points() : x(kPoints), y(kPoints), z(kPoints) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-4, 4);
    for (std::size_t i = 0; i < kPoints; ++i) x[i] = u(rng), y[i] = u(rng), z[i] = u(rng);
  }
};

void BM_Exact(benchmark::State& state) {
  const Points pts;
  PointEvaluator ev(compile(field_for(int(state.range(0)))));
  double sink = 0;
  for (auto _ : state)
    for (std::size_t i = 0; i < kPoints; ++i) sink += ev.value({pts.x[i], pts.y[i], pts.z[i]});
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.SetLabel(kNames[state.range(0)]);
}

void BM_Batch(benchmark::State& state) {
  const Points pts;
  BatchEvaluator ev(compile(field_for(int(state.range(0)))));
  std::vector<float> out(kPoints);
  for (auto _ : state) {
    ev.values(pts.x.data(), pts.y.data(), pts.z.data(), out.data(), kPoints);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.SetLabel(kNames[state.range(0)]);
}

void BM_Interval(benchmark::State& state) {
  PointEvaluator ev(compile(field_for(int(state.range(0)))));
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-4, 4);
  for (auto _ : state) {
    const Vec3 c{u(rng), u(rng), u(rng)};
    benchmark::DoNotOptimize(ev.interval({c, c + Vec3{0.05, 0.05, 0.05}}));
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(kNames[state.range(0)]);
}

// The noise kernel alone, for each instruction set this CPU has (the last is the one the
// batch evaluator uses): octave evaluations per second per core.
void BM_NoiseKernel(benchmark::State& state) {
  const Points pts;
  std::vector<float> out(kPoints);
  const auto kernels = detail::noise_kernels();
  if (std::size_t(state.range(0)) >= kernels.size()) {
    state.SkipWithError("not supported by this CPU");
    return;
  }
  const detail::NoiseKernel kernel = kernels[std::size_t(state.range(0))];
  for (auto _ : state) {
    kernel.run(pts.x.data(), pts.y.data(), pts.z.data(), out.data(), kPoints, {37, 71, 13});
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.SetLabel(kernel.name);
}

// 10⁶ points of the hypertexture scene's surface, as the Python module's bench
// (bench/python_bench.py) evaluates them from numpy: arg 0 = the batch evaluator alone on
// structure-of-arrays floats, one thread; arg 1 = float_values (what Field.values(...,
// exact=False) calls) on rows of doubles, on every core; arg 2 = exact_values likewise.
void BM_MillionPoints(benchmark::State& state) {
  const Scene scene = load_scene(ASPERITY_SOURCE_DIR "/scenes/hypertexture-sphere.toml");
  const Tape tape = compile(*scene.surface);
  constexpr std::size_t n = 1000000;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.6, 1.6);
  std::vector<double> rows(3 * n);
  for (double& v : rows) v = u(rng);
  std::vector<float> x(n), y(n), z(n), out(n);
  std::vector<double> exact(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = float(rows[3 * i]), y[i] = float(rows[3 * i + 1]), z[i] = float(rows[3 * i + 2]);
  BatchEvaluator batch(tape);
  for (auto _ : state) {
    switch (state.range(0)) {
      case 0: batch.values(x.data(), y.data(), z.data(), out.data(), n); break;
      case 1: float_values(tape, rows.data(), n, out.data()); break;
      default: exact_values(tape, rows.data(), n, exact.data()); break;
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetLabel(state.range(0) == 0   ? "batch, 1 thread"
                 : state.range(0) == 1 ? "float_values, all cores"
                                       : "exact_values, all cores");
}

// Fidget's models (mkeeter/fidget's models/, not bundled): the folder named by
// ASPERITY_MODELS holds prospero.vm. Skipped without it.
std::string model_path(const char* name) {
  const char* dir = std::getenv("ASPERITY_MODELS");
  return dir ? std::string(dir) + "/" + name : std::string();
}

// Prospero through import_vm's parser: the 7 866 lines read into a field and compiled to
// the SSA tape that the sign image prunes.
void BM_ProsperoLoad(benchmark::State& state) {
  const std::string path = model_path("prospero.vm");
  if (path.empty() || !std::ifstream(path)) {
    state.SkipWithError("set ASPERITY_MODELS to a folder holding prospero.vm");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(compile_ssa(read_vm_file(path)).code.size());
}

// The Prospero challenge's output: the sign of the model at 1024² pixel centres over
// [-1, 1]² (z = 0), on every core: lattice_inside, interval culling and exact values.
void BM_ProsperoSign(benchmark::State& state) {
  const std::string path = model_path("prospero.vm");
  if (path.empty() || !std::ifstream(path)) {
    state.SkipWithError("set ASPERITY_MODELS to a folder holding prospero.vm");
    return;
  }
  const Tape ssa = compile_ssa(read_vm_file(path));
  const int n = int(state.range(0));
  Lattice lattice;
  for (int i = 0; i < n; ++i) {
    lattice.axes[0].push_back(-1 + (i + 0.5) * 2 / n);
    lattice.axes[1].push_back(1 - (i + 0.5) * 2 / n);
  }
  lattice.axes[2] = {0};
  std::vector<std::uint8_t> inside(lattice.size());
  PruneStats stats;
  for (auto _ : state) {
    lattice_inside(ssa, lattice, inside.data(), &stats);
    benchmark::ClobberMemory();
  }
  state.counters["evaluated"] = double(stats.points) / double(lattice.size());
}

BENCHMARK(BM_ProsperoLoad)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ProsperoSign)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_NoiseKernel)->DenseRange(0, 2);
BENCHMARK(BM_MillionPoints)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Exact)->DenseRange(0, 3);
BENCHMARK(BM_Batch)->DenseRange(0, 3);
BENCHMARK(BM_Interval)->DenseRange(0, 3);

}  // namespace

BENCHMARK_MAIN();
