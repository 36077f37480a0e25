// The quadratic error function of dual contouring (Ju et al. 2002): for the points p_i where
// a cell's edges cross the surface and the surface's unit normals n_i there, the point x
// that minimises Σ (n_i·(x − p_i))². Planes that meet at an edge or a corner put x on it,
// which is how dual contouring keeps sharp features.
#pragma once

#include "asperity/math/vec.h"

namespace asperity {

class Qef {
 public:
  void add(Vec3 point, Vec3 normal);
  int count() const { return count_; }
  Vec3 mass_point() const { return mass_ * (1.0 / count_); }

  struct Solution {
    Vec3 point;
    int rank = 0;  // of the normals' span after truncation: 1 a face, 2 an edge, 3 a corner
  };
  // The minimiser nearest the mass point, by the eigen-decomposition of AᵀA (symmetric, so
  // its SVD) with eigenvalues below `truncation` × the largest treated as zero: nearly
  // parallel normals then do not throw the point far along the direction they barely fix.
  // It is taken if it lies in `cell`, or if it is a point of an edge (rank ≤ 2) within
  // `reach`: a crease that passes just outside a cell whose edges cross both its sides is
  // where the surface is, and the cell beside holds the same crease. (A corner, rank 3,
  // lies in one cell only, so that two cells never put their vertices on the same point.)
  // Otherwise the least error over `cell`: the box-constrained minimum of a convex quadratic
  // lies inside one of the box's 27 faces, edges, corners or its interior, so each is
  // solved with its fixed coordinates and the best that keeps the free ones inside is taken.
  Solution solve(const Box& cell, const Box& reach, double truncation = 0.1) const;
  // Σ (n_i·(x − p_i))².
  double error(Vec3 x) const;

 private:
  double ata_[6] = {};  // xx xy xz yy yz zz
  Vec3 atb_, mass_;
  double btb_ = 0;
  int count_ = 0;
};

}  // namespace asperity
