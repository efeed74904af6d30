// Shading math of the renderer, one definition for the kernel (shaders/render.comp) and the CPU
// reference (engine/ops/render.cpp, in float): colour encodings, tone curves, light falloff and
// the ray-cone texture level. The conventions are in engine/ops/render.h and docs/rendering.md.
#ifndef VIRCAM_RENDER_MATH_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_RENDER_MATH_GLSL_GUARD
#endif

#define RENDER_TONE_CLAMP 0
#define RENDER_TONE_REINHARD 1
#define RENDER_TONE_FILMIC 2

#define RENDER_LIGHT_DIRECTIONAL 0
#define RENDER_LIGHT_POINT 1
#define RENDER_LIGHT_SPOT 2
#define RENDER_LIGHT_AREA 3

// IEC 61966-2-1 sRGB transfer functions on one channel in [0, 1].
VC_INLINE real srgb_to_linear(real c) {
  return c <= real(0.04045) ? c / real(12.92) : pow_((c + real(0.055)) / real(1.055), real(2.4));
}
VC_INLINE real linear_to_srgb(real c) {
  c = clamp(c, real(0), real(1));
  return c <= real(0.0031308) ? c * real(12.92) : real(1.055) * pow_(c, real(1) / real(2.4)) - real(0.055);
}

// exposure-scaled linear radiance -> [0, 1], per channel.
VC_INLINE real tone_map(int curve, real x) {
  x = max(x, real(0));
  if (curve == RENDER_TONE_REINHARD) return x / (real(1) + x);
  if (curve == RENDER_TONE_FILMIC)
    return min((x * (real(2.51) * x + real(0.03))) / (x * (real(2.43) * x + real(0.59)) + real(0.14)), real(1));
  return min(x, real(1));
}

// KHR_lights_punctual's point light: 1 / d^2, times its recommended window that reaches 0 at
// `range` (range <= 0: unlimited).
VC_INLINE real point_falloff(real d, real range) {
  real inv = real(1) / max(d * d, real(1e-12));
  if (range <= real(0)) return inv;
  real q = d / range;
  real w = clamp(real(1) - q * q * q * q, real(0), real(1));
  return inv * w * w;
}

// KHR_lights_punctual's spot cone (the extension's reference code): cd = cos of the angle between
// the spot's axis and the direction from the light to the point; scale = 1 / max(0.001, cos inner
// - cos outer), offset = -cos outer · scale (computed once on the host). 1 inside the inner cone,
// 0 outside the outer one, the square of the linear ramp in cosine between them.
VC_INLINE real spot_attenuation(real cd, real angle_scale, real angle_offset) {
  real a = clamp(cd * angle_scale + angle_offset, real(0), real(1));
  return a * a;
}

// Sample s (0 .. n² - 1) of an area light: the centre of stratum (s mod n, s div n) of the n × n
// grid on the rectangle c ± eu ± ev (eu, ev its half edges). A fixed pattern: every shading point
// uses the same samples, so renders are deterministic (a penumbra shows n steps).
VC_INLINE real3 area_sample_point(real3 c, real3 eu, real3 ev, int n, int s) {
  int i = s % n;
  int j = s / n;
  real su = real(2 * i + 1) / real(n) - real(1);
  real sv = real(2 * j + 1) / real(n) - real(1);
  return c + su * eu + sv * ev;
}

// One sample's share of an area light's irradiance, without the receiver's cosine: cos at the
// emitter (0 on its back side) / d². The light's E carries radiance · area / n², so that
// Σ_samples E · area_sample_factor · cos_receiver -> ∫ L cos θ_light cos θ_receiver / d² dA.
VC_INLINE real area_sample_factor(real3 normal, real3 l, real dist) {
  real cl = -dot(normal, l);
  return cl > real(0) ? cl / max(dist * dist, real(1e-12)) : real(0);
}

// Mip level of a ray cone (Akenine-Moller et al., "Improved Shader and Texture Level of Detail
// Using Ray Cones", JCGT 2021, Eq. 34): lod_base = 0.5 log2(uv area / world area) of the
// triangle, the texture's w x h texels, the cone's width spread * t at the hit and |cos| of the
// incidence angle. Unclamped (may be -inf for spread 0); the caller clamps to its levels.
VC_INLINE real cone_lod(real lod_base, real tex_w, real tex_h, real spread, real t, real abs_cos) {
  return lod_base + real(0.5) * log2(tex_w * tex_h) + log2(spread * t / max(abs_cos, real(1e-6)));
}

// Offset of a shadow ray's origin along the surface normal: a few float ulps of the hit point's
// magnitude and distance, so the ray does not hit the surface it leaves (acne).
VC_INLINE real shadow_offset(real3 p, real t) {
  return real(1e-5) * (real(1) + max(max(abs(p.x), abs(p.y)), max(abs(p.z), t)));
}

#endif
