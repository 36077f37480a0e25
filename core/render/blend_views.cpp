#include "asperity/render/blend_views.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/tape.h"
#include "asperity/field/semantics.h"
#include "asperity/image/orientation.h"
#include "asperity/render/camera.h"

namespace asperity {

namespace {

int channel(const Image& image, const std::string& name) {
  const auto it = std::find(image.channel_names.begin(), image.channel_names.end(), name);
  if (it == image.channel_names.end())
    throw std::invalid_argument("the render has no " + name + " channel");
  return int(it - image.channel_names.begin());
}

// Newton steps along the gradient onto the surface.
Vec3 project(PointEvaluator& f, Vec3 p) {
  for (int k = 0; k < 4; ++k) {
    const Dual d = f.gradient(p);
    const double g2 = dot(d.d, d.d);
    if (!(g2 > 0)) break;
    p = p - d.d * (d.v / g2);
  }
  return p;
}

// Whether the blend lies below min(f_A, f_B) at p (its band), by more than the rounding of
// formulas that equal the min there (the superelliptic f_AB = r_A·(1 − g_A) where g_B = 0).
bool in_band(const BlendSite& site, PointEvaluator& fa, PointEvaluator& fb, Vec3 p) {
  const double a = fa.value(p), b = fb.value(p);
  const double tolerance = 1e-12 * (1 + std::abs(a) + std::abs(b));
  return blend_value(site.node, a, b) < semantics::min(a, b) - tolerance;
}

// Whether p (put on the surface) is a point of this blend's own zero set, not of another
// part of the surface (a union of several blends).
bool on_blend(const BlendSite& site, PointEvaluator& fa, PointEvaluator& fb, Vec3 p,
              double tolerance) {
  return std::abs(blend_value(site.node, fa.value(p), fb.value(p))) <= tolerance;
}

// Heat from yellow (just beyond the contact region) to red (at the bulge).
Vec3 heat(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return Vec3{1.0, 0.85, 0.2} * (1 - t) + Vec3{0.8, 0.08, 0.05} * t;
}
const Vec3 kWithinContact{0.3, 0.55, 0.95};

Vec3 added_colour(double distance, double bulge) {
  if (!(distance > 0)) return kWithinContact;
  return heat(bulge > 0 ? distance / bulge : 1.0);
}

}  // namespace

SurfaceHits::SurfaceHits(const Field& surface, const View& v, const Image& render)
    : view(v), width(render.width), height(render.height) {
  const int z = channel(render, "Z"), status = channel(render, "status");
  const PinholeCamera camera(view.camera, width, height);
  points.assign(std::size_t(width) * height, Vec3{NAN, NAN, NAN});
  const Tape tape = compile(surface);
  tbb::enumerable_thread_specific<PointEvaluator> evaluators([&] { return PointEvaluator(tape); });
  tbb::parallel_for(0, height, [&](int j) {
    PointEvaluator& f = evaluators.local();
    for (int i = 0; i < width; ++i) {
      const float* px = render.at(i, j);
      if (px[status] == 1)
        points[std::size_t(j) * width + i] = project(f, camera.pixel_ray(i, j).at(px[z]));
    }
  });
}

SeamMeasure seam_continuity(const Field& surface, const BlendSite& site, const SurfaceHits& hits) {
  const View& view = hits.view;
  const std::vector<Vec3>& points = hits.points;
  PointEvaluator f(compile(surface)), fa(compile(site.a)), fb(compile(site.b));
  const auto band = [&](Vec3 p) { return in_band(site, fa, fb, p); };
  const auto on_surface = [&](Vec3 p) { return project(f, p); };
  std::vector<double> jumps;
  std::size_t skipped = 0;
  const double tolerance = 1e-9 * length(view.bounds.hi - view.bounds.lo);
  // Neighbours farther apart than a few pixels' footprint lie on different sheets (across a
  // silhouette): no seam between them.
  const double per_pixel =
      view.camera.orthographic
          ? view.camera.ortho_width / hits.width
          : 2 * std::tan(view.camera.fov_degrees * std::numbers::pi / 360) / hits.width;
  const auto footprint = [&](Vec3 p) {
    return view.camera.orthographic ? per_pixel : per_pixel * length(p - view.camera.eye);
  };
  const auto cross = [&](Vec3 p, Vec3 q) {
    if (!std::isfinite(p.x) || !std::isfinite(q.x)) return;
    if (length(p - q) > 4 * footprint(p)) return;
    if (!on_blend(site, fa, fb, p, tolerance) || !on_blend(site, fa, fb, q, tolerance)) return;
    const bool band_p = band(p);
    if (band_p == band(q)) return;
    // Bisect the segment, each point put back on the surface, for where the band ends.
    double lo = 0, hi = 1;
    for (int k = 0; k < 40; ++k) {
      const double mid = 0.5 * (lo + hi);
      (band(on_surface(p + (q - p) * mid)) == band_p ? lo : hi) = mid;
    }
    constexpr double eps = 1e-5;  // of the pixels' distance
    const Vec3 before = on_surface(p + (q - p) * std::max(lo - eps, 0.0));
    const Vec3 after = on_surface(p + (q - p) * std::min(hi + eps, 1.0));
    const auto angle = [](Vec3 u, Vec3 v) {
      return std::acos(std::clamp(dot(normalize(u), normalize(v)), -1.0, 1.0)) * 180 /
             std::numbers::pi;
    };
    // The nearer component's own normal across the same points: where it bends there (the
    // seam runs along a box's edge, or a fractal distance's nearest ball changes), that much
    // of the jump is the component's, not the blend's.
    PointEvaluator& nearer = fa.value(before) < fb.value(before) ? fa : fb;
    const double own = angle(nearer.gradient(before).d, nearer.gradient(after).d);
    if (own > 1) ++skipped;
    jumps.push_back(std::max(angle(f.gradient(before).d, f.gradient(after).d) - own, 0.0));
  };
  const int w = hits.width, h = hits.height;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const Vec3 p = points[std::size_t(j) * w + i];
      if (i + 1 < w) cross(p, points[std::size_t(j) * w + i + 1]);
      if (j + 1 < h) cross(p, points[std::size_t(j + 1) * w + i]);
    }
  SeamMeasure m;
  m.crossings = jumps.size();
  m.on_component_creases = skipped;
  if (jumps.empty()) return m;
  std::sort(jumps.begin(), jumps.end());
  m.max_degrees = jumps.back();
  m.p99_degrees = jumps[std::size_t(0.99 * double(jumps.size() - 1))];
  return m;
}

CrossHatch cross_hatch(const BlendSite& site, const SurfaceHits& hits, const Image& normal_map,
                       double sigma, double threshold) {
  if (normal_map.width != hits.width || normal_map.height != hits.height)
    throw std::invalid_argument("cross_hatch: the normal map must have the render's size");
  const std::vector<Vec3>& points = hits.points;
  PointEvaluator fa(compile(site.a)), fb(compile(site.b));
  const double tolerance = 1e-9 * length(hits.view.bounds.hi - hits.view.bounds.lo);
  // The blend's region, and the rest of the surface (whose grain sets the scale).
  std::vector<float> mask(points.size(), 0.0f), rest(points.size(), 0.0f);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 p = points[i];
    if (!std::isfinite(p.x)) continue;
    const bool blended = in_band(site, fa, fb, p) && on_blend(site, fa, fb, p, tolerance);
    (blended ? mask : rest)[i] = 1;
  }
  const int normals[] = {channel(normal_map, "N.X"), channel(normal_map, "N.Y"),
                         channel(normal_map, "N.Z")};
  const Orientation o = orientation_coherence(normal_map, normals, mask, sigma);
  // Grain is what the rest of the surface has: a pixel whose detail is under a tenth of the
  // rest's median energy has none to cross, and where that median itself is under 0.03 at a
  // window of 8 pixels (per pixel², so (8/σ)² at others) the components have no grain at all
  // and nothing is a cross-hatch: the curvature the high pass leaves of smooth components
  // measured 0.006–0.007 (blend-fillets' balls and slabs) and 4e-5 (Figure 6's cylinders),
  // Figure 6's bark 0.13 (512 px, 2026-12-18).
  const std::vector<float> rest_energy =
      orientation_coherence(normal_map, normals, rest, sigma).energy;
  std::vector<float> own;  // over the rest's pixels, a flat face's zeros included
  for (std::size_t i = 0; i < rest.size(); ++i)
    if (rest[i] > 0) own.push_back(rest_energy[i]);
  double median = 0;
  if (!own.empty()) {
    std::nth_element(own.begin(), own.begin() + std::ptrdiff_t(own.size() / 2), own.end());
    median = own[own.size() / 2];
  }
  const bool grain = median >= 0.03 * (8 / sigma) * (8 / sigma);
  const double floor = 0.1 * median;
  CrossHatch out;
  out.pixel_class.assign(mask.size(), CrossHatch::Pixel::Outside);
  double sum = 0;
  std::size_t hatched = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i] == 0) continue;
    ++out.pixels, sum += o.coherence[i];
    using P = CrossHatch::Pixel;
    out.pixel_class[i] = !grain || o.energy[i] <= floor ? P::NoGrain
                         : o.coherence[i] < threshold   ? P::Hatched
                                                        : P::OneGrain;
    hatched += out.pixel_class[i] == P::Hatched;
  }
  if (out.pixels) out.share = double(hatched) / out.pixels, out.mean_coherence = sum / out.pixels;
  return out;
}

Image cross_hatch_picture(const Image& render, const CrossHatch& hatch) {
  Image out(render.width, render.height, {"R", "G", "B"});
  for (int j = 0; j < render.height; ++j)
    for (int i = 0; i < render.width; ++i) {
      const float* px = render.at(i, j);
      float* o = out.at(i, j);
      const double light = std::max({px[0], px[1], px[2]});
      Vec3 c{light, light, light};  // the rest in grey, so that the tints stand out
      switch (hatch.pixel_class[std::size_t(j) * render.width + i]) {
        case CrossHatch::Pixel::Outside: break;
        case CrossHatch::Pixel::OneGrain: c = Vec3{0.25, 0.85, 0.3} * (0.35 + 0.65 * light); break;
        case CrossHatch::Pixel::Hatched: c = Vec3{0.95, 0.15, 0.1} * (0.35 + 0.65 * light); break;
        case CrossHatch::Pixel::NoGrain: c = Vec3{0.45, 0.55, 0.8} * (0.35 + 0.65 * light); break;
      }
      o[0] = float(c.x), o[1] = float(c.y), o[2] = float(c.z);
    }
  return out;
}

Image bulge_heat(const std::vector<BlendSite>& sites, const std::vector<BulgeMeasure>& measures,
                 const SurfaceHits& hits, const Image& render) {
  if (render.width != hits.width || render.height != hits.height)
    throw std::invalid_argument("bulge_heat: the render must be the hits' own");
  std::vector<PointEvaluator> fa, fb;
  for (const BlendSite& site : sites)
    fa.emplace_back(compile(site.a)), fb.emplace_back(compile(site.b));
  Image out(render.width, render.height, {"R", "G", "B"});
  const View& view = hits.view;
  const double tolerance = 1e-9 * length(view.bounds.hi - view.bounds.lo);
  const double albedo =
      std::max({view.material.color.x, view.material.color.y, view.material.color.z, 1e-6});
  for (int j = 0; j < render.height; ++j)
    for (int i = 0; i < render.width; ++i) {
      const float* px = render.at(i, j);
      float* o = out.at(i, j);
      o[0] = px[0], o[1] = px[1], o[2] = px[2];
      // On the surface (SurfaceHits): a point of the components' own surfaces has a value of
      // a few ulps, not the tracer's tolerance, and is not taken for added material.
      const Vec3 p = hits.points[std::size_t(j) * render.width + i];
      if (!std::isfinite(p.x)) continue;
      for (std::size_t k = 0; k < sites.size(); ++k) {
        if (!(fa[k].value(p) > 0 && fb[k].value(p) > 0 && in_band(sites[k], fa[k], fb[k], p) &&
              on_blend(sites[k], fa[k], fb[k], p, tolerance)))
          continue;
        // The shading's brightness, on the heat colour.
        const double light = std::max({px[0], px[1], px[2]}) / albedo;
        const Vec3 c = added_colour(measures[k].distance_to_contact(p), measures[k].bulge) * light;
        o[0] = float(c.x), o[1] = float(c.y), o[2] = float(c.z);
        break;
      }
    }
  return out;
}

Image bulge_slice(const BlendSite& site, const BulgeMeasure& measure, const PlotSettings& plot) {
  const int ua = plot.plane == "yz" ? 1 : 0, va = plot.plane == "xy" ? 1 : 2, wa = 3 - ua - va;
  // The plot's plane over the blend's own region, padded by a quarter, at the plot's width;
  // at the plot's slice coordinate where that cuts the region, else through its middle.
  PlotSettings plane = plot;
  const Box& r = measure.region;
  const double pad_u = 0.25 * (r.hi[ua] - r.lo[ua]), pad_v = 0.25 * (r.hi[va] - r.lo[va]);
  plane.min[0] = r.lo[ua] - pad_u, plane.max[0] = r.hi[ua] + pad_u;
  plane.min[1] = r.lo[va] - pad_v, plane.max[1] = r.hi[va] + pad_v;
  if (!(plot.slice >= r.lo[wa] && plot.slice <= r.hi[wa]))
    plane.slice = 0.5 * (r.lo[wa] + r.hi[wa]);
  plane.height = std::max(1, int(std::lround(plane.width * (plane.max[1] - plane.min[1]) /
                                             (plane.max[0] - plane.min[0]))));
  PointEvaluator fa(compile(site.a)), fb(compile(site.b));
  Image out(plane.width, plane.height, {"R", "G", "B"});
  for (int j = 0; j < plane.height; ++j)
    for (int i = 0; i < plane.width; ++i) {
      Vec3 p;
      p[ua] = plane.min[0] + (i + 0.5) / plane.width * (plane.max[0] - plane.min[0]);
      p[va] = plane.max[1] - (j + 0.5) / plane.height * (plane.max[1] - plane.min[1]);
      p[wa] = plane.slice;
      const double a = fa.value(p), b = fb.value(p);
      Vec3 c{1, 1, 1};
      if (a <= 0 || b <= 0)
        c = {0.55, 0.56, 0.6};
      else if (blend_value(site.node, a, b) <= 0)
        c = added_colour(measure.distance_to_contact(p), measure.bulge);
      else if (a <= measure.fillet_radius && b <= measure.fillet_radius)
        c = {0.88, 0.92, 1.0};  // the contact region, where nothing was added
      float* o = out.at(i, j);
      o[0] = float(c.x), o[1] = float(c.y), o[2] = float(c.z);
    }
  return out;
}

}  // namespace asperity
