// Dual contouring of a field's zero set (Ju, Losasso, Schaefer & Warren 2002) with one vertex
// per surface patch of a cell, as in Nielson's dual marching cubes (2004) and manifold dual
// contouring (Schaefer, Ju & Warren 2007): the mesh is closed and manifold by construction,
// and each vertex sits where the planes of the exact crossings and gradients meet (qef.h),
// so sharp edges and corners stay sharp: in its cell, or on an edge of the surface within
// half a cell of it (where a crease passes just outside a cell whose crossings see both of
// its sides). Every vertex therefore lies within a cell's diagonal of the surface.
//
// The field is meshed inside the bounds (clipped by the bounds' box, so a surface that leaves
// them is closed by flat caps). The grid of cells is sparse in work: bricks of 8³ cells and
// their octants down to 2³ are skipped where the Lipschitz bound (or, without one, the
// interval bound) proves the surface absent; only cells whose corners change sign are kept.
// Corner values and crossings come from the SIMD batch evaluator, which gives a point the
// same float value in any lane, so neighbouring cells agree on every sign; each crossing is
// then taken one Newton step by the exact gradient. A face with four crossings is split by
// the asymptotic decider from its four corner values in a fixed order, so both cells that
// share it split it alike.
#pragma once

#include <cmath>

#include "asperity/field/field.h"
#include "asperity/math/vec.h"
#include "asperity/mesh/mesh.h"

namespace asperity {

struct MeshOptions {
  double cell = 0;            // cell edge length in scene units (> 0)
  long max_cells = 1L << 33;  // of the dense grid the cells tile (2048³): a guard for the machine
  bool progress = false;      // a progress line on stderr
};

struct MeshStats {
  long grid[3] = {0, 0, 0};  // cells along x, y, z of the dense grid
  double lipschitz = 0;      // of the clipped field over the grid (∞: intervals prune instead)
  long bricks = 0, bricks_skipped = 0;
  long surface_cells = 0;
  long evaluations = 0;  // values and gradients of the field
  long feature_vertices =
      0;  // on a sharp edge or corner (the crossings' normals span ≥ 2 directions)
  double seconds = 0;
};

// How far from the surface, in cells, a vertex or a triangle's centre can lie: a triangle's
// corners are the patches of the four cells around one crossing edge (or its crossings),
// each in its cell or within half a cell of it, so the centre is within 1.5 cells of the
// edge's line and of its ends along it, and the edge's crossing is on the surface:
// √(1.5² + 1.5² + 1.5²) = 1.5·√3 cells (vertices alone: √3).
inline const double kMeshReachInCells = 1.5 * std::sqrt(3.0);

// The cell to mesh with unless told: the bounds' longest side / 256, or finer where the field
// has finer detail (detail_wavelength, eval/lipschitz.h): four cells to its shortest
// wavelength, down to the longest side / 1024 (a 1024³ grid at most).
double default_mesh_cell(const Field& f, const Box& bounds);

// The field the mesher meshes: f inside the bounds, and positive (outside) beyond them:
// max(f, the bounds' box as a max of three slabs).
Field clipped_to_bounds(const Field& f, const Box& bounds);

// Throws std::invalid_argument for a cell size that is not positive or a grid over the limit.
Mesh mesh_field(const Field& f, const Box& bounds, const MeshOptions& options,
                MeshStats* stats = nullptr);

}  // namespace asperity
