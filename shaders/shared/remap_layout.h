// GPU layout of one remap job (shaders/remap.comp, engine/ops/remap.cpp): read by the kernel from
// a uniform buffer (std140; docs/architecture.md says why not a storage buffer), written by C++
// through the f32 instantiation (engine/core/shared_math.h). 16-byte groups of scalars only, and
// the one array as uvec4s in GLSL, so std140 and C++ agree; sizes are pinned by static_assert in
// engine/ops/remap.cpp.
#ifndef VIRCAM_REMAP_LAYOUT_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_REMAP_LAYOUT_GLSL_GUARD
#endif

#define REMAP_NEAREST 0
#define REMAP_BILINEAR 1
#define REMAP_BICUBIC 2
#define REMAP_AA 3        // footprint-adaptive: trilinear probes of a mip pyramid (aa_filter.h)
#define REMAP_LANCZOS3 4  // Lanczos-3 (6x6 taps), for magnification

// "aa": the finite-difference step of the footprint's Jacobian, in output pixels (a quarter: the
// neighbour position stays inside the pixel, so in the same cube face or fisheye circle).
#define REMAP_AA_STEP 0.25

// Mip levels of an input (level 0 included) at most: enough for 65536 pixels.
#define REMAP_MAX_LEVELS 16

// Remap plans: the kernel's PLAN mode, and the word a plan stores where the input does not see
// the ray (a NaN's bits, which no valid position has).
#define REMAP_PLAN_NONE 0
#define REMAP_PLAN_BUILD 1
#define REMAP_PLAN_RUN 2
#define REMAP_PLAN_INVALID 0xffffffffu

#define REMAP_PIXELS_PER_INVOCATION 4
#define REMAP_WORKGROUP_SIZE 64

struct RemapParams {
  CameraParams src;  // the input image's camera
  CameraParams dst;  // the output image's camera
  // input_from_output, row-major, rows padded to 4 scalars
  real r00, r01, r02, pad0;
  real r10, r11, r12, pad1;
  real r20, r21, r22, pad2;
  // The input's mip pyramid (Interp "aa"; levels = 1 otherwise): level l is (width >> l) x
  // (height >> l) pixels, starting at pixel level_offset[l] of the input's texel buffer.
  int32_t src_levels, pad3, pad4, pad5;
#ifdef __cplusplus
  uint32_t level_offset[REMAP_MAX_LEVELS];
#else
  uvec4 level_offset4[REMAP_MAX_LEVELS / 4];  // std140: an array of uvec4 packs like C++'s uints
#endif
};

#endif
