// A proof of the gradient noise's Lipschitz constant kNoiseLipschitz (core/noise/noise.h) that
// holds for every choice of corner gradients, so for any lattice hash and any seed.
//
// Inside a lattice cell, with f ∈ [0, 1]³ the position in it, corner c's weight
// w_c = Π_a (c_a ? s(f_a) : 1 − s(f_a)) (s the quintic fade) and its gradient g_c ∈ G (the 12
// cube-edge vectors, see grad() in noise.h), n = Σ_c w_c·(g_c·(f − c)), so for a unit d
//   d·∇n = Σ_c g_c·v_c,  v_c = (d·∇w_c)·(f − c) + w_c·d,
// and the largest |∇n| over every choice of gradients is max over d of F(f, d) =
// Σ_c σ(v_c), with σ(v) = max_{g∈G} g·v = the sum of the two largest |v_i|. Across cell faces
// the gradient is continuous (the fade's derivative vanishes there), so the noise's
// Lipschitz constant is the supremum of F over f ∈ [0, 1]³ and the unit sphere.
//
// Symmetry halves each axis: reflecting f_a ↦ 1 − f_a maps the cell to itself and G to G, and
// F(f, −d) = F(f, d) (G = −G), so f ∈ [0, ½]³ and d on the three cube faces u_k = 1 (d = u/|u|)
// suffice. On a box of (f, u) interval arithmetic bounds F from above (exact ranges for the
// fade and its derivative, which are monotone and unimodal); branch and bound splits every box
// whose bound exceeds the constant, and F at box centres (a value some choice of gradients
// reaches) bounds the supremum from below. Rounding: doubles with round-to-nearest, a few ulps
// of terms below 10; the constant is proved with a 1e-9 margin, far above that.
//   build/bench/noise_lipschitz_proof [constant]     (a few seconds)
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <type_traits>
#include <vector>

#include "asperity/math/interval.h"
#include "asperity/noise/noise.h"

namespace {

using namespace asperity;

double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }
double dfade(double t) { return 30 * t * t * (t - 1) * (t - 1); }
// Exact ranges over t ∈ [lo, hi] ⊂ [0, 1]: fade rises, dfade peaks at ½.
Interval fade(Interval t) { return {fade(t.lo), fade(t.hi)}; }
Interval dfade(Interval t) {
  const double a = dfade(t.lo), b = dfade(t.hi);
  return {std::min(a, b), (t.lo <= 0.5 && 0.5 <= t.hi) ? dfade(0.5) : std::max(a, b)};
}

// σ(v) = max over G of g·v = the two largest |v_i|; for intervals, an upper bound.
double sigma(const std::array<double, 3>& m) {
  return m[0] + m[1] + m[2] - std::min({m[0], m[1], m[2]});
}

// F(f, u/|u|) for V = double (a point) or Interval (an upper bound over a box).
template <class V>
double objective(const std::array<V, 3>& f, const std::array<V, 3>& u) {
  using std::abs;
  using std::sqrt;
  const V norm = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  std::array<V, 3> d, s, ds;
  for (int a = 0; a < 3; ++a) d[a] = u[a] / norm, s[a] = fade(f[a]), ds[a] = dfade(f[a]);
  double total = 0;
  for (int c = 0; c < 8; ++c) {
    std::array<V, 3> w, dw, off;
    for (int a = 0; a < 3; ++a) {
      const int b = (c >> a) & 1;
      w[a] = b ? s[a] : V(1) - s[a];
      dw[a] = b ? ds[a] : V(0) - ds[a];
      off[a] = f[a] - V(double(b));
    }
    const V weight = w[0] * w[1] * w[2];
    const V d_dot_grad_w =
        d[0] * dw[0] * w[1] * w[2] + d[1] * w[0] * dw[1] * w[2] + d[2] * w[0] * w[1] * dw[2];
    std::array<double, 3> m;
    for (int a = 0; a < 3; ++a) {
      const V v = d_dot_grad_w * off[a] + weight * d[a];
      if constexpr (std::is_same_v<V, double>)
        m[a] = std::abs(v);
      else
        m[a] = v.magnitude();
    }
    total += sigma(m);
  }
  return total;
}

struct SearchBox {            // a box of cell positions and gradient directions
  std::array<Interval, 3> f;  // ⊂ [0, ½]³
  std::array<Interval, 3> u;  // one component fixed at 1, the others ⊂ [−1, 1]
};

}  // namespace

int main(int argc, char** argv) {
  const double constant = argc > 1 ? std::atof(argv[1]) : kNoiseLipschitz;
  const double bound = constant - 1e-9;
  std::vector<SearchBox> stack;
  for (int k = 0; k < 3; ++k) {
    SearchBox b{{Interval{0, 0.5}, Interval{0, 0.5}, Interval{0, 0.5}},
                {Interval{-1, 1}, Interval{-1, 1}, Interval{-1, 1}}};
    b.u[k] = Interval{1, 1};
    stack.push_back(b);
  }
  double largest = 0;  // F at a box centre: reached by some choice of gradients
  std::array<double, 6> where{};
  long boxes = 0;
  while (!stack.empty()) {
    const SearchBox b = stack.back();
    stack.pop_back();
    ++boxes;
    std::array<double, 3> fc, uc;
    for (int a = 0; a < 3; ++a) fc[a] = b.f[a].mid(), uc[a] = b.u[a].mid();
    const double at_centre = objective(fc, uc);
    if (at_centre > largest) {
      largest = at_centre;
      where = {fc[0], fc[1], fc[2], uc[0], uc[1], uc[2]};
    }
    if (objective(b.f, b.u) <= bound) continue;
    // Split the widest of the five free coordinates (f's in units of the cell, u's of 2).
    int widest = 0;
    double width = -1;
    for (int i = 0; i < 6; ++i) {
      const Interval& r = i < 3 ? b.f[i] : b.u[i - 3];
      const double w = (r.hi - r.lo) * (i < 3 ? 2.0 : 1.0);
      if (w > width) width = w, widest = i;
    }
    if (at_centre > bound || width < 1e-7) {
      std::printf("NOT PROVED: F = %.9f at f = (%.6f, %.6f, %.6f), u = (%.6f, %.6f, %.6f)%s\n",
                  at_centre, fc[0], fc[1], fc[2], uc[0], uc[1], uc[2],
                  at_centre > bound ? " exceeds the constant" : ": boxes too small to decide");
      return 1;
    }
    for (int half = 0; half < 2; ++half) {
      SearchBox child = b;
      Interval& r = widest < 3 ? child.f[widest] : child.u[widest - 3];
      const double mid = r.mid();
      r = half ? Interval{mid, r.hi} : Interval{r.lo, mid};
      stack.push_back(child);
    }
    if (boxes % 50000000 == 0)
      std::fprintf(stderr, "%ld boxes, %zu open, largest F %.6f\n", boxes, stack.size(), largest);
  }
  std::printf(
      "%ld boxes; the largest F found is %.6f, at f = (%.4f, %.4f, %.4f), d ∝ (%.4f, "
      "%.4f, %.4f)\n",
      boxes, largest, where[0], where[1], where[2], where[3], where[4], where[5]);
  std::printf("PROVED: |grad n| <= %.6f for every choice of corner gradients\n", constant);
  return 0;
}
