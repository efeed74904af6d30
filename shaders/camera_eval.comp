#version 450
// Evaluates the shared camera math on the GPU for the CPU-GPU parity test
// (engine/ops/remap_gpu_test.cpp, CameraMathGpu): project or unproject a list of points.
#extension GL_GOOGLE_include_directive : require
#include "shared/shim.h"
#include "shared/camera_math.h"

layout(local_size_x = 64) in;
layout(constant_id = 0) const int MODEL = 0;
layout(constant_id = 1) const int UNPROJECT = 1;
// The dispatch every kernel uses (plain ifs on the specialization constant), so the parity test
// checks what the kernels run.
CAM_DEFINE_PROJECT(eval_project, MODEL)
CAM_DEFINE_UNPROJECT(eval_unproject, MODEL)

layout(std430, set = 0, binding = 0) readonly buffer Params { CameraParams cam; uint count; };
layout(std430, set = 0, binding = 1) readonly buffer Inputs { float inputs[]; };    // 3 floats per point
layout(std430, set = 0, binding = 2) writeonly buffer Outputs { float outputs[]; };  // 4 floats per point

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  if (UNPROJECT != 0) {
    vec3 ray;
    bool ok = eval_unproject(cam, vec2(inputs[3 * i], inputs[3 * i + 1]), ray);
    outputs[4 * i] = ray.x;
    outputs[4 * i + 1] = ray.y;
    outputs[4 * i + 2] = ray.z;
    outputs[4 * i + 3] = ok ? 1.0 : 0.0;
  } else {
    vec2 px;
    bool ok = eval_project(cam, vec3(inputs[3 * i], inputs[3 * i + 1], inputs[3 * i + 2]), px);
    outputs[4 * i] = px.x;
    outputs[4 * i + 1] = px.y;
    outputs[4 * i + 2] = 0.0;
    outputs[4 * i + 3] = ok ? 1.0 : 0.0;
  }
}
