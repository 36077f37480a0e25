#include "asperity/image/compare.h"

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "asperity/math/vec.h"

namespace asperity {

namespace {

int channel(const Image& img, const char* name) {
  for (int c = 0; c < img.channels; ++c)
    if (img.channel_names[c] == name) return c;
  return -1;
}

bool covered(const Image& img, int alpha, int x, int y) {
  return alpha < 0 || img.at(x, y)[alpha] > 0.5f;
}

Vec3 normal_at(const Image& img, NormalSource src, int nx, int x, int y) {
  const float* p = img.at(x, y);
  if (src == NormalSource::Aov) return Vec3{p[nx], p[nx + 1], p[nx + 2]};
  return Vec3{2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1};
}

// An OpenImageIO buffer of the R G B channels.
OIIO::ImageBuf rgb_buffer(const Image& img) {
  OIIO::ImageSpec spec(img.width, img.height, 3, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(spec);
  std::vector<float> rgb(std::size_t(img.width) * img.height * 3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c)
        rgb[(std::size_t(y) * img.width + x) * 3 + c] = c < img.channels ? img.at(x, y)[c] : 0.0f;
  buf.set_pixels(OIIO::ROI(0, img.width, 0, img.height, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT,
                 rgb.data());
  return buf;
}

}  // namespace

NormalSource normal_source_of(const Image& image) {
  return channel(image, "N.X") >= 0 ? NormalSource::Aov : NormalSource::Rgb;
}

ImageComparison compare_images(const Image& a, const Image& b, const CompareThresholds& t,
                               NormalSource na, NormalSource nb) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("the images differ in size: " + std::to_string(a.width) + "x" +
                                std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                                std::to_string(b.height));
  ImageComparison r;
  r.pixels = long(a.width) * a.height;
  const int aa = channel(a, "A"), ab = channel(b, "A");
  const int nxa = channel(a, "N.X"), nxb = channel(b, "N.X");
  const int za = channel(a, "Z"), zb = channel(b, "Z");
  if (na == NormalSource::Aov && nxa < 0)
    throw std::invalid_argument("the first image has no N.X N.Y N.Z channels");
  if (nb == NormalSource::Aov && nxb < 0)
    throw std::invalid_argument("the second image has no N.X N.Y N.Z channels");
  r.has_normals = na != NormalSource::None && nb != NormalSource::None;
  r.has_depth = za >= 0 && zb >= 0;
  std::vector<double> angles;
  double depth_sum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const bool ca = covered(a, aa, x, y), cb = covered(b, ab, x, y);
      r.covered_a += ca, r.covered_b += cb, r.coverage_differ += ca != cb;
      if (!(ca && cb)) continue;
      ++r.covered_both;
      if (r.has_normals) {
        const Vec3 u = normal_at(a, na, nxa, x, y), v = normal_at(b, nb, nxb, x, y);
        const double lu = length(u), lv = length(v);
        if (lu > 0 && lv > 0)
          angles.push_back(std::acos(std::clamp(dot(u, v) / (lu * lv), -1.0, 1.0)) * 180 /
                           std::numbers::pi);
      }
      if (r.has_depth) {
        const double da = a.at(x, y)[za], db = b.at(x, y)[zb];
        const double rel = std::abs(da - db) / std::max(std::abs(da), 1e-12);
        depth_sum += rel;
        r.depth_rel_max = std::max(r.depth_rel_max, rel);
      }
    }
  const long either = r.covered_a + r.covered_b - r.covered_both;
  // Two empty images agree on nothing a person would look at: IoU 0, and the normal and depth
  // errors, having no pixel to measure, NaN, so that no expectation on them can hold.
  r.coverage_iou = either ? double(r.covered_both) / double(either) : 0.0;
  r.covered_share_a = double(r.covered_a) / double(r.pixels);
  r.covered_share_b = double(r.covered_b) / double(r.pixels);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (r.has_depth && r.covered_both)
    r.depth_rel_mean = depth_sum / double(r.covered_both);
  else if (r.has_depth)
    r.depth_rel_mean = r.depth_rel_max = kNaN;
  if (r.has_normals && angles.empty())
    r.normal_mean = r.normal_median = r.normal_p99 = r.normal_max = kNaN;
  if (!angles.empty()) {
    double sum = 0;
    for (double v : angles) sum += v;
    r.normal_mean = sum / double(angles.size());
    std::sort(angles.begin(), angles.end());
    r.normal_median = angles[angles.size() / 2];
    r.normal_p99 = angles[std::min(angles.size() - 1, std::size_t(0.99 * double(angles.size())))];
    r.normal_max = angles.back();
  }
  // Colour: OpenImageIO's comparison of R G B, as idiff and OIIO's testsuite count failures.
  const OIIO::ImageBuf ba = rgb_buffer(a), bb = rgb_buffer(b);
  const OIIO::ImageBufAlgo::CompareResults c =
      OIIO::ImageBufAlgo::compare(ba, bb, t.failthresh, t.warnthresh);
  r.rmse = c.rms_error, r.psnr = c.PSNR, r.mean_error = c.meanerror, r.max_error = c.maxerror;
  r.fail_pixels = long(c.nfail);
  r.fail_percent = 100.0 * double(c.nfail) / double(r.pixels);
  r.warn_pixels = long(c.nwarn);
  r.warn_percent = 100.0 * double(c.nwarn) / double(r.pixels);
  r.passed = r.fail_percent <= t.failpercent && r.max_error <= t.hardfail;
  r.warned = r.passed && r.warn_percent > t.warnpercent;
  return r;
}

double covered_share(const Image& image, float above) {
  const int alpha = channel(image, "A");
  long n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) n += alpha < 0 || image.at(x, y)[alpha] > above;
  return image.width && image.height ? double(n) / (double(image.width) * image.height) : 0.0;
}

Vec3 heat_colour(double f) {
  f = std::clamp(f, 0.0, 1.0);
  std::size_t i = 1;
  while (i + 1 < std::size(kHeatScale) && kHeatScale[i].at < f) ++i;
  const HeatStop &lo = kHeatScale[i - 1], &hi = kHeatScale[i];
  const double t = (f - lo.at) / (hi.at - lo.at);
  return {lo.r + t * (hi.r - lo.r), lo.g + t * (hi.g - lo.g), lo.b + t * (hi.b - lo.b)};
}

Image difference_image(const Image& a, const Image& b, Mode what, double full_scale,
                       NormalSource na, NormalSource nb) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("the images differ in size");
  Image d(a.width, a.height, {"R", "G", "B"});
  const int aa = channel(a, "A"), ab = channel(b, "A");
  const int nxa = channel(a, "N.X"), nxb = channel(b, "N.X"), za = channel(a, "Z"),
            zb = channel(b, "Z");
  if (what == Mode::Normal &&
      ((na == NormalSource::Aov && nxa < 0) || (nb == NormalSource::Aov && nxb < 0)))
    throw std::invalid_argument("a normal difference needs N.X N.Y N.Z channels in both images");
  if (what == Mode::Depth && (za < 0 || zb < 0))
    throw std::invalid_argument("a depth difference needs a Z channel in both images");
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      float* p = d.at(x, y);
      const bool ca = covered(a, aa, x, y), cb = covered(b, ab, x, y);
      if (ca != cb) {
        p[0] = ca ? 1.f : 0.f, p[1] = ca ? 0.f : 1.f, p[2] = ca ? 1.f : 0.f;
        continue;
      }
      if (!ca) {
        p[0] = p[1] = p[2] = 0.16f;
        continue;
      }
      double e = 0;
      if (what == Mode::Shaded) {
        for (int c = 0; c < 3; ++c)
          e = std::max(e, double(std::abs(a.at(x, y)[c] - b.at(x, y)[c])));
      } else if (what == Mode::Normal) {
        const Vec3 u = normal_at(a, na, nxa, x, y), v = normal_at(b, nb, nxb, x, y);
        const double l = length(u) * length(v);
        e = l > 0 ? std::acos(std::clamp(dot(u, v) / l, -1.0, 1.0)) * 180 / std::numbers::pi : 180;
      } else {
        const double ta = a.at(x, y)[za], tb = b.at(x, y)[zb];
        e = std::abs(ta - tb) / std::max(std::abs(ta), 1e-12);
      }
      const Vec3 c = heat_colour(e / full_scale);
      p[0] = float(c.x), p[1] = float(c.y), p[2] = float(c.z);
    }
  return d;
}

NormalAgreement compare_normals(const Image& ours, const Image& other) {
  // asperity's coverage is its status AOV (A is fractional with supersampling).
  Image ref = ours;
  const int status = channel(ref, "status"), alpha = channel(ref, "A");
  if (status >= 0 && alpha >= 0)
    for (int y = 0; y < ref.height; ++y)
      for (int x = 0; x < ref.width; ++x)
        ref.at(x, y)[alpha] = ref.at(x, y)[status] == 1 ? 1.f : 0.f;
  const ImageComparison c = compare_images(ref, other, {}, NormalSource::Aov, NormalSource::Rgb);
  return {double(c.coverage_differ) / double(c.pixels), c.normal_mean, c.normal_median,
          c.normal_max, c.covered_both};
}

}  // namespace asperity
