#include "povray/pov_writer.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include "eval/evaluator.h"
#include "eval/lipschitz.h"
#include "field/blend.h"
#include "fractal/rifs.h"
#include "povray/df3.h"

namespace asperity {

PovMode parse_pov_mode(const std::string& name) {
  if (name == "shaded") return PovMode::Shaded;
  if (name == "normal") return PovMode::Normal;
  if (name == "depth") return PovMode::Depth;
  throw std::invalid_argument("unknown mode '" + name + "' (shaded, normal or depth)");
}

std::string pov_number(double v) {
  if (!std::isfinite(v)) throw std::invalid_argument("a constant is not finite: POV-Ray functions cannot hold it");
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return v < 0 || std::signbit(v) ? "(" + std::string(buf) + ")" : buf;
}

std::string pov_identifier(const std::string& name) {
  std::string id = "F_";
  for (char c : name) id += (std::isalnum(static_cast<unsigned char>(c)) ? c : '_');
  return id;
}

namespace {

// The helpers every export may use: operands evaluated once, ties and NaN as in semantics.h,
// and the noise twin of core/noise/noise.h (same operations in the same order).
const char* kLibrary = R"SDL(// ---- asperity's function library: the twins of core/field/semantics.h and core/noise ----
#declare asp_sq = function(p0) { (p0*p0) }
#declare asp_min = function(p0, p1) { select((p0 - p1), p0, p1) }
#declare asp_max = function(p0, p1) { select((p1 - p0), p0, p1) }
#declare asp_len2 = function(p0, p1) { sqrt(((p0*p0) + (p1*p1))) }
#declare asp_len3 = function(p0, p1, p2) { sqrt((((p0*p0) + (p1*p1)) + (p2*p2))) }
#declare asp_pick = function(p_m, p_r) { select(p_m, p_r, p_m) }
// gradient noise: mod-289 permutation hash, Perlin 2002 gradients, quintic fade
#declare asp_m289 = function(p0) { mod((mod(p0, 289) + 289), 289) }
#declare asp_wrap = function(p0, p1) { mod((p0 + p1), 289) }
#declare asp_perm = function(p0) { mod((((34*p0) + 1)*p0), 289) }
#declare asp_fade = function(p0) { (((p0*p0)*p0)*((p0*((p0*6) - 15)) + 10)) }
#declare asp_lerp = function(p0, p1, p2) { (p1 + (p0*(p2 - p1))) }
#declare asp_grad_v = function(p_h, p_dx, p_dy, p_dz) { select((p_h - 4), p_dy, select(((p_h - 12)*(p_h - 14)), p_dz, p_dx, p_dz)) }
#declare asp_grad = function(p_h, p_dx, p_dy, p_dz) {
  (select((mod(p_h, 2) - 0.5), select((p_h - 8), p_dx, p_dy), (-select((p_h - 8), p_dx, p_dy)))
   + select((mod(floor((p_h*0.5)), 2) - 0.5), asp_grad_v(p_h, p_dx, p_dy, p_dz), (-asp_grad_v(p_h, p_dx, p_dy, p_dz))))
}
#declare asp_noise3 = function(p_u, p_v, p_w, p_000, p_100, p_010, p_110, p_001, p_101, p_011, p_111) {
  asp_lerp(p_w, asp_lerp(p_v, asp_lerp(p_u, p_000, p_100), asp_lerp(p_u, p_010, p_110)),
                asp_lerp(p_v, asp_lerp(p_u, p_001, p_101), asp_lerp(p_u, p_011, p_111)))
}
#declare asp_noise2 = function(p_fx, p_fy, p_fz, p_00, p_01, p_10, p_11, p_z0, p_z1) {
  asp_noise3(asp_fade(p_fx), asp_fade(p_fy), asp_fade(p_fz),
    asp_grad(mod(asp_perm((p_00 + p_z0)), 16), p_fx, p_fy, p_fz),
    asp_grad(mod(asp_perm((p_10 + p_z0)), 16), (p_fx - 1), p_fy, p_fz),
    asp_grad(mod(asp_perm((p_01 + p_z0)), 16), p_fx, (p_fy - 1), p_fz),
    asp_grad(mod(asp_perm((p_11 + p_z0)), 16), (p_fx - 1), (p_fy - 1), p_fz),
    asp_grad(mod(asp_perm((p_00 + p_z1)), 16), p_fx, p_fy, (p_fz - 1)),
    asp_grad(mod(asp_perm((p_10 + p_z1)), 16), (p_fx - 1), p_fy, (p_fz - 1)),
    asp_grad(mod(asp_perm((p_01 + p_z1)), 16), p_fx, (p_fy - 1), (p_fz - 1)),
    asp_grad(mod(asp_perm((p_11 + p_z1)), 16), (p_fx - 1), (p_fy - 1), (p_fz - 1)))
}
#declare asp_noise1 = function(p_fx, p_fy, p_fz, p_x0, p_x1, p_y0, p_y1, p_z0, p_z1) {
  asp_noise2(p_fx, p_fy, p_fz, asp_perm((asp_perm(p_x0) + p_y0)), asp_perm((asp_perm(p_x0) + p_y1)),
             asp_perm((asp_perm(p_x1) + p_y0)), asp_perm((asp_perm(p_x1) + p_y1)), p_z0, p_z1)
}
#declare asp_noise = function(x, y, z, p_sx, p_sy, p_sz) {
  asp_noise1((x - floor(x)), (y - floor(y)), (z - floor(z)),
             asp_wrap(asp_m289(floor(x)), p_sx), asp_wrap(asp_m289((floor(x) + 1)), p_sx),
             asp_wrap(asp_m289(floor(y)), p_sy), asp_wrap(asp_m289((floor(y) + 1)), p_sy),
             asp_wrap(asp_m289(floor(z)), p_sz), asp_wrap(asp_m289((floor(z) + 1)), p_sz))
}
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

void PovFunctionWriter::name(const Field& f, const std::string& identifier) { names_.emplace(f.id(), identifier); }
void PovFunctionWriter::count(const Field& root) { count_parents(root); }

std::string PovFunctionWriter::declare(const Field& f) {
  if (auto it = declared_.find(f.id()); it != declared_.end()) return it->second;
  const auto named = names_.find(f.id());
  const std::string name = named != names_.end() ? named->second : "asp_f" + std::to_string(next_id_++);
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
     << "((((" << pov_number(b.ra) << "*p_ga) + (" << pov_number(b.rb) << "*p_gb)) / (p_ga + p_gb))*(1 - "
     << root_text("(" + power_text("p_ga", b.p) + " + " + power_text("p_gb", b.p) + ")", b.p)
     << ")), asp_min(p_a, p_b)) }\n";
  os << "#declare " << id << " = function(p_a, p_b) { " << id << "_g(p_a, p_b, asp_max((1 - (p_a*"
     << pov_number(1.0 / b.ra) << ")), 0), asp_max((1 - (p_b*" << pov_number(1.0 / b.rb) << ")), 0)) }\n";
  if (f.op() == Op::BlendUnion)
    os << "#declare " << id << "_u = function(p_a, p_b) { asp_min(asp_min(p_a, p_b), " << id << "(p_a, p_b)) }\n";
  declarations_.push_back(os.str());
  const std::string name = f.op() == Op::BlendUnion ? id + "_u" : id;
  blend_helpers_[f.id()] = name;
  return name;
}

// Escape time as chains of functions (fractal/rifs.cpp's search, level by level): for each
// map j and remaining depth k, E_j_k is the deepest level reached below a point that lies in
// w_j's part of the hierarchy. Children are tried through select() on the bounding ball, so
// a point outside a ball skips its subtree (POV-Ray's select is lazy). The continuous
// version adds Eq. 14's residual at the deepest points: max over leaves of level + res.
std::string PovFunctionWriter::escape_chain(const Field& f) {
  if (auto it = fractal_chains_.find(f.id()); it != fractal_chains_.end()) return it->second;
  uses_library_ = true;
  const Rifs& s = *f.system();
  const int depth = int(f.params()[0]);
  const bool continuous = f.params()[1] != 0;
  // POV-Ray aborts on call chains deeper than about 1024; each level nests about 4 calls.
  if (depth * 4 + 16 > 900)
    throw std::invalid_argument("escape depth " + std::to_string(depth) + " would exceed POV-Ray's call-depth limit");
  const std::string id = "asp_esc" + std::to_string(next_id_++);
  const Vec3 c = s.bound().center;
  const std::string R = pov_number(s.bound().radius);
  const auto affine = [&](const AffineMap& w, int row) {
    return "((((" + pov_number(w.m(row, 0)) + "*x) + (" + pov_number(w.m(row, 1)) + "*y)) + (" + pov_number(w.m(row, 2)) +
           "*z)) + " + pov_number(w.t[row]) + ")";
  };
  const auto mapped = [&](int i) {
    const AffineMap& w = s.inverse(i);
    return affine(w, 0) + ", " + affine(w, 1) + ", " + affine(w, 2);
  };
  const auto radius_at = [&](const std::string& args) {  // ‖p − c‖ of the point (args)
    return "asp_len3_at(" + args + ", " + pov_number(c.x) + ", " + pov_number(c.y) + ", " + pov_number(c.z) + ")";
  };
  std::ostringstream os;
  os << "#declare asp_len3_at = function(x, y, z, p_cx, p_cy, p_cz) { asp_len3((x - p_cx), (y - p_cy), (z - p_cz)) }\n";
  const int n = int(s.size());
  const auto next_of = [&](int j) {
    std::vector<int> v;
    if (j < 0) for (int i = 0; i < n; ++i) v.push_back(i);
    else v = s.predecessors(j);
    return v;
  };
  // Residual of the point (x, y, z) whose next inverse maps all leave B (rifs.cpp: residual).
  const auto residual_name = [&](int j) { return id + "_res" + std::to_string(j < 0 ? n : j); };
  if (continuous) {
    for (int j = -1; j < n; ++j) {
      const std::vector<int> next = next_of(j);
      std::string args = "p_ry", call = residual_name(j) + "_v(" + radius_at("x, y, z");
      std::string m;
      for (std::size_t k = 0; k < next.size(); ++k) {
        const std::string r = "p_r" + std::to_string(k);
        args += ", " + r;
        call += ", " + radius_at(mapped(next[k]));
        const std::string ratio = "((" + pov_number(std::log(s.bound().radius)) + " - ln(p_ry)) / (ln(" + r + ") - ln(p_ry)))";
        m = m.empty() ? ratio : "asp_max(" + m + ", " + ratio + ")";
      }
      os << "#declare " << residual_name(j) << "_v = function(" << args << ") { select((p_ry - 1e-300), 1, asp_min(asp_max("
         << m << ", 0), 1)) }\n";
      os << "#declare " << residual_name(j) << " = function(x, y, z) { " << call << ") }\n";
    }
  }
  // E_j_k: level functions from k = 0 up; j = n stands for the root (all maps next).
  const auto level_name = [&](int j, int k) { return id + "_" + std::to_string(j < 0 ? n : j) + "_" + std::to_string(k); };
  for (int k = 0; k <= depth; ++k)
    for (int j = (k == depth ? -1 : 0); j < (k == depth ? 0 : n); ++j) {
      if (k == 0) {
        os << "#declare " << level_name(j, 0) << " = function(x, y, z) { 0 }\n";
        continue;
      }
      const std::vector<int> next = next_of(j);
      // Each child: 1 + its level if the mapped point is in B, else −1 (continuous) or 0.
      std::string m;
      for (int i : next) {
        const std::string child = level_name(i, k - 1) + "_in";
        m = m.empty() ? child + "(" + mapped(i) + ")" : "asp_max(" + m + ", " + child + "(" + mapped(i) + "))";
      }
      if (continuous)
        os << "#declare " << level_name(j, k) << " = function(x, y, z) { asp_pick(" << m << ", " << residual_name(j)
           << "(x, y, z)) }\n";
      else
        os << "#declare " << level_name(j, k) << " = function(x, y, z) { " << m << " }\n";
      if (k < depth)
        os << "#declare " << level_name(j, k) << "_in = function(x, y, z) { select((" << radius_at("x, y, z") << " - " << R
           << "), (1 + " << level_name(j, k) << "(x, y, z)), " << (continuous ? "(-1)" : "0") << ") }\n";
    }
  // Level-0 functions are also reached through "_in" (a child at the cap): declare those.
  std::string head;
  for (int j = 0; j < n; ++j)
    head += "#declare " + level_name(j, 0) + "_in = function(x, y, z) { select((" + radius_at("x, y, z") + " - " + R +
            "), 1, " + (continuous ? "(-1)" : "0") + ") }\n";
  std::string text = os.str();
  // Insert the level-0 "_in" helpers right after the level-0 functions (before their users).
  const std::string marker = "#declare " + level_name(0, 1) + " ";
  const std::size_t at = text.find(marker);
  text.insert(at == std::string::npos ? text.size() : at, head);
  const std::string root = id;
  text += "#declare " + root + " = function(x, y, z) { select((" + radius_at("x, y, z") + " - " + R + "), " +
          (continuous ? level_name(-1, depth) + "(x, y, z)" : "(1 + " + level_name(-1, depth) + "(x, y, z))") + ", 0) }\n";
  declarations_.push_back("// escape time to depth " + std::to_string(depth) + (continuous ? ", continuous" : ", discrete") +
                          "\n" + text);
  fractal_chains_[f.id()] = root;
  return root;
}

// The geometric distance (fractal/rifs.cpp: ifs_distance) as chains of functions. The C++
// search is best-first over the ball hierarchy; POV-Ray functions keep no state but their
// arguments, so the export finds the same minimum over the ε-frontier by depth-first search
// that carries the best value so far (argument p_u) through the children in turn, pruning a
// child whose ball is no nearer than it. Started from +∞ that would visit thousands of
// cells; it starts instead from a greedy descent (into the nearest child at each level down
// to the frontier: a frontier ball, so an upper bound), after which it visits about as
// many cells as the best-first search (Menger sponge: ~440 against ~340 lower bounds).
// A cell is its composed map W (12 numbers) and radius r, passed as arguments; a child's
// ball centre is W applied to a constant, so only a child that is entered pays for the
// composition. Rounding differs from the C++ composition in the last bits (≤ 1e-12).
std::string PovFunctionWriter::distance_chain(const Field& f) {
  if (auto it = fractal_chains_.find(f.id()); it != fractal_chains_.end()) return it->second;
  uses_library_ = true;
  const Rifs& s = *f.system();
  const double half_epsilon = 0.5 * f.params()[0];
  const int max_depth = int(f.params()[1]);
  const Ball& B = s.bound();
  const int n = int(s.size());
  // The deepest level any cell can reach: below it every ball has radius ≤ ε/2 (with a
  // margin for the rounding of the radii's running products) or the depth is max_depth.
  double largest = 0;
  for (int i = 0; i < n; ++i) largest = std::max(largest, s.contraction(i));
  int deepest = 1;
  for (double r = B.radius * largest; deepest < max_depth && !(r < half_epsilon * (1 - 1e-9)); r *= largest) ++deepest;
  // Per level: a parent's fold and greedy step, a child's entry (E → V → C); about 5 calls.
  if (deepest * 6 + 16 > 900)
    throw std::invalid_argument("ifs_distance depth " + std::to_string(deepest) + " would exceed POV-Ray's call-depth limit");
  const std::string id = "asp_dist" + std::to_string(next_id_++);

  // A cell's arguments: the point, its map W (rows of m, then t) and its radius.
  const std::string cell = "x, y, z, p_m00, p_m01, p_m02, p_m10, p_m11, p_m12, p_m20, p_m21, p_m22, p_t0, p_t1, p_t2, p_r";
  const auto m = [](int r, int c) { return "p_m" + std::to_string(r) + std::to_string(c); };
  const auto t = [](int r) { return "p_t" + std::to_string(r); };
  // Σ_k terms[k]·W.m(row, k) (+ W.t(row)), skipping zero constants (x·0 adds nothing).
  const auto row_times = [&](int row, Vec3 v, bool plus_t) {
    std::string e;
    for (int k = 0; k < 3; ++k)
      if (v[k] != 0) e = e.empty() ? "(" + m(row, k) + "*" + pov_number(v[k]) + ")" : "(" + e + " + (" + m(row, k) + "*" + pov_number(v[k]) + "))";
    if (plus_t) e = e.empty() ? t(row) : "(" + e + " + " + t(row) + ")";
    return e.empty() ? std::string("0") : e;
  };
  // The arguments of child i's cell: W ∘ w_i and r·s_i.
  const auto child_cell = [&](int i) {
    const AffineMap& w = s.map(i);
    std::string a = "x, y, z";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) a += ", " + row_times(r, {w.m(0, c), w.m(1, c), w.m(2, c)}, false);
    for (int r = 0; r < 3; ++r) a += ", " + row_times(r, w.t, true);
    return a + ", (p_r*" + pov_number(s.contraction(i)) + ")";
  };
  const auto lower = [&](int i) { return id + "_l" + std::to_string(i) + "(" + cell + ")"; };
  const auto name = [&](const char* kind, int i, int k) { return id + "_" + kind + std::to_string(i) + "_" + std::to_string(k); };
  std::ostringstream os;
  os << "// geometric distance: the ε-frontier of radius " << pov_number(half_epsilon) << " within " << deepest
     << " levels, depth first from a greedy bound\n";
  // Lower bound of child i of a cell: ‖x − W(w_i(c))‖ − r·s_i.
  for (int i = 0; i < n; ++i) {
    const Vec3 c = s.map(i).apply(B.center);
    os << "#declare " << id << "_l" << i << " = function(" << cell << ") { (asp_len3((x - " << row_times(0, c, true)
       << "), (y - " << row_times(1, c, true) << "), (z - " << row_times(2, c, true) << ")) - (p_r*"
       << pov_number(s.contraction(i)) << ")) }\n";
  }
  // The children of a cell whose last map is j (all maps for the root, j = −1).
  const auto children = [&](int j) {
    std::vector<int> v;
    if (j < 0) for (int i = 0; i < n; ++i) v.push_back(i);
    else v = s.predecessors(j);
    return v;
  };
  // Per list of children at level k (shared by the parents that have it: all of them for
  // a plain IFS): the fold over the children, min(p_u, their frontier minimum), and the
  // greedy step into the nearest child (p_m: that child's lower bound, the minimum).
  // Declared when first needed; returns the functions' tag.
  std::map<std::pair<std::vector<int>, int>, std::string> parent_tags;
  const auto parent_functions = [&](int j, int k) {
    const std::vector<int> kids = children(j);
    auto [it, fresh] = parent_tags.try_emplace({kids, k}, std::to_string(parent_tags.size()) + "_" + std::to_string(k));
    const std::string& tag = it->second;
    if (!fresh) return tag;
    std::string fold = "p_u", nearest, greedy;
    for (int i : kids) {
      fold = name("e", i, k + 1) + "(" + cell + ", " + fold + ")";
      nearest = nearest.empty() ? lower(i) : "asp_min(" + nearest + ", " + lower(i) + ")";
    }
    // The first child whose lower bound is the minimum (a NaN takes the last branch: descend).
    for (std::size_t q = kids.size(); q-- > 0;) {
      const std::string enter = name("g", kids[q], k + 1) + "(" + child_cell(kids[q]) + ", p_m)";
      greedy = greedy.empty() ? enter : "select((p_m - " + lower(kids[q]) + "), " + greedy + ", " + enter + ")";
    }
    os << "#declare " << id << "_f" << tag << " = function(" << cell << ", p_u) { " << fold << " }\n";
    os << "#declare " << id << "_gm" << tag << " = function(" << cell << ", p_m) { " << greedy << " }\n";
    os << "#declare " << id << "_n" << tag << " = function(" << cell << ") { " << nearest << " }\n";
    return tag;
  };
  // A cell with lower bound p_l: a frontier ball (radius ≤ ε/2) gives p_l, others `deeper`.
  const auto unless_frontier = [&](const std::string& deeper) {
    return "select((p_r - " + pov_number(half_epsilon) + "), p_l, p_l, " + deeper + ")";
  };
  // Levels from the deepest up, so that every function is declared before its callers.
  for (int k = deepest; k >= 1; --k) {
    for (int i = 0; i < n; ++i) {
      // Cell (i, k) with lower bound p_l < p_u: its fold (or p_l at the deepest level).
      std::string inner = "p_l", greedy = "p_l";
      if (k < deepest) {
        const std::string tag = parent_functions(i, k);
        inner = unless_frontier(id + "_f" + tag + "(" + cell + ", p_u)");
        greedy = unless_frontier(id + "_gm" + tag + "(" + cell + ", " + id + "_n" + tag + "(" + cell + "))");
      }
      os << "#declare " << name("c", i, k) << " = function(" << cell << ", p_u, p_l) { " << inner << " }\n";
      os << "#declare " << name("g", i, k) << " = function(" << cell << ", p_l) { " << greedy << " }\n";
      // Entering child i of a parent cell: pruned unless its ball is nearer than the best.
      os << "#declare " << name("v", i, k) << " = function(" << cell << ", p_u, p_l) { select((p_l - p_u), "
         << name("c", i, k) << "(" << child_cell(i) << ", p_u, p_l), p_u) }\n";
      os << "#declare " << name("e", i, k) << " = function(" << cell << ", p_u) { " << name("v", i, k) << "(" << cell
         << ", p_u, " << lower(i) << ") }\n";
    }
  }
  const std::string root = parent_functions(-1, 0);
  const std::string identity = "x, y, z, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, " + pov_number(B.radius);
  os << "#declare " << id << "_from = function(" << cell << ") { " << id << "_f" << root << "(" << cell << ", " << id
     << "_gm" << root << "(" << cell << ", " << id << "_n" << root << "(" << cell << "))) }\n";
  os << "#declare " << id << " = function(x, y, z) { " << id << "_from(" << identity << ") }\n";
  declarations_.push_back(os.str());
  fractal_chains_[f.id()] = id;
  return id;
}

std::string PovFunctionWriter::expr(const Field& f) {
  // Shared subgraphs (and named fields) are functions of their own.
  const bool trivial = f.op() == Op::X || f.op() == Op::Y || f.op() == Op::Z || f.op() == Op::Const;
  if (!trivial && f.id() != defining_ && (declared_.count(f.id()) || names_.count(f.id()) || parents_[f.id()] > 1))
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
    case Op::Noise:
      uses_library_ = true;
      return "asp_noise(x, y, z, " + pov_number(f.params()[0]) + ", " + pov_number(f.params()[1]) + ", " +
             pov_number(f.params()[2]) + ")";
    case Op::Blend:
    case Op::BlendUnion: {
      const std::string helper = blend_helper(f);
      return helper + "(" + c(0) + ", " + c(1) + ")";
    }
    case Op::LipschitzHint: return c(0);
    case Op::Escape: return escape_chain(f) + "(x, y, z)";
    case Op::IfsDistance: return distance_chain(f) + "(x, y, z)";
    default:
      throw std::invalid_argument(std::string("the ") + std::string(op_name(f.op())) +
                                  " node has no POV-Ray function yet; export it sampled (--sampled)");
  }
}

std::string PovFunctionWriter::text() const {
  std::string s = uses_library_ ? kLibrary : "";
  if (!declarations_.empty()) s += "// ---- the scene's fields ----\n";
  for (const std::string& d : declarations_) s += d;
  return s;
}

// ---- the scene ----------------------------------------------------------------------------

namespace {

std::string vec(Vec3 v) { return "<" + pov_number(v.x) + ", " + pov_number(v.y) + ", " + pov_number(v.z) + ">"; }

// A comment line: no newlines or control characters can leave it.
std::string comment(const std::string& text) {
  std::string s = "// ";
  for (char c : text) s += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? ' ' : c;
  return s + "\n";
}

}  // namespace

double pov_depth_scale(const Scene& scene) {
  // Farther than any point of the bounds from the eye, so that t / scale < 1.
  double far = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner{k & 1 ? scene.bounds.hi.x : scene.bounds.lo.x, k & 2 ? scene.bounds.hi.y : scene.bounds.lo.y,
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

std::string export_pov_scene(const Scene& scene, const std::string& surface_name, const PovExportOptions& o,
                             DensityGrid* grid) {
  const Field& surface = scene.fields.at(surface_name);
  const double lambda = lipschitz_bound(surface, scene.bounds);
  std::string function_text, surface_id;
  double sampled_gradient = 0;
  if (o.sampled_resolution > 0) {
    if (!grid) throw std::invalid_argument("a sampled export needs a grid to write");
    for (char ch : o.df3_file)
      if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
        throw std::invalid_argument("the df3 file name may hold only letters, digits, '_', '-' and '.'");
    if (o.samples) {
      *grid = density_layout(surface, scene.bounds, o.sampled_resolution);
      if (o.samples->nx != grid->nx || o.samples->ny != grid->ny || o.samples->nz != grid->nz)
        throw std::invalid_argument("the given samples (" + std::to_string(o.samples->nx) + "x" + std::to_string(o.samples->ny) +
                                    "x" + std::to_string(o.samples->nz) + ") are not this field's grid at " +
                                    std::to_string(o.sampled_resolution) + " samples");
      grid->values = o.samples->values;
    } else {
      *grid = sample_density(surface, scene.bounds, o.sampled_resolution);
    }
    function_text = df3_isosurface_function(*grid, o.df3_file);
    surface_id = "F_sampled";
    // Neighbouring samples differ by at most λ·h/(2·band) = 1/6 (1 where λ is unknown), so
    // the trilinear interpolant's slope is at most √3 times that per sample spacing.
    sampled_gradient = 1.05 * std::sqrt(3.0) * (std::isfinite(lambda) ? 1.0 / 6 : 1.0) / grid->spacing;
  } else {
    // Named fields become named functions where the surface needs them (fields it does not
    // reach are not written); the surface's own name last.
    PovFunctionWriter functions;
    for (const std::string& name : scene.field_order)
      if (name != surface_name) functions.name(scene.fields.at(name), pov_identifier(name));
    functions.name(surface, pov_identifier(surface_name));
    functions.count(surface);
    surface_id = functions.declare(surface);
    function_text = functions.text();
  }

  const double max_gradient = o.max_gradient > 0 ? o.max_gradient : sampled_gradient > 0 ? sampled_gradient : lambda;
  if (!std::isfinite(max_gradient))
    throw std::invalid_argument("field '" + surface_name + "' has no finite Lipschitz bound: give a max_gradient");
  const double accuracy = o.accuracy > 0 ? o.accuracy : scene.render.accuracy;
  // How tight the bound is: the largest gradient found at random points of the bounds.
  double sampled = 0;
  if (o.sampled_resolution == 0) {
    PointEvaluator ev(compile(surface));
    std::uint64_t state = 12345;
    const auto uniform = [&] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return double(state >> 11) / double(1ULL << 53);
    };
    for (int i = 0; i < 20000; ++i) {
      const Vec3 p{scene.bounds.lo.x + uniform() * scene.bounds.size().x, scene.bounds.lo.y + uniform() * scene.bounds.size().y,
                   scene.bounds.lo.z + uniform() * scene.bounds.size().z};
      const double g = length(ev.gradient(p).d);
      if (std::isfinite(g)) sampled = std::max(sampled, g);
    }
  }

  std::ostringstream os;
  os << comment("Generated by asperity from " + scene.path + ", field '" + surface_name + "'.");
  if (!scene.title.empty()) os << comment(scene.title);
  os << comment("Render: povray +I<this file> +O<out>.png +W" + std::to_string(o.width) + " +H" +
                std::to_string(o.height) + " -D -A +FN16 File_Gamma=1.0 +UA");
  os << "#version 3.7;\nglobal_settings { assumed_gamma 1.0 ambient_light 1 }\n\n";
  if (o.sampled_resolution > 0)
    os << "// sampled: " << grid->nx << "x" << grid->ny << "x" << grid->nz << " samples " << pov_number(grid->spacing)
       << " apart in " << o.df3_file << ", density 0.5 at the surface\n";
  os << function_text << "\n";

  const Camera& c = scene.camera;
  const double aspect = double(o.width) / o.height;
  os << "// asperity's primary rays: a right-handed scene needs the negated right vector\n";
  if (c.orthographic) {
    os << "camera { orthographic location " << vec(c.eye) << " right -x*" << pov_number(c.ortho_width) << " up y*"
       << pov_number(c.ortho_width / aspect) << " sky " << vec(c.up) << " look_at " << vec(c.look_at) << " }\n";
  } else {
    os << "camera { perspective location " << vec(c.eye) << " right -x*" << pov_number(aspect) << " up y sky "
       << vec(c.up) << " angle " << pov_number(c.fov_degrees) << " look_at " << vec(c.look_at) << " }\n";
  }
  const Light& l = scene.light;
  if (o.mode == PovMode::Shaded) {
    if (l.directional)
      os << "light_source { " << vec(c.look_at - normalize(l.direction) * 100) << " color rgb " << pov_number(l.intensity)
         << " parallel point_at " << vec(c.look_at) << (l.shadows ? "" : " shadowless") << " }\n";
    else
      os << "light_source { " << vec(l.position) << " color rgb " << pov_number(l.intensity)
         << (l.shadows ? "" : " shadowless") << " }\n";
  }
  os << "\nisosurface {\n  function { " << surface_id << "(x, y, z) }\n";
  os << "  contained_by { box { " << vec(scene.bounds.lo) << ", " << vec(scene.bounds.hi) << " } }\n";
  os << "  threshold 0\n";
  char tight[200];
  if (o.sampled_resolution > 0)
    std::snprintf(tight, sizeof tight, "  // the interpolated density's slope bound (the field's Lipschitz bound is %.6g)\n", lambda);
  else
    std::snprintf(tight, sizeof tight, "  // asperity's Lipschitz bound %.6g; largest gradient at 20000 random points %.6g (bound/sampled %.3g)\n",
                  lambda, sampled, sampled > 0 ? lambda / sampled : 0.0);
  os << tight;
  os << "  max_gradient " << pov_number(max_gradient) << "\n  accuracy " << pov_number(accuracy) << "\n";
  switch (o.mode) {
    case PovMode::Shaded:
      os << "  texture { pigment { rgb " << vec(scene.material.color) << " } finish { ambient " << pov_number(l.ambient)
         << " diffuse 1 } }\n";
      break;
    case PovMode::Normal:
      // slope { axis } is (asin(n·axis)/(π/2) + 1)/2; the average divides by 3.
      os << "  texture { pigment { average pigment_map {\n"
            "    [1 slope { x } color_map { [0 rgb 0] [1 rgb <3, 0, 0>] }]\n"
            "    [1 slope { y } color_map { [0 rgb 0] [1 rgb <0, 3, 0>] }]\n"
            "    [1 slope { z } color_map { [0 rgb 0] [1 rgb <0, 0, 3>] }] } }\n"
            "    finish { ambient 0 emission 1 diffuse 0 } }\n";
      break;
    case PovMode::Depth: {
      // Ray distance t from the eye, as q = t/scale·65536 split into floor(q)/65535 (red)
      // and frac(q) (green); the average divides by 2.
      const double scale = pov_depth_scale(scene);
      const std::string dist = "sqrt(((((x - " + pov_number(c.eye.x) + ")*(x - " + pov_number(c.eye.x) + ")) + ((y - " +
                               pov_number(c.eye.y) + ")*(y - " + pov_number(c.eye.y) + "))) + ((z - " +
                               pov_number(c.eye.z) + ")*(z - " + pov_number(c.eye.z) + "))))";
      const std::string q = "((" + dist + "*" + pov_number(65536.0 / scale) + "))";
      os << "  // depth scale " << pov_number(scale) << "\n";
      os << "  texture { pigment { average pigment_map {\n"
         << "    [1 function { (floor(" << q << ") / 65535) } color_map { [0 rgb 0] [1 rgb <2, 0, 0>] }]\n"
         << "    [1 function { (" << q << " - floor(" << q << ")) } color_map { [0 rgb 0] [1 rgb <0, 2, 0>] }] } }\n"
         << "    finish { ambient 0 emission 1 diffuse 0 } }\n";
      break;
    }
  }
  os << "}\n";
  return os.str();
}

}  // namespace asperity
