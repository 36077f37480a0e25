#include "asperity/render/camera.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace asperity {

CameraFrame camera_frame(const Camera& c) {
  CameraFrame f;
  f.forward = normalize(c.look_at - c.eye);
  f.right = normalize(cross(f.forward, c.up));  // right-handed: forward × up points right
  f.up = cross(f.right, f.forward);
  return f;
}

std::array<std::array<double, 4>, 4> camera_to_world(const Camera& c) {
  const CameraFrame f = camera_frame(c);
  return {{{f.right.x, f.up.x, -f.forward.x, c.eye.x},
           {f.right.y, f.up.y, -f.forward.y, c.eye.y},
           {f.right.z, f.up.z, -f.forward.z, c.eye.z},
           {0, 0, 0, 1}}};
}

PinholeCamera::PinholeCamera(const Camera& c, int width, int height)
    : c_(c), width_(width), height_(height) {
  const CameraFrame f = camera_frame(c);
  forward_ = f.forward, right_ = f.right, up_ = f.up;
  tan_half_ = std::tan(c.fov_degrees * std::numbers::pi / 360);
}

Ray PinholeCamera::ray(double px, double py) const {
  // x0, y0 in [−½, ½] across the image, as POV-Ray's (i + 0.5)/W − 0.5 and 0.5 − (j + 0.5)/H.
  const double x0 = px / width_ - 0.5, y0 = 0.5 - py / height_;
  const double aspect = double(width_) / height_;
  if (c_.orthographic) {
    const Vec3 o = c_.eye + right_ * (x0 * c_.ortho_width) + up_ * (y0 * c_.ortho_width / aspect);
    return {o, forward_};
  }
  // The image plane at distance 1 spans tan(fov/2) either side horizontally.
  const Vec3 d = forward_ + right_ * (2 * x0 * tan_half_) + up_ * (2 * y0 * tan_half_ / aspect);
  return {c_.eye, normalize(d)};
}

Span clip(const Ray& r, const Box& b) {
  double enter = 0, exit = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double inv = 1 / r.dir[a];
    double t0 = (b.lo[a] - r.origin[a]) * inv, t1 = (b.hi[a] - r.origin[a]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    if (std::isnan(t0)) {  // parallel to the slab: inside it or not
      if (r.origin[a] < b.lo[a] || r.origin[a] > b.hi[a]) return {1, 0};
      continue;
    }
    enter = std::max(enter, t0);
    exit = std::min(exit, t1);
  }
  return {enter, exit};
}

}  // namespace asperity
