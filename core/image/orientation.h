// How strongly an image's detail runs one way: the coherence of its structure tensor
// (Bigün & Granlund 1987; Jähne, "Digital Image Processing", ch. 13). Per pixel, with the
// gradients g of the chosen channels (each high-passed first, so that the surface's own
// curvature does not count), J = G_σ * Σ_channels g gᵀ and
//
//   coherence = ((λ1 − λ2)/(λ1 + λ2))² = ((Jxx − Jyy)² + 4 Jxy²)/(Jxx + Jyy)²,
//
// 1 where the detail is stripes of one direction (one grain), near 0 where two directions
// cross (a cross-hatch) or there is none. Pixels outside `mask` (0) neither count nor are
// counted: every sum is normalised by the mask's own blurred weight.
#pragma once

#include <span>
#include <vector>

#include "asperity/image/image.h"

namespace asperity {

// One value per pixel (row-major), 0 outside the mask: the coherence, and the detail's
// energy Jxx + Jyy (where it is near 0 there is no detail whose direction could count).
// `sigma` is the tensor's window in pixels; it should hold a period or two of the detail. The
// high pass removes a blur of 3·sigma.
struct Orientation {
  std::vector<float> coherence, energy;
};
Orientation orientation_coherence(const Image& image, std::span<const int> channels,
                                  const std::vector<float>& mask, double sigma);

}  // namespace asperity
