// A program outside the tree that builds a field with the installed library.
#include <asperity/eval/evaluator.h>
#include <asperity/field/shapes.h>

#include <cstdio>

int main() {
  using namespace asperity;
  PointEvaluator ev(compile(sphere(1.0)));
  const double v = ev.value({2, 0, 0});
  std::printf("sphere(1) at (2,0,0) = %g\n", v);
  return v == 1.0 ? 0 : 1;
}
