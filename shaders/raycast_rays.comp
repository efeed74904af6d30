#version 450
// Closest hit of each ray of a list (shaders/shared/ray_list_layout.h): every ray has its own
// origin, direction and range limits, so a spinning lidar's firings, each at its own pose along a
// trajectory, are cast in one dispatch. One ray per invocation (the rays share no origin, so the
// packet traversal of raycast.comp does not apply). CPU reference: engine/core/bvh.h Intersect
// (engine/ops/raycast.h CastRaysCpu).
#extension GL_GOOGLE_include_directive : require
#include "shared/ray_list_layout.h"

#define BVH_SET 0
#define BVH_BINDING 0  // 0..15: node chunks, triangle chunks
#include "bvh_traverse.glsl"

layout(local_size_x = RAY_LIST_GROUP) in;
layout(set = 0, binding = BVH_BINDING_COUNT) uniform usamplerBuffer rays;
layout(set = 0, binding = BVH_BINDING_COUNT + 1, r32ui) uniform writeonly uimageBuffer results;

layout(push_constant) uniform Push {
  uint count;
  uint groups_x;
} push;

void main() {
  uint i = (gl_WorkGroupID.y * push.groups_x + gl_WorkGroupID.x) * uint(RAY_LIST_GROUP) + gl_LocalInvocationID.x;
  if (i >= push.count) return;
  uvec4 a = texelFetch(rays, int(RAY_LIST_RAY_TEXELS * i));
  uvec4 b = texelFetch(rays, int(RAY_LIST_RAY_TEXELS * i + 1u));
  BvhHit h;
  bool hit = bvh_closest_hit(uintBitsToFloat(a.xyz), uintBitsToFloat(b.xyz), uintBitsToFloat(a.w), uintBitsToFloat(b.w), h);
  imageStore(results, int(RAY_LIST_RESULT_WORDS * i), uvec4(floatBitsToUint(hit ? h.t : 0.0)));
  imageStore(results, int(RAY_LIST_RESULT_WORDS * i + 1u), uvec4(hit ? bvh_mesh_triangle(h.tri) : BVH_NO_HIT));
}
