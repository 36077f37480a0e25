// A fractal distance's ε-frontier listed (fractal/rifs.h, ifs_distance): every frontier ball
// once, in a bounding volume hierarchy over their centres. Where the frontier is small
// enough to list (the leaf's 333 031 balls, the tetrahedron's 1 048 576), a distance is a
// descent through boxes of nearby balls rather than a branch and bound over the ball
// hierarchy, which in an overlapping system (the leaf's maps overlap) opens every cell of
// every level that covers the point, each with a matrix product. The value is the search's,
// bit for bit: the same balls, each distance taken by the same expression, and the minimum
// does not depend on the order.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "asperity/fractal/rifs.h"

namespace asperity {

class FrontierIndex {
 public:
  // nullptr when the frontier has more than `max_balls` balls (the sponge's 64 million at
  // ε = 0.006 would take gigabytes): such systems keep the search.
  static std::shared_ptr<const FrontierIndex> build(const Rifs& s, double epsilon, int max_depth,
                                                    std::size_t max_balls);

  // min over the frontier of ‖x − c‖ − r, with the ball that attains it; `warm`, a frontier
  // ball, bounds the minimum from the start. `visited`: the boxes opened.
  DistanceResult distance(Vec3 x, const Ball* warm = nullptr) const;
  // A batch's distances, rounded to float: each point warm-started also from the ball of
  // the point at its index in this thread's last batch (a packet's rays keep their order).
  void values(const float* x, const float* y, const float* z, float* out, std::size_t n) const;

  std::size_t size() const { return balls_; }

 private:
  static constexpr std::size_t kBucket =
      16;  // balls under one box of the lowest level (8 and 32 measured slower)
  struct Node {
    Vec3 lo, hi;        // the box of its balls' centres (empty: lo > hi)
    double max_radius;  // of its balls
  };
  std::size_t balls_ = 0;
  std::vector<double> cx_, cy_, cz_, r_;  // in Morton order of the centres, padded by empties
  std::vector<Node> nodes_;  // a complete binary tree in heap order, its last level the buckets
  std::size_t first_bucket_ = 0;  // the index in nodes_ of bucket 0
  double tolerance_ = 0;          // ≫ the rounding of a box's lower bound
};

// Whether a cell's children must overlap: for some vertex, the images of the ball under
// its maps add up to more than the ball's own measure (Σ s_i^d > 1, d the system's
// dimension; the leaf's 0.667² + 3 · 0.5² = 1.19). There every level has several cells over
// a point and the search opens them all; where images barely touch (the sponge's Σ s³ =
// 0.74, the tetrahedron's 0.5) it opens few, and the listed frontier measured slower (its
// boxes are out of cache more often than the search's few matrices).
bool images_overlap(const Rifs& s);

// The frontiers listed at most (2²¹ balls, ~80 MB with the boxes).
inline constexpr std::size_t kMaxListedFrontier = std::size_t(1) << 21;

}  // namespace asperity
