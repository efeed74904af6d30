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
