#include "asperity/povray/df3.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/povray/sdl.h"
#include "asperity/render/volume.h"
#include "asperity/util/files.h"

namespace asperity {

namespace {

constexpr int kBlock = 8;
constexpr double kBandVoxels = 3;  // the density ramps over ±3 samples of distance

std::uint16_t encode(double f, double band) {
  if (std::isnan(f)) return 0;
  const double v = std::clamp(0.5 - f / (2 * band), 0.0, 1.0);
  return std::uint16_t(std::lround(v * 65535));
}

}  // namespace

namespace {

// Sizes, placement and spacing: `resolution` samples along the bounds' longest side, and one
// sample of border on every side, outside the bounds (the far faces wrap around).
DensityGrid grid_layout(const Box& bounds, int resolution) {
  if (resolution < 8 || resolution > 1024)
    throw std::invalid_argument("the df3 resolution must be from 8 to 1024");
  DensityGrid g;
  const Vec3 size = bounds.size();
  g.spacing = std::max({size.x, size.y, size.z}) / resolution;
  g.origin = bounds.lo - Vec3{g.spacing, g.spacing, g.spacing};
  g.nx = int(std::ceil(size.x / g.spacing)) + 3;
  g.ny = int(std::ceil(size.y / g.spacing)) + 3;
  g.nz = int(std::ceil(size.z / g.spacing)) + 3;
  if (long(g.nx) * g.ny * g.nz > 1L << 28)
    throw std::invalid_argument("the df3 grid would exceed 2^28 samples");
  return g;
}

// Fills the grid block by block: `uniform(ev, centre, half_diagonal)` gives the value of a
// block it proves uniform (or nothing), `sample(ev, p)` a sample's value. The border stays 0
// so that the wrap-around at the far faces adds nothing.
template <class Uniform, class Sample>
void fill(DensityGrid& g, const Field& f, Uniform&& uniform, Sample&& sample) {
  g.values.assign(std::size_t(g.nx) * g.ny * g.nz, 0);
  const Tape tape = compile(f);
  const int bx = (g.nx + kBlock - 1) / kBlock, by = (g.ny + kBlock - 1) / kBlock,
            bz = (g.nz + kBlock - 1) / kBlock;
  std::atomic<long> evaluated{0};
  tbb::parallel_for(0, bx * by * bz, [&](int b) {
    PointEvaluator ev(tape);
    const int i0 = (b % bx) * kBlock, j0 = ((b / bx) % by) * kBlock, k0 = (b / (bx * by)) * kBlock;
    const int i1 = std::min(i0 + kBlock, g.nx), j1 = std::min(j0 + kBlock, g.ny),
              k1 = std::min(k0 + kBlock, g.nz);
    const auto at = [&](int i, int j, int k) {
      return g.origin + Vec3{double(i), double(j), double(k)} * g.spacing;
    };
    const Vec3 first = at(i0, j0, k0), last = at(i1 - 1, j1 - 1, k1 - 1);
    if (const std::optional<std::uint16_t> v = uniform(ev, Box{first, last})) {
      for (int k = k0; k < k1; ++k)
        for (int j = j0; j < j1; ++j)
          for (int i = i0; i < i1; ++i) g.values[(std::size_t(k) * g.ny + j) * g.nx + i] = *v;
      evaluated += 1;
      return;
    }
    for (int k = k0; k < k1; ++k)
      for (int j = j0; j < j1; ++j)
        for (int i = i0; i < i1; ++i)
          g.values[(std::size_t(k) * g.ny + j) * g.nx + i] = sample(ev, at(i, j, k));
    evaluated += long(i1 - i0) * (j1 - j0) * (k1 - k0);
  });
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i)
        if (i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1)
          g.values[(std::size_t(k) * g.ny + j) * g.nx + i] = 0;
  g.evaluated = evaluated;
}

std::string unit_cube_call(const DensityGrid& g, const std::string& function) {
  // Unit-cube coordinate of world point p along an axis: (p − origin)/(n·spacing).
  const auto axis = [&](const char* c, double origin, int n) {
    return "((" + std::string(c) + " - " + pov_number(origin) + ")*" +
           pov_number(1.0 / (n * g.spacing)) + ")";
  };
  return function + "(" + axis("x", g.origin.x, g.nx) + ", " + axis("y", g.origin.y, g.ny) + ", " +
         axis("z", g.origin.z, g.nz) + ")";
}

std::string df3_pattern(const std::string& df3_name) {
  return "#declare asp_density = function { pattern { density_file df3 \"" + df3_name +
         "\" interpolate 1 } }\n";
}

}  // namespace

DensityGrid density_layout(const Field& f, const Box& bounds, int resolution) {
  DensityGrid g = grid_layout(bounds, resolution);
  const double lambda = lipschitz_bound(f, bounds);
  g.band = kBandVoxels * g.spacing * (std::isfinite(lambda) ? lambda : 1.0);
  return g;
}

DensityGrid sample_density(const Field& f, const Box& bounds, int resolution) {
  DensityGrid g = density_layout(f, bounds, resolution);
  const double lambda = lipschitz_bound(f, bounds);
  fill(
      g, f,
      [&](PointEvaluator& ev, const Box& block) -> std::optional<std::uint16_t> {
        // A block whose centre is farther from the surface than its half-diagonal plus the
        // band (by the Lipschitz bound) is uniformly 0 or 1: no need to sample it.
        if (!std::isfinite(lambda)) return std::nullopt;
        const double fc = ev.value(block.center());
        if (std::abs(fc) <= lambda * 0.5 * length(block.size()) + g.band) return std::nullopt;
        return encode(fc, g.band);
      },
      [&](PointEvaluator& ev, Vec3 p) { return encode(ev.value(p), g.band); });
  return g;
}

DensityGrid sample_medium_density(const Medium& medium, const Box& bounds, int resolution) {
  DensityGrid g = grid_layout(bounds, resolution);
  const auto quantise = [](double rho) {
    return std::isnan(rho) ? std::uint16_t(0)
                           : std::uint16_t(std::lround(std::clamp(rho, 0.0, 1.0) * 65535));
  };
  const UniformDensity proof(medium, bounds);
  tbb::enumerable_thread_specific<UniformDensity> proofs(proof);
  fill(
      g, medium.clamped_density(),
      [&](PointEvaluator&, const Box& block) -> std::optional<std::uint16_t> {
        // (the grid's border reaches a sample outside the bounds, where the proofs still hold
        // for the interval and, within the bounds' Lipschitz bound, nearly so: the border is
        // set to 0 anyway)
        if (const std::optional<double> v = proofs.local().over(block)) return quantise(*v);
        return std::nullopt;
      },
      [&](PointEvaluator& ev, Vec3 p) { return quantise(ev.value(p)); });
  return g;
}

void write_df3(const DensityGrid& g, const std::string& path) {
  if (g.nx > 65535 || g.ny > 65535 || g.nz > 65535)
    throw std::invalid_argument("df3 sizes are 16-bit");
  write_through_temporary(path, [&](const std::string& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    const auto u16 = [&](unsigned v) {
      const char b[2] = {char((v >> 8) & 0xff), char(v & 0xff)};
      out.write(b, 2);
    };
    u16(g.nx), u16(g.ny), u16(g.nz);
    for (std::uint16_t v : g.values) u16(v);
    out.close();
    if (!out) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  });
}

DensityGrid read_df3(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const auto u16 = [&] {
    unsigned char b[2];
    in.read(reinterpret_cast<char*>(b), 2);
    return unsigned(b[0]) << 8 | b[1];
  };
  DensityGrid g;
  g.nx = int(u16()), g.ny = int(u16()), g.nz = int(u16());
  g.values.resize(std::size_t(g.nx) * g.ny * g.nz);
  for (auto& v : g.values) v = std::uint16_t(u16());
  if (!in) throw std::runtime_error(path + ": truncated df3 file");
  return g;
}

std::string df3_isosurface_function(const DensityGrid& g, const std::string& df3_name) {
  return df3_pattern(df3_name) + "#declare F_sampled = function(x, y, z) { (0.5 - " +
         unit_cube_call(g, "asp_density") + ") }\n";
}

std::string df3_density_function(const DensityGrid& g, const std::string& df3_name) {
  return df3_pattern(df3_name) + "#declare F_sampled_density = function(x, y, z) { " +
         unit_cube_call(g, "asp_density") + " }\n";
}

}  // namespace asperity
