#include "asperity/povray/pov_writer.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include "asperity/eval/evaluator.h"
#include "asperity/eval/lipschitz.h"
#include "asperity/eval/prune.h"
#include "asperity/eval/tape.h"
#include "asperity/field/blend.h"
#include "asperity/povray/df3.h"
#include "asperity/povray/pov_primitives.h"
#include "asperity/povray/sdl.h"

namespace asperity {

namespace {

// The helpers every export may use: operands evaluated once, ties and NaN as in semantics.h.
const char* kLibrary =
    R"SDL(// ---- asperity's function library: the twins of core/field/semantics.h ----
#declare asp_sq = function(p0) { (p0*p0) }
#declare asp_min = function(p0, p1) { select((p0 - p1), p0, p1) }
#declare asp_max = function(p0, p1) { select((p1 - p0), p0, p1) }
#declare asp_len2 = function(p0, p1) { sqrt(((p0*p0) + (p1*p1))) }
#declare asp_len3 = function(p0, p1, p2) { sqrt((((p0*p0) + (p1*p1)) + (p2*p2))) }
#declare asp_pick = function(p_m, p_r) { select(p_m, p_r, p_m) }
)SDL";

// g^p as blend_power computes it (field/blend.h).
std::string power_text(const std::string& g, double p) {
  if (p == std::floor(p) && p >= 1 && p <= 16) {
    std::string r = g;
    for (int i = 1; i < int(p); ++i) r = "(" + r + "*" + g + ")";
    return r;
  }
  return "pow(" + g + ", " + pov_number(p) + ")";
}

std::string root_text(const std::string& s, double p) {
  const double inv = 1.0 / p;
  if (inv == std::floor(inv) && inv >= 2 && inv <= 8) return power_text(s, inv);
  return "pow(" + s + ", " + pov_number(inv) + ")";
}

}  // namespace

void PovFunctionWriter::count_parents(const Field& f) {
  if (parents_[f.id()]++ > 0) return;  // children counted on the first visit only
  for (const Field& c : f.children()) count_parents(c);
}

void PovFunctionWriter::name(const Field& f, const std::string& identifier) {
  names_.emplace(f.id(), identifier);
}
void PovFunctionWriter::count(const Field& root) { count_parents(root); }

std::string PovFunctionWriter::declare(const Field& f) {
  if (auto it = declared_.find(f.id()); it != declared_.end()) return it->second;
  const auto named = names_.find(f.id());
  const std::string name =
      named != names_.end() ? named->second : "asp_f" + std::to_string(next_id_++);
  declared_[f.id()] = name;
  const Node* saved = defining_;
  defining_ = f.id();
  const std::string body = expr(f);
  defining_ = saved;
  declarations_.push_back("#declare " + name + " = function(x, y, z) { " + body + " }\n");
  return name;
}

std::string PovFunctionWriter::blend_helper(const Field& f) {
  if (auto it = blend_helpers_.find(f.id()); it != blend_helpers_.end()) return it->second;
  uses_library_ = true;
  const BlendParams b{f.params()[0], f.params()[1], f.params()[2]};
  const std::string id = "asp_blend" + std::to_string(next_id_++);
  std::ostringstream os;
  os << "#declare " << id << "_g = function(p_a, p_b, p_ga, p_gb) { select((-(p_ga + p_gb)), "
     << "((((" << pov_number(b.ra) << "*p_ga) + (" << pov_number(b.rb)
     << "*p_gb)) / (p_ga + p_gb))*(1 - "
     << root_text("(" + power_text("p_ga", b.p) + " + " + power_text("p_gb", b.p) + ")", b.p)
     << ")), asp_min(p_a, p_b)) }\n";
  os << "#declare " << id << " = function(p_a, p_b) { " << id << "_g(p_a, p_b, asp_max((1 - (p_a*"
     << pov_number(1.0 / b.ra) << ")), 0), asp_max((1 - (p_b*" << pov_number(1.0 / b.rb)
     << ")), 0)) }\n";
  if (f.op() == Op::BlendUnion)
    os << "#declare " << id << "_u = function(p_a, p_b) { asp_min(asp_min(p_a, p_b), " << id
       << "(p_a, p_b)) }\n";
  declarations_.push_back(os.str());
  const std::string name = f.op() == Op::BlendUnion ? id + "_u" : id;
  blend_helpers_[f.id()] = name;
  return name;
}

// The fillet unions exactly as field/fillet.h computes them: a < r and b < r is
// max(a, b) − r < 0, and a < b is a − b < 0 (for the finite values a function returns).
std::string PovFunctionWriter::fillet_helper(const Field& f) {
  if (auto it = blend_helpers_.find(f.id()); it != blend_helpers_.end()) return it->second;
  uses_library_ = true;
  const double r = f.params()[0];
  const std::string radius = pov_number(r);
  std::ostringstream os;
  std::string id;
  if (f.op() == Op::RoundUnion) {
    id = "asp_round" + std::to_string(next_id_++);
    os << "#declare " << id << " = function(p_a, p_b) { select((asp_max(p_a, p_b) - " << radius
       << "), (" << radius << " - asp_len2((" << radius << " - p_a), (" << radius
       << " - p_b))), asp_min(p_a, p_b)) }\n";
  } else {
    id = "asp_smooth" + std::to_string(next_id_++);
    const std::string h = "(asp_max((" + radius + " - p_d), 0)*" + pov_number(1.0 / r) + ")";
    os << "#declare " << id << "_f = function(p_m, p_d) { (p_m - ((" << h << "*" << h << ")*"
       << pov_number(0.25 * r) << ")) }\n";
    os << "#declare " << id << " = function(p_a, p_b) { select((p_a - p_b), " << id
       << "_f(p_a, (p_b - p_a)), " << id << "_f(p_b, (p_a - p_b))) }\n";
  }
  declarations_.push_back(os.str());
  blend_helpers_[f.id()] = id;
  return id;
}

std::string PovFunctionWriter::expr(const Field& f) {
  // Shared subgraphs (and named fields) are functions of their own.
  const bool trivial = f.op() == Op::X || f.op() == Op::Y || f.op() == Op::Z || f.op() == Op::Const;
  if (!trivial && f.id() != defining_ &&
      (declared_.count(f.id()) || names_.count(f.id()) || parents_[f.id()] > 1))
    return declare(f) + "(x, y, z)";
  const auto c = [&](std::size_t i) { return expr(f.child(i)); };
  const auto call = [&](const char* fn, std::initializer_list<std::size_t> kids) {
    std::string s = std::string(fn) + "(";
    bool first = true;
    for (std::size_t k : kids) s += (first ? "" : ", ") + c(k), first = false;
    return s + ")";
  };
  switch (f.op()) {
    case Op::X: return "x";
    case Op::Y: return "y";
    case Op::Z: return "z";
    case Op::Const: return pov_number(f.value());
    case Op::Neg: return "(-" + c(0) + ")";
    case Op::Abs: return call("abs", {0});
    case Op::Sqrt: return call("sqrt", {0});
    case Op::Sin: return call("sin", {0});
    case Op::Cos: return call("cos", {0});
    case Op::Exp: return call("exp", {0});
    case Op::Log: return call("ln", {0});  // POV-Ray's log is base 10
    case Op::Floor: return call("floor", {0});
    case Op::Square: uses_library_ = true; return call("asp_sq", {0});
    case Op::Add: return "(" + c(0) + " + " + c(1) + ")";
    case Op::Sub: return "(" + c(0) + " - " + c(1) + ")";
    case Op::Mul: return "(" + c(0) + "*" + c(1) + ")";
    case Op::Div: return "(" + c(0) + " / " + c(1) + ")";
    case Op::Min: uses_library_ = true; return call("asp_min", {0, 1});
    case Op::Max: uses_library_ = true; return call("asp_max", {0, 1});
    case Op::Atan2: return call("atan2", {0, 1});
    case Op::Select: return call("select", {0, 1, 2});
    case Op::Length:
      uses_library_ = true;
      return f.children().size() == 2 ? call("asp_len2", {0, 1}) : call("asp_len3", {0, 1, 2});
    case Op::Remap: return declare(f.child(0)) + "(" + c(1) + ", " + c(2) + ", " + c(3) + ")";
    case Op::Blend:
    case Op::BlendUnion: {
      const std::string helper = blend_helper(f);
      return helper + "(" + c(0) + ", " + c(1) + ")";
    }
    case Op::RoundUnion:
    case Op::SmoothUnion: {
      const std::string helper = fillet_helper(f);
      return helper + "(" + c(0) + ", " + c(1) + ")";
    }
    case Op::LipschitzHint: return c(0);
    case Op::Primitive: return primitive_call(*f.primitive());
    default:
      throw std::invalid_argument(
          std::string("the ") + std::string(op_name(f.op())) +
          " node has no POV-Ray function yet; export it sampled (--sampled)");
  }
}

std::string PovFunctionWriter::primitive_call(const Primitive& p) {
  if (auto it = primitive_calls_.find(&p); it != primitive_calls_.end()) return it->second;
  const PovPrimitiveWriter writer = pov_primitive_writer(p.name());
  if (!writer)
    throw std::invalid_argument(
        "the " + std::string(p.name()) +
        " primitive has no POV-Ray function yet; export it sampled (--sampled)");
  const std::string call = writer(p, *this);
  primitive_calls_.emplace(&p, call);
  return call;
}

void PovFunctionWriter::require(const std::string& key, const std::string& sdl) {
  uses_library_ = true;
  if (!required(key)) requirements_.emplace_back(key, sdl);
}

bool PovFunctionWriter::required(const std::string& key) const {
  for (const auto& [k, text] : requirements_)
    if (k == key) return true;
  return false;
}

std::string PovFunctionWriter::fresh_name(const std::string& prefix) {
  return prefix + std::to_string(next_id_++);
}

std::string PovFunctionWriter::shared_name(const std::string& key, const std::string& prefix) {
  auto [it, fresh] = shared_names_.try_emplace(key);
  if (fresh) it->second = fresh_name(prefix);
  return it->second;
}

void PovFunctionWriter::add_declaration(std::string sdl) {
  declarations_.push_back(std::move(sdl));
}

std::string PovFunctionWriter::text() const {
  std::string s = uses_library_ ? kLibrary : "";
  for (const auto& [key, sdl] : requirements_) s += sdl;
  if (!declarations_.empty()) s += "// ---- the scene's fields ----\n";
  for (const std::string& d : declarations_) s += d;
  return s;
}

// ---- the scene ----------------------------------------------------------------------------

namespace {

std::string vec(Vec3 v) {
  std::string s = "<";  // appended: GCC 12 warns falsely (-Wrestrict) on "<" + std::string
  s += pov_number(v.x) + ", " + pov_number(v.y) + ", " + pov_number(v.z);
  return s + ">";
}

// A comment line: no newlines or control characters can leave it.
std::string comment(const std::string& text) {
  std::string s = "// ";
  for (char c : text) s += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? ' ' : c;
  return s + "\n";
}

}  // namespace

// asperity's camera (docs/renderers.md).
std::string camera_text(const Camera& c, int width, int height, bool mirrored) {
  std::ostringstream os;
  const double aspect = double(width) / height;
  os << "// asperity's primary rays: a right-handed scene needs the negated right vector\n";
  const char* right = mirrored ? " right x*" : " right -x*";
  if (c.orthographic) {
    os << "camera { orthographic location " << vec(c.eye) << right << pov_number(c.ortho_width)
       << " up y*" << pov_number(c.ortho_width / aspect) << " sky " << vec(c.up) << " look_at "
       << vec(c.look_at) << " }\n";
  } else {
    os << "camera { perspective location " << vec(c.eye) << right << pov_number(aspect)
       << " up y sky " << vec(c.up) << " angle " << pov_number(c.fov_degrees) << " look_at "
       << vec(c.look_at) << " }\n";
  }
  return os.str();
}

// The scene's light: a parallel light from far along its direction, or a point light.
std::string light_text(const Scene& scene, const std::string& extra) {
  const Light& l = scene.light;
  std::ostringstream os;
  if (l.directional)
    os << "light_source { " << vec(scene.camera.look_at - normalize(l.direction) * 100)
       << " color rgb " << pov_number(l.intensity) << " parallel point_at "
       << vec(scene.camera.look_at) << extra << " }\n";
  else
    os << "light_source { " << vec(l.position) << " color rgb " << pov_number(l.intensity) << extra
       << " }\n";
  return os.str();
}

double pov_depth_scale(const Scene& scene) {
  // Farther than any point of the bounds from the eye, so that t / scale < 1.
  double far = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner{k & 1 ? scene.bounds.hi.x : scene.bounds.lo.x,
                      k & 2 ? scene.bounds.hi.y : scene.bounds.lo.y,
                      k & 4 ? scene.bounds.hi.z : scene.bounds.lo.z};
    far = std::max(far, length(corner - scene.camera.eye));
  }
  return std::ceil(far * 1.01 + 1e-9);
}

double decode_pov_depth(float r, float g, double scale) {
  // R holds floor(q)/65535 and G frac(q), q = t/scale · 65536, each as 16 bits.
  const double hi = std::round(double(r) * 65535), lo = std::round(double(g) * 65535) / 65535;
  return (hi + lo) / 65536 * scale;
}

Vec3 decode_pov_normal(float r, float g, float b) {
  const auto dec = [](float v) { return std::sin((2 * double(v) - 1) * std::numbers::pi / 2); };
  return {dec(r), dec(g), dec(b)};
}

namespace {

void check_sampled(const PovExportOptions& o, const DensityGrid* grid) {
  if (!grid) throw std::invalid_argument("a sampled export needs a grid to write");
  for (char ch : o.df3_file)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
      throw std::invalid_argument(
          "the df3 file name may hold only letters, digits, '_', '-' and '.'");
}

}  // namespace

namespace {

// The surface's texture for the mode, as a texture body (`texture { ... }`).
std::string surface_texture(const Scene& scene, Mode mode) {
  std::ostringstream os;
  switch (mode) {
    case Mode::Shaded:
      os << "texture { pigment { rgb " << vec(scene.material.color) << " } finish { ambient "
         << pov_number(scene.light.ambient) << " diffuse 1 } }\n";
      break;
    case Mode::Normal:
      // slope { axis } is (asin(n·axis)/(π/2) + 1)/2; the average divides by 3.
      os << "texture { pigment { average pigment_map {\n"
            "    [1 slope { x } color_map { [0 rgb 0] [1 rgb <3, 0, 0>] }]\n"
            "    [1 slope { y } color_map { [0 rgb 0] [1 rgb <0, 3, 0>] }]\n"
            "    [1 slope { z } color_map { [0 rgb 0] [1 rgb <0, 0, 3>] }] } }\n"
            "    finish { ambient 0 emission 1 diffuse 0 } }\n";
      break;
    case Mode::Depth: {
      // Ray distance t from the eye, as q = t/scale·65536 split into floor(q)/65535 (red)
      // and frac(q) (green); the average divides by 2.
      const Camera& c = scene.camera;
      const double scale = pov_depth_scale(scene);
      const std::string dist = "sqrt(((((x - " + pov_number(c.eye.x) + ")*(x - " +
                               pov_number(c.eye.x) + ")) + ((y - " + pov_number(c.eye.y) +
                               ")*(y - " + pov_number(c.eye.y) + "))) + ((z - " +
                               pov_number(c.eye.z) + ")*(z - " + pov_number(c.eye.z) + "))))";
      const std::string q = "((" + dist + "*" + pov_number(65536.0 / scale) + "))";
      os << "// depth scale " << pov_number(scale) << "\n";
      os << "texture { pigment { average pigment_map {\n"
         << "    [1 function { (floor(" << q
         << ") / 65535) } color_map { [0 rgb 0] [1 rgb <2, 0, 0>] }]\n"
         << "    [1 function { (" << q << " - floor(" << q
         << ")) } color_map { [0 rgb 0] [1 rgb <0, 2, 0>] }] } }\n"
         << "    finish { ambient 0 emission 1 diffuse 0 } }\n";
      break;
    }
    default: throw std::invalid_argument(std::string("no surface texture for ") + mode_name(mode));
  }
  return os.str();
}

}  // namespace

std::string export_pov_scene(const Scene& scene, const std::string& surface_name,
                             const PovExportOptions& o, DensityGrid* grid) {
  if (o.mode == Mode::Volume) return export_pov_volume(scene, o, grid);
  if (o.mode == Mode::Evals || o.mode == Mode::Status)
    throw std::invalid_argument(std::string("POV-Ray has no ") + mode_name(o.mode) +
                                " mode (shaded, normal, depth or volume)");
  if (o.regions < 0) throw std::invalid_argument("regions must be 0 (automatic) or more");
  const Field& surface = scene.fields.at(surface_name);
  const double lambda = lipschitz_bound(surface, scene.bounds);
  const double accuracy = o.accuracy > 0 ? o.accuracy : scene.render.accuracy;

  // What is written: one isosurface per box, each a function and its gradient bound.
  struct Piece {
    Box box;
    std::string function;
    double max_gradient;
    std::string note;  // a comment on the bound
  };
  std::vector<Piece> pieces;
  std::string function_text;
  std::string header;  // comments on how the function was written
  const bool split =
      o.sampled_resolution == 0 && (o.regions > 1 || (o.regions == 0 && !std::isfinite(lambda)));
  if (o.sampled_resolution > 0) {
    check_sampled(o, grid);
    if (o.samples) {
      *grid = density_layout(surface, scene.bounds, o.sampled_resolution);
      if (o.samples->nx != grid->nx || o.samples->ny != grid->ny || o.samples->nz != grid->nz)
        throw std::invalid_argument(
            "the given samples (" + std::to_string(o.samples->nx) + "x" +
            std::to_string(o.samples->ny) + "x" + std::to_string(o.samples->nz) +
            ") are not this field's grid at " + std::to_string(o.sampled_resolution) + " samples");
      grid->values = o.samples->values;
    } else {
      *grid = sample_density(surface, scene.bounds, o.sampled_resolution);
    }
    function_text = df3_isosurface_function(*grid, o.df3_file);
    // Neighbouring samples differ by at most λ·h/(2·band) = 1/6 (1 where λ is unknown), so
    // the trilinear interpolant's slope is at most √3 times that per sample spacing.
    const double slope =
        1.05 * std::sqrt(3.0) * (std::isfinite(lambda) ? 1.0 / 6 : 1.0) / grid->spacing;
    char note[160];
    std::snprintf(note, sizeof note,
                  "  // the interpolated density's slope bound (the field's Lipschitz bound is "
                  "%.6g)\n",
                  lambda);
    pieces.push_back(
        {scene.bounds, "F_sampled", o.max_gradient > 0 ? o.max_gradient : slope, note});
    header = "// sampled: " + std::to_string(grid->nx) + "x" + std::to_string(grid->ny) + "x" +
             std::to_string(grid->nz) + " samples " + pov_number(grid->spacing) + " apart in " +
             o.df3_file + ", density 0.5 at the surface\n";
  } else if (split) {
    // Region pruning (eval/prune.h): each box gets the function the surface's tape reduces
    // to there and the bound proved for it there, so POV-Ray's root finder steps by the
    // local bound and evaluates only what can matter. Boxes where the field is proved
    // positive hold nothing to draw and are left out. Where a box's function is negative on
    // a face inside the bounds, POV-Ray puts the container's wall there, but a ray reaches
    // that wall only after crossing the surface in a neighbouring box, so it is never seen.
    RegionSplitOptions split_options;
    if (o.regions > 1) split_options.max_regions = std::size_t(o.regions);
    const Tape ssa = compile_ssa(surface);
    const std::vector<PrunedRegion> regions = surface_regions(ssa, scene.bounds, split_options);
    PovFunctionWriter functions;
    std::vector<Field> fields;
    std::size_t unbounded = 0;
    for (const PrunedRegion& r : regions) {
      if (!std::isfinite(r.lipschitz) && !(o.max_gradient > 0))
        throw std::invalid_argument(
            "field '" + surface_name + "' has no finite Lipschitz bound in the region " +
            vec(r.box.lo) + " .. " + vec(r.box.hi) + " (and " +
            std::to_string(
                std::count_if(regions.begin(), regions.end(),
                              [](const PrunedRegion& q) { return !std::isfinite(q.lipschitz); }) -
                1) +
            " more of " + std::to_string(regions.size()) +
            " regions) however finely the bounds are split: the field may be unbounded "
            "there (a pole); give a max_gradient for the regions without a bound");
      unbounded += !std::isfinite(r.lipschitz);
      fields.push_back(tape_field(r.ssa));
      functions.count(fields.back());
    }
    for (std::size_t i = 0; i < regions.size(); ++i) {
      functions.name(fields[i], "F_region" + std::to_string(i));
      const PrunedRegion& r = regions[i];
      const bool proved = std::isfinite(r.lipschitz);
      char note[200];
      std::snprintf(note, sizeof note, "  // region %zu: %zu of %zu tape instructions; %s %.6g\n",
                    i, r.ssa.code.size(), ssa.code.size(),
                    proved ? "bound proved here" : "no bound proved here: the given max_gradient",
                    proved ? r.lipschitz : o.max_gradient);
      pieces.push_back(
          {r.box, functions.declare(fields[i]), proved ? r.lipschitz : o.max_gradient, note});
    }
    if (unbounded)
      header = "// " + std::to_string(unbounded) +
               " regions have no proved bound and use the given max_gradient " +
               pov_number(o.max_gradient) +
               ": POV-Ray may miss surface where the field is "
               "steeper\n";
    function_text = functions.text();
    header += "// region pruning: the bounds split into " + std::to_string(regions.size()) +
              " boxes that may hold the surface, each with its own function and bound (the\n"
              "// global bound is " +
              (std::isfinite(lambda) ? pov_number(lambda) : "unknown") + ")\n";
  } else {
    // Named fields become named functions where the surface needs them (fields it does not
    // reach are not written); the surface's own name last.
    PovFunctionWriter functions;
    for (const std::string& name : scene.field_order)
      if (name != surface_name) functions.name(scene.fields.at(name), pov_identifier(name));
    functions.name(surface, pov_identifier(surface_name));
    functions.count(surface);
    const std::string id = functions.declare(surface);
    function_text = functions.text();
    const double max_gradient = o.max_gradient > 0 ? o.max_gradient : lambda;
    if (!std::isfinite(max_gradient))
      throw std::invalid_argument("field '" + surface_name +
                                  "' has no finite Lipschitz bound: give a max_gradient, or "
                                  "split the bounds into regions with local bounds");
    // How tight the bound is: the largest gradient found at random points of the bounds.
    double sampled = 0;
    PointEvaluator ev(compile(surface));
    std::uint64_t state = 12345;
    const auto uniform = [&] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return double(state >> 11) / double(1ULL << 53);
    };
    for (int i = 0; i < 20000; ++i) {
      const Vec3 p{scene.bounds.lo.x + uniform() * scene.bounds.size().x,
                   scene.bounds.lo.y + uniform() * scene.bounds.size().y,
                   scene.bounds.lo.z + uniform() * scene.bounds.size().z};
      const double g = length(ev.gradient(p).d);
      if (std::isfinite(g)) sampled = std::max(sampled, g);
    }
    char note[200];
    std::snprintf(note, sizeof note,
                  "  // asperity's Lipschitz bound %.6g; largest gradient at 20000 random points "
                  "%.6g (bound/sampled %.3g)\n",
                  lambda, sampled, sampled > 0 ? lambda / sampled : 0.0);
    pieces.push_back({scene.bounds, id, max_gradient, note});
  }

  std::ostringstream os;
  os << comment("Generated by asperity from " + scene.path + ", field '" + surface_name + "'.");
  if (!scene.title.empty()) os << comment(scene.title);
  os << comment("Render: povray +I<this file> +O<out>.png +W" + std::to_string(o.width) + " +H" +
                std::to_string(o.height) + " -D -A +FN16 File_Gamma=1.0 +UA");
  os << "#version 3.7;\nglobal_settings { assumed_gamma 1.0 ambient_light 1 }\n\n";
  os << header << function_text << "\n";

  const Camera& c = scene.camera;
  os << camera_text(c, o.width, o.height, o.test_mirror_camera);
  const Light& l = scene.light;
  if (o.mode == Mode::Shaded) os << light_text(scene, l.shadows ? "" : " shadowless");
  os << "\n#declare asp_texture = " << surface_texture(scene, o.mode);
  for (const Piece& piece : pieces) {
    os << "\nisosurface {\n  function { " << piece.function << "(x, y, z) }\n";
    os << "  contained_by { box { " << vec(piece.box.lo) << ", " << vec(piece.box.hi) << " } }\n";
    os << "  threshold 0\n" << piece.note;
    os << "  max_gradient " << pov_number(piece.max_gradient) << "\n  accuracy "
       << pov_number(accuracy) << "\n";
    os << "  texture { asp_texture }\n}\n";
  }
  return os.str();
}

std::string export_pov_volume(const Scene& scene, const PovExportOptions& o, DensityGrid* grid) {
  if (!(o.media_samples >= 1)) throw std::invalid_argument("media samples must be at least 1");
  if (o.samples) throw std::invalid_argument("a volume samples its own density");
  const Medium m = scene_medium(scene);
  // The container is the box the density is proved to lie in, not the bounds: method 3 spreads
  // its samples over the container's span, and its error grows with their spacing.
  const Vec3 size = scene.bounds.size();
  const Box container = medium_support(m, scene.bounds, std::max({size.x, size.y, size.z}) / 512)
                            .value_or(scene.bounds);
  // The clamped density as a function (the scene's named fields it reaches become functions),
  // or sampled into a df3 file that a function reads back.
  const Field density = m.clamped_density();
  std::string function_text, density_id;
  if (o.sampled_resolution > 0) {
    check_sampled(o, grid);
    *grid = sample_medium_density(m, scene.bounds, o.sampled_resolution);
    function_text = df3_density_function(*grid, o.df3_file);
    density_id = "F_sampled_density";
  } else {
    PovFunctionWriter functions;
    for (const std::string& name : scene.field_order)
      functions.name(scene.fields.at(name), pov_identifier(name));
    functions.count(density);
    density_id = functions.declare(density);
    function_text = functions.text();
  }
  const Vec3 scattering = m.scattering(), absorption = m.absorption();
  // The ambient term σ_s·ambient, unshadowed, is emission (as on surfaces); POV-Ray's media
  // scale emission, absorption and scattering by the density.
  const Vec3 emission = m.emitted() + scattering * scene.light.ambient;

  std::ostringstream os;
  os << comment("Generated by asperity from " + scene.path + ": the scene's medium.");
  if (!scene.title.empty()) os << comment(scene.title);
  os << comment("Render: povray +I<this file> +O<out>.png +W" + std::to_string(o.width) + " +H" +
                std::to_string(o.height) + " -D -A +FN16 File_Gamma=1.0 +UA");
  os << "#version 3.7;\nglobal_settings { assumed_gamma 1.0 ambient_light 0 }\n\n";
  os << function_text << "\n";
  os << camera_text(scene.camera, o.width, o.height, o.test_mirror_camera);
  // media_attenuation: the light reaches each sample through the medium (shadow rays).
  os << light_text(scene, " media_attenuation on media_interaction on");
  os << "\n// The medium (docs/volumes.md): σ_s = scale·ρ·c, σ_a = scale·ρ·(1 − c)(1 − √a),\n"
        "// emission ρ·(emission·e + σ_s/ρ·ambient); POV-Ray's isotropic scattering matches\n"
        "// asperity's (measured on a constant slab: docs/volumes.md). The box is where the\n"
        "// density's intervals allow it to be nonzero; method 3 samples each ray's span in it "
     << o.media_samples << "\n// times (adaptively, no jitter: the same image every run).\n";
  os << "box { " << vec(container.lo) << ", " << vec(container.hi) << "\n";
  os << "  pigment { rgbt 1 } hollow\n";
  os << "  interior { media {\n";
  os << "    method 3 intervals 1 samples " << o.media_samples << " jitter 0\n";
  os << "    scattering { 1, rgb " << vec(scattering) << " extinction 1 }\n";
  os << "    absorption rgb " << vec(absorption) << "\n";
  os << "    emission rgb " << vec(emission) << "\n";
  os << "    density { function { " << density_id << "(x, y, z) } }\n";
  os << "  } }\n}\n";
  return os.str();
}

}  // namespace asperity
