#include "asperity/render/renderer.h"

#include "asperity/eval/float_error.h"
#include "asperity/eval/prune.h"
#include "asperity/util/progress.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace asperity {

void check_spp(int spp) {
  const int n = int(std::lround(std::sqrt(double(spp))));
  if (spp < 1 || spp > 256 || n * n != spp)
    throw std::invalid_argument("spp must be a square number from 1 to 256 (1, 4, 9, 16, ...)");
}

namespace {

using namespace render_channel;

constexpr int kTile = 16;

}  // namespace

namespace {

// A tile's tracers on its pruned tape.
struct TileTracers {
  Tape ssa, tape;
  TracerSettings settings;
  std::unique_ptr<Tracer> tracer;
  std::unique_ptr<PacketSphereTracer> packet;

  // Prunes the surface's tape over the region the rays cross within the bounds; false when
  // that gains nothing (no ray enters, or nothing was dropped or narrowed).
  bool prune(Pruner& pruner, const Tape& full, const std::vector<Ray>& rays, const Box& bounds,
             double reach) {
    bool any = false;
    Box region;
    for (const Ray& r : rays) {
      const Span span = clip(r, bounds);
      if (span.empty()) continue;
      for (const Vec3 p : {r.at(span.enter), r.at(span.exit)})
        for (int a = 0; a < 3; ++a) {
          region.lo[a] = any ? std::min(region.lo[a], p[a]) : p[a];
          region.hi[a] = any ? std::max(region.hi[a], p[a]) : p[a];
        }
      any = true;
    }
    if (!any) return false;
    // A tracer may look `reach` past a span's end (a probe, a march step), and computed
    // points round a hair off the exact segments.
    for (int a = 0; a < 3; ++a) {
      const double pad = reach + 1e-9 * (std::abs(region.lo[a]) + std::abs(region.hi[a]) + 1);
      region.lo[a] -= pad, region.hi[a] += pad;
    }
    ssa = pruner.prune(full, region);
    if (ssa.code.size() == full.code.size() && ssa.primitives == full.primitives) return false;
    tape = allocate_registers(ssa);
    return true;
  }
};

}  // namespace

RenderResult render(const Field& surface, const View& view, const RenderOptions& o) {
  check_spp(o.spp);
  const int n = int(std::lround(std::sqrt(double(o.spp))));
  const auto start = std::chrono::steady_clock::now();
  const bool packets = PacketSphereTracer::applies(o.tracer);
  const Tape ssa = compile_ssa(surface);
  const Tape tape = allocate_registers(ssa);  // what compile(surface) gives
  // Region pruning per tile (eval/prune.h) for the tracers that evaluate the field; not the
  // pov tracer, whose ray cache lives in one tracer across tiles.
  const bool prune_tiles =
      o.prune_tiles && (o.tracer.kind == TracerKind::Sphere ||
                        o.tracer.kind == TracerKind::Segment || o.tracer.kind == TracerKind::March);
  // The march tracer traces a tile's primary rays together, culled by intervals (TileMarcher).
  const bool march_tiles = prune_tiles && o.tracer.kind == TracerKind::March;
  // How far past a span's end a tracer may evaluate: its longest probe (tracer.cpp,
  // probe_length: 128 tolerances) or march step, twice over.
  const double reach = 2 * (256 * o.tracer.hit_tolerance + o.tracer.march_step);
  const double float_error = packets ? float_error_bound(ssa, view.bounds) : 0.0;
  const PinholeCamera camera(view.camera, o.width, o.height);
  TracerSettings tracer_settings = o.tracer;
  if (tracer_settings.kind == TracerKind::Segment) tracer_settings.ssa = &ssa;
  if (tracer_settings.kind == TracerKind::Hierarchy && tracer_settings.footprint_at_1 == 0 &&
      tracer_settings.footprint_at_0 == 0) {
    // Stop at balls the size of a pixel where they are seen.
    const double pixel = view.camera.orthographic
                             ? view.camera.ortho_width / o.width
                             : 2 * std::tan(view.camera.fov_degrees * M_PI / 360) / o.width;
    (view.camera.orthographic ? tracer_settings.footprint_at_0 : tracer_settings.footprint_at_1) =
        0.5 * pixel;
  }
  const Light& light = view.light;
  const Vec3 albedo = view.material.color;

  tbb::enumerable_thread_specific<std::unique_ptr<Tracer>> tracers(
      [&] { return make_tracer(tape, tracer_settings, view.bounds); });
  // Per thread: the packet marcher (when the settings allow it) and a tile's primary rays.
  struct TileRays {
    std::unique_ptr<PacketSphereTracer> packet;
    std::vector<Ray> rays;
    std::vector<double> free_to;
    std::vector<int> evaluations;
    Pruner pruner;
    std::unique_ptr<TileMarcher> marcher;  // the march tracer's, with region pruning
    std::vector<TraceResult> marched;
  };
  tbb::enumerable_thread_specific<TileRays> tile_rays([&] {
    TileRays t;
    if (packets)
      t.packet =
          std::make_unique<PacketSphereTracer>(tape, float_error, tracer_settings, view.bounds);
    if (march_tiles)
      t.marcher = std::make_unique<TileMarcher>(view.bounds, tracer_settings.march_step);
    return t;
  });
  struct Counts {
    long rays = 0, hits = 0, caps = 0, evals = 0;
  };
  tbb::enumerable_thread_specific<Counts> counts;

  RenderResult result;
  result.image = Image(o.width, o.height, render_channel_names());
  Image& img = result.image;
  // Square tiles from the top left; the pov tracer takes POV-Ray's blocks (its ray cache).
  const int side = tracer_settings.kind == TracerKind::Pov ? kPovBlock : kTile;
  const int tiles_across = (o.width + side - 1) / side;
  const long tiles = long(tiles_across) * ((o.height + side - 1) / side);
  {
    Progress progress(o.progress, "render", tiles, "tiles");
    auto trace_tile = [&](long index) {
      const int x0 = int(index % tiles_across) * side, y0 = int(index / tiles_across) * side;
      const int x1 = std::min(o.width, x0 + side), y1 = std::min(o.height, y0 + side);
      Tracer& tracer = *tracers.local();
      Counts& c = counts.local();
      TileRays& tr = tile_rays.local();
      tr.rays.clear();
      for (int j = y0; j < y1; ++j)
        for (int i = x0; i < x1; ++i)
          for (int sy = 0; sy < n; ++sy)
            for (int sx = 0; sx < n; ++sx)
              tr.rays.push_back(camera.ray(i + (sx + 0.5) / n, j + (sy + 0.5) / n));
      tr.free_to.assign(tr.rays.size(), -INFINITY);  // without packets: nothing proved yet
      tr.evaluations.assign(tr.rays.size(), 0);
      // The tile's own tape: what can matter where its primary rays cross the bounds (the
      // hull of their entry and exit points). Its values there are the full tape's, bit for
      // bit, so the primary rays trace as before; shadow rays leave the tile's region and
      // keep the full tape. Worth its tracers only when it is shorter or narrower.
      TileTracers local;
      PacketSphereTracer* packet = tr.packet.get();
      Tracer* primary = &tracer;
      if (prune_tiles) {
        if (local.prune(tr.pruner, ssa, tr.rays, view.bounds, reach)) {
          local.settings = tracer_settings;
          local.settings.ssa = &local.ssa;
          local.tracer = make_tracer(local.tape, local.settings, view.bounds);
          primary = local.tracer.get();
          if (packet) {
            local.packet = std::make_unique<PacketSphereTracer>(local.tape, float_error,
                                                                local.settings, view.bounds);
            packet = local.packet.get();
          }
        }
      }
      if (packet)
        packet->march(tr.rays.data(), tr.rays.size(), tr.free_to.data(), tr.evaluations.data());
      if (tr.marcher) {
        tr.marched.resize(tr.rays.size());
        tr.marcher->trace(primary == &tracer ? ssa : local.ssa, *primary, tr.rays.data(),
                          tr.rays.size(), x1 - x0, n * n, tr.marched.data());
      }
      std::size_t next_ray = 0;
      for (int j = y0; j < y1; ++j)
        for (int i = x0; i < x1; ++i) {
          float* px = img.at(i, j);
          Vec3 colour, normal_sum;
          double depth_sum = 0;
          int hits = 0, evals = 0, status = 0;
          for (int sy = 0; sy < n; ++sy)
            for (int sx = 0; sx < n; ++sx) {
              const std::size_t k = next_ray++;
              const Ray& ray = tr.rays[k];
              const TraceResult hit =
                  tr.marcher ? tr.marched[k] : primary->trace_from(ray, tr.free_to[k]);
              ++c.rays;
              evals += hit.evaluations + tr.evaluations[k];
              if (hit.status == HitStatus::StepCap) {
                status = 2;
                colour = colour + Vec3{1, 0, 1};  // magenta: never silently a miss
                continue;
              }
              if (hit.status != HitStatus::Hit) continue;
              ++hits;
              status = std::max(status, 1);
              const Vec3 p = ray.at(hit.t);
              normal_sum = normal_sum + hit.normal;
              depth_sum += hit.t;
              Vec3 to_light =
                  light.directional ? -normalize(light.direction) : normalize(light.position - p);
              double lit = std::max(0.0, dot(hit.normal, to_light));
              if (lit > 0 && light.shadows) {
                // Start the shadow ray off the surface by a few tolerances.
                const Ray shadow{
                    p + hit.normal * (20 * o.tracer.hit_tolerance + 4 * o.tracer.accuracy),
                    to_light};
                const TraceResult blocker = tracer.trace_shadow(shadow);
                evals += blocker.evaluations;
                const double light_t = light.directional ? INFINITY : length(light.position - p);
                if (blocker.status != HitStatus::Miss && blocker.t < light_t) lit = 0;
              }
              colour = colour + albedo * (light.ambient + light.intensity * lit);
            }
          const double inv = 1.0 / o.spp;
          px[R] = float(colour.x * inv), px[G] = float(colour.y * inv),
          px[B] = float(colour.z * inv);
          const int covered = hits + (status == 2 ? 1 : 0);
          px[A] = float(std::min(1.0, covered * inv));
          if (hits > 0) {
            const double len = length(normal_sum);
            const Vec3 nrm = len > 0 ? normal_sum * (1 / len) : Vec3{};
            px[NX] = float(nrm.x), px[NY] = float(nrm.y), px[NZ] = float(nrm.z);
            px[Z] = float(depth_sum / hits);
            ++c.hits;
          }
          if (status == 2) ++c.caps;
          px[Evals] = float(evals);
          px[Status] = float(status);
          c.evals += evals;
        }
      progress.advance();
    };
    // The pov tracer's ray cache carries from block to block as in POV-Ray's one thread, so
    // its blocks go in that order on one thread; the other tracers' rays are independent.
    if (tracer_settings.kind == TracerKind::Pov)
      for (long index = 0; index < tiles; ++index) trace_tile(index);
    else
      tbb::parallel_for(long(0), tiles, trace_tile);
  }

  // Flat display modes replace R G B (the shaded colour stays available in the EXR only as
  // the default mode; the other AOVs are always there).
  if (o.display != Mode::Shaded) {
    double zmin = INFINITY, zmax = 0, emax = 1;
    for (int j = 0; j < o.height; ++j)
      for (int i = 0; i < o.width; ++i) {
        const float* px = img.at(i, j);
        if (px[Status] == 1)
          zmin = std::min(zmin, double(px[Z])), zmax = std::max(zmax, double(px[Z]));
        emax = std::max(emax, double(px[Evals]));
      }
    for (int j = 0; j < o.height; ++j)
      for (int i = 0; i < o.width; ++i) {
        float* px = img.at(i, j);
        float v[3] = {0, 0, 0};
        switch (o.display) {
          case Mode::Normal:
            if (px[Status] == 1)
              for (int k = 0; k < 3; ++k) v[k] = px[NX + k] * 0.5f + 0.5f;
            break;
          case Mode::Depth:  // near is bright, far is dark
            if (px[Status] == 1)
              v[0] = v[1] = v[2] = float(1 - 0.8 * (px[Z] - zmin) / std::max(zmax - zmin, 1e-12));
            break;
          case Mode::Evals: v[0] = v[1] = v[2] = float(px[Evals] / emax); break;
          default:
            v[0] = px[Status] == 2 ? 1.f : 0.f, v[1] = px[Status] == 1 ? 1.f : 0.f,
            v[2] = px[Status] == 2 ? 1.f : 0.f;
            break;
        }
        if (px[Status] == 2 && o.display != Mode::Status && o.display != Mode::Evals)
          v[0] = 1, v[1] = 0, v[2] = 1;
        px[R] = v[0], px[G] = v[1], px[B] = v[2];
        if (o.display == Mode::Evals || o.display == Mode::Status) px[A] = 1;
      }
  }

  RenderStats& st = result.stats;
  for (const Counts& c : counts)
    st.rays += c.rays, st.hits += c.hits, st.step_cap_pixels += c.caps, st.evaluations += c.evals;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  st.lipschitz = o.tracer.lipschitz;
  st.threads =
      tracer_settings.kind == TracerKind::Pov
          ? 1
          : int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
  return result;
}

}  // namespace asperity
