// Comparing two renders of the same field (asperity's, POV-Ray's, Blender's): coverage from
// alpha, colour by OpenImageIO's compare (RMSE, PSNR, OIIO-style fail counts), normals and
// depth where both images carry them, and a difference picture.
#pragma once

#include <limits>

#include "asperity/image/image.h"
#include "asperity/image/pixels.h"
#include "asperity/math/vec.h"

namespace asperity {

// Where an image keeps its normals: asperity's N.X N.Y N.Z channels, or R G B as n·½ + ½
// (the flat normal modes of the Blender export and of `asperity render --aov normal`).
enum class NormalSource { None, Aov, Rgb };

struct CompareThresholds {
  float failthresh = 0.02f;  // a channel differing by more than this fails the pixel
  float failpercent = 1;     // the comparison fails when more than this % of pixels fail
  float hardfail = std::numeric_limits<float>::infinity();  // or when any channel differs by more
  // idiff's warning level: more than warnpercent % of pixels with a channel beyond warnthresh
  // (one step of an 8-bit image) is a warning.
  float warnthresh = 0.004f;
  float warnpercent = 0;
};

struct ImageComparison {
  long pixels = 0, covered_a = 0, covered_b = 0, covered_both = 0, coverage_differ = 0;
  double covered_share_a = 0, covered_share_b = 0;  // covered pixels / pixels
  // Intersection over union of the covered pixels; 0 when neither image covers any (an empty
  // image is a fault to find, not an agreement). IoU ≤ min/max of the two shares, so a bar on
  // it also bounds how far the shares may differ.
  double coverage_iou = 0;
  double rmse = 0, psnr = 0, mean_error = 0, max_error = 0;  // R G B
  long fail_pixels = 0, warn_pixels = 0;
  double fail_percent = 0, warn_percent = 0;
  bool passed = true;   // within the fail thresholds
  bool warned = false;  // passed, but beyond the warning thresholds
  bool has_normals = false;
  // Degrees, over the pixels both cover; NaN when there are none.
  double normal_mean = 0, normal_median = 0, normal_p99 = 0, normal_max = 0;
  bool has_depth = false;
  double depth_rel_mean = 0, depth_rel_max = 0;  // |Za − Zb| / Za, both covered; NaN if none
};

NormalSource normal_source_of(const Image& image);  // Aov if it has N.X N.Y N.Z, else Rgb
// Pixels with alpha above `above` (all if no A) / pixels.
double covered_share(const Image& image, float above = 0.5f);
ImageComparison compare_images(const Image& a, const Image& b,
                               const CompareThresholds& thresholds = {},
                               NormalSource normals_a = NormalSource::None,
                               NormalSource normals_b = NormalSource::None);

// The error at each pixel both images cover, on a heat scale from black (0) to pale yellow
// (full_scale and above): colour as the largest |ΔR|, |ΔG|, |ΔB|; normal as the angle in
// degrees; depth as |Za − Zb| / Za. Coverage differences are magenta (a only) and green
// (b only), pixels neither covers dark grey. The picture a person looks at.
Image difference_image(const Image& a, const Image& b, Mode what = Mode::Shaded,
                       double full_scale = 0.1, NormalSource normals_a = NormalSource::Aov,
                       NormalSource normals_b = NormalSource::Aov);

// The heat scale's colours (sRGB, 0..1) at fractions of full scale, linear in between, for a
// colour bar that matches the picture.
struct HeatStop {
  double at;
  float r, g, b;
};
inline constexpr HeatStop kHeatScale[] = {{0.00, 0.00f, 0.00f, 0.02f},
                                          {0.25, 0.34f, 0.06f, 0.43f},
                                          {0.50, 0.73f, 0.21f, 0.33f},
                                          {0.75, 0.98f, 0.55f, 0.04f},
                                          {1.00, 0.99f, 1.00f, 0.64f}};
Vec3 heat_colour(double fraction);  // fraction of full scale, clamped to [0, 1]

// The agreement of another renderer's flat normal image (R G B = n·½ + ½, A = coverage)
// with asperity's render (its AOVs).
struct NormalAgreement {
  double coverage_mismatch = 0;  // fraction of pixels
  double mean_degrees = 0, median_degrees = 0, max_degrees = 0;
  long both = 0;
};
NormalAgreement compare_normals(const Image& asperity_render, const Image& other);

}  // namespace asperity
