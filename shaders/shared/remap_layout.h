// GPU layout of one remap job (shaders/remap.comp, engine/ops/remap.cpp): read by the kernel from
// a storage buffer, written by C++ through the f32 instantiation (engine/core/shared_math.h).
// 16-byte groups of scalars only, so std430 and C++ agree; sizes are pinned by static_assert in
// engine/ops/remap.cpp.
#ifndef VIRCAM_REMAP_LAYOUT_GLSL_GUARD
#ifndef __cplusplus
#define VIRCAM_REMAP_LAYOUT_GLSL_GUARD
#endif

#define REMAP_NEAREST 0
#define REMAP_BILINEAR 1
#define REMAP_BICUBIC 2

#define REMAP_PIXELS_PER_INVOCATION 4
#define REMAP_WORKGROUP_SIZE 64

struct RemapParams {
  CameraParams src;  // the input image's camera
  CameraParams dst;  // the output image's camera
  // input_from_output, row-major, rows padded to 4 scalars
  real r00, r01, r02, pad0;
  real r10, r11, r12, pad1;
  real r20, r21, r22, pad2;
};

#endif
