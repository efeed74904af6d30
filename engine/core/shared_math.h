#pragma once
// Brings the math of shaders/shared/ into C++, twice: vircam::shared::f32 is exactly what the
// kernels compute (float), vircam::shared::f64 is the same formulas in double (CPU references and
// property tests). Nothing else in C++ re-implements these formulas.
#include "shaders/shared/shim.h"
// The model ids and the list of models, once, in namespace vircam (camera_math.h uses them).
#include "shaders/shared/camera_models.h"

namespace vircam::shared::f32 {
using real = float;
using real2 = Vec2<float>;
using real3 = Vec3<float>;
#include "shaders/shared/camera_math.h"
#include "shaders/shared/bvh_math.h"
#include "shaders/shared/aa_filter.h"
#include "shaders/shared/tile_order.h"
}  // namespace vircam::shared::f32

namespace vircam::shared::f64 {
using real = double;
using real2 = Vec2<double>;
using real3 = Vec3<double>;
#include "shaders/shared/camera_math.h"
#include "shaders/shared/aa_filter.h"
}  // namespace vircam::shared::f64

namespace vircam::shared {
// The GPU sees f32::CameraParams; pin its layout.
static_assert(sizeof(f32::CameraParams) == 64);
static_assert(offsetof(f32::CameraParams, fx) == 16);
static_assert(offsetof(f32::CameraParams, cos_half_fov) == 48);
static_assert(offsetof(f32::CameraParams, r_max) == 60);
}  // namespace vircam::shared
