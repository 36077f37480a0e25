#include "asperity/field/primitive.h"

#include <bit>
#include <cstdio>
#include <map>
#include <mutex>

namespace asperity {

namespace {

std::size_t mix(std::size_t h, std::size_t v) {
  return h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2));
}
std::size_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

}  // namespace

// ---- arguments ------------------------------------------------------------------------------

std::optional<std::shared_ptr<const Rifs>> PrimitiveArguments::any_system() const {
  for (const auto& [name, v] : values_)
    if (const auto* s = std::get_if<std::shared_ptr<const Rifs>>(&v)) return *s;
  return std::nullopt;
}

std::size_t PrimitiveArguments::hash() const {
  std::size_t h = values_.size();
  for (const auto& [name, v] : values_) {
    h = mix(h, std::hash<std::string>{}(name));
    h = mix(h, v.index());
    if (const auto* d = std::get_if<double>(&v))
      h = mix(h, bits(*d));
    else if (const auto* p = std::get_if<Vec3>(&v))
      h = mix(mix(mix(h, bits(p->x)), bits(p->y)), bits(p->z));
    else if (const auto* w = std::get_if<std::string>(&v))
      h = mix(h, std::hash<std::string>{}(*w));
    else
      h = mix(h, std::hash<const void*>{}(std::get<std::shared_ptr<const Rifs>>(v).get()));
  }
  return h;
}

bool PrimitiveArguments::operator==(const PrimitiveArguments& o) const {
  if (values_.size() != o.values_.size()) return false;
  for (std::size_t i = 0; i < values_.size(); ++i) {
    const auto& [na, a] = values_[i];
    const auto& [nb, b] = o.values_[i];
    if (na != nb || a.index() != b.index()) return false;
    // Numbers compare by bit pattern, as the node table's parameters do (−0 is not 0).
    if (const auto* d = std::get_if<double>(&a)) {
      if (bits(*d) != bits(std::get<double>(b))) return false;
    } else if (const auto* p = std::get_if<Vec3>(&a)) {
      const Vec3 q = std::get<Vec3>(b);
      if (bits(p->x) != bits(q.x) || bits(p->y) != bits(q.y) || bits(p->z) != bits(q.z))
        return false;
    } else if (const auto* w = std::get_if<std::string>(&a)) {
      if (*w != std::get<std::string>(b)) return false;
    } else if (std::get<std::shared_ptr<const Rifs>>(a) !=
               std::get<std::shared_ptr<const Rifs>>(b)) {
      return false;  // systems by identity
    }
  }
  return true;
}

// ---- the defaults -----------------------------------------------------------------------------

void Primitive::values(const float* x, const float* y, const float* z, float* out,
                       std::size_t n) const {
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<float>(value({x[i], y[i], z[i]}));
}

void Primitive::gradients(const Dual* x, const Dual* y, const Dual* z, Dual* out,
                          std::size_t n) const {
  for (std::size_t i = 0; i < n; ++i) out[i] = gradient(x[i], y[i], z[i]);
}

double Primitive::float_error(double magnitude) const { return 0x1p-24 * magnitude + 0x1p-149; }

SlopeInterval Primitive::slope(const Box& box, Interval dx, Interval dy, Interval dz) const {
  return {interval(box), lipschitz_times(lipschitz(box), dx, dy, dz)};
}

std::size_t Primitive::hash() const {
  return mix(std::hash<std::string_view>{}(name()), arguments().hash());
}

Interval lipschitz_times(double lambda, Interval d0, Interval d1, Interval d2) {
  const double m = std::sqrt(d0.magnitude() * d0.magnitude() + d1.magnitude() * d1.magnitude() +
                             d2.magnitude() * d2.magnitude());
  if (!std::isfinite(m) || !std::isfinite(lambda)) return Interval::everything();
  return {-lambda * m, lambda * m};
}

// ---- the scene functions ----------------------------------------------------------------------

namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, SceneFunction, std::less<>> functions;
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

bool register_scene_function(SceneFunction function) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  const std::string name = function.name;
  return r.functions.emplace(name, std::move(function)).second;
}

const SceneFunction* find_scene_function(std::string_view name) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  const auto it = r.functions.find(name);
  return it == r.functions.end() ? nullptr : &it->second;
}

std::vector<std::string> scene_function_names() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [name, f] : r.functions) names.push_back(name);
  return names;
}

}  // namespace asperity
