#version 450
// Test kernel for shaders/bvh_traverse.glsl's packet query (engine/ops/bvh_traverse_gpu_test.cpp):
// one packet of BVH_PACKET rays from one origin per invocation, so the test compares each ray's
// hit with the CPU traversal's. Packet i: texel 10i (org xyz, t_min bits), 10i + 1 (t_max bits,
// 0, 0, 0), 10i + 2 + r (dir xyz of ray r, 1 if valid). Output per ray (8 words, ray 8i + r):
//   hit (0/1), t, tri, u, v, 0, 0, 0.
#extension GL_GOOGLE_include_directive : require

#define BVH_SET 0
#define BVH_BINDING 0
#define BVH_PACKET 8
#include "bvh_traverse.glsl"

layout(local_size_x = 8) in;
layout(set = 0, binding = BVH_BINDING_COUNT) uniform usamplerBuffer packets;
layout(set = 0, binding = BVH_BINDING_COUNT + 1, r32ui) uniform writeonly uimageBuffer results;

layout(push_constant) uniform Push { uint count; } push;

void put(uint ray, uint k, uint value) { imageStore(results, int(8u * ray + k), uvec4(value)); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= push.count) return;
  uvec4 a = texelFetch(packets, int(10u * i));
  uvec4 b = texelFetch(packets, int(10u * i + 1u));
  vec3 dirs[BVH_PACKET];
  bool valid[BVH_PACKET];
  for (int r = 0; r < BVH_PACKET; ++r) {
    uvec4 d = texelFetch(packets, int(10u * i + 2u + uint(r)));
    dirs[r] = uintBitsToFloat(d.xyz);
    valid[r] = d.w != 0u;
  }
  BvhHit hits[BVH_PACKET];
  bvh_closest_hit_packet(uintBitsToFloat(a.xyz), dirs, valid, uintBitsToFloat(a.w), uintBitsToFloat(b.x), hits);
  for (int r = 0; r < BVH_PACKET; ++r) {
    uint ray = 8u * i + uint(r);
    bool hit = hits[r].tri != BVH_NO_HIT;
    put(ray, 0u, hit ? 1u : 0u);
    put(ray, 1u, floatBitsToUint(hit ? hits[r].t : 0.0));
    put(ray, 2u, hits[r].tri);
    put(ray, 3u, floatBitsToUint(hit ? hits[r].u : 0.0));
    put(ray, 4u, floatBitsToUint(hit ? hits[r].v : 0.0));
    for (uint k = 5u; k < 8u; ++k) put(ray, k, 0u);
  }
}
