// Ray–surface intersection for f = 0, four ways (chosen per scene or on the command line):
//
//   sphere  sphere tracing (Hart 1996; Hart 1995, Eq. 19) with the global Lipschitz bound:
//           t += f/λ never oversteps. A hit needs f/λ < hit_tolerance and a sign change
//           within 2·tolerance further on (so grazing near-misses stay misses); the root is
//           then refined (false position). A ray skimming the surface probes farther each
//           time (up to 128·tolerance), so grazing passes stay cheap. Optional
//           over-relaxation t += ω·f/λ with the safe fallback of Keinert et al. 2014 (step
//           back when the unbounding spheres do not overlap).
//   segment sphere tracing with local bounds (segment tracing, Galin et al. 2020): each step
//           is one query that returns f at t and how far f > 0 is proved along a segment
//           ahead, from interval bounds on the values and directional derivatives of f's
//           terms over the segment's box (core/eval/slope.h); the next segment is 1.5
//           times the step. Never steps less than the global f/λ. Hits, tolerance and
//           refinement as for sphere. A field without a finite global bound (λ = ∞) is
//           traced on its local bounds alone; where they prove nothing the tracer probes
//           ahead as it does near the surface (steps of up to 128·tolerance, each checked for
//           a sign change), which, like march, can step over a feature thinner than a probe.
//   march   fixed-step ray marching with root refinement (Perlin & Hoffert's baseline).
//           Chunks of steps that interval arithmetic proves free of the surface are skipped,
//           which changes no result, only the cost; with region pruning a tile's rays are
//           culled together first (TileMarcher below), likewise. The default for a field
//           without a finite global bound.
//   hierarchy  for a surface that is a linear fractal's distance field: the first hit with
//           the attractor by depth-first search of its ball hierarchy in order of entry
//           distance, stopping at a ball no larger than the pixel footprint there (Hart &
//           DeFanti 1991); it never evaluates the field.
//   pov     POV-Ray's isosurface root finder as docs/renderers.md describes it: the container is
//           the scene bounds; f < 0 at the entry is a hit on the container; otherwise
//           recursive bisection of [t1, t2], discarding an interval when
//           f1 + f2 − max_gradient·(t2 − t1) ≥ 0; the hit is the right end of the first
//           interval shorter than `accuracy` where f < 0; the normal is a forward difference
//           with step `accuracy`. And POV-Ray's ray cache: after a primary ray finds no
//           root, the next rays whose span ends lie within fmax/max_gradient of that ray's
//           (fmax: the least value it evaluated) are misses without evaluation. That is not
//           sound (fmax is a minimum over samples, not over the ray) and shows as holes in
//           fine detail. The cache lives per POV-Ray thread and carries from each 32×32
//           block to the next that thread takes, so the renderer traces POV-Ray's blocks in
//           its one-thread order (row by row, on one thread of ours too), which predicts
//           POV-Ray run with +WT1 pixel for pixel; with more threads POV-Ray's own image
//           changes from run to run where the cache crosses a block's first rays.
//
// A ray that runs out of steps is reported as StepCap, never as a miss.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/prune.h"
#include "asperity/render/camera.h"

namespace asperity {

class Rifs;

enum class TracerKind { Sphere, Segment, March, Pov, Hierarchy };
inline constexpr TracerKind kTracerKinds[] = {TracerKind::Sphere, TracerKind::Segment,
                                              TracerKind::March, TracerKind::Pov,
                                              TracerKind::Hierarchy};
TracerKind parse_tracer_kind(const std::string& name);  // throws std::invalid_argument
const char* tracer_name(TracerKind k);

struct TracerSettings {
  TracerKind kind = TracerKind::Sphere;
  double lipschitz = 1;         // global bound over the scene bounds
  double hit_tolerance = 1e-5;  // sphere: distance (f/λ) that counts as reaching the surface
  int max_steps = 2048;         // sphere: steps along one ray before StepCap (a march always
                                // ends after (exit − entry)/march_step steps)
  double relaxation = 1;        // sphere: ω in [1, 2); 1 = plain sphere tracing
  bool packets = true;          // sphere (ω = 1): primary rays of a tile marched together
                                // through the SIMD batch evaluator (PacketSphereTracer)
  double march_step = 1e-3;     // march: step length
  double accuracy = 1e-3;       // pov: POV-Ray's accuracy
  double max_gradient = 0;      // pov: POV-Ray's max_gradient; 0 = the Lipschitz bound
  // hierarchy: the system, and the stopping radius footprint_at_1·t + footprint_at_0
  const Rifs* system = nullptr;
  // segment: the surface's SSA tape (compile_ssa), for the local bounds
  const Tape* ssa = nullptr;
  double footprint_at_1 = 0, footprint_at_0 = 0;
};

enum class HitStatus : std::uint8_t { Miss = 0, Hit = 1, StepCap = 2 };

struct TraceResult {
  HitStatus status = HitStatus::Miss;
  double t = 0;         // ray distance to the hit
  Vec3 normal;          // unit, outward (toward increasing f)
  int evaluations = 0;  // field evaluations spent on this ray: values, gradients, interval
                        // bounds, and segment queries (a value with its segment bound)
};

// One sphere-tracing step, for the Figure 3 picture: the point at t, f there and the radius
// of the sphere that f/λ proves empty.
struct TraceStep {
  double t, f, radius;
};

class Tracer {
 public:
  virtual ~Tracer() = default;
  // Intersects within the bounds. `steps`, if given, receives each step (sphere tracing).
  virtual TraceResult trace(const Ray& ray, std::vector<TraceStep>* steps = nullptr) = 0;
  // The same for a ray already proved free of the surface up to t = start (by a packet).
  virtual TraceResult trace_from(const Ray& ray, double start) {
    (void)start;
    return trace(ray);
  }
  // A shadow ray (POV-Ray's cache treats those apart; only the pov tracer keeps state
  // between rays).
  virtual TraceResult trace_shadow(const Ray& ray) { return trace(ray); }
  // The march tracer only (TileMarcher): its samples in (from, to], and at the entry when
  // from ≤ entry, for a caller that proved f > 0 at every other sample before `to`: the hit
  // among them (status Hit), or none (Miss). Throws std::logic_error for other tracers.
  virtual TraceResult trace_segment(const Ray& ray, double from, double to);
};

// The square blocks in which POV-Ray renders (its default Render_Block_Size), in whose order
// the pov tracer's ray cache runs.
inline constexpr int kPovBlock = 32;

// Sphere tracing of many rays at once, in float through the SIMD batch evaluator: every
// step evaluates the field at all the rays still marching, and rays that finish drop out
// (the rest are compacted, so the lanes stay full). A ray stops marching where its float
// step falls below the hit tolerance; the double-precision SphereTracer then finishes it
// from there (trace_from), so hits, depths and normals keep its exact criteria. The float
// values are lowered by a margin for their rounding, so a float step never oversteps what
// the exact value would allow by more than that rounding.
class PacketSphereTracer {
 public:
  // float_error: how far the batch evaluator may lie from the exact field over the bounds
  // (float_error_bound, eval/float_error.h); each step is (f − float_error)/λ.
  PacketSphereTracer(const Tape& tape, double float_error, const TracerSettings& settings,
                     const Box& bounds);
  // For rays[0..n): free_to[i] = the distance up to which ray i is free of the surface
  // (INFINITY if it leaves the bounds without coming near it), evaluations[i] the field
  // evaluations spent on it.
  void march(const Ray* rays, std::size_t n, double* free_to, int* evaluations);
  // Whether the settings allow packets (plain sphere tracing asked for them).
  static bool applies(const TracerSettings& settings) {
    return settings.packets && settings.kind == TracerKind::Sphere && settings.relaxation == 1;
  }

 private:
  BatchEvaluator batch_;
  double float_error_;
  TracerSettings s_;
  Box bounds_;
  std::vector<std::uint32_t> active_;
  std::vector<double> t_, exit_;
  std::vector<float> x_, y_, z_, f_;
};

// The march tracer over a whole tile's rays at once, with interval culling shared among
// them (the way Fidget's and libfive's renderers cull whole images): a box that encloses
// the segments [ta, tb] of many rays is proved free of the surface by the interval
// evaluator on a tape pruned to that box (eval/prune.h); what is not proved is split, front
// to back, across the rays or along them, each part pruned again from its parent's shorter
// tape, down to a few rays' segments of a few march steps, whose samples the march tracer
// then takes (Tracer::trace_segment). A ray is done at its first hit. The samples
// taken are those of the march from the entry that no interval proved positive, so every
// result is the march's own: the same hits, depths and normals, at less cost.
class TileMarcher {
 public:
  // Segments of at most kMinSteps march steps, for at most kMinRays rays, are sampled: a
  // sample on these tapes costs a small fraction of an interval evaluation (on Fidget's
  // bear head at 512², 32 and 8 measured best of 16–128 and 1–32: 4.4 s with one ray).
  static constexpr int kMinSteps = 32, kMinRays = 8;
  TileMarcher(const Box& bounds, double march_step) : bounds_(bounds), step_(march_step) {}
  // rays[0..n) in the renderer's order: `columns` pixels a row, `per_pixel` rays each;
  // `march` a march tracer on the same field (its tape: `ssa`'s, or a prune of it over the
  // tile). results[i]: ray i's, its evaluations counting every interval one (each on one
  // ray of its box).
  void trace(const Tape& ssa, Tracer& march, const Ray* rays, std::size_t n, int columns,
             int per_pixel, TraceResult* results);

 private:
  void visit(const Tape& ssa, std::size_t a, std::size_t b, double ta, double tb);
  void sample(std::size_t q, double from, double to);

  Box bounds_;
  double step_;
  Pruner pruner_;
  Tracer* march_ = nullptr;
  long budget_ = 0;  // interval evaluations left for the tile
  // Per ray, in Z order over the tile's pixels (a range of it is a compact patch of rays):
  std::vector<std::uint64_t> order_;  // Z-order place << 32 | the ray's index
  std::vector<Ray> rays_;
  std::vector<double> enter_, exit_;
  std::vector<char> done_;
  std::vector<TraceResult> results_;
};

// A tracer owns evaluators with scratch space: make one per thread.
std::unique_ptr<Tracer> make_tracer(const Tape& tape, const TracerSettings& settings,
                                    const Box& bounds);

}  // namespace asperity
