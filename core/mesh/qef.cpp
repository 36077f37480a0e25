#include "asperity/mesh/qef.h"

#include <Eigen/Eigenvalues>

namespace asperity {

void Qef::add(Vec3 p, Vec3 n) {
  ata_[0] += n.x * n.x, ata_[1] += n.x * n.y, ata_[2] += n.x * n.z;
  ata_[3] += n.y * n.y, ata_[4] += n.y * n.z, ata_[5] += n.z * n.z;
  atb_ = atb_ + n * dot(n, p);
  btb_ += dot(n, p) * dot(n, p);
  mass_ = mass_ + p;
  ++count_;
}

double Qef::error(Vec3 x) const {
  const double ax = ata_[0] * x.x + ata_[1] * x.y + ata_[2] * x.z,
               ay = ata_[1] * x.x + ata_[3] * x.y + ata_[4] * x.z,
               az = ata_[2] * x.x + ata_[4] * x.y + ata_[5] * x.z;
  return x.x * ax + x.y * ay + x.z * az - 2 * dot(atb_, x) + btb_;
}

namespace {

// The minimiser of xᵀAx − 2bᵀx over the coordinates not fixed (fixed[i] ≥ 0: x_i is set to
// value[i]), nearest the mass point m in those coordinates, with the eigenvalues of the free
// block below `truncation` × its largest dropped. Returns the rank used.
int solve_free(const Eigen::Matrix3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& m,
               const bool fixed[3], const Eigen::Vector3d& value, double truncation,
               Eigen::Vector3d& x) {
  int free_index[3], nf = 0;
  for (int i = 0; i < 3; ++i) {
    x(i) = fixed[i] ? value(i) : m(i);
    if (!fixed[i]) free_index[nf++] = i;
  }
  if (nf == 0) return 0;
  // At most 3×3: sizes fixed at compile time keep the solver off the heap.
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  using Column = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;
  Block aff(nf, nf);
  Column rf(nf);
  for (int r = 0; r < nf; ++r) {
    // r = b − A x at x (the mass point in the free coordinates, the fixed values elsewhere).
    rf(r) = b(free_index[r]) - a.row(free_index[r]).dot(x);
    for (int c = 0; c < nf; ++c) aff(r, c) = a(free_index[r], free_index[c]);
  }
  const Eigen::SelfAdjointEigenSolver<Block> eig(aff);
  const double largest = eig.eigenvalues()(nf - 1);
  int rank = 0;
  for (int i = nf - 1; i >= 0; --i) {
    if (!(largest > 0) || eig.eigenvalues()(i) < truncation * largest) break;
    const Column v = eig.eigenvectors().col(i);
    const Column step = v * (v.dot(rf) / eig.eigenvalues()(i));
    for (int r = 0; r < nf; ++r) x(free_index[r]) += step(r);
    ++rank;
  }
  return rank;
}

}  // namespace

Qef::Solution Qef::solve(const Box& within, const Box& reach, double truncation) const {
  Eigen::Matrix3d a;
  a << ata_[0], ata_[1], ata_[2], ata_[1], ata_[3], ata_[4], ata_[2], ata_[4], ata_[5];
  const Vec3 mp = mass_point();
  const Eigen::Vector3d m(mp.x, mp.y, mp.z), b(atb_.x, atb_.y, atb_.z);
  const double slack = 1e-9 * length(within.size());
  auto inside = [&](const Eigen::Vector3d& x) {
    for (int i = 0; i < 3; ++i)
      if (x(i) < within.lo[i] - slack || x(i) > within.hi[i] + slack) return false;
    return true;
  };
  Eigen::Vector3d x;
  const bool none[3] = {false, false, false};
  const int rank = solve_free(a, b, m, none, m, truncation, x);
  const Vec3 free_point{x(0), x(1), x(2)};
  if (inside(x) || (rank <= 2 && reach.contains(free_point))) return {free_point, rank};
  // Every face, edge and corner of the box: fix the coordinates it fixes, solve the rest.
  Solution best{mp, 0};
  double best_error = error(mp);
  for (int code = 1; code < 27; ++code) {
    bool fixed[3];
    Eigen::Vector3d value;
    for (int i = 0, c = code; i < 3; ++i, c /= 3) {
      fixed[i] = c % 3 != 0;
      value(i) = c % 3 == 1 ? within.lo[i] : within.hi[i];
    }
    Eigen::Vector3d y;
    const int r = solve_free(a, b, m, fixed, value, truncation, y);
    if (!inside(y)) continue;
    const Vec3 p{y(0), y(1), y(2)};
    const double e = error(p);
    if (e < best_error)
      best = {p, r + int(fixed[0]) + int(fixed[1]) + int(fixed[2])}, best_error = e;
  }
  // The rank says how many directions the planes fix: a constrained point still sits on a
  // feature when the planes' own rank is 2 or 3.
  best.rank = rank;
  return best;
}

}  // namespace asperity
