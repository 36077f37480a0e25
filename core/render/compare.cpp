#include "render/compare.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "math/vec.h"

namespace asperity {

NormalAgreement compare_normals(const Image& ref, const Image& other) {
  if (ref.width != other.width || ref.height != other.height)
    throw std::invalid_argument("the images differ in size");
  enum { NX = 4, STATUS = 9 };
  NormalAgreement a;
  long differ = 0;
  std::vector<double> angles;
  for (int j = 0; j < ref.height; ++j)
    for (int i = 0; i < ref.width; ++i) {
      const float* p = other.at(i, j);
      const float* q = ref.at(i, j);
      const bool other_hit = p[3] > 0.5f, ref_hit = q[STATUS] == 1;
      differ += other_hit != ref_hit;
      if (!(other_hit && ref_hit)) continue;
      const Vec3 n = normalize(Vec3{2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1});
      const Vec3 m{q[NX], q[NX + 1], q[NX + 2]};
      angles.push_back(std::acos(std::clamp(dot(n, m), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
  a.coverage_mismatch = double(differ) / (double(ref.width) * ref.height);
  a.both = long(angles.size());
  if (!angles.empty()) {
    double sum = 0;
    for (double v : angles) sum += v;
    a.mean_degrees = sum / angles.size();
    std::sort(angles.begin(), angles.end());
    a.median_degrees = angles[angles.size() / 2];
    a.max_degrees = angles.back();
  }
  return a;
}

}  // namespace asperity
