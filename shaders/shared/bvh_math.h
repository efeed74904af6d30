// Ray-box and ray-triangle tests of the BVH traversal, one definition for the kernel
// (shaders/raycast.comp) and the CPU reference (engine/core/bvh.cpp), which runs them in float.
//
// Triangles: the watertight test of Woop, Benthin and Wald (JCGT 2013). The ray is sheared so it
// runs along +z; each vertex is transformed the same way whichever triangle it belongs to, and the
// edge functions of a shared edge are exact negatives of each other (the products are computed in
// the same order; `VC_PRECISE` stops the GLSL compiler from fusing them into FMAs, which would
// break that), so a ray through an edge or a vertex of a closed mesh hits at least one of the
// triangles that meet there. Double-sided (no culling); hits with t in (t_min, t_max).
// Boxes: the slab test with t_max scaled by 1 + 2 gamma(3) (Ize 2013, pbrt), so rounding never
// culls a box the ray touches.
#ifndef VIRCAM_BVH_MATH_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_BVH_MATH_GLSL_GUARD
#endif

struct WoopRay {
  int kx;
  int ky;
  int kz;
  real sx;
  real sy;
  real sz;
};

VC_INLINE real vc_comp(real3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

// Per ray: kz is the axis of the largest |dir| component, kx and ky the other two (swapped when
// dir[kz] < 0 to keep the winding); the shear takes dir to (0, 0, 1).
VC_INLINE WoopRay woop_setup(real3 dir) {
  real ax = abs(dir.x);
  real ay = abs(dir.y);
  real az = abs(dir.z);
  WoopRay r;
  r.kz = (ax > ay && ax > az) ? 0 : (ay > az ? 1 : 2);
  r.kx = r.kz == 2 ? 0 : r.kz + 1;
  r.ky = r.kx == 2 ? 0 : r.kx + 1;
  real dz = vc_comp(dir, r.kz);
  if (dz < real(0)) {
    int t = r.kx;
    r.kx = r.ky;
    r.ky = t;
  }
  r.sx = vc_comp(dir, r.kx) / dz;
  r.sy = vc_comp(dir, r.ky) / dz;
  r.sz = real(1) / dz;
  return r;
}

// Closest-hit candidate: true and t, barycentrics (u, v) of vertices 1 and 2 when the ray hits
// the triangle (a, b, c) with t in (t_min, t_max); woop_intersect_rel takes the vertices relative
// to the ray's origin (A = a - org, ...).
VC_INLINE bool woop_intersect_rel(WoopRay r, real3 A, real3 B, real3 C, real t_min, real t_max,
                              VC_OUT(real) t, VC_OUT(real) u, VC_OUT(real) v) {
  real Az = vc_comp(A, r.kz);
  real Bz = vc_comp(B, r.kz);
  real Cz = vc_comp(C, r.kz);
  VC_PRECISE real Ax = vc_comp(A, r.kx) - r.sx * Az;
  VC_PRECISE real Ay = vc_comp(A, r.ky) - r.sy * Az;
  VC_PRECISE real Bx = vc_comp(B, r.kx) - r.sx * Bz;
  VC_PRECISE real By = vc_comp(B, r.ky) - r.sy * Bz;
  VC_PRECISE real Cx = vc_comp(C, r.kx) - r.sx * Cz;
  VC_PRECISE real Cy = vc_comp(C, r.ky) - r.sy * Cz;
  VC_PRECISE real U = Cx * By - Cy * Bx;
  VC_PRECISE real V = Ax * Cy - Ay * Cx;
  VC_PRECISE real W = Bx * Ay - By * Ax;
  bool outside = (U < real(0) || V < real(0) || W < real(0)) && (U > real(0) || V > real(0) || W > real(0));
  real det = U + V + W;
  real T = (U * (r.sz * Az) + V * (r.sz * Bz)) + W * (r.sz * Cz);
  // t = T / det, compared without dividing: det's sign flips the inequalities.
  real sgn = det < real(0) ? real(-1) : real(1);
  bool in_range = sgn * T > t_min * abs(det) && sgn * T < t_max * abs(det);
  bool ok = !outside && det != real(0) && in_range;
  real inv = ok ? real(1) / det : real(0);
  t = T * inv;
  u = V * inv;
  v = W * inv;
  return ok;
}
VC_INLINE bool woop_intersect(WoopRay r, real3 org, real3 a, real3 b, real3 c, real t_min, real t_max,
                              VC_OUT(real) t, VC_OUT(real) u, VC_OUT(real) v) {
  return woop_intersect_rel(r, a - org, b - org, c - org, t_min, t_max, t, u, v);
}

// min and max as selects: one instruction each on x86 (minps/maxps), where GLSL's min/max compile
// to three on lavapipe (a NaN check and a blend); no NaN reaches the slab test (safe_inverse).
VC_INLINE real vc_min_(real a, real b) { return a < b ? a : b; }
VC_INLINE real vc_max_(real a, real b) { return a > b ? a : b; }

// Entry distance of the ray into the box [lo, hi] if it enters before t_max (and leaves after 0);
// box_hit_rel takes the box relative to the ray's origin (t0 = lo - org, t1 = hi - org), so rays
// that share an origin share that subtraction (shaders/bvh_traverse.glsl's packets).
VC_INLINE bool box_hit_rel(real3 t0, real3 t1, real3 inv_dir, real t_max, VC_OUT(real) t_near) {
  real tx0 = t0.x * inv_dir.x;
  real tx1 = t1.x * inv_dir.x;
  real ty0 = t0.y * inv_dir.y;
  real ty1 = t1.y * inv_dir.y;
  real tz0 = t0.z * inv_dir.z;
  real tz1 = t1.z * inv_dir.z;
  real tn = vc_max_(vc_max_(vc_min_(tx0, tx1), vc_min_(ty0, ty1)), vc_min_(tz0, tz1));
  real tf = vc_min_(vc_min_(vc_max_(tx0, tx1), vc_max_(ty0, ty1)), vc_max_(tz0, tz1));
  tf *= real(1) + real(6) * epsilon_(real(0));  // 1 + 2 gamma(3), gamma(n) = n eps/2 / (1 - n eps/2)
  t_near = tn;
  return tn <= tf && tf >= real(0) && tn <= t_max;
}
VC_INLINE bool box_hit(real3 lo, real3 hi, real3 org, real3 inv_dir, real t_max, VC_OUT(real) t_near) {
  return box_hit_rel(lo - org, hi - org, inv_dir, t_max, t_near);
}

// A BVH4 child's box plane (shaders/shared/bvh_layout.h): origin + q * step, step a power of two,
// so the product is exact and the sum the only rounding (the same with or without FMA); the
// builder checks that the rounded plane lies outside the child's box.
VC_INLINE real bvh_plane(real origin, real step, uint32_t q) { return origin + real(q) * step; }

// 1 / d per component, with zero components replaced by a tiny value of the same sign, so the
// slab test never multiplies 0 by infinity.
VC_INLINE real3 safe_inverse(real3 d) {
  real e = real(1e-30);
  real x = abs(d.x) < e ? (d.x < real(0) ? -e : e) : d.x;
  real y = abs(d.y) < e ? (d.y < real(0) ? -e : e) : d.y;
  real z = abs(d.z) < e ? (d.z < real(0) ? -e : e) : d.z;
  return real3(real(1) / x, real(1) / y, real(1) / z);
}

#endif
