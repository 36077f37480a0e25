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

}  // namespace asperity
