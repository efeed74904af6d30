// The registry of camera models: one line per model, compiled by both glslang and the C++
// compiler. Everything that switches on a model expands this list (an X-macro) instead of
// writing the models out again:
//   GLSL and C++   the ids CAM_<ID> (below), cam_project / cam_unproject, and the
//                  specialization-constant dispatch of every kernel (CAM_DEFINE_PROJECT /
//                  CAM_DEFINE_UNPROJECT in camera_math.h)
//   C++            the std::variant CameraModel and the model names (engine/core/camera.h), the
//                  per-image dispatch cam_visit, checks, Describe, the camera-file keys, their
//                  reading and writing (engine/core/camera_file.cpp), CameraFromKeys
//   tests          every property, GPU-parity and file round-trip test iterates it (a model
//                  without test instances fails CameraRegistry.EveryModelHasTestInstances), and
//                  docs/cameras.md's list of models is checked against it
//
// A line is X(A, ID, N, name, prefix, Type):
//   ID      CAM_<ID>, the model id's name;  N  its value (CameraParams::model and the kernels'
//           specialization constant: never renumber a model);
//   name    the model's name in camera files, specs and messages (C++ stringifies it);
//   prefix  its math in camera_math.h: prefix_project and prefix_unproject;
//   Type    its parameter struct in engine/core/camera.h (ignored by GLSL);
// and A is what the expansion passes through (a specialization constant, a functor).
//
// Adding a model: its math section in camera_math.h (formulas, domain, prefix_project /
// prefix_unproject), its parameter struct in engine/core/camera.h (fields, file keys, Check,
// SetParams), one line here, and its section in docs/cameras.md.
#ifndef VIRCAM_CAMERA_MODELS_H
#define VIRCAM_CAMERA_MODELS_H

// clang-format off
#define VC_CAMERA_MODELS(X, A) \
  X(A, EQUIRECT,       0, equirect,         equirect, EquirectModel)      \
  X(A, PINHOLE,        1, pinhole,          pinhole,  PinholeModel)       \
  X(A, DOUBLE_SPHERE,  2, double_sphere,    ds,       DoubleSphereModel)  \
  X(A, KANNALA_BRANDT, 3, kannala_brandt,   kb,       KannalaBrandtModel) \
  X(A, UNIFIED,        4, unified,          ucm,      UnifiedModel)       \
  X(A, EXT_UNIFIED,    5, extended_unified, eucm,     ExtUnifiedModel)    \
  X(A, RADTAN,         6, pinhole_radtan,   rt,       RadTanModel)        \
  X(A, FOV,            7, fov,              fov,      FovModel)           \
  X(A, CUBE,           8, cube,             cube,     CubeModel)
// clang-format on

// The ids: `const int CAM_PINHOLE = 1;` ... (C++: constexpr, in namespace vircam).
#ifdef __cplusplus
namespace vircam {
#define VC_CAM_ID_(A, ID, N, NAME, PREFIX, TYPE) constexpr int CAM_##ID = N;
#else
#define VC_CAM_ID_(A, ID, N, NAME, PREFIX, TYPE) const int CAM_##ID = N;
#endif
VC_CAMERA_MODELS(VC_CAM_ID_, _)
#undef VC_CAM_ID_
#ifdef __cplusplus
}  // namespace vircam
#endif

#endif  // VIRCAM_CAMERA_MODELS_H
