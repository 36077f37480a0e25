// What a render sees of the world besides the field: the camera, one light, the material,
// and the bounds that contain the surface (rays are clipped to them). A scene file fills
// them in (Scene::view); a program can as well.
#pragma once

#include "asperity/math/vec.h"

namespace asperity {

struct Camera {
  Vec3 eye{0, 0, 4}, look_at{0, 0, 0}, up{0, 1, 0};
  double fov_degrees = 40;  // full horizontal field of view (POV-Ray's angle)
  bool orthographic = false;
  double ortho_width = 2;  // horizontal extent of an orthographic view
};

struct Light {
  bool directional = true;
  Vec3 direction{-1, -1, -1};  // travel direction of a directional light
  Vec3 position{4, 4, 4};      // of a point light
  double intensity = 1;
  double ambient = 0.1;
  bool shadows = false;
};

struct Material {
  Vec3 color{0.8, 0.8, 0.8};
};

struct View {
  Camera camera;
  Light light;
  Material material;
  Box bounds{{-2, -2, -2}, {2, 2, 2}};
};

}  // namespace asperity
