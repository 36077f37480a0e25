// Exhaustive search for the largest gradient magnitude of asperity's gradient noise.
//
// The noise is periodic with period 289 on every axis (its lattice hash works mod 289), so
// its 289³ lattice cells are all the noise there is. For every cell this samples the
// analytic gradient on a 6×6×6 grid, keeps the best cells and refines each by a local
// search. The result backs kNoiseLipschitz (core/noise/noise.h). Takes a few minutes:
//   build/bench/noise_lipschitz_search
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <queue>
#include <random>
#include <vector>

#include "asperity/noise/noise.h"

namespace {

using namespace asperity;
using noise_detail::mod289;
using noise_detail::permute;

struct Corner {
  double g[3];
};

// The gradient vector that grad(h, ...) dots with the offset.
Corner gradient_of(int h) {
  Corner c{};
  for (int axis = 0; axis < 3; ++axis) {
    double d[3] = {0, 0, 0};
    d[axis] = 1;
    c.g[axis] = noise_detail::grad(h, d[0], d[1], d[2]);
  }
  return c;
}

double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }
double dfade(double t) { return 30 * t * t * (t - 1) * (t - 1); }

// |∇n| inside one cell with corner gradients c (index bit 0 = x, 1 = y, 2 = z).
double gradient_magnitude(const std::array<Corner, 8>& c, double fx, double fy, double fz) {
  const double f[3] = {fx, fy, fz};
  const double s[3] = {fade(fx), fade(fy), fade(fz)};
  const double ds[3] = {dfade(fx), dfade(fy), dfade(fz)};
  double grad[3] = {0, 0, 0};
  for (int k = 0; k < 8; ++k) {
    const int b[3] = {k & 1, (k >> 1) & 1, (k >> 2) & 1};
    double d[3], w[3], dw[3];
    double dotv = 0;
    for (int a = 0; a < 3; ++a) {
      d[a] = f[a] - b[a];
      w[a] = b[a] ? s[a] : 1 - s[a];
      dw[a] = b[a] ? ds[a] : -ds[a];
      dotv += c[k].g[a] * d[a];
    }
    const double wall = w[0] * w[1] * w[2];
    for (int a = 0; a < 3; ++a) {
      const double wother = w[(a + 1) % 3] * w[(a + 2) % 3];
      grad[a] += dw[a] * wother * dotv + wall * c[k].g[a];
    }
  }
  return std::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
}

std::array<Corner, 8> cell(int i, int j, int k) {
  std::array<Corner, 8> c;
  for (int n = 0; n < 8; ++n) {
    const int cx = mod289(double(i + (n & 1))), cy = mod289(double(j + ((n >> 1) & 1))),
              cz = mod289(double(k + ((n >> 2) & 1)));
    c[n] = gradient_of(permute(permute(permute(cx) + cy) + cz) % 16);
  }
  return c;
}

}  // namespace

int main() {
  struct Best {
    double g;
    int i, j, k;
    bool operator>(const Best& o) const { return g > o.g; }
  };
  std::priority_queue<Best, std::vector<Best>, std::greater<>> top;  // the best 100000 cells
  for (int i = 0; i < 289; ++i) {
    for (int j = 0; j < 289; ++j)
      for (int k = 0; k < 289; ++k) {
        const auto c = cell(i, j, k);
        double m = 0;
        for (int a = 0; a < 6; ++a)
          for (int b = 0; b < 6; ++b)
            for (int e = 0; e < 6; ++e)
              m = std::max(m, gradient_magnitude(c, (a + 0.5) / 6, (b + 0.5) / 6, (e + 0.5) / 6));
        if (top.size() < 100000)
          top.push({m, i, j, k});
        else if (m > top.top().g) {
          top.pop();
          top.push({m, i, j, k});
        }
      }
    if (i % 32 == 0) std::fprintf(stderr, "\rcells: %d/289 planes", i);
  }
  std::fprintf(stderr, "\n");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-1, 1), unit(0, 1);
  double best = 0;
  while (!top.empty()) {
    const Best b = top.top();
    top.pop();
    const auto c = cell(b.i, b.j, b.k);
    for (int start = 0; start < 4; ++start) {
      double p[3] = {unit(rng), unit(rng), unit(rng)};
      double g = gradient_magnitude(c, p[0], p[1], p[2]);
      for (double step = 0.1; step > 1e-7;) {
        double q[3];
        for (int a = 0; a < 3; ++a) q[a] = std::clamp(p[a] + step * jitter(rng), 0.0, 1.0);
        const double gq = gradient_magnitude(c, q[0], q[1], q[2]);
        if (gq > g) {
          g = gq;
          std::copy(q, q + 3, p);
        } else
          step *= 0.95;
      }
      if (g > best) {
        best = g;
        std::printf("max |grad| %.6f in cell (%d,%d,%d) at (%.4f,%.4f,%.4f)\n", g, b.i, b.j, b.k,
                    p[0], p[1], p[2]);
      }
    }
  }
  std::printf("largest gradient magnitude over the whole period: %.6f\n", best);
}
