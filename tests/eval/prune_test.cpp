// Region pruning: a tape pruned over a box gives, at every point of the box, the full tape's
// exact value bit for bit (every bundled scene, nested boxes), while it holds fewer
// instructions; the fractal distance's seeds shorten its search; lattice_values equals the
// point evaluator everywhere.
#include "asperity/eval/prune.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstring>

#include "asperity/fractal/rifs.h"
#include "asperity/scene/scene.h"
#include "asperity/scene/vm_import.h"
#include "support.h"

namespace asperity {
namespace {

// Equal bits (NaN equal to NaN of the same bits): what "the same value" means here.
bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// How many of `count` random points of the box the pruned tape gets wrong.
int mismatches(PointEvaluator& full, const Tape& pruned_ssa, const Box& box, test::Random& rng,
               int count) {
  PointEvaluator pruned(allocate_registers(pruned_ssa));
  int wrong = 0;
  for (int i = 0; i < count; ++i) {
    const Vec3 p = rng.in_box(box);
    if (!same_bits(full.value(p), pruned.value(p))) ++wrong;
  }
  return wrong;
}

class ScenePrune : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenePrune, PrunedTapesKeepEveryValueBitForBit) {
  const Scene scene = load_scene(GetParam());
  const Box& bounds = scene.bounds;
  const double diagonal = length(bounds.size());
  for (const std::string& name : scene.field_order) {
    const Field& f = scene.fields.at(name);
    const Tape ssa = compile_ssa(f);
    PointEvaluator full(compile(f));
    Pruner pruner;
    test::Random rng(31);
    // Boxes from half the bounds' size down to 1/64 of it, each pruned again over a sub-box
    // (nested pruning is how lattice_values and the tracers use it).
    for (int i = 0; i < 24; ++i) {
      const double edge = diagonal * std::exp2(-1 - i % 6);
      const Box box = rng.sub_box(bounds, edge);
      const Tape once = pruner.prune(ssa, box);
      EXPECT_EQ(mismatches(full, once, box, rng, 40), 0) << name << " box " << i;
      const Vec3 size = box.size();
      const Box inner = rng.sub_box(box, std::min({size.x, size.y, size.z}));
      EXPECT_EQ(mismatches(full, pruner.prune(once, inner), inner, rng, 20), 0)
          << name << " inner box " << i;
      EXPECT_LE(once.code.size(), ssa.code.size());
    }
  }
}

// surface_regions (what the POV-Ray export writes one isosurface for): the regions cover
// every point where the field is ≤ 0, each region's tape keeps the full values there, and the
// field rebuilt from a tape (tape_field, how the export writes a pruned tape) evaluates as
// the tape does.
TEST_P(ScenePrune, SurfaceRegionsCoverTheSurfaceAndRebuildAsFields) {
  const Scene scene = load_scene(GetParam());
  if (!scene.surface) GTEST_SKIP() << "no surface";
  const Tape ssa = compile_ssa(*scene.surface);
  PointEvaluator full(compile(*scene.surface));
  const std::vector<PrunedRegion> regions = surface_regions(ssa, scene.bounds, {.max_regions = 32});
  ASSERT_FALSE(regions.empty());
  EXPECT_LE(regions.size(), 32u);
  test::Random rng(41);
  int uncovered_inside = 0, wrong = 0;
  for (int i = 0; i < 400; ++i) {
    const Vec3 p = rng.in_box(scene.bounds);
    const double v = full.value(p);
    const auto in = std::find_if(regions.begin(), regions.end(),
                                 [&](const PrunedRegion& r) { return r.box.contains(p); });
    if (in == regions.end()) {
      uncovered_inside += !(v > 0);
      continue;
    }
    PointEvaluator region(compile(tape_field(in->ssa)));
    wrong += !same_bits(region.value(p), v);
  }
  EXPECT_EQ(uncovered_inside, 0) << "a point where f <= 0 lies in no region";
  EXPECT_EQ(wrong, 0);
}

INSTANTIATE_TEST_SUITE_P(Bundled, ScenePrune, ::testing::ValuesIn(test::bundled_field_scenes()),
                         [](const auto& info) { return test::scene_test_name(info.param); });

// The check above can fail: a tape pruned over one box is wrong in another where a different
// branch wins.
TEST(Prune, APrunedTapeIsWrongOutsideItsBox) {
  const Field x = Field::x();
  const Field f = min(x - 1, 1 - x);  // x − 1 wins for x < 1, 1 − x beyond
  Pruner pruner;
  const Tape left = pruner.prune(compile_ssa(f), Box{{-3, -1, -1}, {0, 1, 1}});
  PointEvaluator full(compile(f));
  test::Random rng(5);
  EXPECT_EQ(mismatches(full, left, Box{{-3, -1, -1}, {0, 1, 1}}, rng, 50), 0);
  EXPECT_GT(mismatches(full, left, Box{{2, -1, -1}, {3, 1, 1}}, rng, 50), 40);
}

TEST(Prune, DropsTheBranchesThatCannotWin) {
  const Field x = Field::x(), y = Field::y(), z = Field::z();
  const Field ball = length(x - 2, y, z) - 0.5, box = max(abs(x + 2) - 0.5, abs(y) - 0.5);
  Pruner pruner;
  Interval range;
  // Near the ball only the ball is left: its length and subtraction (and their constant).
  const Tape near_ball =
      pruner.prune(compile_ssa(min(ball, box)), Box{{1.5, -0.5, -0.5}, {2.5, 0.5, 0.5}}, &range);
  EXPECT_LT(range.lo, 0);
  for (const Instr& ins : near_ball.code) EXPECT_NE(ins.op, Op::Max) << near_ball.listing();
  EXPECT_EQ(allocate_registers(near_ball).code.size(),
            allocate_registers(compile_ssa(ball)).code.size());
  // A blended union far outside both radii of influence is the plain min there, and then
  // whichever operand is nearer.
  const Field blended = Field::make(Op::BlendUnion, {ball, box}, {0.2, 0.2, 2});
  const Tape far = pruner.prune(compile_ssa(blended), Box{{2.9, 1.9, -0.1}, {3.1, 2.1, 0.1}});
  for (const Instr& ins : far.code) EXPECT_NE(ins.op, Op::BlendUnion) << far.listing();
  // So is a bare blend (f_AB is defined as min(f_A, f_B) outside both radii).
  const Field bare = Field::make(Op::Blend, {ball, box}, {0.2, 0.2, 2});
  const Tape far_bare = pruner.prune(compile_ssa(bare), Box{{2.9, 1.9, -0.1}, {3.1, 2.1, 0.1}});
  for (const Instr& ins : far_bare.code) EXPECT_NE(ins.op, Op::Blend) << far_bare.listing();
  // Within a radius the blend stays.
  const Tape near_bare = pruner.prune(compile_ssa(bare), Box{{2.4, -0.1, -0.1}, {2.6, 0.1, 0.1}});
  EXPECT_TRUE(std::any_of(near_bare.code.begin(), near_bare.code.end(),
                          [](const Instr& ins) { return ins.op == Op::Blend; }));
  // A select whose condition has one sign over the box.
  const Tape chosen = pruner.prune(compile_ssa(select(x, y, z)), Box{{1, 0, 0}, {2, 1, 1}});
  EXPECT_EQ(chosen.result, Tape::kZ);
  EXPECT_TRUE(chosen.code.empty());
}

// A model of many CSG terms (the kind Fidget's .vm files hold) keeps only a few per region.
TEST(Prune, ModelsShrinkToAFewTermsPerRegion) {
  const Field model = read_vm_file(test::source_path("tests/data/models/ball-and-box.vm"));
  Field many = model;
  for (int i = 1; i < 16; ++i)  // 16 copies side by side along x
    many = min(many, remap(model, Field::x() - 2.0 * i, Field::y(), Field::z()));
  Lattice lattice;
  for (int i = 0; i < 256; ++i) lattice.axes[0].push_back(-1 + i * (32.0 / 255));
  for (int j = 0; j < 32; ++j) lattice.axes[1].push_back(-1 + j * (2.0 / 31));
  lattice.axes[2] = {0.1};
  std::vector<double> values(lattice.size());
  PruneStats stats;
  lattice_values(compile_ssa(many), lattice, values.data(), &stats, 16);
  PointEvaluator ev(compile(many));
  for (std::size_t j = 0; j < 32; ++j)
    for (std::size_t i = 0; i < 256; ++i) {
      const double v = ev.value({lattice.axes[0][i], lattice.axes[1][j], 0.1});
      ASSERT_TRUE(same_bits(values[j * 256 + i], v)) << i << ", " << j;
    }
  EXPECT_EQ(stats.points, lattice.size());
  // 16 copies: a region of 16 points meets at most two, so at most ~1/8 of the full tape
  // should be left on average (measured 2026-12-18: 12.0 of 257 instructions; without
  // pruning every point would run all 257).
  EXPECT_LT(stats.mean_instructions(), stats.full_instructions / 8.0)
      << stats.mean_instructions() << " of " << stats.full_instructions;
}

namespace {

// lattice_inside's answers, checked against lattice_values' exact values.
PruneStats check_inside(const Field& f, const Lattice& lattice, const std::string& what) {
  const Tape ssa = compile_ssa(f);
  std::vector<double> values(lattice.size());
  std::vector<std::uint8_t> inside(lattice.size(), 7);
  lattice_values(ssa, lattice, values.data());
  PruneStats stats;
  lattice_inside(ssa, lattice, inside.data(), &stats, 16);
  for (std::size_t i = 0; i < values.size(); ++i)
    EXPECT_EQ(int(inside[i]), values[i] < 0 ? 1 : 0) << what << " point " << i << ": " << values[i];
  EXPECT_EQ(stats.points + stats.filled_points, lattice.size()) << what;
  return stats;
}

}  // namespace

// The sign image: on every bundled scene's surface (a slice through the middle of its
// bounds), lattice_inside says "below 0" exactly where lattice_values' exact values are,
// deciding most of a plain shape's points by intervals alone.
TEST(Prune, LatticeInsideIsTheSignOfTheExactValues) {
  for (const std::string& path : test::bundled_scenes_with_a_surface()) {
    const Scene scene = load_scene(path);
    const Box& b = scene.bounds;
    Lattice lattice;
    for (int i = 0; i < 48; ++i) lattice.axes[0].push_back(b.lo.x + (i + 0.5) / 48 * b.size().x);
    for (int j = 0; j < 40; ++j) lattice.axes[1].push_back(b.hi.y - (j + 0.5) / 40 * b.size().y);
    lattice.axes[2] = {b.center().z};
    check_inside(*scene.surface, lattice, path);
  }
  // A ball's slice: only the pixels along its rim need a value. Measured 2026-12-21: 2 304
  // of the 256² points (3.5 %) evaluated; 10 % fails if regions stop being filled by their
  // bound (then all are evaluated).
  Lattice lattice;
  for (int i = 0; i < 256; ++i) {
    lattice.axes[0].push_back(-1 + (i + 0.5) / 128);
    lattice.axes[1].push_back(1 - (i + 0.5) / 128);
  }
  lattice.axes[2] = {0};
  const PruneStats stats =
      check_inside(length(Field::x(), Field::y(), Field::z()) - 0.8, lattice, "ball");
  EXPECT_LT(stats.points * 10, lattice.size()) << stats.points << " of " << lattice.size();
}

// The fractal distance from its seeds: the same values, from a shorter search.
TEST(Prune, DistanceSeedsShortenTheSearch) {
  const Scene scene = load_scene(test::source_path("scenes/menger-sponge.toml"));
  const Rifs& sponge = *scene.systems.at("sponge");
  test::Random rng(9);
  long from_root = 0, from_seeds = 0;
  for (int i = 0; i < 40; ++i) {
    // Boxes near the attractor, about a pixel's frustum segment at 256².
    const Vec3 on = sponge.chaos_game(1, 100 + i)[0];
    const Box box{on - Vec3{0.02, 0.02, 0.02}, on + Vec3{0.02, 0.02, 0.02}};
    const auto seeds = distance_seeds(sponge, box, 0.006, 40);
    ASSERT_TRUE(seeds);
    for (int k = 0; k < 20; ++k) {
      const Vec3 p = rng.in_box(box);
      const DistanceResult a = ifs_distance(sponge, p, 0.006, 40);
      const DistanceResult b = ifs_distance(sponge, p, 0.006, 40, seeds.get());
      ASSERT_TRUE(same_bits(a.value, b.value)) << a.value << " vs " << b.value;
      from_root += a.visited, from_seeds += b.visited;
    }
  }
  // Measured 2026-12-18: 0.65 of the cells (both searches warm-started, at most 16 seeds).
  // 0.8 fails if the seeds stop narrowing the search: seeds that were the root's cells
  // would visit as many.
  EXPECT_LT(from_seeds * 5, from_root * 4) << from_seeds << " vs " << from_root;
}

// The escape search with a box's cuts: the same results at points of the box, with maps
// cut at its first levels; the cuts are wrong for points elsewhere (the check can fail).
TEST(Prune, EscapeCutsKeepTheSearchAndCutMaps) {
  const Scene scene = load_scene(test::source_path("scenes/figure2-gasket.toml"));
  const Rifs& gasket = *scene.systems.at("gasket");
  test::Random rng(10);
  std::size_t root_maps = 0, boxes = 0;
  int wrong_elsewhere = 0;
  for (int i = 0; i < 40; ++i) {
    const Vec3 on = gasket.chaos_game(1, 200 + i)[0];
    const Box box{on - Vec3{0.02, 0.02, 0.02}, on + Vec3{0.02, 0.02, 0.02}};
    const auto cuts = escape_cuts(gasket, box, 8);
    ASSERT_TRUE(cuts);
    ASSERT_LE(cuts->nodes.size(), kMaxEscapeCutNodes);
    root_maps += cuts->nodes[0].maps.size(), ++boxes;
    for (int k = 0; k < 20; ++k) {
      const Vec3 p = rng.in_box(box);
      for (const bool continuous : {true, false}) {
        const EscapeResult a = escape_time(gasket, p, 8, continuous);
        const EscapeResult b = escape_time(gasket, p, 8, continuous, cuts.get());
        ASSERT_TRUE(same_bits(a.value, b.value)) << a.value << " vs " << b.value;
        ASSERT_EQ(a.path, b.path);
      }
      // The same cuts at a point of the attractor far from the box.
      const Vec3 far = gasket.chaos_game(1, 300 + k)[0];
      if (!box.contains(far))
        wrong_elsewhere += !same_bits(escape_time(gasket, far, 8, true).value,
                                      escape_time(gasket, far, 8, true, cuts.get()).value);
    }
  }
  // A box of edge 0.04 near the attractor meets one or two of the three half-size balls at
  // the root: measured 2026-12-18, 1.075 maps a box on average, against 3 uncut; the bar 2.5
  // fails if the cuts stop cutting.
  EXPECT_LT(double(root_maps) / double(boxes), 2.5);
  EXPECT_GT(wrong_elsewhere, 0);
}

}  // namespace
}  // namespace asperity
