#include "asperity/render/volume.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/render/camera.h"
#include "asperity/util/progress.h"

namespace asperity {

Vec3 Medium::absorption() const {
  Vec3 r;
  for (int k = 0; k < 3; ++k)
    r[k] = scale * std::max(0.0, 1 - color[k]) * std::max(0.0, 1 - std::sqrt(absorption_color[k]));
  return r;
}

Field Medium::clamped_density() const { return max(min(density, Field(1.0)), Field(0.0)); }

UniformDensity::UniformDensity(const Medium& medium, const Box& bounds)
    : clamped_(compile(medium.clamped_density())),
      raw_(compile(medium.density)),
      lambda_(lipschitz_bound(medium.density, bounds)) {}

std::optional<double> UniformDensity::over(const Box& box) {
  const Interval r = clamped_.interval(box);
  if (r.hi <= 0) return 0.0;
  if (r.lo >= 1) return 1.0;
  if (!std::isfinite(lambda_)) return std::nullopt;
  // Within λ·(half-diagonal) of the centre's value everywhere in the box, widened by far
  // more than the exact evaluator's rounding of that value.
  const double v = raw_.value(box.center());
  const double reach = lambda_ * 0.5 * length(box.size()) * (1 + 1e-9) + 1e-9 * (1 + std::abs(v));
  if (v + reach <= 0) return 0.0;
  if (v - reach >= 1) return 1.0;
  return std::nullopt;
}

namespace {

using namespace render_channel;

constexpr int kTile = 16;
// Samples a ray takes per round of the wavefront (each round is one batch over the tile).
constexpr int kRound = 8;
// The largest optical depth of one light-grid cell at which the grid replaces shadow rays by
// default (LightDepthGrid). The grid's light error grows about as 0.04·σ_t·h of the light
// (VolumeRender.LightGridAgreesWithShadowRays: 0.44 % at 0.12, 2.3 % at 0.43, 5.7 % at 1.1).
constexpr double kLightGridDepth = 0.125;

double mean(Vec3 v) { return (v.x + v.y + v.z) / 3; }

// Which cells of a grid over the bounds may hold density: a cell proved empty (UniformDensity)
// holds none, and its samples are skipped.
class Occupancy {
 public:
  Occupancy(const Medium& medium, const Box& bounds, int divisions) : lo_(bounds.lo) {
    const Vec3 size = bounds.size();
    cell_ = std::max({size.x, size.y, size.z}) / divisions;
    for (int a = 0; a < 3; ++a) n_[a] = std::max(1L, long(std::ceil(size[a] / cell_ - 1e-9)));
    occupied_.assign(std::size_t(n_[0] * n_[1] * n_[2]), 0);
    // Blocks of 4³ cells first: most of the bounds is proved empty a block at a time.
    constexpr long kBlock = 4;
    const long nb[3] = {(n_[0] + kBlock - 1) / kBlock, (n_[1] + kBlock - 1) / kBlock,
                        (n_[2] + kBlock - 1) / kBlock};
    const UniformDensity proof(medium, bounds);
    tbb::enumerable_thread_specific<UniformDensity> proofs(proof);
    const auto empty = [&](UniformDensity& p, const Box& b) { return p.over(b) == 0.0; };
    tbb::parallel_for(0L, nb[0] * nb[1] * nb[2], [&](long b) {
      UniformDensity& proof_here = proofs.local();
      const long bi = (b % nb[0]) * kBlock, bj = ((b / nb[0]) % nb[1]) * kBlock,
                 bk = (b / (nb[0] * nb[1])) * kBlock;
      const long ei = std::min(bi + kBlock, n_[0]), ej = std::min(bj + kBlock, n_[1]),
                 ek = std::min(bk + kBlock, n_[2]);
      if (empty(proof_here, box(bi, bj, bk, ei, ej, ek))) return;
      for (long k = bk; k < ek; ++k)
        for (long j = bj; j < ej; ++j)
          for (long i = bi; i < ei; ++i)
            if (!empty(proof_here, box(i, j, k, i + 1, j + 1, k + 1)))
              occupied_[std::size_t((k * n_[1] + j) * n_[0] + i)] = 1;
    });
  }

  bool occupied(Vec3 p) const {
    long c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(long(std::floor((p[a] - lo_[a]) / cell_)), 0L, n_[a] - 1);
    return occupied_[std::size_t((c[2] * n_[1] + c[1]) * n_[0] + c[0])];
  }

 private:
  Box box(long i0, long j0, long k0, long i1, long j1, long k1) const {
    // A little wider than the cell: a sample on its face may round into either neighbour.
    const Vec3 pad = Vec3{1, 1, 1} * (1e-9 * cell_);
    return {lo_ + Vec3{double(i0), double(j0), double(k0)} * cell_ - pad,
            lo_ + Vec3{double(i1), double(j1), double(k1)} * cell_ + pad};
  }
  Vec3 lo_;
  double cell_ = 1;
  long n_[3] = {1, 1, 1};
  std::vector<char> occupied_;
};

// The light's optical depth per unit extinction, ∫ρ ds from a point to where its ray towards a
// directional light leaves the bounds, on a lattice of the light's frame (w towards the light,
// a and b across it), read back trilinearly. Each lattice column is one shadow ray for all the
// samples near it: the cost is the lattice's, not the camera samples' times their shadow rays'.
// Each column's integral is exact where the column enters and leaves the bounds, and takes the
// density at the midpoint of every lattice segment between (the midpoint rule, as the
// marches); the trilinear read adds the interpolation error of the spacing across the light.
class LightDepthGrid {
 public:
  LightDepthGrid(const Tape& tape, const Occupancy& occupancy, const Box& bounds, Vec3 to_light,
                 double spacing)
      : w_(normalize(to_light)), h_(spacing) {
    const Vec3 pick = std::abs(w_.x) < 0.6 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    a_ = normalize(cross(w_, pick)), b_ = cross(w_, a_);
    // The bounds' corners in the frame: the lattice covers them.
    Vec3 lo{1e300, 1e300, 1e300}, hi = lo * -1;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p{corner & 1 ? bounds.hi.x : bounds.lo.x, corner & 2 ? bounds.hi.y : bounds.lo.y,
                   corner & 4 ? bounds.hi.z : bounds.lo.z};
      const Vec3 q{dot(p, a_), dot(p, b_), dot(p, w_)};
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], q[k]), hi[k] = std::max(hi[k], q[k]);
    }
    for (int k = 0; k < 3; ++k) n_[k] = std::max(2L, long(std::ceil((hi[k] - lo[k]) / h_)) + 1);
    origin_ = a_ * lo.x + b_ * lo.y + w_ * lo.z;
    depth_.assign(std::size_t(n_[0] * n_[1] * n_[2]), 0.f);
    struct Column {
      explicit Column(const Tape& t) : batch(t) {}
      BatchEvaluator batch;
      std::vector<float> x, y, z, f;
      std::vector<double> length;
      std::vector<long> node;
      std::vector<double> segment;  // each lattice segment's ∫ρ
      long evaluations = 0;
    };
    tbb::enumerable_thread_specific<Column> columns([&] { return Column(tape); });
    tbb::parallel_for(0L, n_[0] * n_[1], [&](long c) {
      Column& col = columns.local();
      const long i = c % n_[0], j = c / n_[0];
      const Vec3 base = origin_ + a_ * (double(i) * h_) + b_ * (double(j) * h_);
      const Span span = clip(Ray{base, w_}, bounds);
      if (span.empty()) return;
      // Segment k: [k·h, (k + 1)·h] (the last one open towards the light) within the span.
      col.x.clear(), col.y.clear(), col.z.clear(), col.length.clear(), col.node.clear();
      for (long k = 0; k < n_[2]; ++k) {
        const double t0 = std::max(double(k) * h_, span.enter),
                     t1 = k + 1 < n_[2] ? std::min(double(k + 1) * h_, span.exit) : span.exit;
        if (!(t1 > t0)) continue;
        const Vec3 p = base + w_ * (0.5 * (t0 + t1));
        if (!occupancy.occupied(p)) continue;
        col.x.push_back(float(p.x)), col.y.push_back(float(p.y)), col.z.push_back(float(p.z));
        col.length.push_back(t1 - t0), col.node.push_back(k);
      }
      col.f.resize(col.x.size());
      col.batch.values(col.x.data(), col.y.data(), col.z.data(), col.f.data(), col.x.size());
      col.evaluations += long(col.x.size());
      // Node k's depth: every segment at or above it, summed from the light's side down.
      std::vector<double>& segment = col.segment;
      segment.assign(std::size_t(n_[2]), 0);
      for (std::size_t q = 0; q < col.x.size(); ++q)
        segment[std::size_t(col.node[q])] = std::clamp(double(col.f[q]), 0.0, 1.0) * col.length[q];
      double sum = 0;
      for (long k = n_[2] - 1; k >= 0; --k) {
        sum += segment[std::size_t(k)];
        depth_[index(i, j, k)] = float(sum);
      }
    });
    for (const Column& col : columns) evaluations_ += col.evaluations;
  }

  double at(Vec3 p) const {
    const Vec3 d = p - origin_;
    const double u[3] = {dot(d, a_) / h_, dot(d, b_) / h_, dot(d, w_) / h_};
    long c[3];
    double f[3];
    for (int k = 0; k < 3; ++k) {
      c[k] = std::clamp(long(std::floor(u[k])), 0L, n_[k] - 2);
      f[k] = std::clamp(u[k] - double(c[k]), 0.0, 1.0);
    }
    double v = 0;
    for (int corner = 0; corner < 8; ++corner) {
      const int di = corner & 1, dj = (corner >> 1) & 1, dk = (corner >> 2) & 1;
      const double weight =
          (di ? f[0] : 1 - f[0]) * (dj ? f[1] : 1 - f[1]) * (dk ? f[2] : 1 - f[2]);
      v += weight * depth_[index(c[0] + di, c[1] + dj, c[2] + dk)];
    }
    return v;
  }

  long evaluations() const { return evaluations_; }

 private:
  std::size_t index(long i, long j, long k) const {
    return std::size_t((k * n_[1] + j) * n_[0] + i);
  }
  Vec3 w_, a_, b_, origin_;
  double h_;
  long n_[3] = {2, 2, 2};
  std::vector<float> depth_;
  long evaluations_ = 0;
};

// A march along one ray in equal steps: the span [enter, enter + steps·dt] cut into `steps`
// pieces, sampled at their midpoints; `next` is the next step to take.
struct March {
  Vec3 origin, dir;
  double enter = 0, dt = 0;
  long steps = 0, next = 0;
  Vec3 transmittance{1, 1, 1};  // camera rays: T before step `next`; shadow rays: unused
  Vec3 depth{0, 0, 0};          // shadow rays: optical depth so far
  bool done = false;
  Vec3 midpoint(long k) const { return origin + dir * (enter + (double(k) + 0.5) * dt); }
};

March make_march(Vec3 origin, Vec3 dir, double enter, double exit, double step) {
  March m;
  m.origin = origin, m.dir = dir, m.enter = enter;
  if (!(exit > enter)) {
    m.done = true;
    return m;
  }
  m.steps = std::max(1L, long(std::ceil((exit - enter) / step)));
  m.dt = (exit - enter) / double(m.steps);
  return m;
}

}  // namespace

// Octree descent: a box proved empty holds no medium, one proved dense throughout is support
// as a whole, and one inside the support found so far cannot widen it; the rest split until
// their cells reach `cell`.
std::optional<Box> medium_support(const Medium& medium, const Box& bounds, double cell) {
  if (!(cell > 0)) throw std::invalid_argument("the support's cell size must be positive");
  UniformDensity proof(medium, bounds);
  std::optional<Box> support;
  const auto inside = [&](const Box& b) {
    for (int a = 0; a < 3; ++a)
      if (b.lo[a] < support->lo[a] || b.hi[a] > support->hi[a]) return false;
    return true;
  };
  const auto descend = [&](auto&& self, const Box& b) -> void {
    if (support && inside(b)) return;
    const std::optional<double> uniform = proof.over(b);
    if (uniform == 0.0) return;
    const Vec3 size = b.size();
    // (a box proved dense throughout is support as a whole)
    if (uniform == 1.0 || std::max({size.x, size.y, size.z}) <= cell) {
      if (!support) support = b;
      for (int a = 0; a < 3; ++a)
        support->lo[a] = std::min(support->lo[a], b.lo[a]),
        support->hi[a] = std::max(support->hi[a], b.hi[a]);
      return;
    }
    const Vec3 c = b.center();
    for (int k = 0; k < 8; ++k) {
      Box child = b;
      for (int a = 0; a < 3; ++a) ((k >> a) & 1 ? child.lo[a] : child.hi[a]) = c[a];
      self(self, child);
    }
  };
  descend(descend, bounds);
  return support;
}

namespace {

// One camera-ray step where the medium is: which ray, where, its density, and T before it.
struct Sample {
  std::uint32_t ray;
  double t, dt, density;
  Vec3 transmittance;
  Vec3 light{0, 0, 0};  // the light's transmittance from the sample (shadow ray)
};

// Per thread: the batch evaluator and its buffers.
struct Worker {
  explicit Worker(const Tape& tape) : batch(tape) {}
  BatchEvaluator batch;
  std::vector<float> x, y, z, f;
  std::vector<std::uint32_t> owner;  // the march each lane belongs to
  std::vector<long> step;            // and its step
  std::vector<March> rays, shadows;
  std::vector<Sample> samples;
  long evaluations = 0;

  // One wavefront: every march takes up to kRound occupied steps per round, all evaluated in
  // one batch, and `take(march, step, density)` consumes them in order; it returns false to
  // stop that march (the rest of its round is dropped).
  template <class Take>
  void run(std::vector<March>& marches, const Occupancy& occupancy, Take&& take) {
    for (;;) {
      x.clear(), y.clear(), z.clear(), owner.clear(), step.clear();
      for (std::uint32_t m = 0; m < marches.size(); ++m) {
        March& r = marches[m];
        int taken = 0;
        while (!r.done && taken < kRound && r.next < r.steps) {
          const Vec3 p = r.midpoint(r.next);
          if (occupancy.occupied(p)) {
            x.push_back(float(p.x)), y.push_back(float(p.y)), z.push_back(float(p.z));
            owner.push_back(m), step.push_back(r.next), ++taken;
          }
          ++r.next;
        }
        if (r.next >= r.steps && taken == 0) r.done = true;
      }
      if (x.empty()) return;
      f.resize(x.size());
      batch.values(x.data(), y.data(), z.data(), f.data(), x.size());
      evaluations += long(x.size());
      for (std::size_t q = 0; q < x.size(); ++q) {
        March& r = marches[owner[q]];
        if (r.done) continue;
        if (!take(owner[q], r, step[q], std::clamp(double(f[q]), 0.0, 1.0))) r.done = true;
      }
    }
  }
};

}  // namespace

RenderResult render_volume(const Medium& medium, const View& view, const VolumeRenderOptions& o) {
  if (o.width < 1 || o.height < 1) throw std::invalid_argument("the image size must be positive");
  if (!(o.step > 0) || !std::isfinite(o.step))
    throw std::invalid_argument("the volume step must be a positive number");
  if (!(o.cutoff > 0 && o.cutoff < 1))
    throw std::invalid_argument("the transmittance cutoff must be between 0 and 1");
  const Vec3 size = view.bounds.size();
  if (std::max({size.x, size.y, size.z}) / o.step > 1e6)
    throw std::invalid_argument("the volume step is under a millionth of the bounds");
  const auto start = std::chrono::steady_clock::now();
  const Tape tape = compile(medium.clamped_density());
  const Occupancy occupancy(medium, view.bounds, std::max(1, o.occupancy_divisions));
  const PinholeCamera camera(view.camera, o.width, o.height);
  const Light& light = view.light;
  const Vec3 scattering = medium.scattering(), extinction = medium.extinction(),
             emitted = medium.emitted();
  const double stop_depth = -std::log(o.cutoff);  // optical depth where a shadow ray stops
  const bool lit = light.intensity != 0 && mean(scattering) > 0;
  std::optional<LightDepthGrid> light_grid;
  if (lit && light.directional && o.light_grid) {
    // The spacing: `light_spacing`, or twice the step, but no more than 2^25 nodes.
    double h = o.light_spacing > 0 ? o.light_spacing : 2 * o.step;
    h = std::max(h, length(size) / std::cbrt(double(1L << 25)));
    // By default only where a grid cell is optically thin: across a thick one the light's
    // transmittance falls faster than the trilinear read follows (and there shadow rays end
    // soon anyway). A spacing given is used whatever the medium.
    const double densest = std::clamp(PointEvaluator(tape).interval(view.bounds).hi, 0.0, 1.0);
    const double thickest = densest * std::max({extinction.x, extinction.y, extinction.z}) * h;
    if (thickest <= kLightGridDepth || o.light_spacing > 0)
      light_grid.emplace(tape, occupancy, view.bounds, -light.direction, h);
  }

  RenderResult result;
  result.image = Image(o.width, o.height, render_channel_names());
  Image& img = result.image;
  tbb::enumerable_thread_specific<Worker> workers([&] { return Worker(tape); });
  const int tiles_across = (o.width + kTile - 1) / kTile;
  const long tiles = long(tiles_across) * ((o.height + kTile - 1) / kTile);
  {
    Progress progress(o.progress, "volume", tiles, "tiles");
    tbb::parallel_for(0L, tiles, [&](long index) {
      Worker& w = workers.local();
      const long before = w.evaluations;
      const int x0 = int(index % tiles_across) * kTile, y0 = int(index / tiles_across) * kTile;
      const int x1 = std::min(o.width, x0 + kTile), y1 = std::min(o.height, y0 + kTile);
      // 1. Camera rays: the steps where the medium is, until the transmittance is spent.
      w.rays.clear(), w.samples.clear();
      for (int j = y0; j < y1; ++j)
        for (int i = x0; i < x1; ++i) {
          const Ray ray = camera.pixel_ray(i, j);
          const Span span = clip(ray, view.bounds);
          // (an empty span makes a march that is done)
          w.rays.push_back(make_march(ray.origin, ray.dir, std::max(0.0, span.enter),
                                      span.empty() ? 0 : span.exit, o.step));
        }
      w.run(w.rays, occupancy, [&](std::uint32_t m, March& r, long k, double rho) {
        if (rho <= 0) return true;
        w.samples.push_back({m, r.enter + (double(k) + 0.5) * r.dt, r.dt, rho, r.transmittance});
        for (int c = 0; c < 3; ++c) r.transmittance[c] *= std::exp(-rho * extinction[c] * r.dt);
        return mean(r.transmittance) >= o.cutoff;
      });
      // 2. The light's transmittance at every sample: from the light's depth grid, or by a
      //    shadow ray towards the light.
      if (light_grid) {
        for (Sample& s : w.samples) {
          const March& r = w.rays[s.ray];
          const double d = light_grid->at(r.origin + r.dir * s.t);
          for (int c = 0; c < 3; ++c) s.light[c] = std::exp(-extinction[c] * d);
        }
      } else if (lit) {
        w.shadows.clear();
        for (const Sample& s : w.samples) {
          const March& r = w.rays[s.ray];
          const Vec3 p = r.origin + r.dir * s.t;
          const Vec3 to_light =
              light.directional ? -normalize(light.direction) : normalize(light.position - p);
          const Span span = clip(Ray{p, to_light}, view.bounds);
          double exit = span.empty() ? 0 : span.exit;
          if (!light.directional) exit = std::min(exit, length(light.position - p));
          w.shadows.push_back(make_march(p, to_light, 0, exit, o.step));
        }
        w.run(w.shadows, occupancy, [&](std::uint32_t, March& r, long, double rho) {
          r.depth = r.depth + extinction * (rho * r.dt);
          return mean(r.depth) < stop_depth;
        });
        for (std::size_t q = 0; q < w.samples.size(); ++q)
          for (int c = 0; c < 3; ++c) w.samples[q].light[c] = std::exp(-w.shadows[q].depth[c]);
      }
      // 3. Each pixel's light: every step's source, constant over the step, integrated with
      //    the step's own attenuation: ∫₀^dt e^(−σ_t·s) ds = (1 − e^(−σ_t·dt))/σ_t.
      std::vector<Vec3> colour(w.rays.size());
      std::vector<double> weight(w.rays.size(), 0), depth(w.rays.size(), 0);
      for (const Sample& s : w.samples) {
        Vec3 source = emitted * s.density;
        for (int c = 0; c < 3; ++c) {
          source[c] += s.density * scattering[c] *
                       (light.intensity * s.light[c] * (lit ? 1 : 0) + light.ambient);
          const double sigma = s.density * extinction[c];
          const double kept = sigma * s.dt > 1e-12 ? (1 - std::exp(-sigma * s.dt)) / sigma : s.dt;
          colour[s.ray][c] += s.transmittance[c] * kept * source[c];
        }
        Vec3 absorbed;
        for (int c = 0; c < 3; ++c)
          absorbed[c] = s.transmittance[c] * (1 - std::exp(-s.density * extinction[c] * s.dt));
        weight[s.ray] += mean(absorbed), depth[s.ray] += mean(absorbed) * s.t;
      }
      const long evals = w.evaluations - before;
      std::size_t q = 0;
      for (int j = y0; j < y1; ++j)
        for (int i = x0; i < x1; ++i, ++q) {
          float* px = img.at(i, j);
          px[R] = float(colour[q].x), px[G] = float(colour[q].y), px[B] = float(colour[q].z);
          const double alpha = 1 - mean(w.rays[q].transmittance);
          px[A] = float(alpha);
          px[NX] = px[NY] = px[NZ] = 0;
          px[Z] = weight[q] > 0 ? float(depth[q] / weight[q]) : 0.f;
          // The tile's evaluations spread over its pixels: the shadow rays serve them all.
          px[Evals] = float(double(evals) / double(w.rays.size()));
          px[Status] = alpha > 0 ? 1.f : 0.f;
        }
      progress.advance();
    });
  }
  RenderStats& st = result.stats;
  for (const Worker& w : workers) st.evaluations += w.evaluations;
  if (light_grid) st.evaluations += light_grid->evaluations();
  st.rays = long(o.width) * o.height;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) st.hits += img.at(i, j)[Status] > 0;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  st.threads = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
  return result;
}

}  // namespace asperity
