#include "asperity/eval/points.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <array>
#include <vector>

#include "asperity/eval/evaluator.h"

namespace asperity {

namespace {

// Chunks large enough to amortise a task, small enough to balance 2–64 cores.
constexpr std::size_t kChunk = 4096;

template <class Evaluator, class Body>
void in_parallel(const Tape& tape, std::size_t n, Body body) {
  tbb::enumerable_thread_specific<Evaluator> evaluators([&] { return Evaluator(tape); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kChunk),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      body(evaluators.local(), r.begin(), r.end());
                    });
}

Vec3 point(const double* p, std::size_t i) { return {p[3 * i], p[3 * i + 1], p[3 * i + 2]}; }

}  // namespace

void exact_values(const Tape& tape, const double* points, std::size_t n, double* out) {
  in_parallel<PointEvaluator>(tape, n, [&](PointEvaluator& ev, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) out[i] = ev.value(point(points, i));
  });
}

void float_values(const Tape& tape, const double* points, std::size_t n, float* out) {
  in_parallel<BatchEvaluator>(tape, n, [&](BatchEvaluator& ev, std::size_t b, std::size_t e) {
    // The batch evaluator reads coordinates as separate float arrays.
    std::array<std::vector<float>, 3> xyz;
    for (auto& c : xyz) c.resize(e - b);
    for (std::size_t i = b; i < e; ++i)
      for (int k = 0; k < 3; ++k) xyz[k][i - b] = float(points[3 * i + k]);
    ev.values(xyz[0].data(), xyz[1].data(), xyz[2].data(), out + b, e - b);
  });
}

void exact_gradients(const Tape& tape, const double* points, std::size_t n, double* out) {
  in_parallel<PointEvaluator>(tape, n, [&](PointEvaluator& ev, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Dual d = ev.gradient(point(points, i));
      for (int k = 0; k < 3; ++k) out[3 * i + k] = d.d[k];
    }
  });
}

void box_intervals(const Tape& tape, const double* lo, const double* hi, std::size_t n,
                   double* out) {
  in_parallel<PointEvaluator>(tape, n, [&](PointEvaluator& ev, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Interval v = ev.interval({point(lo, i), point(hi, i)});
      out[2 * i] = v.lo, out[2 * i + 1] = v.hi;
    }
  });
}

}  // namespace asperity
