#include "asperity/render/plot.h"

#include <cmath>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/prune.h"
#include "asperity/fractal/fields.h"
#include "asperity/render/tracer.h"

namespace asperity {

namespace {

constexpr int kGap = 8;  // pixels between panels

// The world axes of the slice: a and b span it, c is fixed at the slice coordinate.
struct SliceAxes {
  int a, b, c;
  explicit SliceAxes(const PlotSettings& s)
      : a(s.plane == "yz" ? 1 : 0), b(s.plane == "xy" ? 1 : 2), c(3 - a - b) {}
};

// ---- a tiny rasteriser for the overlays ---------------------------------------------------

struct Canvas {
  Image& img;
  int x0, width, height;

  void dot(double x, double y, Vec3 colour) {
    const int i = int(std::floor(x)), j = int(std::floor(y));
    if (i < 0 || j < 0 || i >= width || j >= height) return;
    float* px = img.at(x0 + i, j);
    px[0] = float(colour.x), px[1] = float(colour.y), px[2] = float(colour.z);
  }
  void line(double xa, double ya, double xb, double yb, Vec3 colour) {
    const int n = int(std::ceil(std::max(std::abs(xb - xa), std::abs(yb - ya)))) + 1;
    for (int k = 0; k <= n; ++k) dot(xa + (xb - xa) * k / n, ya + (yb - ya) * k / n, colour);
  }
  void circle(double cx, double cy, double r, Vec3 colour) {
    const int n = std::max(16, int(2 * 3.14159265 * r * 1.5));
    for (int k = 0; k < n; ++k) {
      const double a = 2 * 3.14159265358979 * k / n;
      dot(cx + r * std::cos(a), cy + r * std::sin(a), colour);
    }
  }
  void disc(double cx, double cy, double r, Vec3 colour) {
    for (double y = -r; y <= r; y += 0.5)
      for (double x = -r; x <= r; x += 0.5)
        if (x * x + y * y <= r * r) dot(cx + x, cy + y, colour);
  }
};

void draw_rays(const Field& f, const PlotSettings& s, const Box& bounds, Canvas canvas) {
  if (s.rays.empty()) return;
  const SliceAxes ax(s);
  TracerSettings ts;
  ts.lipschitz = lipschitz_bound(f, bounds);
  if (!std::isfinite(ts.lipschitz)) return;  // nothing to sphere trace with
  ts.hit_tolerance = 1e-4;
  const Tape tape = compile(f);
  auto tracer = make_tracer(tape, ts, bounds);
  const double sx = s.width / (s.max[0] - s.min[0]), sy = s.height / (s.max[1] - s.min[1]);
  const auto px = [&](Vec3 p) {
    return std::pair{(p[ax.a] - s.min[0]) * sx, (s.max[1] - p[ax.b]) * sy};
  };
  for (const auto& r : s.rays) {
    Vec3 o, d;
    o[ax.a] = r[0], o[ax.b] = r[1], o[ax.c] = s.slice;
    d[ax.a] = r[2], d[ax.b] = r[3];
    const Ray ray{o, normalize(d)};
    std::vector<TraceStep> steps;
    const TraceResult hit = tracer->trace(ray, &steps);
    const Span span = clip(ray, bounds);
    const double t_end = hit.status == HitStatus::Hit ? hit.t : span.empty() ? 0 : span.exit;
    const Vec3 ray_colour =
        hit.status == HitStatus::Hit ? Vec3{0.1, 0.5, 0.1} : Vec3{0.7, 0.1, 0.1};
    for (const TraceStep& st : steps) {
      const auto [cx, cy] = px(ray.at(st.t));
      canvas.circle(cx, cy, st.radius * sx, {0.25, 0.25, 0.25});
    }
    const auto [xa, ya] = px(ray.origin);
    const auto [xb, yb] = px(ray.at(t_end));
    canvas.line(xa, ya, xb, yb, ray_colour);
    for (const TraceStep& st : steps) {
      const auto [cx, cy] = px(ray.at(st.t));
      canvas.disc(cx, cy, 1.5, ray_colour);
    }
    if (hit.status == HitStatus::Hit) canvas.disc(xb, yb, 3, {0.9, 0.9, 0.1});
  }
}

void draw_membership(const Field& f, const PlotSettings& s, Canvas canvas) {
  const Rifs* system = fractal_system_of(f);
  if (!s.membership || !system) return;
  const SliceAxes ax(s);
  Vec3 x;
  x[ax.a] = (*s.membership)[0], x[ax.b] = (*s.membership)[1], x[ax.c] = s.slice;
  const double sx = s.width / (s.max[0] - s.min[0]), sy = s.height / (s.max[1] - s.min[1]);
  membership(*system, x, s.membership_depth, [&](const Ball& b, int, bool inside) {
    canvas.circle((b.center[ax.a] - s.min[0]) * sx, (s.max[1] - b.center[ax.b]) * sy, b.radius * sx,
                  inside ? Vec3{0.05, 0.55, 0.1} : Vec3{0.75, 0.1, 0.1});
  });
  canvas.disc(((*s.membership)[0] - s.min[0]) * sx, (s.max[1] - (*s.membership)[1]) * sy, 3,
              {0.9, 0.9, 0.1});
}

// The panel's pixel centres as a lattice (row 0 at the top: the largest second coordinate).
Lattice panel_lattice(const PlotSettings& s) {
  const SliceAxes axes(s);
  Lattice lattice;
  for (int col = 0; col < s.width; ++col)
    lattice.axes[axes.a].push_back(s.min[0] + (col + 0.5) / s.width * (s.max[0] - s.min[0]));
  for (int row = 0; row < s.height; ++row)
    lattice.axes[axes.b].push_back(s.max[1] - (row + 0.5) / s.height * (s.max[1] - s.min[1]));
  lattice.axes[axes.c] = {s.slice};
  return lattice;
}

// The lattice stores x fastest; the panel stores its columns fastest.
template <class T>
std::vector<T> in_panel_order(const std::vector<T>& grid, const Lattice& lattice,
                              const PlotSettings& s) {
  const SliceAxes axes(s);
  std::vector<T> v(std::size_t(s.width) * s.height);
  const std::size_t n[3] = {lattice.axes[0].size(), lattice.axes[1].size(), lattice.axes[2].size()};
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col) {
      std::size_t index[3];
      index[axes.a] = std::size_t(col), index[axes.b] = std::size_t(row), index[axes.c] = 0;
      v[std::size_t(row) * s.width + col] = grid[(index[2] * n[1] + index[1]) * n[0] + index[0]];
    }
  return v;
}

// Field values on the panel's pixel centres: by region pruning (eval/prune.h), the exact
// values bit for bit.
std::vector<double> sample(const Field& f, const PlotSettings& s) {
  const Lattice lattice = panel_lattice(s);
  std::vector<double> grid(lattice.size());
  lattice_values(compile_ssa(f), lattice, grid.data());
  return in_panel_order(grid, lattice, s);
}

// The sign image: white where the exact value is below 0, black elsewhere (NaN included).
void draw_sign_panel(const Field& f, const PlotSettings& s, Image& img, int x0) {
  const Lattice lattice = panel_lattice(s);
  std::vector<std::uint8_t> grid(lattice.size());
  lattice_inside(compile_ssa(f), lattice, grid.data());
  const std::vector<std::uint8_t> inside = in_panel_order(grid, lattice, s);
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col) {
      const float c = inside[std::size_t(row) * s.width + col] ? 1.0f : 0.0f;
      float* px = img.at(x0 + col, row);
      px[0] = px[1] = px[2] = c;
    }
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
        if (f > 0) {
          rgb[0] = float(0.95 - 0.15 * t);
          rgb[1] = float(0.85 - 0.35 * t);
          rgb[2] = float(0.7 - 0.4 * t);
        } else {
          rgb[0] = float(0.6 - 0.4 * t);
          rgb[1] = float(0.75 - 0.3 * t);
          rgb[2] = float(0.95 - 0.1 * t);
        }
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
      if (contour)
        for (float& c : rgb) c *= 0.55f;
      if (zero) rgb[0] = rgb[1] = rgb[2] = 0.0f;
      float* px = img.at(x0 + col, row);
      px[0] = rgb[0], px[1] = rgb[1], px[2] = rgb[2];
    }
}

}  // namespace

Image plot_fields(const std::vector<Field>& fields, const PlotSettings& s, const Box& bounds) {
  const int n = int(fields.size());
  Image img(n * s.width + (n - 1) * kGap, s.height, {"R", "G", "B"});
  std::fill(img.pixels.begin(), img.pixels.end(), 1.0f);
  for (int i = 0; i < n; ++i) {
    if (s.sign) {
      draw_sign_panel(fields[i], s, img, i * (s.width + kGap));
      continue;
    }
    draw_panel(sample(fields[i], s), s, img, i * (s.width + kGap));
    draw_rays(fields[i], s, bounds, {img, i * (s.width + kGap), s.width, s.height});
    draw_membership(fields[i], s, {img, i * (s.width + kGap), s.width, s.height});
  }
  return img;
}

}  // namespace asperity
