#include "asperity/eval/lipschitz.h"
#include "asperity/fractal/fields.h"
#include "asperity/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace asperity {

RenderOptions render_options(const Scene& scene, const Field& surface) {
  RenderOptions o;
  o.width = scene.render.width, o.height = scene.render.height, o.spp = scene.render.spp;
  o.tracer.lipschitz = lipschitz_bound(surface, scene.bounds);
  // Sphere tracing needs a finite global bound: without one, and without a tracer named, the
  // surface is marched (tile by tile, culled by intervals: render/tracer.h, TileMarcher).
  o.tracer.kind = scene.render.tracer_given || std::isfinite(o.tracer.lipschitz)
                      ? scene.render.tracer
                      : TracerKind::March;
  o.tracer.hit_tolerance = scene.render.hit_tolerance;
  o.tracer.max_steps = scene.render.max_steps;
  o.tracer.relaxation = scene.render.relaxation;
  o.tracer.march_step = scene.render.march_step;
  o.tracer.accuracy = scene.render.accuracy;
  o.tracer.max_gradient = scene.render.max_gradient;
  // The hierarchy tracer reads the fractal system of a surface ifs_distance(...) − c.
  o.tracer.system = distance_system_of(surface);
  return o;
}

namespace {

double default_shell(const Scene& scene) {
  const Vec3 size = scene.bounds.size();
  return std::max({size.x, size.y, size.z}) / 64;
}

}  // namespace

Medium scene_medium(const Scene& scene) {
  const VolumeSettings& v = scene.volume;
  Medium m;
  const double shell = v.shell > 0 ? v.shell : default_shell(scene);
  if (v.density) {
    m.density = *v.density;
  } else {
    if (!scene.surface)
      throw std::invalid_argument(
          "the scene has no [volume] density and no surface to make a soft shell of");
    m.density = -*scene.surface * Field(1 / shell);
  }
  m.scale = v.scale > 0 ? v.scale : 8 / shell;
  m.color = v.color.value_or(scene.material.color);
  m.absorption_color = v.absorption_color;
  m.emission_color = v.emission_color;
  m.emission = v.emission;
  return m;
}

double volume_step(const Scene& scene) {
  const VolumeSettings& v = scene.volume;
  return v.step > 0 ? v.step : (v.shell > 0 && !v.density ? v.shell : default_shell(scene)) / 8;
}

}  // namespace asperity
