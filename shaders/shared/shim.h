// The few spelling differences between GLSL and C++, shimmed in one place so that the headers in
// shaders/shared/ compile as both (pbrt-v4's approach). Shared headers use only:
//   real, real2, real3, ints, bool; real2(x, y) / real3(x, y, z) constructors; .x .y .z (no
//   swizzles); + - * / on vectors and scalars; dot, length, normalize, sqrt, abs, min, max, clamp,
//   sin, cos, asin, acos, floor, log2, fract_ (not fract), pow_ (not pow), atan2_(y, x) (not atan), epsilon_(real(0))
//   (the machine epsilon of real: float's in GLSL), VC_OUT(T) for out parameters, VC_CONST for
//   shared constants.
// C++ includes each shared math header twice, once with real = float (what the GPU runs) and once
// with real = double (tests and CPU references), inside namespaces vircam::shared::f32 / f64; see
// engine/core/shared_math.h.
#ifndef VIRCAM_SHADERS_SHARED_SHIM_H
#define VIRCAM_SHADERS_SHARED_SHIM_H

#ifdef __cplusplus
#include <cmath>
#include <cstdint>
#include <limits>

namespace vircam::shared {
template <class T> struct Vec2 {
  T x, y;
  constexpr Vec2() : x(0), y(0) {}
  constexpr Vec2(T x_, T y_) : x(x_), y(y_) {}
};
template <class T> struct Vec3 {
  T x, y, z;
  constexpr Vec3() : x(0), y(0), z(0) {}
  constexpr Vec3(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
};
// clang-format off
template <class T> constexpr Vec2<T> operator+(Vec2<T> a, Vec2<T> b) { return {a.x + b.x, a.y + b.y}; }
template <class T> constexpr Vec2<T> operator-(Vec2<T> a, Vec2<T> b) { return {a.x - b.x, a.y - b.y}; }
template <class T> constexpr Vec2<T> operator*(Vec2<T> a, T s) { return {a.x * s, a.y * s}; }
template <class T> constexpr Vec2<T> operator*(T s, Vec2<T> a) { return {a.x * s, a.y * s}; }
template <class T> constexpr Vec2<T> operator/(Vec2<T> a, T s) { return {a.x / s, a.y / s}; }
template <class T> constexpr Vec3<T> operator+(Vec3<T> a, Vec3<T> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T> constexpr Vec3<T> operator-(Vec3<T> a, Vec3<T> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T> constexpr Vec3<T> operator-(Vec3<T> a) { return {-a.x, -a.y, -a.z}; }
template <class T> constexpr Vec3<T> operator*(Vec3<T> a, T s) { return {a.x * s, a.y * s, a.z * s}; }
template <class T> constexpr Vec3<T> operator*(T s, Vec3<T> a) { return {a.x * s, a.y * s, a.z * s}; }
template <class T> constexpr Vec3<T> operator/(Vec3<T> a, T s) { return {a.x / s, a.y / s, a.z / s}; }
template <class T> constexpr T dot(Vec2<T> a, Vec2<T> b) { return a.x * b.x + a.y * b.y; }
template <class T> constexpr T dot(Vec3<T> a, Vec3<T> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T> T length(Vec3<T> a) { return std::sqrt(dot(a, a)); }
template <class T> Vec3<T> normalize(Vec3<T> a) { return a / length(a); }
template <class T> T atan2_(T y, T x) { return std::atan2(y, x); }
template <class T> T fract_(T x) { return x - std::floor(x); }
template <class T> T pow_(T x, T y) { return std::pow(x, y); }
template <class T> T clamp(T x, T lo, T hi) { return x < lo ? lo : (x > hi ? hi : x); }
template <class T> constexpr T epsilon_(T) { return std::numeric_limits<T>::epsilon(); }
// clang-format on
using std::abs, std::acos, std::asin, std::cos, std::floor, std::log2, std::max, std::min, std::sin, std::sqrt;
}  // namespace vircam::shared

#define VC_OUT(T) T&
#define VC_INOUT(T) T&
#define VC_CONST constexpr
#define VC_INLINE inline
#define VC_PRECISE  // g++ on x86-64 emits no FMA without -mfma; GLSL needs `precise`

#else  // GLSL

#define VC_OUT(T) out T
#define VC_INOUT(T) inout T
#define VC_CONST const
#define VC_INLINE
#define VC_PRECISE precise  // no FMA contraction: bvh_math.h's edge functions rely on it
// atan2 as branch-free arithmetic (Cephes' atanf: range reduction to |t| <= tan(pi/8) and a
// degree-9 odd polynomial; max error ~2e-7 rad). GLSL's atan(y, x) is several times slower on
// CPU drivers (lavapipe), where it was the remap kernel's largest cost.
float vc_atan2(float y, float x) {
  float ax = abs(x);
  float ay = abs(y);
  float hi = max(ax, ay);
  float lo = min(ax, ay);
  float t = hi > 0.0 ? lo / hi : 0.0;  // in [0, 1]: atan(t) in [0, pi/4]
  bool big = t > 0.41421356237;         // tan(pi/8)
  float u = big ? (t - 1.0) / (t + 1.0) : t;
  float z = u * u;
  float r = (((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z - 3.33329491539e-1) * z * u + u;
  r += big ? 0.78539816339744831 : 0.0;
  r = ay > ax ? 1.57079632679489662 - r : r;
  r = x < 0.0 ? 3.14159265358979324 - r : r;
  return y < 0.0 ? -r : r;
}
#define atan2_(y, x) vc_atan2(y, x)
#define fract_(x) fract(x)
#define pow_(x, y) pow(x, y)
#define epsilon_(x) 1.1920929e-7
#define real float
#define real2 vec2
#define real3 vec3
#define uint32_t uint
#define int32_t int

#endif
#endif  // VIRCAM_SHADERS_SHARED_SHIM_H
