// Camera models: the one definition of their math, compiled by both glslang (the kernels) and the
// C++ compiler (engine/core/camera.h wraps it; tests and CPU references use it in double).
//
// Conventions (docs/conventions.md):
//   camera frame x right, y down, z forward; pixels are continuous, (0,0) is the top-left corner
//   of the image and pixel (i, j) is centred at (i + 0.5, j + 0.5). Rays are unit vectors.
//
// Every model has  bool X_project(CameraParams c, real3 p, out real2 px)   ray -> pixel
//                  bool X_unproject(CameraParams c, real2 px, out real3 ray) pixel -> unit ray
// returning validity. "Valid" is exact: a ray is valid iff its pixel unprojects back to it
// (it may still fall outside the image: see cam_in_image). The optional fov limit
// (c.cos_half_fov > -1) also masks rays farther than fov/2 from +z.
//
// Models and parameters (k0..k3):
//   EQUIRECT       lon = (u - W/2) 2pi/W, lat = (H/2 - v) pi/H,
//                  ray = (cos lat sin lon, -sin lat, cos lat cos lon)
//   PINHOLE        u = fx x/z + cx, v = fy y/z + cy; valid iff z > 0
//   DOUBLE_SPHERE  k0 = xi in [-1,1], k1 = alpha in [0,1]  (Usenko et al. 2018)
//                  d1 = |p|, d2 = |(x, y, z + xi d1)|, s = alpha d2 + (1 - alpha)(xi d1 + z)
//                  u = fx x/s + cx, v = fy y/s + cy
//                  valid iff z + xi d1 > -w1 d2, w1 = alpha/(1-alpha) if alpha <= 1/2 else
//                  (1-alpha)/alpha. (The shift by xi is always invertible for |xi| <= 1; the
//                  bound is the unified projection's exact domain. basalt's "w2" bound on z is
//                  an approximation of it.)
//                  unproject: m = ((u-cx)/fx, (v-cy)/fy), r2 = |m|^2, valid iff alpha <= 1/2 or
//                  r2 <= 1/(2 alpha - 1); mz = (1 - alpha^2 r2)/(alpha sqrt(1-(2 alpha-1) r2) + 1-alpha)
//                  ray = (mz xi + sqrt(mz^2 + (1-xi^2) r2))/(mz^2 + r2) (mx, my, mz) - (0, 0, xi)
//   KANNALA_BRANDT k0..k3 = k1..k4; theta = atan2(r, z), r = |(x, y)|,
//                  d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
//                  u = fx d x/r + cx, v = fy d y/r + cy. Valid iff theta <= theta_max, the first
//                  angle where d stops increasing (or pi): works past 90 degrees, unlike
//                  cv::fisheye which uses atan(r/z). Unproject: Newton on d with bisection
//                  whenever a step leaves the bracket or fails to halve (rtsafe).
//   UNIFIED        k0 = alpha in [0,1] (basalt's form; Mei's xi = alpha/(1-alpha),
//                  gamma = fx/(1-alpha)); the EXT_UNIFIED model with beta = 1.
//   EXT_UNIFIED    k0 = alpha in [0,1], k1 = beta > 0 (Khomenko et al. 2016)
//                  d = sqrt(beta (x^2 + y^2) + z^2), s = alpha d + (1 - alpha) z,
//                  u = fx x/s + cx, v = fy y/s + cy; valid iff z > -w1 d (w1 as above)
//                  unproject: valid iff alpha <= 1/2 or beta r2 (2 alpha - 1) <= 1,
//                  mz = (1 - beta alpha^2 r2)/(alpha sqrt(1 - (2 alpha - 1) beta r2) + 1 - alpha),
//                  ray = normalize(mx, my, mz)
//   RADTAN         OpenCV's pinhole with radial-tangential distortion ("plumb bob"), distCoeffs order
//                  k1 k2 p1 p2 k3 stored as k0 k1 k2 k3 = k1 k2 p1 p2 and theta_max = k3 (a derived
//                  slot the model does not use). q = (x/z, y/z), r2 = |q|^2,
//                  radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3,
//                  x'' = qx radial + 2 p1 qx qy + p2 (r2 + 2 qx^2),
//                  y'' = qy radial + p1 (r2 + 2 qy^2) + 2 p2 qx qy,  u = fx x'' + cx, v = fy y'' + cy.
//                  Domain: z > 0 and |q| <= r_max. The distortion q -> (x'', y'') is the gradient of
//                  a potential, so its Jacobian J is symmetric; r_max (engine/core/camera.cpp) is the
//                  first radius where the smallest eigenvalue of J somewhere on the circle |q| = r,
//                  or d(r radial)/dr, falls to 1/20 (without p1, p2 both give one radius), capped
//                  at 10 (84.3 degrees off axis: beyond, the polynomial is extrapolation and float
//                  loses the pixel). J positive definite on the disc makes the map injective there
//                  (the gradient of a strictly convex function), so validity is exact; the margin
//                  of 1/20 before the fold (where J becomes singular) is what lets a fixed number of
//                  Newton steps converge everywhere on the disc.
//                  Unproject: the radial part alone by safeguarded Newton (r radial(r) is
//                  increasing on [0, r_max]), then at most 12 Newton steps on the 2x2 Jacobian for
//                  the tangential terms, each halved until it stays in the disc and does not raise
//                  the residual. Valid iff the residual is below 64 eps (1 + |m|) (eps: the type's
//                  machine epsilon) and the undistorted point is inside the disc.
//   FOV            k0 = w in (0, pi) (Devernay & Faugeras 2001); w1 = 2 tan(w/2), r_max = pi/w
//                  (derived). r = |(x, y)|, rd = atan2(2 tan(w/2) r, z) / w (the paper's
//                  atan(2 tan(w/2) r/z) / w for z > 0, continued past 90 degrees),
//                  u = fx rd x/r + cx, v = fy rd y/r + cy. The angle theta from +z maps to
//                  phi = rd w = atan2(2 tan(w/2) sin theta, cos theta), increasing from 0 to pi
//                  over [0, pi): valid everywhere but the -z axis, for every w.
//                  Unproject: phi = |m| w, valid iff phi < pi (|m| < r_max);
//                  theta = atan2(sin phi, 2 tan(w/2) cos phi), ray = (sin theta m/|m|, cos theta).
//   CUBE           six 90-degree pinhole faces of s x s pixels in one image; k0 = layout (0: horizon
//                  6 x 1, W = 6 s, H = s; 1: dice 4 x 3, W = 4 s, H = 3 s). Faces and their
//                  orientations: cube_project below. Project: the face of the largest |component|
//                  (ties: x, then y, then z), valid for every ray but 0; unproject: valid on the
//                  face tiles (the dice's six empty tiles see nothing).
#ifndef VIRCAM_CAMERA_MATH_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_CAMERA_MATH_GLSL_GUARD
#endif
// (In C++ this header is included once per scalar type, inside a namespace; no include guard.)

// The model ids CAM_<ID> and the list of models: camera_models.h (C++ reads it once, outside the
// namespaces this header is included in: engine/core/shared_math.h).
#ifndef __cplusplus
#include "camera_models.h"
#endif

// GPU layout: 16 four-byte scalars (64 bytes), no vectors, so std430 / scalar / C++ agree.
struct CameraParams {
  int32_t model;
  int32_t width;
  int32_t height;
  int32_t pad0;
  real fx;
  real fy;
  real cx;
  real cy;
  real k0;
  real k1;
  real k2;
  real k3;
  real cos_half_fov;  // -2: no fov limit
  real w1;            // derived: unified-projection bound (DOUBLE_SPHERE, UNIFIED, EXT_UNIFIED);
                      //   FOV: 2 tan(w/2)
  real theta_max;     // derived: KANNALA_BRANDT monotonic limit; RADTAN: k3 (a parameter, not derived)
  real r_max;         // derived: KANNALA_BRANDT d(theta_max); unified models: sqrt of the r2 bound;
                      //   RADTAN: the domain's radius (normalized); FOV: pi/w
};

VC_CONST real CAM_PI = real(3.14159265358979323846);

VC_INLINE bool cam_fov_ok(CameraParams c, real3 p) {
  return c.cos_half_fov < real(-1) || p.z >= c.cos_half_fov * length(p);
}

VC_INLINE bool cam_in_image(CameraParams c, real2 px) {
  return px.x >= real(0) && px.y >= real(0) && px.x <= real(c.width) && px.y <= real(c.height);
}

// ---- equirectangular ----
VC_INLINE bool equirect_project(CameraParams c, real3 p, VC_OUT(real2) px) {
  real h = sqrt(p.x * p.x + p.z * p.z);
  real lon = atan2_(p.x, p.z);
  real lat = atan2_(-p.y, h);
  px = real2(lon * (real(c.width) / (real(2) * CAM_PI)) + real(c.width) * real(0.5),
             real(c.height) * real(0.5) - lat * (real(c.height) / CAM_PI));
  return (h > real(0) || p.y != real(0)) && cam_fov_ok(c, p);
}

VC_INLINE bool equirect_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) {
  real lon = (px.x - real(c.width) * real(0.5)) * (real(2) * CAM_PI / real(c.width));
  real lat = (real(c.height) * real(0.5) - px.y) * (CAM_PI / real(c.height));
  real cl = cos(lat);
  ray = real3(cl * sin(lon), -sin(lat), cl * cos(lon));
  return px.y >= real(0) && px.y <= real(c.height) && cam_fov_ok(c, ray);
}

// ---- pinhole ----
VC_INLINE bool pinhole_project(CameraParams c, real3 p, VC_OUT(real2) px) {
  real iz = real(1) / p.z;
  px = real2(c.fx * p.x * iz + c.cx, c.fy * p.y * iz + c.cy);
  return p.z > real(0) && cam_fov_ok(c, p);
}

VC_INLINE bool pinhole_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) {
  ray = normalize(real3((px.x - c.cx) / c.fx, (px.y - c.cy) / c.fy, real(1)));
  return cam_fov_ok(c, ray);
}

// ---- Double Sphere ----
VC_INLINE bool ds_project(CameraParams c, real3 p, VC_OUT(real2) px) {
  real xi = c.k0;
  real alpha = c.k1;
  real d1 = length(p);
  real zs = xi * d1 + p.z;
  real d2 = sqrt(p.x * p.x + p.y * p.y + zs * zs);
  real s = alpha * d2 + (real(1) - alpha) * zs;
  px = real2(c.fx * p.x / s + c.cx, c.fy * p.y / s + c.cy);
  return zs > -c.w1 * d2 && s > real(0) && cam_fov_ok(c, p);
}

VC_INLINE bool ds_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) {
  real xi = c.k0;
  real alpha = c.k1;
  real mx = (px.x - c.cx) / c.fx;
  real my = (px.y - c.cy) / c.fy;
  real r2 = mx * mx + my * my;
  bool ok = alpha <= real(0.5) || r2 <= c.r_max * c.r_max;
  real disc = max(real(1) - (real(2) * alpha - real(1)) * r2, real(0));
  real den = alpha * sqrt(disc) + real(1) - alpha;  // 0 only on alpha = 1's rim
  ok = ok && den > real(0);
  real mz = (real(1) - alpha * alpha * r2) / den;
  real k = (mz * xi + sqrt(max(mz * mz + (real(1) - xi * xi) * r2, real(0)))) / (mz * mz + r2);
  ray = real3(k * mx, k * my, k * mz - xi);
  ray = normalize(ray);  // unit already up to rounding; keeps float results unit
  return ok && cam_fov_ok(c, ray);
}

// ---- Kannala-Brandt (4 radial terms) ----
VC_INLINE real kb_d(CameraParams c, real t) {
  real t2 = t * t;
  return t * (real(1) + t2 * (c.k0 + t2 * (c.k1 + t2 * (c.k2 + t2 * c.k3))));
}
VC_INLINE real kb_dd(CameraParams c, real t) {
  real t2 = t * t;
  return real(1) + t2 * (real(3) * c.k0 + t2 * (real(5) * c.k1 + t2 * (real(7) * c.k2 + t2 * real(9) * c.k3)));
}

VC_INLINE bool kb_project(CameraParams c, real3 p, VC_OUT(real2) px) {
  real r = sqrt(p.x * p.x + p.y * p.y);
  real theta = atan2_(r, p.z);
  // Near the axis d/r -> 1/z; the guard avoids 0/0 on the axis itself.
  real scale = r > real(1e-7) * abs(p.z) ? kb_d(c, theta) / r : real(1) / p.z;
  px = real2(c.fx * p.x * scale + c.cx, c.fy * p.y * scale + c.cy);
  return theta <= c.theta_max && (r > real(0) || p.z > real(0)) && cam_fov_ok(c, p);
}

VC_INLINE bool kb_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) {
  real mx = (px.x - c.cx) / c.fx;
  real my = (px.y - c.cy) / c.fy;
  real rd = sqrt(mx * mx + my * my);
  bool ok = rd <= c.r_max;
  // d is increasing on [0, theta_max]: Newton inside a shrinking bracket, falling back to
  // bisection when a step leaves the bracket or does not at least halve the step before it
  // (Numerical Recipes' rtsafe), so lenses whose d(theta) is nearly flat somewhere converge too.
  real lo = real(0);
  real hi = c.theta_max;
  real t = min(rd, hi);
  real step_before = hi - lo;
  real tol = real(4) * epsilon_(real(0)) * (real(1) + t);
  for (int i = 0; i < 64; ++i) {
    real f = kb_d(c, t) - rd;
    if (f > real(0)) hi = t; else lo = t;
    real tn = t - f / kb_dd(c, t);
    bool newton = tn > lo && tn < hi && abs(tn - t) < real(0.5) * step_before;
    tn = newton ? tn : real(0.5) * (lo + hi);
    step_before = abs(tn - t);
    t = tn;
    if (step_before <= tol) break;
  }
  real st = rd > real(0) ? sin(t) / rd : real(1);
  ray = real3(mx * st, my * st, cos(t));
  return ok && cam_fov_ok(c, ray);
}

// ---- Extended Unified (and Unified, beta = 1) ----
VC_INLINE bool eucm_project_ab(CameraParams c, real alpha, real beta, real3 p, VC_OUT(real2) px) {
  real d = sqrt(beta * (p.x * p.x + p.y * p.y) + p.z * p.z);
  real s = alpha * d + (real(1) - alpha) * p.z;
  px = real2(c.fx * p.x / s + c.cx, c.fy * p.y / s + c.cy);
  return p.z > -c.w1 * d && s > real(0) && cam_fov_ok(c, p);
}

VC_INLINE bool eucm_unproject_ab(CameraParams c, real alpha, real beta, real2 px, VC_OUT(real3) ray) {
  real mx = (px.x - c.cx) / c.fx;
  real my = (px.y - c.cy) / c.fy;
  real r2 = mx * mx + my * my;
  bool ok = alpha <= real(0.5) || r2 <= c.r_max * c.r_max;
  real disc = max(real(1) - (real(2) * alpha - real(1)) * beta * r2, real(0));
  real den = alpha * sqrt(disc) + real(1) - alpha;  // 0 only on alpha = 1's rim
  ok = ok && den > real(0);
  real mz = (real(1) - beta * alpha * alpha * r2) / den;
  ray = normalize(real3(mx, my, mz));
  return ok && cam_fov_ok(c, ray);
}

VC_INLINE bool eucm_project(CameraParams c, real3 p, VC_OUT(real2) px) { return eucm_project_ab(c, c.k0, c.k1, p, px); }
VC_INLINE bool eucm_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) { return eucm_unproject_ab(c, c.k0, c.k1, px, ray); }
VC_INLINE bool ucm_project(CameraParams c, real3 p, VC_OUT(real2) px) { return eucm_project_ab(c, c.k0, real(1), p, px); }
VC_INLINE bool ucm_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) { return eucm_unproject_ab(c, c.k0, real(1), px, ray); }

// ---- OpenCV radial-tangential (k0 k1 k2 k3 theta_max = k1 k2 p1 p2 k3) ----
VC_INLINE real rt_radial(CameraParams c, real r2) { return real(1) + r2 * (c.k0 + r2 * (c.k1 + r2 * c.theta_max)); }
// d radial / d r2
VC_INLINE real rt_dradial(CameraParams c, real r2) {
  return c.k0 + r2 * (real(2) * c.k1 + r2 * real(3) * c.theta_max);
}

VC_INLINE real2 rt_distort(CameraParams c, real2 q) {
  real r2 = q.x * q.x + q.y * q.y;
  real rad = rt_radial(c, r2);
  real xy2 = real(2) * q.x * q.y;
  return real2(q.x * rad + c.k2 * xy2 + c.k3 * (r2 + real(2) * q.x * q.x),
               q.y * rad + c.k2 * (r2 + real(2) * q.y * q.y) + c.k3 * xy2);
}

// The distortion's Jacobian, symmetric: (d x''/d qx, d x''/d qy = d y''/d qx, d y''/d qy).
VC_INLINE real3 rt_jacobian(CameraParams c, real2 q) {
  real r2 = q.x * q.x + q.y * q.y;
  real rad = rt_radial(c, r2);
  real dr = real(2) * rt_dradial(c, r2);
  return real3(rad + dr * q.x * q.x + real(2) * c.k2 * q.y + real(6) * c.k3 * q.x,
               dr * q.x * q.y + real(2) * c.k2 * q.x + real(2) * c.k3 * q.y,
               rad + dr * q.y * q.y + real(6) * c.k2 * q.y + real(2) * c.k3 * q.x);
}

VC_INLINE bool rt_project(CameraParams c, real3 p, VC_OUT(real2) px) {
  real iz = real(1) / p.z;
  real2 q = real2(p.x * iz, p.y * iz);
  real2 d = rt_distort(c, q);
  px = real2(c.fx * d.x + c.cx, c.fy * d.y + c.cy);
  return p.z > real(0) && q.x * q.x + q.y * q.y <= c.r_max * c.r_max && cam_fov_ok(c, p);
}

VC_INLINE bool rt_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) {
  real mx = (px.x - c.cx) / c.fx;
  real my = (px.y - c.cy) / c.fy;
  real rd = sqrt(mx * mx + my * my);
  // The radial part alone: r radial(r^2) = rd, increasing on [0, r_max]. Newton kept inside a
  // shrinking bracket, bisecting where a Newton step would leave it or would not be under half
  // the step before last (Numerical Recipes' rtsafe): unlike plain Newton it cannot cycle on an
  // S-shaped r radial(r).
  real lo = real(0);
  real hi = c.r_max;
  real t = min(rd, hi);
  real step_old = hi;
  real step = hi;
  for (int i = 0; i < 24; ++i) {
    real t2 = t * t;
    real rad = rt_radial(c, t2);
    real f = t * rad - rd;
    real df = rad + real(2) * t2 * rt_dradial(c, t2);
    if (f > real(0)) hi = t; else lo = t;
    real tn = t - f / df;
    bool newton = tn > lo && tn < hi && abs(real(2) * f) <= abs(step_old * df);
    step_old = step;
    tn = newton ? tn : real(0.5) * (lo + hi);
    step = tn - t;
    t = tn;
    if (abs(step) <= real(1e-12) + real(1e-7) * t) break;
  }
  // The tangential terms: Newton on the 2x2 Jacobian from the radial solution, each step halved
  // until it stays inside the disc and does not increase the residual (a Newton step is a
  // descent direction of |residual|^2 wherever J is invertible, and J is on the disc).
  real s = rd > real(0) ? t / rd : real(1);
  real qx = mx * s;
  real qy = my * s;
  real2 d = rt_distort(c, real2(qx, qy));
  real ex = d.x - mx;
  real ey = d.y - my;
  real rr = c.r_max * c.r_max;
  real tol = real(64) * epsilon_(real(0)) * (real(1) + rd);
  for (int i = 0; i < 12; ++i) {
    if (abs(ex) + abs(ey) <= tol) break;
    real3 j = rt_jacobian(c, real2(qx, qy));
    real det = j.x * j.z - j.y * j.y;
    real dx = (j.z * ex - j.y * ey) / det;
    real dy = (j.x * ey - j.y * ex) / det;
    real e2 = ex * ex + ey * ey;
    real a = real(1);
    real nx = qx;
    real ny = qy;
    for (int k = 0; k < 8; ++k) {
      nx = qx - a * dx;
      ny = qy - a * dy;
      d = rt_distort(c, real2(nx, ny));
      if (nx * nx + ny * ny <= rr && (d.x - mx) * (d.x - mx) + (d.y - my) * (d.y - my) <= e2) break;
      a *= real(0.5);
    }
    qx = nx;
    qy = ny;
    ex = d.x - mx;
    ey = d.y - my;
  }
  bool ok = abs(ex) + abs(ey) <= tol && qx * qx + qy * qy <= rr;
  ray = normalize(real3(qx, qy, real(1)));
  return ok && cam_fov_ok(c, ray);
}

// ---- FOV (k0 = w, w1 = 2 tan(w/2), r_max = pi/w) ----
VC_INLINE bool fov_project(CameraParams c, real3 p, VC_OUT(real2) px) {
  real r = sqrt(p.x * p.x + p.y * p.y);
  real rd = atan2_(c.w1 * r, p.z) / c.k0;
  // Near +z, rd/r -> w1/(w z); the guard avoids 0/0 on the axis itself.
  real scale = r > real(1e-7) * p.z ? rd / r : c.w1 / (c.k0 * p.z);
  px = real2(c.fx * p.x * scale + c.cx, c.fy * p.y * scale + c.cy);
  return (r > real(0) || p.z > real(0)) && cam_fov_ok(c, p);
}

VC_INLINE bool fov_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) {
  real mx = (px.x - c.cx) / c.fx;
  real my = (px.y - c.cy) / c.fy;
  real rd = sqrt(mx * mx + my * my);
  real phi = rd * c.k0;
  real theta = atan2_(sin(phi), c.w1 * cos(phi));
  real st = rd > real(0) ? sin(theta) / rd : c.k0 / c.w1;
  ray = real3(mx * st, my * st, cos(theta));
  return rd < c.r_max && cam_fov_ok(c, ray);
}

// ---- cube map (six 90-degree pinhole faces in one image) ----
// k0 = layout: 0 horizon (6 x 1 faces, W = 6 s, H = s), 1 dice (4 x 3, W = 4 s, H = 3 s).
// Faces in FFmpeg v360's default order r l u d f b: right (+x), left (-x), up (-y), down (+y),
// front (+z), back (-z). Face f's pixel (u, v) in [0, s]^2 has m = (2 u / s - 1, 2 v / s - 1)
// and ray R_f (m.x, m.y, 1): front (mx, my, 1), right (1, my, -mx), back (-mx, my, -1),
// left (-1, my, mx), up (mx, -1, my), down (mx, 1, -my): the ring l f r b and the dice's
// up-above-front and down-below-front meet edge to edge. Dice tiles (column, row):
// u (1, 0); l (0, 1), f (1, 1), r (2, 1), b (3, 1); d (1, 2); the other six tiles see nothing.
VC_INLINE int cube_face_size(CameraParams c) { return c.k0 > real(0.5) ? c.height / 3 : c.height; }

VC_INLINE bool cube_project(CameraParams c, real3 p, VC_OUT(real2) px) {
  real ax = abs(p.x);
  real ay = abs(p.y);
  real az = abs(p.z);
  int f;
  real mx;
  real my;
  if (ax >= ay && ax >= az) {
    f = p.x > real(0) ? 0 : 1;
    mx = (p.x > real(0) ? -p.z : p.z) / ax;
    my = p.y / ax;
  } else if (ay >= az) {
    f = p.y < real(0) ? 2 : 3;
    mx = p.x / ay;
    my = (p.y < real(0) ? p.z : -p.z) / ay;
  } else {
    f = p.z > real(0) ? 4 : 5;
    mx = (p.z > real(0) ? p.x : -p.x) / az;
    my = p.y / az;
  }
  real s = real(cube_face_size(c));
  bool dice = c.k0 > real(0.5);
  int col = dice ? (f == 0 ? 2 : (f == 1 ? 0 : (f == 5 ? 3 : 1))) : f;
  int row = dice ? (f == 2 ? 0 : (f == 3 ? 2 : 1)) : 0;
  px = real2((real(col) + real(0.5) * (clamp(mx, real(-1), real(1)) + real(1))) * s,
             (real(row) + real(0.5) * (clamp(my, real(-1), real(1)) + real(1))) * s);
  return ax + ay + az > real(0) && cam_fov_ok(c, p);
}

VC_INLINE bool cube_unproject(CameraParams c, real2 px, VC_OUT(real3) ray) {
  real s = real(cube_face_size(c));
  bool dice = c.k0 > real(0.5);
  int col = clamp(int(floor(px.x / s)), 0, dice ? 3 : 5);
  int row = clamp(int(floor(px.y / s)), 0, dice ? 2 : 0);
  real mx = real(2) * (px.x / s - real(col)) - real(1);
  real my = real(2) * (px.y / s - real(row)) - real(1);
  int f = col;
  if (dice) {
    f = row == 0 ? (col == 1 ? 2 : -1) : (row == 2 ? (col == 1 ? 3 : -1) : (col == 0 ? 1 : (col == 1 ? 4 : (col == 2 ? 0 : 5))));
  }
  real3 r = real3(mx, my, real(1));
  if (f == 0) r = real3(real(1), my, -mx);
  if (f == 1) r = real3(real(-1), my, mx);
  if (f == 2) r = real3(mx, real(-1), my);
  if (f == 3) r = real3(mx, real(1), -my);
  if (f == 5) r = real3(-mx, my, real(-1));
  ray = normalize(r);
  bool inside = px.x >= real(0) && px.y >= real(0) && px.x <= real(c.width) && px.y <= real(c.height);
  return f >= 0 && inside && cam_fov_ok(c, ray);
}

// The face tile (in pixels: x0, y0 and the size s) that a position in a cube image lies in, for
// sampling within one face (taps clamp to its edge instead of reading the neighbouring tile).
VC_INLINE int cube_tile_x0(CameraParams c, real2 px) {
  int s = cube_face_size(c);
  return clamp(int(floor(px.x / real(s))), 0, c.k0 > real(0.5) ? 3 : 5) * s;
}
VC_INLINE int cube_tile_y0(CameraParams c, real2 px) {
  int s = cube_face_size(c);
  return clamp(int(floor(px.y / real(s))), 0, c.k0 > real(0.5) ? 2 : 0) * s;
}

// ---- dispatch, expanded from the registry (camera_models.h) ----

#define CAM_PROJECT_IF_(M, ID, N, NAME, PREFIX, TYPE) \
  if ((M) == CAM_##ID) return PREFIX##_project(c, p, px);
#define CAM_UNPROJECT_IF_(M, ID, N, NAME, PREFIX, TYPE) \
  if ((M) == CAM_##ID) return PREFIX##_unproject(c, px, ray);

// Kernels: CAM_DEFINE_PROJECT(name, M) defines bool name(CameraParams c, real3 p, out real2 px),
// the projection of the model M, a specialization constant, as one plain `if (M == CAM_<ID>)` per
// model, which fold when the pipeline is created. (Calling cam_project(M, ...) below with the
// constant as an argument did not fold on Mesa 22.3's lavapipe: every model's code ran, with
// masks, several times slower; docs/performance.md.) CAM_DEFINE_UNPROJECT likewise.
#define CAM_DEFINE_PROJECT(NAME, M)                                 \
  bool NAME(CameraParams c, real3 p, VC_OUT(real2) px) {            \
    VC_CAMERA_MODELS(CAM_PROJECT_IF_, M)                            \
    px = real2(real(0), real(0));                                   \
    return false;                                                   \
  }
#define CAM_DEFINE_UNPROJECT(NAME, M)                               \
  bool NAME(CameraParams c, real2 px, VC_OUT(real3) ray) {          \
    VC_CAMERA_MODELS(CAM_UNPROJECT_IF_, M)                          \
    ray = real3(real(0), real(0), real(1));                         \
    return false;                                                   \
  }

// A model id known only at run time (C++ callers that handle a point or two; loops over pixels
// dispatch once per image with cam_visit below).
VC_INLINE bool cam_project(int model, CameraParams c, real3 p, VC_OUT(real2) px) {
  VC_CAMERA_MODELS(CAM_PROJECT_IF_, model)
  px = real2(real(0), real(0));
  return false;
}

VC_INLINE bool cam_unproject(int model, CameraParams c, real2 px, VC_OUT(real3) ray) {
  VC_CAMERA_MODELS(CAM_UNPROJECT_IF_, model)
  ray = real3(real(0), real(0), real(1));
  return false;
}

#ifdef __cplusplus
// C++ loops over pixels dispatch once per image: cam_visit(model, f) calls f(CamModel_<ID>{}),
// whose static project / unproject are the model's functions, so the loop inside f is compiled
// once per model with the model's math inlined, and nothing switches per pixel. An unknown id
// gets CamModelNone, which sees nothing (as cam_project does).
#define CAM_MODEL_TYPE_(A, ID, N, NAME, PREFIX, TYPE)                                                      \
  struct CamModel_##ID {                                                                                  \
    static constexpr int id = N;                                                                          \
    static bool project(const CameraParams& c, real3 p, real2& px) { return PREFIX##_project(c, p, px); }  \
    static bool unproject(const CameraParams& c, real2 px, real3& ray) { return PREFIX##_unproject(c, px, ray); } \
  };
VC_CAMERA_MODELS(CAM_MODEL_TYPE_, _)
#undef CAM_MODEL_TYPE_
struct CamModelNone {
  static constexpr int id = -1;
  static bool project(const CameraParams&, real3, real2& px) { return px = real2(), false; }
  static bool unproject(const CameraParams&, real2, real3& ray) { return ray = real3(0, 0, 1), false; }
};

#define CAM_VISIT_CASE_(F, ID, N, NAME, PREFIX, TYPE) \
  case N: return F(CamModel_##ID{});
template <class F> decltype(auto) cam_visit(int model, F&& f) {
  switch (model) { VC_CAMERA_MODELS(CAM_VISIT_CASE_, f) }
  return f(CamModelNone{});
}
#undef CAM_VISIT_CASE_
#endif

#endif  // VIRCAM_CAMERA_MATH_GLSL_GUARD
