// The POV-Ray writers of the primitives (core/field/primitive.h), by name: each returns the
// SDL that evaluates its primitive at (x, y, z), declaring what it needs through the writer.
// Every one computes the same operations in the same order as the primitive's exact value,
// so that POV-Ray's numbers equal asperity's bit for bit (tests/exporters/povray_test.cpp).
#include "asperity/povray/pov_primitives.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "asperity/fractal/fields.h"
#include "asperity/fractal/rifs.h"
#include "asperity/povray/pov_writer.h"
#include "asperity/povray/sdl.h"

namespace asperity {

namespace {

// ---- gradient noise (core/primitives/gradient_noise.cpp) ------------------------------------

const char* kLattice =
    R"SDL(// the lattice hash of core/noise/noise.h: mod 289 and the permutation polynomial
#declare asp_m289 = function(p0) { mod((mod(p0, 289) + 289), 289) }
#declare asp_wrap = function(p0, p1) { mod((p0 + p1), 289) }
#declare asp_perm = function(p0) { mod((((34*p0) + 1)*p0), 289) }
)SDL";

const char* kGradientNoise =
    R"SDL(// gradient noise (core/noise/noise.h): Perlin 2002 gradients, quintic fade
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

std::string gradient_noise(const Primitive& p, PovFunctionWriter& w) {
  w.require("lattice", kLattice);
  w.require("gradient_noise", kGradientNoise);
  const Vec3 shift = p.arguments().vector("shift");
  return "asp_noise(x, y, z, " + pov_number(shift.x) + ", " + pov_number(shift.y) + ", " +
         pov_number(shift.z) + ")";
}

// ---- cellular noise (core/noise/cellular.h) -------------------------------------------------

// The 27-cell search as a chain of functions (POV-Ray functions have no variables but their
// arguments): step n visits cell n of the block, (a, b, c) = offsets in x-major order, and
// passes the updated (f1, f2) on; p_k < 0 picks F1 at the end, otherwise F2 − F1.
std::string cellular_library(double margin, double scale, double start) {
  const std::string cell = "x, y, z, p_ix, p_iy, p_iz, p_sx, p_sy, p_sz";
  std::ostringstream os;
  os << "// cellular noise: the nearest two of one feature point per cell, 27 cells around\n";
  os << "#declare asp_cel_o = function(p_h) { ((p_h*" << pov_number(scale) << ") + "
     << pov_number(margin) << ") }\n";
  os << "#declare asp_cel_dh = function(x, y, z, p_cx, p_cy, p_cz, p_h) { asp_len3((x - (p_cx + "
        "asp_cel_o(p_h))), "
        "(y - (p_cy + asp_cel_o(asp_perm((p_h + 1))))), (z - (p_cz + asp_cel_o(asp_perm((p_h + "
        "2)))))) }\n";
  os << "#declare asp_cel_d = function(x, y, z, p_cx, p_cy, p_cz, p_sx, p_sy, p_sz) { "
        "asp_cel_dh(x, y, z, p_cx, p_cy, "
        "p_cz, asp_perm((asp_perm((asp_perm(asp_wrap(asp_m289(p_cx), p_sx)) + "
        "asp_wrap(asp_m289(p_cy), p_sy))) + "
        "asp_wrap(asp_m289(p_cz), p_sz)))) }\n";
  os << "#declare asp_cel_s27 = function(" << cell
     << ", p_f1, p_f2, p_k) { select(p_k, p_f1, (p_f2 - p_f1)) }\n";
  for (int n = 26; n >= 0; --n) {
    const int a = n / 9 - 1, b = (n / 3) % 3 - 1, c = n % 3 - 1;
    os << "#declare asp_cel_u" << n << " = function(" << cell
       << ", p_f1, p_f2, p_k, p_d) { asp_cel_s" << n + 1 << "(" << cell
       << ", asp_min(p_f1, p_d), asp_min(p_f2, asp_max(p_f1, p_d)), p_k) }\n";
    os << "#declare asp_cel_s" << n << " = function(" << cell << ", p_f1, p_f2, p_k) { asp_cel_u"
       << n << "(" << cell << ", p_f1, p_f2, p_k, asp_cel_d(x, y, z, (p_ix + " << pov_number(a)
       << "), (p_iy + " << pov_number(b) << "), (p_iz + " << pov_number(c)
       << "), p_sx, p_sy, p_sz)) }\n";
  }
  os << "#declare asp_cellular = function(x, y, z, p_sx, p_sy, p_sz, p_k) { asp_cel_s0(x, y, z, "
        "floor(x), floor(y), "
        "floor(z), p_sx, p_sy, p_sz, "
     << pov_number(start) << ", " << pov_number(start) << ", p_k) }\n";
  return os.str();
}

std::string cellular(const Primitive& p, PovFunctionWriter& w) {
  const PrimitiveArguments& a = p.arguments();
  w.require("lattice", kLattice);
  w.require("cellular", cellular_library(a.number("margin"), a.number("scale"), a.number("start")));
  const Vec3 shift = a.vector("shift");
  return "asp_cellular(x, y, z, " + pov_number(shift.x) + ", " + pov_number(shift.y) + ", " +
         pov_number(shift.z) + ", " + (a.word("kind") == "f1" ? "(-1)" : "1") + ")";
}

// ---- linear fractals (core/primitives/escape.cpp, ifs_distance.cpp) -------------------------

// The maps that may follow map j in the hierarchy (its predecessors in the digraph), or every
// map at the root (j = −1).
std::vector<int> maps_after(const Rifs& s, int j) {
  if (j >= 0) return s.predecessors(j);
  std::vector<int> all(s.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  return all;
}

// Escape time as chains of functions (fractal/rifs.cpp's search, level by level): for each
// map j and remaining depth k, E_j_k is the deepest level reached below a point that lies in
// w_j's part of the hierarchy. Children are tried through select() on the bounding ball, so
// a point outside a ball skips its subtree (POV-Ray's select is lazy). The continuous
// version adds Eq. 14's residual at the deepest points: max over leaves of level + res.
std::string escape_chain(const Primitive& p, PovFunctionWriter& w) {
  w.use_library();
  const Rifs& s = *p.arguments().system("system");
  const int depth = p.arguments().integer("depth");
  const bool continuous = p.arguments().number("continuous") != 0;
  // POV-Ray aborts on call chains deeper than about 1024; each level nests about 4 calls.
  if (depth * 4 + 16 > 900)
    throw std::invalid_argument("escape depth " + std::to_string(depth) +
                                " would exceed POV-Ray's call-depth limit");
  // Written once per file however many copies (each region's narrowed one) use it.
  char key[160];
  std::snprintf(key, sizeof key, "escape chain %p %d %d", static_cast<const void*>(&s), depth,
                int(continuous));
  const std::string id = w.shared_name(key, "asp_esc");
  if (w.required(key)) return id + "(x, y, z)";
  const Vec3 c = s.bound().center;
  const std::string R = pov_number(s.bound().radius);
  const auto affine = [&](const AffineMap& w, int row) {
    return "((((" + pov_number(w.m(row, 0)) + "*x) + (" + pov_number(w.m(row, 1)) + "*y)) + (" +
           pov_number(w.m(row, 2)) + "*z)) + " + pov_number(w.t[row]) + ")";
  };
  const auto mapped = [&](int i) {
    const AffineMap& w = s.inverse(i);
    return affine(w, 0) + ", " + affine(w, 1) + ", " + affine(w, 2);
  };
  const auto radius_at = [&](const std::string& args) {  // ‖p − c‖ of the point (args)
    return "asp_len3_at(" + args + ", " + pov_number(c.x) + ", " + pov_number(c.y) + ", " +
           pov_number(c.z) + ")";
  };
  std::ostringstream os;
  os << "#declare asp_len3_at = function(x, y, z, p_cx, p_cy, p_cz) { asp_len3((x - p_cx), (y - "
        "p_cy), (z - p_cz)) }\n";
  const int n = int(s.size());
  // Residual of the point (x, y, z) whose next inverse maps all leave B (rifs.cpp: residual).
  const auto residual_name = [&](int j) { return id + "_res" + std::to_string(j < 0 ? n : j); };
  if (continuous) {
    for (int j = -1; j < n; ++j) {
      const std::vector<int> next = maps_after(s, j);
      std::string args = "p_ry", call = residual_name(j) + "_v(" + radius_at("x, y, z");
      std::string m;
      for (std::size_t k = 0; k < next.size(); ++k) {
        const std::string r = "p_r" + std::to_string(k);
        args += ", " + r;
        call += ", " + radius_at(mapped(next[k]));
        const std::string ratio = "((" + pov_number(std::log(s.bound().radius)) +
                                  " - ln(p_ry)) / (ln(" + r + ") - ln(p_ry)))";
        m = m.empty() ? ratio : "asp_max(" + m + ", " + ratio + ")";
      }
      os << "#declare " << residual_name(j) << "_v = function(" << args
         << ") { select((p_ry - 1e-300), 1, asp_min(asp_max(" << m << ", 0), 1)) }\n";
      os << "#declare " << residual_name(j) << " = function(x, y, z) { " << call << ") }\n";
    }
  }
  // E_j_k: level functions from k = 0 up; j = n stands for the root (all maps next).
  const auto level_name = [&](int j, int k) {
    return id + "_" + std::to_string(j < 0 ? n : j) + "_" + std::to_string(k);
  };
  for (int k = 0; k <= depth; ++k)
    for (int j = (k == depth ? -1 : 0); j < (k == depth ? 0 : n); ++j) {
      if (k == 0) {
        os << "#declare " << level_name(j, 0) << " = function(x, y, z) { 0 }\n";
        continue;
      }
      const std::vector<int> next = maps_after(s, j);
      // Each child: 1 + its level if the mapped point is in B, else −1 (continuous) or 0.
      std::string m;
      for (int i : next) {
        const std::string child = level_name(i, k - 1) + "_in";
        m = m.empty() ? child + "(" + mapped(i) + ")"
                      : "asp_max(" + m + ", " + child + "(" + mapped(i) + "))";
      }
      if (continuous)
        os << "#declare " << level_name(j, k) << " = function(x, y, z) { asp_pick(" << m << ", "
           << residual_name(j) << "(x, y, z)) }\n";
      else
        os << "#declare " << level_name(j, k) << " = function(x, y, z) { " << m << " }\n";
      if (k < depth)
        os << "#declare " << level_name(j, k) << "_in = function(x, y, z) { select(("
           << radius_at("x, y, z") << " - " << R << "), (1 + " << level_name(j, k) << "(x, y, z)), "
           << (continuous ? "(-1)" : "0") << ") }\n";
    }
  // Level-0 functions are also reached through "_in" (a child at the cap): declare those.
  std::string head;
  for (int j = 0; j < n; ++j)
    head += "#declare " + level_name(j, 0) + "_in = function(x, y, z) { select((" +
            radius_at("x, y, z") + " - " + R + "), 1, " + (continuous ? "(-1)" : "0") + ") }\n";
  std::string text = os.str();
  // Insert the level-0 "_in" helpers right after the level-0 functions (before their users).
  const std::string marker = "#declare " + level_name(0, 1) + " ";
  const std::size_t at = text.find(marker);
  text.insert(at == std::string::npos ? text.size() : at, head);
  const std::string root = id;
  text += "#declare " + root + " = function(x, y, z) { select((" + radius_at("x, y, z") + " - " +
          R + "), " +
          (continuous ? level_name(-1, depth) + "(x, y, z)"
                      : "(1 + " + level_name(-1, depth) + "(x, y, z))") +
          ", 0) }\n";
  w.require(key, "// escape time to depth " + std::to_string(depth) +
                     (continuous ? ", continuous" : ", discrete") + "\n" + text);
  return root + "(x, y, z)";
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
std::string distance_chain(const Primitive& p, PovFunctionWriter& w) {
  w.use_library();
  const Rifs& s = *p.arguments().system("system");
  const double half_epsilon = 0.5 * p.arguments().number("epsilon");
  const int max_depth = p.arguments().integer("max_depth");
  const Ball& B = s.bound();
  const int n = int(s.size());
  // The deepest level any cell can reach: below it every ball has radius ≤ ε/2 (with a
  // margin for the rounding of the radii's running products) or the depth is max_depth.
  double largest = 0;
  for (int i = 0; i < n; ++i) largest = std::max(largest, s.contraction(i));
  int deepest = 1;
  for (double r = B.radius * largest; deepest < max_depth && !(r < half_epsilon * (1 - 1e-9));
       r *= largest)
    ++deepest;
  // Per level: a parent's fold and greedy step, a child's entry (E → V → C); about 5 calls.
  if (deepest * 6 + 16 > 900)
    throw std::invalid_argument("ifs_distance depth " + std::to_string(deepest) +
                                " would exceed POV-Ray's call-depth limit");
  // The chain depends only on the system, ε and the depth: written once per file, shared by
  // every copy of the primitive (each region's narrowed copy adds only its seeds' fold).
  char key[160];
  std::snprintf(key, sizeof key, "ifs_distance chain %p %.17g %d", static_cast<const void*>(&s),
                half_epsilon, max_depth);
  const std::string id = w.shared_name(key, "asp_dist");
  const bool written = w.required(key);

  // A cell's arguments: the point, its map W (rows of m, then t) and its radius.
  const std::string cell =
      "x, y, z, p_m00, p_m01, p_m02, p_m10, p_m11, p_m12, p_m20, p_m21, p_m22, p_t0, p_t1, p_t2, "
      "p_r";
  const auto m = [](int r, int c) { return "p_m" + std::to_string(r) + std::to_string(c); };
  const auto t = [](int r) { return "p_t" + std::to_string(r); };
  // Σ_k terms[k]·W.m(row, k) (+ W.t(row)), skipping zero constants (x·0 adds nothing).
  const auto row_times = [&](int row, Vec3 v, bool plus_t) {
    std::string e;
    for (int k = 0; k < 3; ++k)
      if (v[k] != 0)
        e = e.empty() ? "(" + m(row, k) + "*" + pov_number(v[k]) + ")"
                      : "(" + e + " + (" + m(row, k) + "*" + pov_number(v[k]) + "))";
    if (plus_t) e = e.empty() ? t(row) : "(" + e + " + " + t(row) + ")";
    return e.empty() ? std::string("0") : e;
  };
  // The arguments of child i's cell: W ∘ w_i and r·s_i.
  const auto child_cell = [&](int i) {
    const AffineMap& w = s.map(i);
    std::string a = "x, y, z";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        a += ", " + row_times(r, {w.m(0, c), w.m(1, c), w.m(2, c)}, false);
    for (int r = 0; r < 3; ++r) a += ", " + row_times(r, w.t, true);
    return a + ", (p_r*" + pov_number(s.contraction(i)) + ")";
  };
  const auto lower = [&](int i) { return id + "_l" + std::to_string(i) + "(" + cell + ")"; };
  const auto name = [&](const char* kind, int i, int k) {
    return id + "_" + kind + std::to_string(i) + "_" + std::to_string(k);
  };
  std::ostringstream os;
  os << "// geometric distance: the ε-frontier of radius " << pov_number(half_epsilon) << " within "
     << deepest << " levels, depth first from a greedy bound\n";
  // Lower bound of child i of a cell: ‖x − W(w_i(c))‖ − r·s_i.
  for (int i = 0; i < n; ++i) {
    const Vec3 c = s.map(i).apply(B.center);
    os << "#declare " << id << "_l" << i << " = function(" << cell << ") { (asp_len3((x - "
       << row_times(0, c, true) << "), (y - " << row_times(1, c, true) << "), (z - "
       << row_times(2, c, true) << ")) - (p_r*" << pov_number(s.contraction(i)) << ")) }\n";
  }
  // Per list of children at level k (shared by the parents that have it: all of them for
  // a plain IFS): the fold over the children, min(p_u, their frontier minimum), and the
  // greedy step into the nearest child (p_m: that child's lower bound, the minimum).
  // Declared when first needed; returns the functions' tag.
  std::map<std::pair<std::vector<int>, int>, std::string> parent_tags;
  const auto parent_functions = [&](int j, int k) {
    const std::vector<int> kids = maps_after(s, j);
    auto [it, fresh] = parent_tags.try_emplace(
        {kids, k}, std::to_string(parent_tags.size()) + "_" + std::to_string(k));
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
      greedy = greedy.empty()
                   ? enter
                   : "select((p_m - " + lower(kids[q]) + "), " + greedy + ", " + enter + ")";
    }
    os << "#declare " << id << "_f" << tag << " = function(" << cell << ", p_u) { " << fold
       << " }\n";
    os << "#declare " << id << "_gm" << tag << " = function(" << cell << ", p_m) { " << greedy
       << " }\n";
    os << "#declare " << id << "_n" << tag << " = function(" << cell << ") { " << nearest << " }\n";
    return tag;
  };
  // A cell with lower bound p_l: a frontier ball (radius ≤ ε/2) gives p_l, others `deeper`.
  const auto unless_frontier = [&](const std::string& deeper) {
    return "select((p_r - " + pov_number(half_epsilon) + "), p_l, p_l, " + deeper + ")";
  };
  // Levels from the deepest up, so that every function is declared before its callers.
  for (int k = written ? 0 : deepest; k >= 1; --k) {
    for (int i = 0; i < n; ++i) {
      // Cell (i, k) with lower bound p_l < p_u: its fold (or p_l at the deepest level).
      std::string inner = "p_l", greedy = "p_l";
      if (k < deepest) {
        const std::string tag = parent_functions(i, k);
        inner = unless_frontier(id + "_f" + tag + "(" + cell + ", p_u)");
        greedy = unless_frontier(id + "_gm" + tag + "(" + cell + ", " + id + "_n" + tag + "(" +
                                 cell + "))");
      }
      os << "#declare " << name("c", i, k) << " = function(" << cell << ", p_u, p_l) { " << inner
         << " }\n";
      os << "#declare " << name("g", i, k) << " = function(" << cell << ", p_l) { " << greedy
         << " }\n";
      // Entering child i of a parent cell: pruned unless its ball is nearer than the best.
      os << "#declare " << name("v", i, k) << " = function(" << cell
         << ", p_u, p_l) { select((p_l - p_u), " << name("c", i, k) << "(" << child_cell(i)
         << ", p_u, p_l), p_u) }\n";
      os << "#declare " << name("e", i, k) << " = function(" << cell << ", p_u) { "
         << name("v", i, k) << "(" << cell << ", p_u, " << lower(i) << ") }\n";
    }
  }
  if (!written) {
    const std::string root = parent_functions(-1, 0);
    const std::string identity =
        "x, y, z, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, " + pov_number(B.radius);
    os << "#declare " << id << "_from = function(" << cell << ") { " << id << "_f" << root << "("
       << cell << ", " << id << "_gm" << root << "(" << cell << ", " << id << "_n" << root << "("
       << cell << "))) }\n";
    os << "#declare " << id << " = function(x, y, z) { " << id << "_from(" << identity << ") }\n";
    w.require(key, os.str());
  }
  // A primitive narrowed to a box (region pruning) searches from its seed cells, starting
  // from the frontier ball nearest the box's centre, as the C++ search does there.
  const DistanceSeeds* seeds = distance_seeds_of(p);
  const auto seedable = [&] {
    if (!seeds || !seeds->warm) return false;
    for (const HierarchyCell& c : seeds->cells)
      if (c.level < 1 || c.level > deepest || c.last < 0) return false;
    return true;
  };
  if (seedable()) {
    const std::string fold_id = w.fresh_name(id + "_s");
    std::ostringstream seeded;
    const auto to_centre = [](Vec3 centre) {
      return "(x - " + pov_number(centre.x) + "), (y - " + pov_number(centre.y) + "), (z - " +
             pov_number(centre.z) + ")";
    };
    // Each seed's cell (its map and radius as arguments) and its lower bound at the point.
    std::vector<std::string> seed_cells, seed_lower;
    for (const HierarchyCell& c : seeds->cells) {
      std::string args = "x, y, z";
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) args += ", " + pov_number(c.w.m(r, k));
      for (int r = 0; r < 3; ++r) args += ", " + pov_number(c.w.t[r]);
      seed_cells.push_back(args + ", " + pov_number(c.radius));
      seed_lower.push_back("(asp_len3(" + to_centre(c.w.apply(B.center)) + ") - " +
                           pov_number(c.radius) + ")");
    }
    // The first bound: a greedy descent from the seed nearest the point (a frontier ball, so
    // an upper bound), or the ball nearest the box's centre if that is nearer; without a close
    // one the depth-first fold below would visit thousands of cells.
    std::string nearest, greedy;
    for (std::size_t k = 0; k < seed_lower.size(); ++k)
      nearest = nearest.empty() ? seed_lower[k] : "asp_min(" + nearest + ", " + seed_lower[k] + ")";
    for (std::size_t k = seed_lower.size(); k-- > 0;) {
      const HierarchyCell& c = seeds->cells[k];
      const std::string enter = name("g", c.last, c.level) + "(" + seed_cells[k] + ", p_m)";
      greedy = greedy.empty()
                   ? enter
                   : "select((p_m - " + seed_lower[k] + "), " + greedy + ", " + enter + ")";
    }
    seeded << "#declare " << fold_id << "_n = function(x, y, z) { " << nearest << " }\n";
    seeded << "#declare " << fold_id << "_g = function(x, y, z, p_m) { " << greedy << " }\n";
    std::string fold = "asp_min((asp_len3(" + to_centre(seeds->ball.center) + ") - " +
                       pov_number(seeds->ball.radius) + "), " + fold_id + "_g(x, y, z, " + fold_id +
                       "_n(x, y, z)))";
    for (std::size_t k = 0; k < seed_cells.size(); ++k) {
      const HierarchyCell& c = seeds->cells[k];
      fold = fold_id + "_seed(" + seed_cells[k] + ", " + fold + ", " + seed_lower[k] + ", " +
             std::to_string(c.last * (deepest + 1) + c.level) + ")";
    }
    // One dispatcher on the seed's (map, level), so the fold stays a chain of calls: the
    // keys in ascending order, each tried only once the smaller ones are passed.
    std::set<int> keys;
    for (const HierarchyCell& c : seeds->cells) keys.insert(c.last * (deepest + 1) + c.level);
    std::string dispatch = "p_u";
    for (auto it = keys.rbegin(); it != keys.rend(); ++it)
      dispatch = "select((p_which - " + std::to_string(*it) + "), p_u, " +
                 name("c", *it / (deepest + 1), *it % (deepest + 1)) + "(" + cell +
                 ", p_u, p_l), " + dispatch + ")";
    seeded << "#declare " << fold_id << "_seedc = function(" << cell << ", p_u, p_l, p_which) { "
           << dispatch << " }\n";
    seeded << "#declare " << fold_id << "_seed = function(" << cell
           << ", p_u, p_l, p_which) { select((p_l - p_u), " << fold_id << "_seedc(" << cell
           << ", p_u, p_l, p_which), p_u) }\n";
    seeded << "#declare " << fold_id << " = function(x, y, z) { " << fold << " }\n";
    w.add_declaration(seeded.str());
    return fold_id + "(x, y, z)";
  }
  return id + "(x, y, z)";
}

}  // namespace

PovPrimitiveWriter pov_primitive_writer(std::string_view name) {
  static const std::map<std::string, PovPrimitiveWriter, std::less<>> writers{
      {"gradient_noise", gradient_noise},
      {"cellular", cellular},
      {"escape", escape_chain},
      {"ifs_distance", distance_chain},
  };
  const auto it = writers.find(name);
  return it == writers.end() ? nullptr : it->second;
}

}  // namespace asperity
