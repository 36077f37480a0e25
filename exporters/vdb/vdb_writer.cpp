#include "asperity/vdb/vdb_writer.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <vector>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/prune.h"
#include "asperity/util/files.h"

namespace asperity {

namespace {

// The medium's clamped density at every voxel centre (batch evaluator, float), but not in the
// 8³ blocks proved 0 or 1 (UniformDensity); voxels of density 0 stay inactive (background 0).
openvdb::FloatGrid::Ptr sample_density(const Medium& medium, const Box& bounds, double h,
                                       const VdbExportOptions& o, VdbExportStats& st) {
  const Field density = medium.clamped_density();
  const Tape ssa = compile_ssa(density);
  const Vec3 size = bounds.size();
  const long n[3] = {long(std::ceil(size.x / h)) + 1, long(std::ceil(size.y / h)) + 1,
                     long(std::ceil(size.z / h)) + 1};
  constexpr long B = 8;
  const long nb[3] = {(n[0] + B - 1) / B, (n[1] + B - 1) / B, (n[2] + B - 1) / B};
  struct Local {
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.f);
    std::vector<float> x, y, z, f;
    long samples = 0;
    float lo = INFINITY, hi = -INFINITY;
  };
  tbb::enumerable_thread_specific<Local> locals;
  const UniformDensity proof(medium, bounds);
  tbb::enumerable_thread_specific<UniformDensity> proofs(proof);
  tbb::enumerable_thread_specific<Pruner> pruners;
  const auto world = [&](long i, long j, long k) {
    return bounds.lo + Vec3{double(i), double(j), double(k)} * h;
  };
  tbb::parallel_for(0L, nb[0] * nb[1] * nb[2], [&](long b) {
    Local& local = locals.local();
    const long i0 = (b % nb[0]) * B, j0 = ((b / nb[0]) % nb[1]) * B, k0 = (b / (nb[0] * nb[1])) * B;
    const long i1 = std::min(i0 + B, n[0]), j1 = std::min(j0 + B, n[1]),
               k1 = std::min(k0 + B, n[2]);
    const std::optional<double> uniform =
        proofs.local().over(Box{world(i0, j0, k0), world(i1 - 1, j1 - 1, k1 - 1)});
    if (uniform == 0.0) return;
    if (uniform == 1.0) {  // the whole block at density 1, no samples needed
      auto acc = local.grid->getAccessor();
      for (long k = k0; k < k1; ++k)
        for (long j = j0; j < j1; ++j)
          for (long i = i0; i < i1; ++i) acc.setValue(openvdb::Coord(int(i), int(j), int(k)), 1.f);
      local.lo = std::min(local.lo, 1.f), local.hi = 1.f;
      return;
    }
    local.x.clear(), local.y.clear(), local.z.clear();
    for (long k = k0; k < k1; ++k)
      for (long j = j0; j < j1; ++j)
        for (long i = i0; i < i1; ++i) {
          const Vec3 p = world(i, j, k);
          local.x.push_back(float(p.x)), local.y.push_back(float(p.y)),
              local.z.push_back(float(p.z));
        }
    local.f.resize(local.x.size());
    // The block's own tape (region pruning, eval/prune.h).
    const Box block{world(i0, j0, k0), world(i1 - 1, j1 - 1, k1 - 1)};
    BatchEvaluator(allocate_registers(pruners.local().prune(ssa, block)))
        .values(local.x.data(), local.y.data(), local.z.data(), local.f.data(), local.x.size());
    local.samples += long(local.x.size());
    auto acc = local.grid->getAccessor();
    std::size_t q = 0;
    for (long k = k0; k < k1; ++k)
      for (long j = j0; j < j1; ++j)
        for (long i = i0; i < i1; ++i, ++q) {
          const float v = std::clamp(local.f[q], 0.f, 1.f);
          if (v > 0) {
            acc.setValue(openvdb::Coord(int(i), int(j), int(k)), v);
            local.lo = std::min(local.lo, v), local.hi = std::max(local.hi, v);
          }
        }
  });
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.f);
  float lo = INFINITY, hi = -INFINITY;
  for (Local& l : locals) {
    grid->tree().merge(l.grid->tree(), openvdb::MERGE_ACTIVE_STATES);
    st.density_samples += l.samples, lo = std::min(lo, l.lo), hi = std::max(hi, l.hi);
  }
  grid->setTransform(openvdb::math::Transform::createLinearTransform(h));
  grid->transform().postTranslate(openvdb::Vec3d(bounds.lo.x, bounds.lo.y, bounds.lo.z));
  grid->setGridClass(openvdb::GRID_FOG_VOLUME);
  grid->setName("density");
  const auto colour = [](Vec3 c) { return openvdb::Vec3DMetadata(openvdb::Vec3d(c.x, c.y, c.z)); };
  grid->insertMeta("asperity_scene", openvdb::StringMetadata(o.scene));
  grid->insertMeta("asperity_voxel_size", openvdb::DoubleMetadata(h));
  grid->insertMeta("asperity_density_scale", openvdb::DoubleMetadata(medium.scale));
  grid->insertMeta("asperity_density_min",
                   openvdb::DoubleMetadata(grid->activeVoxelCount() ? lo : 0));
  grid->insertMeta("asperity_density_max",
                   openvdb::DoubleMetadata(grid->activeVoxelCount() ? hi : 0));
  grid->insertMeta("asperity_color", colour(medium.color));
  grid->insertMeta("asperity_absorption_color", colour(medium.absorption_color));
  grid->insertMeta("asperity_emission_color", colour(medium.emission_color));
  grid->insertMeta("asperity_emission", openvdb::DoubleMetadata(medium.emission));
  st.density_voxels = long(grid->activeVoxelCount());
  return grid;
}

}  // namespace

VdbExportStats export_vdb(const Field& f, const Box& bounds, const VdbExportOptions& o,
                          const std::string& path) {
  const auto start = std::chrono::steady_clock::now();
  openvdb::initialize();
  const double h = o.voxel_size;
  if (!(h > 0)) throw std::invalid_argument("the voxel size must be > 0");
  const Vec3 size = bounds.size();
  const long nx = long(std::ceil(size.x / h)) + 1, ny = long(std::ceil(size.y / h)) + 1,
             nz = long(std::ceil(size.z / h)) + 1;
  if (double(nx) * ny * nz > double(o.max_voxels))
    throw std::invalid_argument("voxel size " + std::to_string(h) + " gives " + std::to_string(nx) +
                                "x" + std::to_string(ny) + "x" + std::to_string(nz) +
                                " voxels, over the limit of " + std::to_string(o.max_voxels));
  const double lambda = lipschitz_bound(f, bounds);
  if (!std::isfinite(lambda))
    throw std::invalid_argument(
        "the field has no finite Lipschitz bound over the bounds: it cannot become a level set");
  const float band = float(o.half_width * h);
  const Tape ssa = compile_ssa(f);

  // Voxel (i, j, k) sits at bounds.lo + (i, j, k)·h; blocks are 8³, OpenVDB's leaf size.
  constexpr int B = 8;
  const long bx = (nx + B - 1) / B, by = (ny + B - 1) / B, bz = (nz + B - 1) / B;
  struct Local {
    openvdb::FloatGrid::Ptr grid;
    long samples = 0, skipped = 0, sampled = 0;
    std::vector<openvdb::Coord> voxels;  // a block's voxels near the surface, to sample
    std::vector<float> x, y, z, f;
  };
  tbb::enumerable_thread_specific<Local> locals([&] {
    Local local;
    local.grid = openvdb::FloatGrid::create(band);
    return local;
  });
  tbb::enumerable_thread_specific<Pruner> pruners;
  const auto world = [&](long i, long j, long k) {
    return bounds.lo + Vec3{double(i), double(j), double(k)} * h;
  };
  tbb::parallel_for(0L, bx * by * bz, [&](long b) {
    Local& local = locals.local();
    const long bi = (b % bx) * B, bj = ((b / bx) % by) * B, bk = (b / (bx * by)) * B;
    // The block's own tape (region pruning, eval/prune.h: the exact values unchanged), and
    // the block skipped outright where its enclosure lies outside the band.
    Interval range;
    const Tape pruned = pruners.local().prune(
        ssa,
        Box{world(bi, bj, bk),
            world(std::min(bi + B, nx) - 1, std::min(bj + B, ny) - 1, std::min(bk + B, nz) - 1)},
        &range);
    if (range.lo > band * lambda || range.hi < -band * lambda) {
      ++local.skipped;
      return;
    }
    const Tape tape = allocate_registers(pruned);
    PointEvaluator ev(tape);
    local.voxels.clear(), local.x.clear(), local.y.clear(), local.z.clear();
    // Octree descent inside the block: a cube of side s voxels is skipped when its centre is
    // farther from the surface than its half-diagonal plus the band (|f|/λ is a distance
    // lower bound); otherwise its eight halves are tried, down to cubes of 2³ voxels, whose
    // voxels are then sampled together by the SIMD batch evaluator.
    const std::function<void(long, long, long, long)> visit = [&](long i0, long j0, long k0,
                                                                  long s) {
      if (i0 >= nx || j0 >= ny || k0 >= nz) return;
      if (s > 2) {
        const double half = 0.5 * double(s - 1);
        const double fc = ev.value(world(i0, j0, k0) + Vec3{half, half, half} * h);
        ++local.samples;
        if (std::abs(fc) / lambda - std::sqrt(3.0) * half * h > band) return;
        const long c = s / 2;
        for (int octant = 0; octant < 8; ++octant)
          visit(i0 + (octant & 1) * c, j0 + ((octant >> 1) & 1) * c, k0 + ((octant >> 2) & 1) * c,
                c);
        return;
      }
      for (long k = k0; k < std::min(k0 + s, nz); ++k)
        for (long j = j0; j < std::min(j0 + s, ny); ++j)
          for (long i = i0; i < std::min(i0 + s, nx); ++i) {
            const Vec3 p = world(i, j, k);
            local.voxels.emplace_back(int(i), int(j), int(k));
            local.x.push_back(float(p.x)), local.y.push_back(float(p.y)),
                local.z.push_back(float(p.z));
          }
    };
    visit(bi, bj, bk, B);
    const std::size_t n = local.voxels.size();
    local.f.resize(n);
    BatchEvaluator(tape).values(local.x.data(), local.y.data(), local.z.data(), local.f.data(), n);
    local.samples += long(n);
    auto acc = local.grid->getAccessor();
    bool any = false;
    const float inv_lambda = float(1 / lambda);
    for (std::size_t v = 0; v < n; ++v) {
      // f/λ: a distance underestimate, exact for exact distances (λ = 1).
      const float d = local.f[v] * inv_lambda;
      if (std::abs(d) < band) acc.setValue(local.voxels[v], d), any = true;
    }
    ++(any ? local.sampled : local.skipped);
  });

  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(band);
  VdbExportStats st;
  for (Local& l : locals) {
    grid->tree().merge(l.grid->tree(), openvdb::MERGE_ACTIVE_STATES);
    st.samples += l.samples, st.blocks_skipped += l.skipped, st.blocks_sampled += l.sampled;
  }
  openvdb::tools::signedFloodFill(grid->tree());
  grid->setTransform(openvdb::math::Transform::createLinearTransform(h));
  grid->transform().postTranslate(openvdb::Vec3d(bounds.lo.x, bounds.lo.y, bounds.lo.z));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName("surface");
  grid->insertMeta("asperity_scene", openvdb::StringMetadata(o.scene));
  grid->insertMeta("asperity_field", openvdb::StringMetadata(o.field));
  grid->insertMeta("asperity_voxel_size", openvdb::DoubleMetadata(h));
  grid->insertMeta("asperity_lipschitz", openvdb::DoubleMetadata(lambda));

  openvdb::GridPtrVec grids{grid};
  if (o.medium) grids.push_back(sample_density(*o.medium, bounds, h, o, st));

  write_through_temporary(path, [&](const std::string& temporary) {
    openvdb::io::File file(temporary);
    file.write(grids);
    file.close();
  });
  st.active_voxels = long(grid->activeVoxelCount());
  st.file_bytes = long(std::filesystem::file_size(path));
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return st;
}

}  // namespace asperity
