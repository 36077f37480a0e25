#include "asperity/image/orientation.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

namespace asperity {

namespace {

// A separable Gaussian blur of a w×h field (zero beyond the edges), radius 3σ.
std::vector<double> blur(const std::vector<double>& f, int w, int h, double sigma) {
  const int radius = std::max(1, int(std::ceil(3 * sigma)));
  std::vector<double> kernel(std::size_t(2 * radius + 1));
  for (int k = -radius; k <= radius; ++k)
    kernel[std::size_t(k + radius)] = std::exp(-0.5 * k * k / (sigma * sigma));
  std::vector<double> rows(f.size(), 0.0), out(f.size(), 0.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int k = std::max(-radius, -x); k <= std::min(radius, w - 1 - x); ++k)
        s += kernel[std::size_t(k + radius)] * f[std::size_t(y) * w + x + k];
      rows[std::size_t(y) * w + x] = s;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int k = std::max(-radius, -y); k <= std::min(radius, h - 1 - y); ++k)
        s += kernel[std::size_t(k + radius)] * rows[std::size_t(y + k) * w + x];
      out[std::size_t(y) * w + x] = s;
    }
  return out;
}

// blur(f·m)/blur(m): the mask's pixels only (normalised convolution).
std::vector<double> masked_blur(const std::vector<double>& f, const std::vector<double>& m, int w,
                                int h, double sigma) {
  std::vector<double> fm(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) fm[i] = f[i] * m[i];
  std::vector<double> num = blur(fm, w, h, sigma);
  const std::vector<double> den = blur(m, w, h, sigma);
  for (std::size_t i = 0; i < num.size(); ++i) num[i] = den[i] > 1e-12 ? num[i] / den[i] : 0.0;
  return num;
}

}  // namespace

Orientation orientation_coherence(const Image& image, std::span<const int> channels,
                                  const std::vector<float>& mask, double sigma) {
  const int w = image.width, h = image.height;
  const std::size_t n = std::size_t(w) * h;
  if (mask.size() != n) throw std::invalid_argument("orientation_coherence: mask size");
  if (!(sigma > 0)) throw std::invalid_argument("orientation_coherence: sigma must be > 0");
  std::vector<double> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = mask[i] > 0 ? 1.0 : 0.0;
  // Where a central difference stays inside the mask.
  std::vector<double> inner(n, 0.0);
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const std::size_t i = std::size_t(y) * w + x;
      inner[i] = m[i] * m[i - 1] * m[i + 1] * m[i - std::size_t(w)] * m[i + std::size_t(w)];
    }
  std::vector<double> jxx(n, 0.0), jxy(n, 0.0), jyy(n, 0.0);
  for (const int c : channels) {
    if (c < 0 || c >= image.channels) throw std::invalid_argument("orientation_coherence: channel");
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = image.pixels[i * std::size_t(image.channels) + c];
    const std::vector<double> low = masked_blur(v, m, w, h, 3 * sigma);
    for (std::size_t i = 0; i < n; ++i) v[i] -= low[i];
    for (int y = 1; y + 1 < h; ++y)
      for (int x = 1; x + 1 < w; ++x) {
        const std::size_t i = std::size_t(y) * w + x;
        if (inner[i] == 0) continue;
        const double gx = 0.5 * (v[i + 1] - v[i - 1]),
                     gy = 0.5 * (v[i + std::size_t(w)] - v[i - std::size_t(w)]);
        jxx[i] += gx * gx, jxy[i] += gx * gy, jyy[i] += gy * gy;
      }
  }
  jxx = masked_blur(jxx, inner, w, h, sigma);
  jxy = masked_blur(jxy, inner, w, h, sigma);
  jyy = masked_blur(jyy, inner, w, h, sigma);
  Orientation out{std::vector<float>(n, 0.0f), std::vector<float>(n, 0.0f)};
  for (std::size_t i = 0; i < n; ++i) {
    const double trace = jxx[i] + jyy[i];
    if (m[i] == 0 || !(trace > 0)) continue;
    const double d = jxx[i] - jyy[i];
    out.coherence[i] = float((d * d + 4 * jxy[i] * jxy[i]) / (trace * trace));
    out.energy[i] = float(trace);
  }
  return out;
}

}  // namespace asperity
