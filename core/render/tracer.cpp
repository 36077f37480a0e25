#include "asperity/render/tracer.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "asperity/eval/slope.h"
#include "asperity/fractal/rifs.h"

namespace asperity {

TracerKind parse_tracer_kind(const std::string& name) {
  for (TracerKind k : kTracerKinds)
    if (name == tracer_name(k)) return k;
  throw std::invalid_argument("unknown tracer '" + name +
                              "' (sphere, segment, march, pov or hierarchy)");
}

const char* tracer_name(TracerKind k) {
  switch (k) {
    case TracerKind::Sphere: return "sphere";
    case TracerKind::Segment: return "segment";
    case TracerKind::March: return "march";
    case TracerKind::Pov: return "pov";
    case TracerKind::Hierarchy: return "hierarchy";
  }
  return "?";
}

namespace {

// Shared by the tracers: counted evaluation, root refinement and the gradient normal.
class TracerBase : public Tracer {
 public:
  TracerBase(const Tape& tape, const TracerSettings& s, const Box& bounds)
      : ev_(tape), s_(s), bounds_(bounds) {}

 protected:
  double f(const Ray& r, double t) {
    ++evals_;
    return ev_.value(r.at(t));
  }

  // A root of f in [lo, hi] with f(lo) = flo ≥ 0 > f(hi) = fhi, to 1e-9 of the ray length;
  // returns the end point where f < 0 (just inside, as POV-Ray's hits are). False position
  // with the Illinois correction (the end that stays has its value halved, so both ends
  // move): superlinear on a smooth crossing, a few evaluations where bisection takes 15.
  double find_root(const Ray& r, double lo, double flo, double hi, double fhi) {
    int kept = 0;  // which end stayed last time: -1 lo, +1 hi
    while (hi - lo > 1e-9) {
      double mid = hi - fhi * (hi - lo) / (fhi - flo);
      if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);  // rounding, or f not finite
      const double fm = f(r, mid);
      if (fm < 0) {
        hi = mid, fhi = fm;
        if (kept == -1) flo *= 0.5;
        kept = -1;
      } else {
        lo = mid, flo = fm;
        if (kept == 1) fhi *= 0.5;
        kept = 1;
      }
    }
    return hi;
  }

  TraceResult hit_with_gradient_normal(const Ray& r, double t) {
    ++evals_;
    const Dual g = ev_.gradient(r.at(t));
    const double len = length(g.d);
    TraceResult res{HitStatus::Hit, t, len > 0 ? g.d * (1 / len) : -r.dir, 0};
    return res;
  }

  TraceResult finish(TraceResult r) {
    r.evaluations = evals_;
    return r;
  }

  PointEvaluator ev_;
  TracerSettings s_;
  Box bounds_;
  int evals_ = 0;
};

class SphereTracer final : public TracerBase {
 public:
  SphereTracer(const Tape& tape, const TracerSettings& s, const Box& bounds)
      : TracerBase(tape, s, bounds) {
    if (s.kind == TracerKind::Segment) {
      if (!s.ssa) throw std::invalid_argument("the segment tracer needs the surface's SSA tape");
      slopes_ = std::make_unique<SlopeEvaluator>(*s.ssa);
    }
  }

  TraceResult trace(const Ray& r, std::vector<TraceStep>* steps) override {
    return trace_span(r, clip(r, bounds_), steps);
  }
  TraceResult trace_from(const Ray& r, double start) override {
    Span span = clip(r, bounds_);
    span.enter = std::max(span.enter, start);
    return trace_span(r, span, nullptr);
  }

 private:
  TraceResult trace_span(const Ray& r, const Span span, std::vector<TraceStep>* steps) {
    evals_ = 0;
    if (span.empty()) return finish({});
    return slopes_ ? segment_trace(r, span, steps) : sphere_trace(r, span, steps);
  }

  // Near the surface (a proved step below the tolerance): probe for a crossing a little
  // further on; a ray that keeps skimming the surface probes farther each time (doubling
  // every 4 probes, up to 128·tol), so a grazing pass costs tens of evaluations, not
  // thousands, and can miss at most a sliver of depth λ·64·tol. Returns the hit, or moves
  // t (and ft) to the probe.
  double probe_length(int skimming) const {
    return 2 * s_.hit_tolerance * double(1 << std::min(skimming / 4, 6));
  }

  std::optional<TraceResult> probe(const Ray& r, double& t, double& ft, int& skimming) {
    const double t2 = t + probe_length(skimming);
    const double f2 = f(r, t2);
    if (f2 < 0) return hit_with_gradient_normal(r, find_root(r, t, ft, t2, f2));
    ++skimming;
    t = t2, ft = f2;
    return std::nullopt;
  }

  TraceResult sphere_trace(const Ray& r, const Span span, std::vector<TraceStep>* steps) {
    const double inv_lambda = 1 / s_.lipschitz, tol = s_.hit_tolerance;
    double t = span.enter, ft = f(r, t);
    if (ft < 0) return finish(hit_with_gradient_normal(r, t));  // inside at the bounds
    double omega = s_.relaxation, prev_radius = 0, prev_step = 0;
    int skimming = 0;  // consecutive probes within the tolerance of the surface
    for (int n = 0; n < s_.max_steps; ++n) {
      const double radius = ft * inv_lambda;
      if (steps) steps->push_back({t, ft, radius});
      // Keinert et al.: a relaxed step is safe only if the new unbounding sphere overlaps
      // the previous one; otherwise go back and take the plain step, and stop relaxing.
      if (omega > 1 && prev_step > prev_radius + radius) {
        t -= prev_step - prev_radius;
        omega = 1;
        ft = f(r, t);
        prev_step = 0;
        continue;
      }
      if (radius < tol) {
        if (auto hit = probe(r, t, ft, skimming)) return finish(*hit);
        prev_step = 0;
        if (t > span.exit) return finish({});
        continue;
      }
      skimming = 0;
      const double step = omega * radius;
      prev_radius = radius, prev_step = step;
      t += step;
      if (t > span.exit) {
        if (omega > 1 && step > radius) {  // a relaxed step left the bounds: retry it plain
          t -= step - radius;
          omega = 1;
          prev_step = 0;
          ft = f(r, t);
          continue;
        }
        return finish({});
      }
      ft = f(r, t);
    }
    return finish({HitStatus::StepCap, t, {}, 0});
  }

  // Segment tracing: every step asks, in one query, for f at t and for the distance over
  // which f > 0 is proved on the segment [t, t + s] ahead (SlopeEvaluator::segment), and
  // steps that far, never less than the global step f/λ. The segment ahead is κ = 1.5
  // times the last step (Galin et al. use 2; here the bound over a longer segment loses more
  // than the longer step gains, measured on the hypertexture and bark scenes); the first is
  // the whole span, which a ray far from the surface crosses at once.
  TraceResult segment_trace(const Ray& r, const Span span, std::vector<TraceStep>* steps) {
    constexpr double kappa = 1.5;
    const double inv_lambda = 1 / s_.lipschitz, tol = s_.hit_tolerance;
    double t = span.enter, ahead = span.exit - span.enter;
    double probed_from = -1, f_before = 0;  // where the last step started, if it was a probe
    int skimming = 0;
    for (int n = 0; n < s_.max_steps; ++n) {
      const double seg_end = std::min(t + std::max(ahead, 2 * tol), span.exit);
      ++evals_;  // one query: the value and the segment's bound
      const SegmentBound bound = slopes_->segment(r.at(t), r.dir, seg_end - t);
      const double ft = bound.start_value;
      if (ft < 0) {
        if (probed_from < 0) return finish(hit_with_gradient_normal(r, t));  // inside at the bounds
        return finish(hit_with_gradient_normal(r, find_root(r, probed_from, f_before, t, ft)));
      }
      double step = std::max(bound.free_length, ft * inv_lambda);
      if (steps) steps->push_back({t, ft, step});
      probed_from = -1;
      if (step < tol) {
        // Near the surface: probe past it, farther each time a ray keeps skimming it (as the
        // sphere tracer does); the next query finds the crossing if there is one.
        probed_from = t, f_before = ft;
        step = probe_length(skimming);
        ++skimming;
      } else {
        skimming = 0;
      }
      t += step;
      if (t > span.exit) return finish({});
      ahead = kappa * step;
    }
    return finish({HitStatus::StepCap, t, {}, 0});
  }

  std::unique_ptr<SlopeEvaluator> slopes_;
};

class MarchTracer final : public TracerBase {
 public:
  MarchTracer(const Tape& tape, const TracerSettings& s, const Box& bounds)
      : TracerBase(tape, s, bounds), batch_(tape) {}

  TraceResult trace(const Ray& r, std::vector<TraceStep>*) override {
    evals_ = 0;
    const Span span = clip(r, bounds_);
    if (span.empty()) return finish({});
    if (f(r, span.enter) < 0) return finish(hit_with_gradient_normal(r, span.enter));
    return march(r, span, 1, long(std::ceil((span.exit - span.enter) / s_.march_step)), true);
  }
  TraceResult trace_segment(const Ray& r, double from, double to) override {
    evals_ = 0;
    const Span span = clip(r, bounds_);
    if (span.empty() || from > span.exit || to < span.enter) return finish({});
    if (from <= span.enter && f(r, span.enter) < 0)
      return finish(hit_with_gradient_normal(r, span.enter));
    // The samples k with from < t_k ≤ to (t_total is the exit).
    const long total = long(std::ceil((span.exit - span.enter) / s_.march_step));
    const long last = to < span.exit ? std::min(first_sample_after(span, to) - 1, total) : total;
    return march(r, span, first_sample_after(span, from), last, false);
  }

 private:
  // The least k ≥ 1 whose sample entry + k·h lies past t (the expression march() uses).
  long first_sample_after(const Span& span, double t) const {
    const double h = s_.march_step;
    long k = std::max(1L, long((t - span.enter) / h));
    while (span.enter + double(k) * h <= t) ++k;
    while (k > 1 && span.enter + double(k - 1) * h > t) --k;
    return k;
  }

  // Samples t_k = min(entry + k·h, exit) for k = first_sample … total, in chunks of kChunk,
  // each culled by its interval first (but the first chunk unless cull_first).
  TraceResult march(const Ray& r, const Span span, long first_sample, long total, bool cull_first) {
    const double h = s_.march_step;
    for (long first = first_sample; first <= total; first += kChunk) {
      const long count = std::min<long>(kChunk, total - first + 1);
      const double ta = span.enter + (first - 1) * h,
                   tb = std::min(span.enter + (first + count - 1) * h, span.exit);
      // Interval culling: if f > 0 over the chunk's box, none of its samples can be a hit.
      if (first != first_sample || cull_first) {
        const Vec3 a = r.at(ta), b = r.at(tb);
        const Box box = Box::spanning(a, b);
        ++evals_;
        if (ev_.interval(box).lo > 0) continue;
      }
      for (long i = 0; i < count; ++i) {
        const double t = std::min(span.enter + (first + i) * h, span.exit);
        xs_[i] = float(r.origin.x + r.dir.x * t), ys_[i] = float(r.origin.y + r.dir.y * t),
        zs_[i] = float(r.origin.z + r.dir.z * t);
      }
      batch_.values(xs_, ys_, zs_, out_, std::size_t(count));
      evals_ += int(count);
      for (long i = 0; i < count; ++i) {
        if (out_[i] < 0) {
          const double t = std::min(span.enter + (first + i) * h, span.exit);
          // Confirm and refine in double between the previous sample and this one.
          const double lo = std::max(span.enter, t - h);
          const double ft = f(r, t);
          if (ft >= 0) continue;  // float said inside, double disagrees: keep going
          const double flo = f(r, lo);
          return finish(hit_with_gradient_normal(r, flo < 0 ? lo : find_root(r, lo, flo, t, ft)));
        }
      }
    }
    return finish({});
  }

  static constexpr long kChunk = 256;
  BatchEvaluator batch_;
  float xs_[kChunk], ys_[kChunk], zs_[kChunk], out_[kChunk];
};

class PovTracer final : public TracerBase {
 public:
  using TracerBase::TracerBase;

  TraceResult trace(const Ray& r, std::vector<TraceStep>*) override { return find(r, false); }
  TraceResult trace_shadow(const Ray& r) override { return find(r, true); }

 private:
  TraceResult find(const Ray& r, bool shadow) {
    evals_ = 0;
    const Span span = clip(r, bounds_);
    if (span.empty()) return finish({});
    gradient_ = s_.max_gradient > 0 ? s_.max_gradient : s_.lipschitz;
    const double f1 = f(r, span.enter);
    if (f1 < 0) return finish(hit(r, span.enter));
    if (span.exit - span.enter < s_.accuracy) return finish({});
    // The cache: a ray near the last one that found nothing is taken to find nothing.
    const Vec3 start = r.at(span.enter), end = r.at(span.exit);
    if (cache_ &&
        least_ - gradient_ * std::max(length(start - cache_start_), length(end - cache_end_)) > 0)
      return finish({});
    cache_ = false;
    const double f2 = f(r, span.exit);
    least_ = std::min(f1, f2);
    double t;
    // POV-Ray halves the width and steps from the left end (not the midpoint formula).
    if (solve(r, span.enter, f1, span.exit, f2, span.exit - span.enter,
              gradient_ * (span.exit - span.enter), 0, t))
      return finish(hit(r, t));
    if (!shadow) cache_ = true, cache_start_ = start, cache_end_ = end;
    return finish({});
  }

  bool solve(const Ray& r, double t1, double f1, double t2, double f2, double width, double drop,
             int depth, double& hit_t) {
    if (width < s_.accuracy || depth > 60) {
      if (f2 < 0) {
        hit_t = t2;
        return true;
      }
      return false;
    }
    if (f1 + f2 - drop >= 0) return false;  // cannot reach zero in between
    width *= 0.5, drop *= 0.5;
    const double tm = t1 + width, fm = f(r, tm);
    least_ = std::min(least_, fm);
    return solve(r, t1, f1, tm, fm, width, drop, depth + 1, hit_t) ||
           solve(r, tm, fm, t2, f2, width, drop, depth + 1, hit_t);
  }

  TraceResult hit(const Ray& r, double t) {
    const Vec3 p = r.at(t);
    const double a = s_.accuracy, f0 = ev_.value(p);
    const Vec3 g{ev_.value(p + Vec3{a, 0, 0}) - f0, ev_.value(p + Vec3{0, a, 0}) - f0,
                 ev_.value(p + Vec3{0, 0, a}) - f0};
    evals_ += 4;
    const double len = length(g);
    return {HitStatus::Hit, t, len > 0 ? g * (1 / len) : -r.dir, 0};
  }

  double gradient_ = 1;
  // The last primary ray that found no root: its span's ends and the least value it saw
  // (kept from block to block, as POV-Ray's thread keeps it).
  bool cache_ = false;
  Vec3 cache_start_, cache_end_;
  double least_ = 0;
};

class HierarchyTracer final : public Tracer {
 public:
  HierarchyTracer(const TracerSettings& s, const Box& bounds) : s_(s), bounds_(bounds) {
    if (!s.system)
      throw std::invalid_argument("the hierarchy tracer needs a surface that is ifs_distance(...)");
  }

  TraceResult trace(const Ray& r, std::vector<TraceStep>*) override {
    const Span span = clip(r, bounds_);
    if (span.empty()) return {};
    const HierarchyHit h = hierarchy_hit(*s_.system, r.origin, r.dir, span.enter, span.exit,
                                         s_.footprint_at_1, s_.footprint_at_0);
    TraceResult res;
    res.evaluations =
        int(std::min<long>(h.visited, 1 << 30));  // balls tested stand in for evaluations
    if (!h.hit) return res;
    res.status = HitStatus::Hit;
    res.t = h.t;
    res.normal = h.normal;
    return res;
  }

 private:
  TracerSettings s_;
  Box bounds_;
};

}  // namespace

PacketSphereTracer::PacketSphereTracer(const Tape& tape, double float_error,
                                       const TracerSettings& settings, const Box& bounds)
    : batch_(tape), float_error_(float_error), s_(settings), bounds_(bounds) {}

void PacketSphereTracer::march(const Ray* rays, std::size_t n, double* free_to, int* evaluations) {
  active_.clear();
  t_.assign(n, 0), exit_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Span span = clip(rays[i], bounds_);
    evaluations[i] = 0;
    free_to[i] = INFINITY;
    if (span.empty()) continue;
    t_[i] = span.enter, exit_[i] = span.exit;
    active_.push_back(std::uint32_t(i));
  }
  const double inv_lambda = 1 / s_.lipschitz, tol = s_.hit_tolerance;
  x_.resize(n), y_.resize(n), z_.resize(n), f_.resize(n);
  for (int step = 0; step < s_.max_steps && !active_.empty(); ++step) {
    const std::size_t m = active_.size();
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint32_t i = active_[k];
      const Vec3 p = rays[i].at(t_[i]);
      x_[k] = float(p.x), y_[k] = float(p.y), z_[k] = float(p.z);
    }
    batch_.values(x_.data(), y_.data(), z_.data(), f_.data(), m);
    // No step can pass the surface: the batch's value at the float-rounded point lies within
    // float_error_ of the exact f at p (float_error.h), so f_batch − float_error_ ≤ f(p), and
    // for f(p) > 0 the ball of radius f(p)/λ around p holds no zero of f (λ bounds the slope
    // over the bounds). A ray that reaches this step inside the bounds is therefore free of
    // the surface up to t + radius, and hands over to the exact tracer once radius < tol.
    std::size_t kept = 0;
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint32_t i = active_[k];
      ++evaluations[i];
      const double radius = (double(f_[k]) - float_error_) * inv_lambda;
      // Near the surface, inside it, or NaN: the exact tracer takes over here.
      if (!(radius >= tol)) {
        free_to[i] = t_[i];
        continue;
      }
      t_[i] += radius;
      if (t_[i] > exit_[i]) continue;  // left the bounds: a miss (free_to stays ∞)
      active_[kept++] = i;
    }
    active_.resize(kept);
  }
  for (std::uint32_t i : active_) free_to[i] = t_[i];  // out of steps: the exact tracer decides
}

namespace {

// The index of a pixel (x, y) along the Z-order curve (bits interleaved).
std::uint32_t z_order(std::uint32_t x, std::uint32_t y) {
  std::uint32_t z = 0;
  for (int b = 0; b < 16; ++b) z |= ((x >> b) & 1u) << (2 * b) | ((y >> b) & 1u) << (2 * b + 1);
  return z;
}

}  // namespace

TraceResult Tracer::trace_segment(const Ray&, double, double) {
  throw std::logic_error("trace_segment: only the march tracer samples segments");
}

void TileMarcher::trace(const Tape& ssa, Tracer& march, const Ray* rays, std::size_t n, int columns,
                        int per_pixel, TraceResult* results) {
  march_ = &march;
  // Each ray's place on the curve in the high half, its index in the low one.
  order_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t pixel = std::uint32_t(k) / std::uint32_t(per_pixel);
    order_[k] =
        std::uint64_t(z_order(pixel % std::uint32_t(columns), pixel / std::uint32_t(columns)))
            << 32 |
        k;
  }
  std::sort(order_.begin(), order_.end());
  rays_.resize(n), enter_.resize(n), exit_.resize(n);
  done_.assign(n, 0), results_.assign(n, TraceResult{});
  double ta = INFINITY, tb = -INFINITY;
  for (std::size_t q = 0; q < n; ++q) {
    const Ray& r = rays[std::uint32_t(order_[q])];
    const Span span = clip(r, bounds_);
    rays_[q] = r, enter_[q] = span.enter, exit_[q] = span.exit;
    if (span.empty())
      done_[q] = 1;  // a miss without an evaluation
    else
      ta = std::min(ta, span.enter), tb = std::max(tb, span.exit);
  }
  // A budget of interval evaluations: where the intervals decide nothing (a field they
  // cannot bound) the tile is marched as before rather than split down to every segment.
  budget_ = 8 * long(n) + 64;
  if (ta <= tb) visit(ssa, 0, n, ta, tb);
  for (std::size_t q = 0; q < n; ++q) results[std::uint32_t(order_[q])] = results_[q];
}

// The march's samples of ray q in (from, to]; a hit ends the ray.
void TileMarcher::sample(std::size_t q, double from, double to) {
  const TraceResult r = march_->trace_segment(rays_[q], from, to);
  const int spent = results_[q].evaluations + r.evaluations;
  if (r.status != HitStatus::Miss) results_[q] = r, done_[q] = 1;
  results_[q].evaluations = spent;
}

// The rays a..b over [ta, tb]: those not yet done and inside the bounds somewhere in it;
// their segments' end points bound the box (each coordinate of o + t·d is monotone in t, in
// floating point too, so every sample the march takes in between lies within it). Earlier
// segments of each ray were proved or sampled before (front to back), so what is proved
// here leaves no sample out.
void TileMarcher::visit(const Tape& ssa, std::size_t a, std::size_t b, double ta, double tb) {
  Box box{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  Box far = box;  // the segments' far ends: the rays' spread across
  std::size_t live = 0, first_live = b;
  const auto extend = [](Box& x, Vec3 p) {
    for (int k = 0; k < 3; ++k)
      x.lo[k] = std::min(x.lo[k], p[k]), x.hi[k] = std::max(x.hi[k], p[k]);
  };
  const auto segment = [&](std::size_t q, double& from, double& to) {
    from = std::max(ta, enter_[q]), to = std::min(tb, exit_[q]);
    return !done_[q] && from <= to;
  };
  for (std::size_t q = a; q < b; ++q) {
    double from, to;
    if (!segment(q, from, to)) continue;
    if (live++ == 0) first_live = q;
    const Vec3 end = rays_[q].at(to);
    extend(box, rays_[q].at(from)), extend(box, end), extend(far, end);
  }
  if (live == 0) return;
  const double length = tb - ta;
  const bool short_segment = length <= kMinSteps * step_;
  if (budget_ <= 0 || (live <= kMinRays && short_segment)) {  // the march's samples decide
    for (std::size_t q = a; q < b; ++q) {
      double from, to;
      if (segment(q, from, to)) sample(q, ta, to);
    }
    return;
  }
  --budget_, ++results_[first_live].evaluations;
  Interval range;
  const Tape pruned = pruner_.prune(ssa, box, &range);
  if (range.lo > 0) return;  // no sample in the box can be a hit
  const double across = asperity::length(far.size());
  if (live > 1 && (across > length || short_segment)) {
    const std::size_t m = (a + b) / 2;
    visit(pruned, a, m, ta, tb), visit(pruned, m, b, ta, tb);
  } else {
    const double tm = 0.5 * (ta + tb);
    visit(pruned, a, b, ta, tm), visit(pruned, a, b, tm, tb);
  }
}

std::unique_ptr<Tracer> make_tracer(const Tape& tape, const TracerSettings& s, const Box& bounds) {
  switch (s.kind) {
    case TracerKind::Sphere:
    case TracerKind::Segment: return std::make_unique<SphereTracer>(tape, s, bounds);
    case TracerKind::March: return std::make_unique<MarchTracer>(tape, s, bounds);
    case TracerKind::Pov: return std::make_unique<PovTracer>(tape, s, bounds);
    case TracerKind::Hierarchy: return std::make_unique<HierarchyTracer>(s, bounds);
  }
  return nullptr;
}

}  // namespace asperity
