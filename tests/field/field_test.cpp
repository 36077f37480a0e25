// The field graph: deduplication and the builder's rewrites (which the POV-Ray exporter
// relies on to write text that rounds like the exact evaluator).
#include "asperity/field/field.h"

#include <gtest/gtest.h>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/field/shapes.h"
#include "support.h"

namespace asperity {
namespace {

const Field X = Field::x(), Y = Field::y(), Z = Field::z();

TEST(FieldGraph, EqualExpressionsAreOneNode) {
  EXPECT_EQ(sin(X * 2.0) + Y, sin(X * 2.0) + Y);
  EXPECT_FALSE(sin(X * 2.0) + Y == sin(X * 3.0) + Y);
  // A shared subexpression is stored once: 2 uses, 1 node.
  const Field s = sphere(1.0);
  EXPECT_EQ((s * s).node_count(), s.node_count() + 1);
}

TEST(FieldGraph, ZeroAndNegativeZeroStayDistinct) { EXPECT_FALSE(Field(0.0) == Field(-0.0)); }

TEST(FieldGraph, ConstantsFoldWithTheEvaluatorsArithmetic) {
  const Field f = Field(0.1) + Field(0.2);
  ASSERT_TRUE(f.is_const());
  EXPECT_EQ(f.value(), 0.1 + 0.2);
  EXPECT_EQ(sqrt(Field(2.0)).value(), std::sqrt(2.0));
}

TEST(FieldGraph, DivisionByAConstantBecomesMultiplicationByItsReciprocal) {
  const Field f = X / 3.0;
  ASSERT_EQ(f.op(), Op::Mul);
  EXPECT_EQ(f.child(1).value(), 1.0 / 3.0);
}

TEST(FieldGraph, RunsOfConstantsMergeAsPovRayFoldsThem) {
  const Field f = (X + 0.1) + 0.2;  // POV-Ray compiles q+0.1+0.2 as q+0.30000000000000004
  ASSERT_EQ(f.op(), Op::Add);
  EXPECT_EQ(f.child(0), X);
  EXPECT_EQ(f.child(1).value(), 0.1 + 0.2);
  EXPECT_EQ(((X * 2.0) * 3.0).child(1).value(), 6.0);
}

TEST(FieldGraph, ConstantsGoRightAndIdentitiesVanish) {
  EXPECT_EQ(Field(2.0) * X, X * 2.0);
  EXPECT_EQ(X + 0.0, X);
  EXPECT_EQ(X * 1.0, X);
  EXPECT_EQ(-(-X), X);
  EXPECT_EQ(min(X, X), X);
}

// √ of a sum of two or three squares, however written, is a length: the same values bit
// for bit, and a Lipschitz bound of 1 where √ of the sum has none (the bear head of
// Fidget's models writes its spheres so).
TEST(FieldGraph, SquareRootOfASumOfSquaresIsALength) {
  const Field x = Field::x(), y = Field::y() - 0.5, z = Field::z() * 2;
  const Field forms[] = {sqrt(square(x) + square(y) + square(z)), sqrt(x * x + (y * y + z * z)),
                         sqrt(square(z) + square(x))};
  EXPECT_EQ(forms[0].op(), Op::Length);
  EXPECT_EQ(forms[1].op(), Op::Length);
  EXPECT_EQ(forms[2].op(), Op::Length);
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  EXPECT_NEAR(lipschitz_bound(forms[0], box), 2, 1e-9);  // z is scaled by 2
  EXPECT_NEAR(lipschitz_bound(forms[2], box), 2, 1e-9);
  PointEvaluator e0(compile(forms[0])), e1(compile(forms[1])), e2(compile(forms[2]));
  test::Random rng(7);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 p = rng.in_box(box);
    const volatile double u = p.x, v = p.y - 0.5, w = p.z * 2;  // (no contraction into FMA)
    const volatile double uu = u * u, vv = v * v, ww = w * w;
    const volatile double uv = uu + vv, vw = vv + ww;
    ASSERT_EQ(e0.value(p), std::sqrt(uv + ww));
    ASSERT_EQ(e1.value(p), std::sqrt(uu + vw));
    ASSERT_EQ(e2.value(p), std::sqrt(ww + uu));
  }
  // Not a sum of squares: left a square root.
  EXPECT_EQ(sqrt(x * y + square(z)).op(), Op::Sqrt);
  EXPECT_EQ(sqrt(square(x) - square(y)).op(), Op::Sqrt);
  EXPECT_EQ(sqrt(square(x) + square(y) + z).op(), Op::Sqrt);
}

TEST(FieldGraph, RemapSubstitutesLeavesAndComposes) {
  EXPECT_EQ(remap(X, Y, Z, X), Y);
  EXPECT_EQ(remap(sin(X), X, Y, Z), sin(X));
  const Field inner = remap(sin(X), X + 1.0, Y, Z);
  const Field outer = remap(inner, X * 2.0, Y, Z);
  ASSERT_EQ(outer.op(), Op::Remap);
  EXPECT_EQ(outer.child(0), sin(X));  // one remap, not two
  EXPECT_EQ(outer.child(1), X * 2.0 + 1.0);
}

}  // namespace
}  // namespace asperity
