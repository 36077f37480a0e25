// The batch noise kernel, included once per instruction set by noise_batch.cpp inside a
// namespace of its own and a `#pragma GCC target` region, with ASPERITY_LANES lanes (the
// register width). Everything here is compiled for that target: no templates or library
// functions are instantiated (they would be shared with other translation units under one
// name and could hand an older CPU an instruction it lacks); the scalar fallback is
// scalar_noise(), defined outside for the baseline. No lambdas either: a lambda is a function
// of its own and would not be built for the target.

constexpr std::size_t kLanes = ASPERITY_LANES;
using F = float __attribute__((vector_size(kLanes * sizeof(float))));
using I = std::int32_t __attribute__((vector_size(kLanes * sizeof(std::int32_t))));

// Lane selection by masks (all ones or zero per lane, as comparisons give): written as bit
// operations because GCC scalarizes the vector ?: on these types.
ASPERITY_INLINE F pick(I mask, F a, F b) { return (F)(((I)a & mask) | ((I)b & ~mask)); }
ASPERITY_INLINE I pick(I mask, I a, I b) { return (a & mask) | (b & ~mask); }

// v mod 289 in [0, 289) for |v| < 2^24: the quotient through float is off by at most one
// (relative error 2^-23 of a quotient below 2^16), which the two corrections absorb.
ASPERITY_INLINE I mod289(I v) {
  const I q = __builtin_convertvector(__builtin_convertvector(v, F) * (1.0f / 289.0f), I);
  I r = v - q * 289;
  r += 289 & (r >> 31);                   // r < 0: + 289
  return r - (289 & ~((r - 289) >> 31));  // r ≥ 289: − 289
}
// noise_detail::permute for 0 ≤ a < 578: (34a + 1)·a < 2^24.
ASPERITY_INLINE I permute(I a) { return mod289((34 * a + 1) * a); }

ASPERITY_INLINE F grad(I h, F dx, F dy, F dz) {
  const F u = pick(h < 8, dx, dy);
  const F v = pick(h < 4, dy, pick((h == 12) | (h == 14), dx, dz));
  // h & 1, h & 2: flip the sign bit of u, v
  const I sign_u = (h & 1) << 31, sign_v = (h & 2) << 30;
  return (F)((I)u ^ sign_u) + (F)((I)v ^ sign_v);
}
// (reduced + shift) mod 289, for a sum below 578
ASPERITY_INLINE I wrap(I v) { return v - (289 & ~((v - 289) >> 31)); }
ASPERITY_INLINE F corner(I pxy, I zc, F dx, F dy, F dz) {
  return grad(permute(pxy + zc) & 15, dx, dy, dz);
}
ASPERITY_INLINE F fade(F t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }
ASPERITY_INLINE F lerp(F t, F a, F b) { return a + t * (b - a); }

// floor of lanes with |a| < 2^23, as noise_detail::floor_exact: truncate, step down where
// that rounded up, keep the sign of a zero. Returns the float floor and its integer.
ASPERITY_INLINE F floor_small(F a, I& as_int) {
  const I t = __builtin_convertvector(a, I);
  const F tf = __builtin_convertvector(t, F);
  as_int = t + (tf > a);  // −1 where truncation went up
  const F f = __builtin_convertvector(as_int, F);
  // f == 0: copysign(0, a) (vector casts reinterpret the bits)
  const I sign = (I)a & std::int32_t(0x80000000u);
  return (F)pick(f == 0.0f, sign, (I)f);
}

ASPERITY_INLINE bool all_small(F x, F y, F z) {
  // |v| < 2^23 in every lane (false for NaN): the integer path is exact there.
  const F limit = F{} + 8388608.0f;
  const I ok = (x < limit) & (x > -limit) & (y < limit) & (y > -limit) & (z < limit) & (z > -limit);
  for (std::size_t i = 0; i < kLanes; ++i)
    if (!ok[i]) return false;
  return true;
}

ASPERITY_INLINE F noise_lanes(F x, F y, F z, LatticeShift s) {
  I ix, iy, iz;
  const F fx = x - floor_small(x, ix), fy = y - floor_small(y, iy), fz = z - floor_small(z, iz);
  const I x0 = wrap(mod289(ix) + s.x), x1 = wrap(mod289(ix + 1) + s.x);
  const I y0 = wrap(mod289(iy) + s.y), y1 = wrap(mod289(iy + 1) + s.y);
  const I z0 = wrap(mod289(iz) + s.z), z1 = wrap(mod289(iz + 1) + s.z);
  const I px0 = permute(x0), px1 = permute(x1);
  const I p00 = permute(px0 + y0), p01 = permute(px0 + y1);
  const I p10 = permute(px1 + y0), p11 = permute(px1 + y1);
  const F gx = fx - 1.0f, gy = fy - 1.0f, gz = fz - 1.0f;
  const F n000 = corner(p00, z0, fx, fy, fz), n100 = corner(p10, z0, gx, fy, fz);
  const F n010 = corner(p01, z0, fx, gy, fz), n110 = corner(p11, z0, gx, gy, fz);
  const F n001 = corner(p00, z1, fx, fy, gz), n101 = corner(p10, z1, gx, fy, gz);
  const F n011 = corner(p01, z1, fx, gy, gz), n111 = corner(p11, z1, gx, gy, gz);
  const F u = fade(fx), v = fade(fy), w = fade(fz);
  const F nx00 = lerp(u, n000, n100), nx10 = lerp(u, n010, n110);
  const F nx01 = lerp(u, n001, n101), nx11 = lerp(u, n011, n111);
  const F nxy0 = lerp(v, nx00, nx10), nxy1 = lerp(v, nx01, nx11);
  return lerp(w, nxy0, nxy1);
}

void noise_batch(const float* x, const float* y, const float* z, float* out, std::size_t n,
                 LatticeShift shift) {
  for (std::size_t start = 0; start < n; start += kLanes) {
    const std::size_t m = n - start < kLanes ? n - start : kLanes;
    F vx{}, vy{}, vz{};  // a short last group is padded with zeros
    __builtin_memcpy(&vx, x + start, m * sizeof(float));
    __builtin_memcpy(&vy, y + start, m * sizeof(float));
    __builtin_memcpy(&vz, z + start, m * sizeof(float));
    if (all_small(vx, vy, vz)) {
      const F r = noise_lanes(vx, vy, vz, shift);
      __builtin_memcpy(out + start, &r, m * sizeof(float));
    } else {  // huge, infinite or NaN coordinates somewhere: the scalar definition
      for (std::size_t i = 0; i < m; ++i) out[start + i] = scalar_noise(vx[i], vy[i], vz[i], shift);
    }
  }
}

// ---- dual numbers: gradient_noise<Dual> in double lanes -------------------------------------
// Half as many lanes as floats in the same registers. Each operation is Dual's (math/dual.h)
// written out on the four components, constants included as duals with zero derivatives
// (adding one turns a −0 component into +0, as the scalar code does), so every lane gets
// the scalar result's bits.

constexpr std::size_t kDualLanes = kLanes / 2;
using D = double __attribute__((vector_size(kDualLanes * sizeof(double))));
using L = std::int64_t __attribute__((vector_size(kDualLanes * sizeof(std::int64_t))));
using J = std::int32_t __attribute__((vector_size(kDualLanes * sizeof(std::int32_t))));
using G = float __attribute__((vector_size(kDualLanes * sizeof(float))));

struct DV {
  D v, x, y, z;  // value and gradient
};

ASPERITY_INLINE D pick(L mask, D a, D b) { return (D)(((L)a & mask) | ((L)b & ~mask)); }
ASPERITY_INLINE DV pick(L mask, DV a, DV b) {
  return {pick(mask, a.v, b.v), pick(mask, a.x, b.x), pick(mask, a.y, b.y), pick(mask, a.z, b.z)};
}
ASPERITY_INLINE L widen(J mask) { return __builtin_convertvector(mask, L); }
ASPERITY_INLINE J pick(J mask, J a, J b) { return (a & mask) | (b & ~mask); }

ASPERITY_INLINE DV constant(double c) { return {D{} + c, D{}, D{}, D{}}; }
ASPERITY_INLINE DV add(DV a, DV b) { return {a.v + b.v, a.x + b.x, a.y + b.y, a.z + b.z}; }
ASPERITY_INLINE DV sub(DV a, DV b) { return {a.v - b.v, a.x - b.x, a.y - b.y, a.z - b.z}; }
ASPERITY_INLINE DV neg(DV a) { return {-a.v, -a.x, -a.y, -a.z}; }
ASPERITY_INLINE DV mul(DV a, DV b) {
  return {a.v * b.v, a.x * b.v + b.x * a.v, a.y * b.v + b.y * a.v, a.z * b.v + b.z * a.v};
}

// As mod289 and the others above, on the half-width integer lanes.
ASPERITY_INLINE J mod289(J v) {
  const J q = __builtin_convertvector(__builtin_convertvector(v, G) * (1.0f / 289.0f), J);
  J r = v - q * 289;
  r += 289 & (r >> 31);
  return r - (289 & ~((r - 289) >> 31));
}
ASPERITY_INLINE J permute(J a) { return mod289((34 * a + 1) * a); }
ASPERITY_INLINE J wrap(J v) { return v - (289 & ~((v - 289) >> 31)); }

// noise_detail::floor_exact for lanes with |a| < 2^23: the double floor and its integer.
ASPERITY_INLINE D floor_small(D a, J& as_int) {
  const J t = __builtin_convertvector(a, J);
  const D tf = __builtin_convertvector(t, D);
  as_int = t + __builtin_convertvector(tf > a, J);  // −1 where truncation went up
  const D f = __builtin_convertvector(as_int, D);
  const L sign = (L)a & std::int64_t(0x8000000000000000ull);
  return (D)pick(f == 0.0, (D)sign, f);
}

ASPERITY_INLINE bool all_small(D x, D y, D z) {
  const D limit = D{} + 8388608.0;
  const L ok = (x < limit) & (x > -limit) & (y < limit) & (y > -limit) & (z < limit) & (z > -limit);
  for (std::size_t i = 0; i < kDualLanes; ++i)
    if (!ok[i]) return false;
  return true;
}

// noise_detail::grad on duals: u is dx for h < 8, else dy; v is dy for h < 4, dx for h = 12
// or 14, else dz; h & 1 negates u, h & 2 negates v.
ASPERITY_INLINE DV grad(J h, DV dx, DV dy, DV dz) {
  const DV u = pick(widen(h < 8), dx, dy);
  const DV v = pick(widen(h < 4), dy, pick(widen((h == 12) | (h == 14)), dx, dz));
  const DV su = pick(widen((h & 1) != 0), neg(u), u);
  const DV sv = pick(widen((h & 2) != 0), neg(v), v);
  return add(su, sv);
}
ASPERITY_INLINE DV corner(J pxy, J zc, DV dx, DV dy, DV dz) {
  return grad(permute(pxy + zc) & 15, dx, dy, dz);
}
ASPERITY_INLINE DV fade(DV t) {
  const DV inner = add(mul(t, sub(mul(t, constant(6)), constant(15))), constant(10));
  return mul(mul(mul(t, t), t), inner);
}
ASPERITY_INLINE DV lerp(DV t, DV a, DV b) { return add(a, mul(t, sub(b, a))); }

ASPERITY_INLINE DV noise_dual_lanes(DV x, DV y, DV z, LatticeShift s) {
  J ix, iy, iz;
  const DV fx = sub(x, {floor_small(x.v, ix), D{}, D{}, D{}});
  const DV fy = sub(y, {floor_small(y.v, iy), D{}, D{}, D{}});
  const DV fz = sub(z, {floor_small(z.v, iz), D{}, D{}, D{}});
  const J x0 = wrap(mod289(ix) + s.x), x1 = wrap(mod289(ix + 1) + s.x);
  const J y0 = wrap(mod289(iy) + s.y), y1 = wrap(mod289(iy + 1) + s.y);
  const J z0 = wrap(mod289(iz) + s.z), z1 = wrap(mod289(iz + 1) + s.z);
  const J px0 = permute(x0), px1 = permute(x1);
  const J p00 = permute(px0 + y0), p01 = permute(px0 + y1);
  const J p10 = permute(px1 + y0), p11 = permute(px1 + y1);
  const DV one = constant(1);
  const DV gx = sub(fx, one), gy = sub(fy, one), gz = sub(fz, one);
  const DV n000 = corner(p00, z0, fx, fy, fz), n100 = corner(p10, z0, gx, fy, fz);
  const DV n010 = corner(p01, z0, fx, gy, fz), n110 = corner(p11, z0, gx, gy, fz);
  const DV n001 = corner(p00, z1, fx, fy, gz), n101 = corner(p10, z1, gx, fy, gz);
  const DV n011 = corner(p01, z1, fx, gy, gz), n111 = corner(p11, z1, gx, gy, gz);
  const DV u = fade(fx), v = fade(fy), w = fade(fz);
  const DV nx00 = lerp(u, n000, n100), nx10 = lerp(u, n010, n110);
  const DV nx01 = lerp(u, n001, n101), nx11 = lerp(u, n011, n111);
  const DV nxy0 = lerp(v, nx00, nx10), nxy1 = lerp(v, nx01, nx11);
  return lerp(w, nxy0, nxy1);
}

ASPERITY_INLINE DV load(const Dual* p, std::size_t m) {
  DV r{D{}, D{}, D{}, D{}};  // a short last group is padded with zeros
  for (std::size_t i = 0; i < m; ++i)
    r.v[i] = p[i].v, r.x[i] = p[i].d.x, r.y[i] = p[i].d.y, r.z[i] = p[i].d.z;
  return r;
}

void noise_dual_batch(const Dual* x, const Dual* y, const Dual* z, Dual* out, std::size_t n,
                      LatticeShift shift) {
  for (std::size_t start = 0; start < n; start += kDualLanes) {
    const std::size_t m = n - start < kDualLanes ? n - start : kDualLanes;
    const DV vx = load(x + start, m), vy = load(y + start, m), vz = load(z + start, m);
    if (all_small(vx.v, vy.v, vz.v)) {
      const DV r = noise_dual_lanes(vx, vy, vz, shift);
      for (std::size_t i = 0; i < m; ++i) {
        Dual& o = out[start + i];
        o.v = r.v[i], o.d.x = r.x[i], o.d.y = r.y[i], o.d.z = r.z[i];
      }
    } else {  // huge, infinite or NaN coordinates somewhere: the scalar definition
      for (std::size_t i = 0; i < m; ++i)
        out[start + i] = scalar_noise(x[start + i], y[start + i], z[start + i], shift);
    }
  }
}

// ---- cellular noise: cellular_distances (cellular.h) in double lanes ---------------------------
// Its integers and doubles lane by lane, in its order, squares and all.

ASPERITY_INLINE D cellular_offset(J h) {
  return __builtin_convertvector(h, D) * kCellularScale + kCellularMargin;
}

ASPERITY_INLINE void cellular_lanes(D x, D y, D z, LatticeShift s, D& f1, D& f2) {
  J ix, iy, iz;
  const D fx = floor_small(x, ix), fy = floor_small(y, iy), fz = floor_small(z, iz);
  // The block's lattice coordinates, reduced and shifted as the scalar hash takes them.
  J hx[3], hy[3], hz[3];
  for (int a = 0; a < 3; ++a) {
    hx[a] = wrap(mod289(ix + (a - 1)) + s.x);
    hy[a] = wrap(mod289(iy + (a - 1)) + s.y);
    hz[a] = wrap(mod289(iz + (a - 1)) + s.z);
  }
  D near1 = D{} + kCellularStart * kCellularStart, near2 = near1;
  for (int a = 0; a < 3; ++a) {
    const D cx = fx + double(a - 1);
    const J px = permute(hx[a]);
    for (int b = 0; b < 3; ++b) {
      const D cy = fy + double(b - 1);
      const J pxy = permute(px + hy[b]);
      for (int c = 0; c < 3; ++c) {
        const D cz = fz + double(c - 1);
        const J h = permute(pxy + hz[c]);
        const D dx = x - (cx + cellular_offset(h));
        const D dy = y - (cy + cellular_offset(permute(h + 1)));
        const D dz = z - (cz + cellular_offset(permute(h + 2)));
        const D d = (dx * dx + dy * dy) + dz * dz;
        // f2 = min(f2, max(f1, d)), f1 = min(f1, d), on squares
        const D high = pick(near1 > d, near1, d);
        near2 = pick(near2 < high, near2, high);
        near1 = pick(near1 < d, near1, d);
      }
    }
  }
  for (std::size_t i = 0; i < kDualLanes; ++i)
    f1[i] = __builtin_sqrt(near1[i]), f2[i] = __builtin_sqrt(near2[i]);
}

void cellular_batch(const float* x, const float* y, const float* z, float* out, std::size_t n,
                    LatticeShift shift, bool gap) {
  for (std::size_t start = 0; start < n; start += kDualLanes) {
    const std::size_t m = n - start < kDualLanes ? n - start : kDualLanes;
    D vx{}, vy{}, vz{};  // a short last group is padded with zeros
    for (std::size_t i = 0; i < m; ++i)
      vx[i] = x[start + i], vy[i] = y[start + i], vz[i] = z[start + i];
    if (all_small(vx, vy, vz)) {
      D f1{}, f2{};
      cellular_lanes(vx, vy, vz, shift, f1, f2);
      const D r = gap ? f2 - f1 : f1;
      for (std::size_t i = 0; i < m; ++i) out[start + i] = static_cast<float>(r[i]);
    } else {  // huge, infinite or NaN coordinates somewhere: the scalar definition
      for (std::size_t i = 0; i < m; ++i)
        out[start + i] = scalar_cellular(vx[i], vy[i], vz[i], shift, gap);
    }
  }
}
