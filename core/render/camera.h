// POV-Ray's pinhole camera in asperity's right-handed, y-up world (docs/renderers.md):
// eye, look-at, up, full horizontal field of view; rays through pixel centres, pixel (0, 0)
// at the top left. The same primary rays are what the exporters reproduce.
#pragma once

#include <array>

#include "asperity/math/vec.h"
#include "asperity/render/view.h"

namespace asperity {

struct Ray {
  Vec3 origin, dir;  // dir has unit length
  Vec3 at(double t) const { return origin + dir * t; }
};

// The camera's orthonormal frame: forward towards look_at, right = forward × up (so the
// frame is right-handed), and up re-orthogonalised.
struct CameraFrame {
  Vec3 forward, right, up;
};
CameraFrame camera_frame(const Camera& c);
// The camera-to-world matrix (rows; right, up, backward as columns, the eye as translation)
// of a camera looking along its −Z with +Y up, as Blender's and OpenGL's cameras do.
std::array<std::array<double, 4>, 4> camera_to_world(const Camera& c);

class PinholeCamera {
 public:
  PinholeCamera(const Camera& c, int width, int height);

  // The ray through the point (px, py) of the image plane in pixel units: (i + 0.5, j + 0.5)
  // is the centre of pixel (i, j).
  Ray ray(double px, double py) const;
  Ray pixel_ray(int i, int j) const { return ray(i + 0.5, j + 0.5); }

  Vec3 forward() const { return forward_; }

 private:
  Camera c_;
  int width_, height_;
  Vec3 forward_, right_, up_;
  double tan_half_;  // tan(fov/2)
};

// [t_enter, t_exit] of the ray inside the box; empty (enter > exit) if it misses.
struct Span {
  double enter, exit;
  bool empty() const { return !(enter <= exit); }
};
Span clip(const Ray& r, const Box& b);

}  // namespace asperity
