// What a blend adds (eval/bulge.h) and whether its seam is smooth (render/blend_views.h), on
// two half-spaces crossing at a right angle, where every quantity has a closed form.
#include "asperity/eval/bulge.h"

#include <gtest/gtest.h>

#include <cmath>

#include "asperity/field/shapes.h"
#include "asperity/render/blend_views.h"
#include "asperity/render/renderer.h"
#include "asperity/scene/scene.h"
#include "support.h"

namespace asperity {
namespace {

const Field X = Field::x(), Y = Field::y();
const Box kBounds{{-0.5, -0.5, -0.5}, {1, 1, 1}};

BulgeMeasure measure(const Field& f) {
  const std::vector<BlendSite> sites = find_blends(f);
  EXPECT_EQ(sites.size(), 1u);
  return measure_bulge(sites.at(0), kBounds, {.resolution = 96});
}

// f_A = x, f_B = y: distances to planes crossing at a right angle along the z axis.
TEST(Bulge, RoundUnionAddsNothingBeyondItsContactRegion) {
  const double r = 0.4;
  const BulgeMeasure m = measure(round_union(X, Y, r));
  // The quarter circle of radius r centred at (r, r): deepest at its diagonal point.
  EXPECT_NEAR(m.depth, r * (1 - 1 / std::sqrt(2.0)), 2 * m.spacing);
  EXPECT_NEAR(m.fillet_radius, r, 2 * m.spacing / (1 - 1 / std::sqrt(2.0)));
  // ρ and the contact region come from the depth reported (a first version took them from
  // a coarser lattice's depth and reported the finer one's).
  EXPECT_DOUBLE_EQ(m.fillet_radius, m.depth / (1 - 1 / std::sqrt(2.0)));
  EXPECT_DOUBLE_EQ(m.thickness, 0.25 * m.depth);
  EXPECT_LE(m.bulge, 2 * m.spacing) << "a rolling ball's fillet lies within its contact region";
  // The area between the corner and the circle, r²(1 − π/4), times the z extent.
  EXPECT_NEAR(m.added_volume, r * r * (1 - M_PI / 4) * 1.5, 0.1 * r * r * 1.5);
}

TEST(Bulge, HigherDegreeSuperellipticBlendBulges) {
  // Degree 4, radii r, on the crossing planes: depth r(1 − 2^(−1/4)), so ρ = that/(1 − 1/√2).
  // M reaches (r, 0) as a skin thinning to nothing, so the sampled bulge lies between 0 and
  // r − ρ; material δ = T/4 thick ends at x = r(1 − (1 − (1 − δ/r)^4)^(1/4)), inside C.
  const double r = 0.4, p = 4;
  const BulgeMeasure m = measure(blended_union(X, Y, {r, r, p}));
  const double depth = r * (1 - std::pow(2.0, -1 / p));
  const double rho = depth / (1 - 1 / std::sqrt(2.0));
  EXPECT_NEAR(m.depth, depth, 2 * m.spacing);
  EXPECT_LE(m.bulge, r - rho + 2 * m.spacing);
  EXPECT_LE(m.thick_bulge, 2 * m.spacing);
  // At degree 2 the superellipse is the round union's circle: no bulge.
  EXPECT_LE(measure(blended_union(X, Y, {r, r, 2})).bulge, 2 * m.spacing);
}

// A ball over a slab (the blend study's): where the surfaces approach each other at a shallow
// angle, the degree-4 blend's skin is thick and reaches far beyond its contact region; a
// round union of the same depth adds nothing beyond it.
TEST(Bulge, BallOnSlabShowsTheSuperellipticBulge) {
  const Field ball = sphere(0.5, {0, 0.45, 0}), slab = box({1.6, 0.3, 1.2}, {0, -0.25, 0});
  const Box bounds{{-0.9, -0.5, -0.7}, {0.9, 1.0, 0.7}};
  const auto at = [&](const Field& f) {
    return measure_bulge(find_blends(f).at(0), bounds, {.resolution = 96});
  };
  const BulgeMeasure super = at(blended_union(ball, slab, {0.4, 0.4, 4}));
  const BulgeMeasure round = at(round_union(ball, slab, super.fillet_radius));
  EXPECT_NEAR(round.depth, super.depth, 2 * super.spacing) << "compared at equal depth";
  // 0.1: the degree-4 skin measured 0.148 at this resolution (2026-12-18); a measure that
  // missed the skin would give 0.
  EXPECT_GT(super.bulge, 0.1);
  EXPECT_LE(round.bulge, 2 * round.spacing);
}

TEST(Bulge, SeamsOfC1BlendsAreSmoothAndAChamfersIsNot) {
  View view;
  view.camera.eye = {1.6, 1.3, 1.9};
  view.camera.look_at = {0.1, 0.1, 0};
  view.bounds = kBounds;
  const auto seam = [&](const Field& f) {
    RenderOptions o;
    o.width = o.height = 96;
    o.tracer.lipschitz = 2;  // the chamfer's bound; the others' are below it
    const Image image = render(f, view, o).image;
    return seam_continuity(f, find_blends(f).at(0), SurfaceHits(f, view, image));
  };
  for (const Field& f :
       {round_union(X, Y, 0.4), smooth_union(X, Y, 0.4), blended_union(X, Y, {0.4, 0.4, 4})}) {
    const SeamMeasure s = seam(f);
    EXPECT_GT(s.crossings, 20u);
    // 1°: the bar; a C¹ fillet's jump over 1e-5 of a pixel is far below it.
    EXPECT_LT(s.max_degrees, 1.0) << find_blends(f).at(0).description;
  }
  // The degree-1 blend is a chamfer at 45°: its seams are creases of 45° each side... the
  // measure must see them.
  EXPECT_GT(seam(blended_union(X, Y, {0.4, 0.4, 1})).max_degrees, 20.0);
}

}  // namespace
}  // namespace asperity

namespace asperity {
namespace {

// Figure 6's bark crosses where the blend carries one grain onto the other: the cross-hatch
// measure sees it with three octaves (14.5 % of the blend's region at 512 px, 15.9 % at 256,
// 2026-12-18), nothing on the same branch without bark, where there is no grain to cross, and
// next to nothing where one bark's grain follows the branch through the junction (1.8 % at
// 512, 0 at 256: the saddle where the two flows meet above it).
TEST(CrossHatch, SeesFigure6sCrossingGrainsAndNotOneGrainThatFollowsTheBranch) {
  const auto share = [](const char* scene, double octaves) {
    const Scene s = load_scene(test::source_path(scene), {{"octaves", octaves}});
    RenderOptions o = render_options(s, *s.surface);
    o.width = o.height = 256;
    const Image image = render(*s.surface, s.view(), o).image;
    o.spp = kCrossHatchSamples;
    const Image normals = render(*s.surface, s.view(), o).image;
    return cross_hatch(find_blends(*s.surface).at(0), SurfaceHits(*s.surface, s.view(), image),
                       normals, 256 / 64.0);
  };
  const CrossHatch smooth = share("scenes/figure6-fir-branch.toml", 0),
                   rough = share("scenes/figure6-fir-branch.toml", 3),
                   following = share("scenes/figure6-following-grain.toml", 3);
  EXPECT_GT(smooth.pixels, 1000u);
  EXPECT_EQ(smooth.share, 0.0);
  // 0.05: well below the 0.159 measured, above what a measure blind to it gives.
  EXPECT_GT(rough.share, 0.05);
  // #26's bar: the following grain's share at most a quarter of the crossing barks'.
  EXPECT_GT(following.pixels, 1000u);
  EXPECT_LE(following.share, rough.share / 4);
  // Smooth balls and slabs, whose fillets curve tightly (the measure's first version read
  // 37–71 % of their regions as cross-hatched): no grain, nothing crossed.
  const Scene s = load_scene(test::source_path("scenes/blend-fillets.toml"));
  RenderOptions o = render_options(s, *s.surface);
  o.width = 512, o.height = 213;
  const Image image = render(*s.surface, s.view(), o).image;
  o.spp = kCrossHatchSamples;
  const Image normals = render(*s.surface, s.view(), o).image;
  const SurfaceHits hits(*s.surface, s.view(), image);
  for (const BlendSite& site : find_blends(*s.surface))
    EXPECT_EQ(cross_hatch(site, hits, normals, 8).share, 0.0) << site.description;
}

}  // namespace
}  // namespace asperity
