// Where a blend adds material, as pictures, and whether its fillet meets the surfaces
// smoothly (eval/bulge.h measures the material; docs/blends.md).
#pragma once

#include <cstddef>
#include <vector>

#include "asperity/eval/bulge.h"
#include "asperity/image/image.h"
#include "asperity/render/plot.h"
#include "asperity/render/view.h"

namespace asperity {

// A render's hits as points of the surface, for the views below: each hit pixel's camera ray
// (its Z and status channels) put on the surface by Newton steps along the gradient, so that
// a point of a component's own surface has a value of a few ulps, not the tracer's
// tolerance; NaN where the ray missed. Row by row; computed once per render.
struct SurfaceHits {
  SurfaceHits(const Field& surface, const View& view, const Image& render);
  View view;
  int width = 0, height = 0;
  std::vector<Vec3> points;
};

// The jump of the surface normal across the edge of the blend's band (where the blend starts
// to differ from min(f_A, f_B)), at every crossing between two neighbouring hit pixels of a
// render: the crossing is located on the
// surface by bisection and the exact normals compared a hundred-thousandth of the pixels'
// distance either side of it. A C¹ blend's jump is the surface's turning over that distance,
// nothing; a chamfer's is its angle. What the nearer component's own normal jumps between the
// same two points (the band ending on a box's edge, or where a fractal distance's nearest
// ball changes) is the component's crease and is taken off; such crossings (over 1°) are
// counted too.
struct SeamMeasure {
  std::size_t crossings = 0, on_component_creases = 0;
  double max_degrees = 0, p99_degrees = 0;
};
SeamMeasure seam_continuity(const Field& surface, const BlendSite& site, const SurfaceHits& hits);

// The grain in the blend's region: the share of the render's pixels on the blend's own zero
// set within its band whose normal map (N.X N.Y N.Z) has grain (energy at least a tenth of
// the rest of the surface's median, where that median shows grain at all: 0.03·(8/σ)² or
// more) but no dominant direction, a structure-tensor coherence below `threshold`
// (image/orientation.h; window `sigma` pixels). Below 0.5 the weaker direction holds more
// than 17 % of the stronger one's gradient energy: two grains cross. What Figure 6 shows
// where the blend carries one bark onto the other. `hits` gives the pixels' surface points,
// `normal_map` the normals: the same view rendered with kCrossHatchSamples samples a pixel, since a
// thin ridge at a slant, aliased into a staircase, reads as two directions (Figure 6's following
// grain: 26.8 % of its region at one sample, 1.8 % at nine; 512 px).
inline constexpr int kCrossHatchSamples = 9;
struct CrossHatch {
  std::size_t pixels = 0;  // in the blend's region
  double share = 0;        // of them cross-hatched
  double mean_coherence = 0;
  // Per pixel of the render (row by row): what it is to the measure.
  enum class Pixel : unsigned char { Outside, OneGrain, Hatched, NoGrain };
  std::vector<Pixel> pixel_class;
};
CrossHatch cross_hatch(const BlendSite& site, const SurfaceHits& hits, const Image& normal_map,
                       double sigma, double threshold = 0.5);

// The render's shading with the blend's region tinted by the measure: green where one grain
// runs, red where two cross, blue-grey where there is too little detail to tell.
Image cross_hatch_picture(const Image& render, const CrossHatch& hatch);

// The render's shading with the surface each blend added (its own zero set, with f_A > 0
// and f_B > 0 there) coloured by the distance from its contact region: blue within it (what
// a rolling ball of the fillet's radius adds), yellow to red beyond it, up to its bulge B.
Image bulge_heat(const std::vector<BlendSite>& sites, const std::vector<BulgeMeasure>& measures,
                 const SurfaceHits& hits, const Image& render);

// The same on a slice (the scene's [plot] plane and width, over the blend's region): the
// components grey, the added material blue within the contact region and yellow to red
// beyond it, the contact region where nothing was added pale blue, the rest white.
Image bulge_slice(const BlendSite& site, const BulgeMeasure& measure, const PlotSettings& plot);

}  // namespace asperity
