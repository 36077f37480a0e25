// The exact evaluator at points read from stdin, for the Python module's tests: it prints
// f(x, y, z) for each line "x y z" (C99 hex floats, %a) as a hex float, straight from
// PointEvaluator, with nothing of the module in between.
//   eval_points SCENE FIELD < points > values
#include <cstdio>

#include "asperity/eval/evaluator.h"
#include "asperity/scene/scene.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: eval_points SCENE FIELD < points\n");
    return 2;
  }
  const asperity::Scene scene = asperity::load_scene(argv[1]);
  asperity::PointEvaluator ev(asperity::compile(scene.fields.at(argv[2])));
  double x, y, z;
  while (std::scanf("%la %la %la", &x, &y, &z) == 3) std::printf("%a\n", ev.value({x, y, z}));
  return 0;
}
