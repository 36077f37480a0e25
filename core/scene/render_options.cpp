#include "asperity/eval/lipschitz.h"
#include "asperity/fractal/fields.h"
#include "asperity/scene/scene.h"

namespace asperity {

RenderOptions render_options(const Scene& scene, const Field& surface) {
  RenderOptions o;
  o.width = scene.render.width, o.height = scene.render.height, o.spp = scene.render.spp;
  o.tracer.kind = scene.render.tracer;
  o.tracer.lipschitz = lipschitz_bound(surface, scene.bounds);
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

}  // namespace asperity
