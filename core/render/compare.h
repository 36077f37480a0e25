// Comparing two renders of the same field (asperity's, POV-Ray's, Blender's): coverage from
// alpha, colour by OpenImageIO's compare (RMSE, PSNR, OIIO-style fail counts), normals and
// depth where both images carry them, and a difference picture.
#pragma once

#include <limits>

#include "render/image.h"

namespace asperity {

// Where an image keeps its normals: asperity's N.X N.Y N.Z channels, or R G B as n·½ + ½
// (the flat normal modes of the Blender export and of `asperity render --aov normal`).
enum class NormalSource { None, Aov, Rgb };

struct CompareThresholds {
  float failthresh = 0.02f;  // a channel differing by more than this fails the pixel
  float failpercent = 1;     // the comparison fails when more than this % of pixels fail
  float hardfail = std::numeric_limits<float>::infinity();  // or when any channel differs by more
};

struct ImageComparison {
  long pixels = 0, covered_a = 0, covered_b = 0, covered_both = 0, coverage_differ = 0;
  double coverage_iou = 1;
  double rmse = 0, psnr = 0, mean_error = 0, max_error = 0;  // R G B
  long fail_pixels = 0;
  double fail_percent = 0;
  bool passed = true;
  bool has_normals = false;
  double normal_mean = 0, normal_median = 0, normal_p99 = 0, normal_max = 0;  // degrees, both covered
  bool has_depth = false;
  double depth_rel_mean = 0, depth_rel_max = 0;  // |Za − Zb| / Za, both covered
};

NormalSource normal_source_of(const Image& image);  // Aov if it has N.X N.Y N.Z, else Rgb
ImageComparison compare_images(const Image& a, const Image& b, const CompareThresholds& thresholds = {},
                               NormalSource normals_a = NormalSource::None, NormalSource normals_b = NormalSource::None);

// |a − b| in R G B, scaled so that `full_scale` is white, with coverage differences in
// magenta (a only) and green (b only): the picture a person looks at.
Image difference_image(const Image& a, const Image& b, float full_scale = 0.1f);

// The agreement of another renderer's flat normal image (R G B = n·½ + ½, A = coverage)
// with asperity's render (its AOVs).
struct NormalAgreement {
  double coverage_mismatch = 0;  // fraction of pixels
  double mean_degrees = 0, median_degrees = 0, max_degrees = 0;
  long both = 0;
};
NormalAgreement compare_normals(const Image& asperity_render, const Image& other);

}  // namespace asperity
