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
//                  cv::fisheye which uses atan(r/z). Unproject: safeguarded Newton on d.
//   UNIFIED        k0 = alpha in [0,1] (basalt's form; Mei's xi = alpha/(1-alpha),
//                  gamma = fx/(1-alpha)); the EXT_UNIFIED model with beta = 1.
//   EXT_UNIFIED    k0 = alpha in [0,1], k1 = beta > 0 (Khomenko et al. 2016)
//                  d = sqrt(beta (x^2 + y^2) + z^2), s = alpha d + (1 - alpha) z,
//                  u = fx x/s + cx, v = fy y/s + cy; valid iff z > -w1 d (w1 as above)
//                  unproject: valid iff alpha <= 1/2 or beta r2 (2 alpha - 1) <= 1,
//                  mz = (1 - beta alpha^2 r2)/(alpha sqrt(1 - (2 alpha - 1) beta r2) + 1 - alpha),
//                  ray = normalize(mx, my, mz)
#ifndef VIRCAM_CAMERA_MATH_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_CAMERA_MATH_GLSL_GUARD
#endif
// (In C++ this header is included once per scalar type, inside a namespace; no include guard.)

#define CAM_EQUIRECT 0
#define CAM_PINHOLE 1
#define CAM_DOUBLE_SPHERE 2
#define CAM_KANNALA_BRANDT 3
#define CAM_UNIFIED 4
#define CAM_EXT_UNIFIED 5
#define CAM_MODEL_COUNT 6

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
  real w1;            // derived: unified-projection bound (DOUBLE_SPHERE, UNIFIED, EXT_UNIFIED)
  real theta_max;     // derived: KANNALA_BRANDT monotonic limit
  real r_max;         // derived: KANNALA_BRANDT d(theta_max); unified models: sqrt of the r2 bound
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
  // d is increasing on [0, theta_max]: Newton kept inside a shrinking bracket converges always.
  real lo = real(0);
  real hi = c.theta_max;
  real t = min(rd, hi);
  for (int i = 0; i < 24; ++i) {
    real f = kb_d(c, t) - rd;
    if (f > real(0)) hi = t; else lo = t;
    real tn = t - f / kb_dd(c, t);
    if (!(tn > lo && tn < hi)) tn = real(0.5) * (lo + hi);
    if (abs(tn - t) <= real(1e-12) + real(1e-7) * t) { t = tn; break; }
    t = tn;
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

// ---- dispatch on a model id. Kernels pass a specialization constant, so the switch folds away;
// C++ hot loops dispatch once per image (engine/core/camera.h), not per pixel. ----
VC_INLINE bool cam_project(int model, CameraParams c, real3 p, VC_OUT(real2) px) {
  switch (model) {
    case CAM_EQUIRECT: return equirect_project(c, p, px);
    case CAM_PINHOLE: return pinhole_project(c, p, px);
    case CAM_DOUBLE_SPHERE: return ds_project(c, p, px);
    case CAM_KANNALA_BRANDT: return kb_project(c, p, px);
    case CAM_UNIFIED: return ucm_project(c, p, px);
    case CAM_EXT_UNIFIED: return eucm_project(c, p, px);
  }
  px = real2(real(0), real(0));
  return false;
}

VC_INLINE bool cam_unproject(int model, CameraParams c, real2 px, VC_OUT(real3) ray) {
  switch (model) {
    case CAM_EQUIRECT: return equirect_unproject(c, px, ray);
    case CAM_PINHOLE: return pinhole_unproject(c, px, ray);
    case CAM_DOUBLE_SPHERE: return ds_unproject(c, px, ray);
    case CAM_KANNALA_BRANDT: return kb_unproject(c, px, ray);
    case CAM_UNIFIED: return ucm_unproject(c, px, ray);
    case CAM_EXT_UNIFIED: return eucm_unproject(c, px, ray);
  }
  ray = real3(real(0), real(0), real(1));
  return false;
}

#endif  // VIRCAM_CAMERA_MATH_GLSL_GUARD
