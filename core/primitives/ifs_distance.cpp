// The geometric-distance primitive of a linear fractal (core/fractal/rifs.h: ifs_distance):
// min over the ε-frontier of the ball hierarchy of ‖x − c‖ − r, 1-Lipschitz.
#include <algorithm>
#include <cmath>
#include <mutex>

#include "asperity/field/primitive.h"
#include "asperity/field/semantics.h"
#include "asperity/fractal/fields.h"
#include "asperity/fractal/frontier.h"
#include "asperity/fractal/rifs.h"

namespace asperity {

namespace {

class IfsDistance final : public Primitive {
 public:
  IfsDistance(std::shared_ptr<const Rifs> system, double epsilon, int max_depth)
      : system_(*system),
        epsilon_(epsilon),
        max_depth_(max_depth),
        arguments_{
            {"system", std::move(system)}, {"epsilon", epsilon}, {"max_depth", double(max_depth)}} {
  }

  std::string_view name() const override { return "ifs_distance"; }
  const PrimitiveArguments& arguments() const override { return arguments_; }

  double value(Vec3 p) const override { return search(p).value; }

  // A batch searches its points in groups (ifs_distances): the same values, fewer cells.
  void values(const float* x, const float* y, const float* z, float* out,
              std::size_t n) const override {
    if (const FrontierIndex* listed = frontier()) return listed->values(x, y, z, out, n);
    for (std::size_t first = 0; first < n; first += kChunk) {
      const std::size_t count = std::min(kChunk, n - first);
      double px[kChunk], py[kChunk], pz[kChunk], v[kChunk];
      for (std::size_t k = 0; k < count; ++k)
        px[k] = x[first + k], py[k] = y[first + k], pz[k] = z[first + k];
      ifs_distances(system_, px, py, pz, count, epsilon_, max_depth_, seeds_.get(), v);
      for (std::size_t k = 0; k < count; ++k) out[first + k] = static_cast<float>(v[k]);
    }
  }

  // The search runs on values; the distance to the winning ball is then taken on duals.
  Dual gradient(const Dual& x, const Dual& y, const Dual& z) const override {
    const DistanceResult d = search({x.v, y.v, z.v});
    return semantics::length(x - d.ball.center.x, y - d.ball.center.y, z - d.ball.center.z) -
           d.ball.radius;
  }

  // 1-Lipschitz: the value at the centre ± the half-diagonal.
  Interval interval(const Box& box) const override {
    const Interval x{box.lo.x, box.hi.x}, y{box.lo.y, box.hi.y}, z{box.lo.z, box.hi.z};
    const double h =
        0.5 * std::sqrt(x.width() * x.width() + y.width() * y.width() + z.width() * z.width());
    if (!std::isfinite(h)) return Interval::everything();
    const double c = search({x.mid(), y.mid(), z.mid()}).value;
    return widen({c - h, c + h});
  }

  // A minimum of distances to balls.
  double lipschitz(const Box&) const override { return 1; }

  // The same search started from the cells that can still win in the box.
  std::shared_ptr<const Primitive> restricted(const Box& box) const override {
    auto seeds = distance_seeds(system_, box, epsilon_, max_depth_, seeds_.get());
    if (!seeds) return nullptr;
    auto narrow = std::make_shared<IfsDistance>(*this);
    narrow->seeds_ = std::move(seeds);
    // The box it answers for is part of its identity: two copies narrowed to different
    // boxes must not be taken for one another (fields are hash-consed by their arguments).
    narrow->arguments_.add("within_lo", box.lo);
    narrow->arguments_.add("within_hi", box.hi);
    return narrow;
  }

  const DistanceSeeds* seeds() const { return seeds_.get(); }

 private:
  static constexpr std::size_t kChunk = 64;

  // The listed frontier where it is small enough (fractal/frontier.h), else the search from
  // the box's seeds: the same value and ball either way.
  DistanceResult search(Vec3 p) const {
    if (const FrontierIndex* listed = frontier()) return listed->distance(p);
    return ifs_distance(system_, p, epsilon_, max_depth_, seeds_.get());
  }

  // Listed on first use, once for the primitive and the copies narrowed from it, where the
  // maps' images overlap (that is where listing pays).
  const FrontierIndex* frontier() const {
    std::call_once(listed_->once, [&] {
      // Listing opens every frontier cell once: at most eight evaluations' worth of the
      // cost limit (2²¹ balls by default; a fuzzer's lowered limit keeps its inputs cheap).
      const auto limit = std::size_t(fractal_cost_limits().distance_cells) * 8;
      if (images_overlap(system_))
        listed_->index = FrontierIndex::build(system_, epsilon_, max_depth_,
                                              std::min(kMaxListedFrontier, limit));
    });
    return listed_->index.get();
  }
  struct Listed {
    std::once_flag once;
    std::shared_ptr<const FrontierIndex> index;
  };

  const Rifs& system_;  // kept alive by arguments_
  double epsilon_;
  int max_depth_;
  PrimitiveArguments arguments_;
  std::shared_ptr<const DistanceSeeds> seeds_;  // null: from the root (valid everywhere)
  std::shared_ptr<Listed> listed_ = std::make_shared<Listed>();
};

[[maybe_unused]] const bool registered = register_scene_function(
    {"ifs_distance",
     {{"system", ArgumentKind::System},
      {"epsilon", ArgumentKind::Number, 0.01},
      {"max_depth", ArgumentKind::Integer, 40.0}},
     [](const PrimitiveArguments& a) {
       const int max_depth = a.integer("max_depth");
       if (max_depth < 1 || max_depth > kMaxFractalDepth)
         throw ArgumentError(2, "max_depth must be from 1 to " + std::to_string(kMaxFractalDepth));
       const double epsilon = a.number("epsilon");
       if (!(epsilon > 0))
         throw ArgumentError(1, "epsilon must be > 0, got " + format_number(epsilon));
       // Refuse a cost that would hang a render: probe on the attractor itself (the maps'
       // fixed points), where the search is deepest.
       const Rifs& s = *a.system("system");
       for (std::size_t j = 0; j < s.size() && j < 8; ++j) {
         Vec3 p = s.bound().center;
         for (int k = 0; k < 200; ++k) p = s.map(j).apply(p);
         try {
           ifs_distance(s, p, epsilon, max_depth);
         } catch (const FractalCostError&) {
           throw ArgumentError(1, "epsilon " + std::to_string(epsilon) + " needs more than " +
                                      std::to_string(fractal_cost_limits().distance_cells) +
                                      " cells for one evaluation of this system's distance; raise "
                                      "it (or --fractal-cells)");
         }
       }
       return distance_field(a.system("system"), epsilon, max_depth);
     }});

}  // namespace

const DistanceSeeds* distance_seeds_of(const Primitive& p) {
  const auto* d = dynamic_cast<const IfsDistance*>(&p);
  return d ? d->seeds() : nullptr;
}

Field distance_field(std::shared_ptr<const Rifs> system, double epsilon, int max_depth) {
  return primitive_field(std::make_shared<IfsDistance>(std::move(system), epsilon, max_depth));
}

}  // namespace asperity
