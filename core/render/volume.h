// Volumes: a participating medium whose density is a field, and asperity's renderer of it.
//
// The medium (one definition for every renderer; docs/volumes.md): at a point x the density
// ρ(x) = clamp(density(x), 0, 1), and per colour channel
//   σ_s = scale·ρ·c                     scattering (c: the scattering colour),
//   σ_a = scale·ρ·(1 − c)·(1 − √a)      absorption (a: the absorption colour),
//   σ_t = σ_s + σ_a                     extinction (a black absorption colour: scale·ρ),
//   ε   = ρ·emission·e                  emitted radiance per unit length (e: its colour),
// which is Blender's Principled Volume (its Color, Density, Absorption Color) with the emission
// proportional to the density. Light: single scattering with an isotropic phase function, the
// scene's one light arriving through the medium (shadow rays), no falloff for a point light,
// as the surface shading has none; a light of intensity I scatters σ_s·I·T_light per unit
// length (the phase function times 4π), the ambient term σ_s·ambient (unshadowed, as on
// surfaces). Along a camera ray, L = ∫ T(t)·(σ_s·(I·T_light + ambient) + ε) dt, T the
// transmittance from the eye.
//
// The renderer marches every ray in fixed steps (the span inside the bounds cut into equal
// steps no longer than `step`), the density at each step's midpoint taken as constant over
// it (its transmittance and source integrated exactly for that constant: a constant medium
// is rendered exactly), and each shadow ray the same way towards the light; a directional
// light's transmittance comes from a grid of such shadow rays, one per column of a lattice
// across the light, read back trilinearly (VolumeRenderOptions::light_grid). The error is the
// midpoint rule's, O(step²) for a smooth density (docs/volumes.md measures it). Nothing is
// random: the same scene gives the same image. Empty space is skipped exactly: cells of an
// occupancy grid over the bounds proved empty (UniformDensity) are never sampled. The
// density goes through the batch evaluator (float).
#pragma once

#include <optional>

#include "asperity/eval/evaluator.h"
#include "asperity/field/field.h"
#include "asperity/image/image.h"
#include "asperity/math/vec.h"
#include "asperity/render/renderer.h"
#include "asperity/render/view.h"

namespace asperity {

struct Medium {
  Field density;     // ρ before the clamp; the renderers and exporters clamp it (clamped_density)
  double scale = 1;  // σ_t per unit length at ρ = 1 (for a black absorption colour)
  Vec3 color{0.8, 0.8, 0.8};       // the scattering colour c
  Vec3 absorption_color{0, 0, 0};  // a
  Vec3 emission_color{1, 1, 1};    // e
  double emission = 0;             // radiance emitted per unit length at ρ = 1

  // Per unit density: σ_s/ρ, σ_a/ρ, σ_t/ρ and ε/ρ.
  Vec3 scattering() const { return color * scale; }
  Vec3 absorption() const;
  Vec3 extinction() const { return scattering() + absorption(); }
  Vec3 emitted() const { return emission_color * emission; }
  // clamp(density, 0, 1): the density every renderer uses.
  Field clamped_density() const;
};

// Proves a medium's density 0 or 1 over boxes, for skipping them: by the clamped density's
// interval, or where that is loose (a fractal distance's intervals are), by the unclamped
// density's value at the box's centre and its Lipschitz bound over the bounds (a proved
// bound; ∞ leaves the intervals alone). Copy one per thread: it holds evaluators.
class UniformDensity {
 public:
  UniformDensity(const Medium& medium, const Box& bounds);
  // 0 or 1 where the density is that everywhere in the box (a box within the bounds).
  std::optional<double> over(const Box& box);

 private:
  PointEvaluator clamped_, raw_;
  double lambda_;
};

struct VolumeRenderOptions {
  int width = 256, height = 256;
  double step = 0.01;  // the longest march step, along camera and shadow rays
  // A ray (camera or shadow) stops where its transmittance falls below this: what it leaves
  // out is at most this share of what lies behind.
  double cutoff = 1e-4;
  int occupancy_divisions = 64;  // occupancy cells along the bounds' longest side
  // A directional light's transmittance from a grid of its optical depth (one shadow ray per
  // grid column, read back trilinearly: docs/volumes.md) instead of a shadow ray per sample,
  // where a grid cell's optical depth is at most 1/8 (its error then under about 0.5 % of
  // the light).
  bool light_grid = true;
  // The grid's spacing, used whatever the medium's optical depth; 0: twice the step (at most
  // 2^25 nodes), only where the medium is thin enough.
  double light_spacing = 0;
  bool progress = false;
};

// A box inside the bounds that the medium provably lies in: the smallest holding every octree
// cell (no longer than `cell`) not proved empty (UniformDensity). Nothing when the density is
// proved zero everywhere.
std::optional<Box> medium_support(const Medium& medium, const Box& bounds, double cell);

// The image in render_channel order: R G B the medium's radiance, A = 1 − transmittance
// (the mean over the channels), Z the transmittance-weighted depth (where along the ray the
// light it carries was scattered or emitted, weighted by 1 − T of each step), evals, status
// (1 where A > 0). Throws std::invalid_argument for a step or size that cannot be.
RenderResult render_volume(const Medium& medium, const View& view, const VolumeRenderOptions& o);

}  // namespace asperity
