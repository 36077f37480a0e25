// What a blend adds, measured (Hart 1995, §7: "elimination of the bulge in Figure 4 would be
// an immediate improvement"; docs/blends.md). For a blend node of operands f_A and f_B (the
// superelliptic blend or blended union, a round or smooth union), the added material is
//
//   M = {f ≤ 0, f_A > 0, f_B > 0}:
//
//   depth T          the largest distance of M from the nearer component, max over M of
//                    min(f_A, f_B) (in the operands' units: distances where they are);
//   fillet radius ρ  T/(1 − 1/√2), the radius of the rolling-ball (circular) fillet that is
//                    T deep where two surfaces cross at a right angle;
//   contact region   C = {f_A ≤ ρ, f_B ≤ ρ}: the points within ρ of both surfaces, all the
//                    material a rolling ball of radius ρ could add;
//   bulge B          the largest Euclidean distance of a point of M from C: material beyond
//                    what a constant-radius fillet of the same depth adds. A blend of high
//                    degree leaves a skin over each component, thinning to nothing as far
//                    as its radii reach: a finer lattice sees more of it, so B grows with
//                    the resolution;
//   thick bulge      the same over the points of M at least δ = T/4 from both components:
//                    the part of the bulge that moves the surface by δ or more;
//   volume           of M.
//
// Blends are compared at equal depth ("equal fillet radius at the contact"). Everything is
// sampled on a lattice of spacing h over the part of the bounds where the blend can act
// (found by interval subdivision): T, ρ and B are within about h·λ of the sampled set's.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/math/vec.h"

namespace asperity {

struct BulgeOptions {
  int resolution = 128;              // lattice points along the longest side of the blend's region
  double thickness_fraction = 0.25;  // δ = this × T, for the thick bulge
  std::size_t max_points = std::size_t(1) << 23;  // h grows until the lattice fits
};

// A blend node found in a field, with its operands in world coordinates (every remap above
// the node applied to them).
struct BlendSite {
  Field node;
  Field a, b;               // f_A, f_B at world points
  std::string description;  // "round_union(r=0.2)"
};

// The blend nodes of the field, outermost first, each once.
std::vector<BlendSite> find_blends(const Field& root);

struct BulgeMeasure {
  Box region;          // the lattice's box (where the blend can act, padded by ρ)
  double spacing = 0;  // h
  std::size_t points = 0, added_points = 0;
  double added_volume = 0;   // of M
  double depth = 0;          // T
  double fillet_radius = 0;  // ρ
  double thickness = 0;      // δ
  double bulge = 0;          // B, over all of M as the lattice samples it
  double thick_bulge = 0;    // over the points of M at least δ from both components
  Vec3 bulge_at;             // a point of M at distance B from C
  double seconds = 0;

  // The distance from the contact region C at the lattice point nearest p (∞ outside the
  // lattice, or where C is empty), for pictures of where M lies.
  double distance_to_contact(Vec3 p) const;
  std::shared_ptr<const std::vector<float>> contact_distance;  // per lattice point
  std::size_t nx = 0, ny = 0, nz = 0;
};

BulgeMeasure measure_bulge(const BlendSite& site, const Box& bounds,
                           const BulgeOptions& options = {});

// The node's value from its operands' values (what the tape computes).
double blend_value(const Field& node, double fa, double fb);

}  // namespace asperity
