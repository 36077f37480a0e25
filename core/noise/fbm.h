// Random-fractal fields built from gradient noise (Hart 1995, §3 and §6).
#pragma once

#include "asperity/field/field.h"
#include "asperity/math/vec.h"
#include "asperity/noise/noise.h"

namespace asperity {

// Gradient noise at the current coordinates, its lattice hash shifted by whole cells
// (core/primitives/gradient_noise.cpp).
Field gradient_noise_field(LatticeShift shift = {});
// Gradient noise at frequency × p, shifted by an offset derived from the seed (seed 0: none).
Field noise(double frequency = 1, int seed = 0);

struct FbmParams {
  int octaves = 4;
  double H = 0.5;  // roughness: octave i has amplitude lacunarity^(−iH)
  double lacunarity = 2;
  double frequency = 1;  // of octave 0
  double amplitude = 1;  // of octave 0
  int seed = 0;
};
// Eq. 15: fbm(p) = amplitude · Σ_{i<N} L^(−iH) · n(L^i · frequency · p).
Field fbm(const FbmParams& p);

struct BarkParams {
  double amplitude = 0.05;
  int frequency = 16;  // ridges around the axis (an integer keeps the field continuous)
  int octaves = 1;     // octave i: frequency·2^i ridges, amplitude·gain^i
  double gain = 0.5;
  double inner_radius = 1;  // inside it the ridges fade linearly to 0 at the axis
  Vec3 axis{0, 1, 0};
  Vec3 center{};
};
// Figure 6's radial sinusoid a·sin(f·atan2) around an axis, summed over octaves. The fade
// inside inner_radius keeps the gradient bounded at the axis, where atan2 has none; with
// inner_radius at or below the trunk's radius the surface sees the paper's bark unchanged.
Field bark(const BarkParams& p);

// Bark of a trunk with a branch whose grain runs on through the junction (Hart 1995's open
// problem: Figure 6's two barks cross-hatch where the blend carries one onto the other). One
// phase, the trunk's angle around its axis times its ridge count plus the branch's angle
// around a skeleton times its own: the branch's axis, bent with radius `bend` into a line
// along the trunk's axis (toward `turn`·trunk_axis: −1, the roots). Every octave is a sine of
// a multiple of that one phase, so at every point there is one grain, the level lines of
// the phase; it follows the branch, turns through the junction and joins the trunk's (whose
// ridge count grows by the branch's on the side the fibres run to). Add the same field to
// both operands of the blend. docs/blends.md has the construction and its Lipschitz proof.
struct JunctionBarkParams {
  Vec3 trunk_axis{0, 1, 0}, trunk_center{};
  int trunk_frequency = 24;  // ridges around the trunk
  double trunk_amplitude = 0.03;
  double trunk_radius = 0.5;      // inside it the ridges fade toward the axis, as bark's
  Vec3 branch_axis{1, 0, 0};      // from the trunk outward
  Vec3 branch_center{0, 0.2, 0};  // a point of the branch's axis
  int branch_frequency = 12;
  double branch_amplitude = 0.02;
  double branch_radius = 0.22;
  double bend = 0.25;  // the skeleton's turning radius
  int turn = -1;
  int octaves = 3;  // octave i: 2^i times the phase, amplitude·gain^i
  double gain = 0.5;
};
Field junction_bark(const JunctionBarkParams& p);

}  // namespace asperity
