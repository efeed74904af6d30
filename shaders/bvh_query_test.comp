#version 450
// Test kernel for shaders/bvh_traverse.glsl (engine/ops/bvh_traverse_gpu_test.cpp): every query of
// the include's API for a list of rays, so the tests compare each with its CPU counterpart.
// Ray i: texels 2i (org xyz, t_min bits) and 2i + 1 (dir xyz, t_max bits). Output i, 16 words:
//   closest hit (0/1), t, tri, u, v, any hit (0/1), mesh triangle of tri, p0 p1 p2 (9), 0.
#extension GL_GOOGLE_include_directive : require

#define BVH_SET 0
#define BVH_BINDING 0
#include "bvh_traverse.glsl"

layout(local_size_x = 64) in;
layout(set = 0, binding = BVH_BINDING_COUNT) uniform usamplerBuffer rays;
layout(set = 0, binding = BVH_BINDING_COUNT + 1, r32ui) uniform writeonly uimageBuffer results;

layout(push_constant) uniform Push { uint count; } push;

void put(uint i, uint k, uint value) { imageStore(results, int(16u * i + k), uvec4(value)); }
void putf(uint i, uint k, float value) { put(i, k, floatBitsToUint(value)); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= push.count) return;
  uvec4 a = texelFetch(rays, int(2u * i));
  uvec4 b = texelFetch(rays, int(2u * i + 1u));
  vec3 org = uintBitsToFloat(a.xyz);
  vec3 dir = uintBitsToFloat(b.xyz);
  float t_min = uintBitsToFloat(a.w);
  float t_max = uintBitsToFloat(b.w);
  BvhHit h;
  bool closest = bvh_closest_hit(org, dir, t_min, t_max, h);
  bool any = bvh_any_hit(org, dir, t_min, t_max);
  put(i, 0u, closest ? 1u : 0u);
  putf(i, 1u, closest ? h.t : 0.0);
  put(i, 2u, closest ? h.tri : BVH_NO_HIT);
  putf(i, 3u, closest ? h.u : 0.0);
  putf(i, 4u, closest ? h.v : 0.0);
  put(i, 5u, any ? 1u : 0u);
  vec3 p0 = vec3(0.0), p1 = vec3(0.0), p2 = vec3(0.0);
  if (closest) bvh_triangle_vertices(h.tri, p0, p1, p2);
  put(i, 6u, closest ? bvh_mesh_triangle(h.tri) : BVH_NO_HIT);
  putf(i, 7u, p0.x); putf(i, 8u, p0.y); putf(i, 9u, p0.z);
  putf(i, 10u, p1.x); putf(i, 11u, p1.y); putf(i, 12u, p1.z);
  putf(i, 13u, p2.x); putf(i, 14u, p2.y); putf(i, 15u, p2.z);
}
