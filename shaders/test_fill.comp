#version 450
// Test kernel for the GPU core (engine/gpu/pipeline_gpu_test.cpp): data[i] = i * push.k + kOffset
// for i < push.count, exercising a storage buffer, push constants and a specialization constant.
layout(local_size_x = 64) in;

layout(constant_id = 0) const uint kOffset = 0;

layout(std430, set = 0, binding = 0) writeonly buffer Data { uint data[]; };

layout(push_constant) uniform Push {
  uint count;
  uint k;
} push;

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i < push.count) data[i] = i * push.k + kOffset;
}
