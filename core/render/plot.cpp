#include "render/plot.h"

#include <tbb/parallel_for.h>

#include <cmath>

#include "eval/evaluator.h"

namespace asperity {

namespace {

constexpr int kGap = 8;  // pixels between panels

// Field values on the panel's pixel centres, row 0 at the top (largest second coordinate).
std::vector<double> sample(const Field& f, const PlotSettings& s) {
  const Tape tape = compile(f);
  std::vector<double> v(std::size_t(s.width) * s.height);
  const int a = s.plane == "yz" ? 1 : 0;
  const int b = s.plane == "xy" ? 1 : 2;
  const int c = 3 - a - b;
  tbb::parallel_for(0, s.height, [&](int row) {
    PointEvaluator ev(tape);
    for (int col = 0; col < s.width; ++col) {
      Vec3 p;
      p[a] = s.min[0] + (col + 0.5) / s.width * (s.max[0] - s.min[0]);
      p[b] = s.max[1] - (row + 0.5) / s.height * (s.max[1] - s.min[1]);
      p[c] = s.slice;
      v[std::size_t(row) * s.width + col] = ev.value(p);
    }
  });
  return v;
}

void draw_panel(const std::vector<double>& v, const PlotSettings& s, Image& img, int x0) {
  const auto at = [&](int col, int row) { return v[std::size_t(row) * s.width + col]; };
  const auto band = [&](double f) { return std::floor(f / s.contour_spacing); };
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col) {
      const double f = at(col, row);
      float rgb[3];
      if (!std::isfinite(f)) {
        rgb[0] = rgb[1] = rgb[2] = 0.5f;  // undefined (NaN) or infinite: grey
      } else {
        // Outside warm, inside cool, fading with distance from the surface.
        const double t = std::exp(-std::abs(f) * 0.7);
        if (f > 0) { rgb[0] = float(0.95 - 0.15 * t); rgb[1] = float(0.85 - 0.35 * t); rgb[2] = float(0.7 - 0.4 * t); }
        else { rgb[0] = float(0.6 - 0.4 * t); rgb[1] = float(0.75 - 0.3 * t); rgb[2] = float(0.95 - 0.1 * t); }
      }
      // A contour or the zero set lies between this pixel and a right or lower neighbour.
      bool contour = false, zero = false;
      for (auto [dc, dr] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{-1, 0}, std::pair{0, -1}}) {
        const int nc = col + dc, nr = row + dr;
        if (nc < 0 || nr < 0 || nc >= s.width || nr >= s.height) continue;
        const double g = at(nc, nr);
        if (!std::isfinite(f) || !std::isfinite(g)) continue;
        if ((f < 0) != (g < 0)) zero = true;
        if (dc + dr > 0 && band(f) != band(g)) contour = true;
      }
      if (contour) for (float& c : rgb) c *= 0.55f;
      if (zero) rgb[0] = rgb[1] = rgb[2] = 0.0f;
      float* px = img.at(x0 + col, row);
      px[0] = rgb[0], px[1] = rgb[1], px[2] = rgb[2];
    }
}

}  // namespace

Image plot_fields(const std::vector<Field>& fields, const PlotSettings& s) {
  const int n = int(fields.size());
  Image img(n * s.width + (n - 1) * kGap, s.height, {"R", "G", "B"});
  std::fill(img.pixels.begin(), img.pixels.end(), 1.0f);
  for (int i = 0; i < n; ++i) draw_panel(sample(fields[i], s), s, img, i * (s.width + kGap));
  return img;
}

}  // namespace asperity
