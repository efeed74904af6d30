// The antialiased remap's filter plan (Interp "aa"), shared by the kernel (shaders/remap.comp)
// and the CPU reference (engine/ops/remap_cpu.cpp) so both choose the same probes.
//
// An output pixel covers, in the input image, about the parallelogram spanned by
//   a = d px_in / d x_out,  b = d px_in / d y_out   (level-0 input pixels per output pixel),
// centred on the pixel centre's position; what a camera's pixel records is the box average over
// it. The filter approximates that box by rows of trilinear probes of the input's mip pyramid
// along a and b, chosen so that along each side the filter's variance equals the box's
// (l^2 / 12 for a side l input pixels long), which is what sets blur against aliasing:
//   - a probe at mip level l (a 2^l box, then bilinear: a 2^l tent) has variance 4^l / 4 along
//     any axis; trilinear between levels l and l + 1 at weight t has 4^l (1 + 3 t) / 4, so the
//     weight is chosen linear in the wanted variance v_p = S^2 / 4;
//   - S is set by the shorter side ls: n_s = floor(ls / sqrt(3)) probes across it (1 or 2), so
//     S^2 = (ls / n_s)^2 / 3 (then n_s probes with v_p exactly fill that side), and at least 1
//     (level 0) and (longer side / AA_MAX_PROBES)^2 / 3 (so the longer side needs at most
//     AA_MAX_PROBES probes);
//   - along each side, n probes d apart add d^2 (n^2 - 1) / 12 to v_p: the fewest n whose
//     spacing d stays within sqrt(12 v_p) (no gaps between probes), and d solving
//     v_p + d^2 (n^2 - 1) / 12 = l^2 / 12; a side shorter than that is one probe (l^2 / 12 <= v_p:
//     it gets v_p, the least this level has).
// A footprint under sqrt(3) input pixels on both sides (no or little minification) is thus one
// probe at level 0: exactly bilinear. Mip level l is the 2x2 box average of level l - 1
// (engine/ops/remap.h), its pixel (i, j) covering level-0 pixels [2^l i, 2^l (i + 1)), so a
// level-0 position p is p / 2^l there.
#ifndef VIRCAM_AA_FILTER_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_AA_FILTER_GLSL_GUARD

#endif

#define AA_MAX_PROBES 8

// One side of the footprint, l input pixels long, at probe variance vp: the probe count n and
// the spacing as a fraction f of the side (probe k of n sits at (k - (n - 1) / 2) f along it).
VC_INLINE void aa_side(real l, real vp, int cap, VC_OUT(int) n, VC_OUT(real) f) {
  real v = l * l * real(1.0 / 12.0) - vp;  // the variance the probes' spread must add
  // ceil(sqrt(1 + v / vp)) without ceil (not in the shim), less a little for exact integers
  int want = int(-floor(real(1e-4) - sqrt(real(1) + max(v, real(0)) / vp)));
  n = clamp(want, 1, cap);
  real d = n > 1 ? sqrt(real(12) * max(v, real(0)) / real(n * n - 1)) : real(0);
  f = l > real(0) ? d / l : real(0);
}

// The probes of an output pixel with footprint (a, b): na probes along the footprint's major
// axis, sa apart, times nb along its minor axis, sb apart (probe (i, j) at
// p + (i - (na - 1) / 2) sa + (j - (nb - 1) / 2) sb), at mip level lod = l0 + t (trilinear
// between levels l0 and l0 + 1, weight t).
// The axes are the principal axes of the parallelogram's covariance (a a^T + b b^T) / 12, the
// singular vectors of the Jacobian: a sheared parallelogram (a and b long, but nearly parallel)
// is a thin footprint, which its side lengths would not say.
VC_INLINE void aa_plan(real2 a, real2 b, int levels, VC_OUT(int) na, VC_OUT(int) nb, VC_OUT(real2) sa,
                       VC_OUT(real2) sb, VC_OUT(real) lod) {
  real m00 = a.x * a.x + b.x * b.x;
  real m11 = a.y * a.y + b.y * b.y;
  real m01 = a.x * a.y + b.x * b.y;
  real half_tr = real(0.5) * (m00 + m11);
  real root = sqrt(real(0.25) * (m00 - m11) * (m00 - m11) + m01 * m01);
  real l_major0 = sqrt(half_tr + root);
  real l_minor0 = sqrt(max(half_tr - root, real(0)));
  real angle = real(0.5) * atan2_(real(2) * m01, m00 - m11);
  real2 e_major = real2(cos(angle), sin(angle));
  real2 e_minor = real2(-e_major.y, e_major.x);
  // The major axis is cut to AA_MAX_PROBES times the minor (and sqrt(3)): the parallelogram is
  // a first-order footprint, and where it is that elongated (a pixel at or next to an equirect's
  // pole, whose footprint wraps around it, or whose difference crossed it) it is no longer the
  // pixel's footprint; the cut keeps such pixels sharp rather than grey.
  real lb = l_minor0;
  real la = min(l_major0, real(AA_MAX_PROBES) * max(lb, real(1.7320508075688772)));
  real ns = clamp(floor(lb * real(0.57735026918962576)), real(1), real(2));
  real s2 = max(real(1), max(lb * lb / (real(3) * ns * ns),
                             la * la / (real(3) * real(AA_MAX_PROBES) * real(AA_MAX_PROBES))));
  // l0 = floor(log2(S^2) / 2), and the weight whose variance is S^2 / 4; the coarsest level
  // caps it (its variance is then what the probes have).
  int l0 = min(int(floor(log2(s2) * real(0.5))), levels - 1);
  real scale = real(1 << (2 * l0));  // 4^l0
  real t = clamp((s2 / scale - real(1)) * real(1.0 / 3.0), real(0), real(1));
  bool top = l0 >= levels - 1;
  t = top ? real(0) : min(t, real(0.99999));
  lod = real(l0) + t;
  real vp = scale * (real(1) + real(3) * t) * real(0.25);
  real fa;
  real fb;
  aa_side(la, vp, AA_MAX_PROBES, na, fa);
  aa_side(lb, vp, 2, nb, fb);
  sa = e_major * (fa * la);
  sb = e_minor * (fb * lb);
}

// A probe position brought back into the image before its taps are fetched (a probe may land
// far outside when the footprint is large): an equirect's position past a pole is reflected
// across it and turned by half a turn, then wrapped into [0, w) in longitude; other inputs are
// clamped to one pixel outside their border (their taps clamp to the edge anyway).
VC_INLINE real2 aa_fold(real2 q, real w, real h, bool equirect) {
  bool above = q.y < real(0);
  bool below = q.y > h;
  real y = above ? -q.y : (below ? real(2) * h - q.y : q.y);
  real x = q.x + ((above || below) ? real(0.5) * w : real(0));
  y = clamp(y, real(0), h);
  x = x - w * floor(x / w);
  return equirect ? real2(x, y) : real2(clamp(q.x, real(-1), w + real(1)), clamp(q.y, real(-1), h + real(1)));
}

#endif
