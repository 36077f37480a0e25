// Agreement between an asperity render and another renderer's flat normal image.
#pragma once

#include "render/image.h"

namespace asperity {

struct NormalAgreement {
  double coverage_mismatch = 0;  // fraction of pixels covered by one image and not the other
  double mean_degrees = 0, median_degrees = 0, max_degrees = 0;  // normal angle, pixels both cover
  long both = 0;
};

// `reference`: asperity's render (its AOVs: N.X N.Y N.Z and status). `other`: R G B = n·½ + ½
// and A = coverage, as the POV-Ray and Blender normal modes write them (other decodings:
// pass a decoder).
NormalAgreement compare_normals(const Image& reference, const Image& other);

}  // namespace asperity
