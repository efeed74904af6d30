#version 450
// Ray-mesh depth: for each pixel centre, unproject with the camera (a specialization constant,
// camera_rays.glsl), rotate into the world, and find the closest hit in the BVH with
// shaders/bvh_traverse.glsl: the CPU reference's tests (engine/core/bvh.cpp Intersect), on
// packets of 4 x 2 pixels per invocation (their rays share the camera centre), so each
// workgroup's 8 invocations cover an 8 x 8 tile, its tile row spread by shared/tile_order.h. The
// GPU tests check that the hits are the CPU reference's.
// Outputs per pixel (R32_UINT storage texel buffers): depth bits (range or z; 0 where nothing is
// hit or the camera sees no ray), the hit triangle's mesh index (0xffffffff: no hit) and, when
// asked, barycentrics (2 words) and the geometric normal in the world frame, facing the camera
// (3 words).
#extension GL_GOOGLE_include_directive : require
#include "shared/shim.h"
#include "shared/camera_math.h"
#include "shared/tile_order.h"
#include "shared/raycast_layout.h"

#define BVH_SET 0
#define BVH_BINDING 1  // 1..16: node chunks, triangle chunks
#define BVH_PACKET (RAYCAST_PACKET_X * RAYCAST_PACKET_Y)
#include "bvh_traverse.glsl"
#include "camera_rays.glsl"

layout(local_size_x = RAYCAST_INVOCATIONS) in;
layout(constant_id = 2) const int KIND = RAYCAST_RANGE;
layout(constant_id = 5) const int WANT_BARY = 0;
layout(constant_id = 6) const int WANT_NORMAL = 0;

layout(std140, set = 0, binding = 0) uniform ParamsBuffer { RaycastParams job; };
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 0, r32ui) uniform writeonly uimageBuffer out_depth;
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 1, r32ui) uniform writeonly uimageBuffer out_id;
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 2, r32ui) uniform writeonly uimageBuffer out_bary;
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 3, r32ui) uniform writeonly uimageBuffer out_normal;

void main() {
  uint w = uint(job.cam.width);
  uint h = uint(job.cam.height);
  uint x0, y0;
  packet_first_pixel(gl_WorkGroupID.x, gl_WorkGroupID.y, gl_LocalInvocationID.x, job.tile_row_stride, gl_NumWorkGroups.y,
                     RAYCAST_TILE_X, RAYCAST_TILE_Y, RAYCAST_PACKET_X, RAYCAST_PACKET_Y, x0, y0);
  vec3 rays[BVH_PACKET];  // camera frame
  vec3 dirs[BVH_PACKET];  // world frame
  bool valid[BVH_PACKET];
  camera_packet_rays(job.cam, vec3(job.r00, job.r01, job.r02), vec3(job.r10, job.r11, job.r12),
                     vec3(job.r20, job.r21, job.r22), x0, y0, RAYCAST_PACKET_X, rays, dirs, valid);
  BvhHit hits[BVH_PACKET];
  bvh_closest_hit_packet(vec3(job.cx, job.cy, job.cz), dirs, valid, job.t_min, job.t_max, hits);
  for (int r = 0; r < BVH_PACKET; ++r) {
    uint x = x0 + uint(r % RAYCAST_PACKET_X), y = y0 + uint(r / RAYCAST_PACKET_X);
    if (x >= w || y >= h) continue;
    uint pixel = y * w + x;
    BvhHit hr = hits[r];
    bool hit = hr.tri != BVH_NO_HIT;
    float depth = hit ? (KIND == RAYCAST_Z ? hr.t * rays[r].z : hr.t) : 0.0;
    imageStore(out_depth, int(pixel), uvec4(floatBitsToUint(depth)));
    imageStore(out_id, int(pixel), uvec4(hit ? bvh_mesh_triangle(hr.tri) : BVH_NO_HIT));
    if (WANT_BARY != 0) {
      imageStore(out_bary, int(2u * pixel), uvec4(floatBitsToUint(hit ? hr.u : 0.0)));
      imageStore(out_bary, int(2u * pixel + 1u), uvec4(floatBitsToUint(hit ? hr.v : 0.0)));
    }
    if (WANT_NORMAL != 0) {
      vec3 n = vec3(0.0);
      if (hit) {
        vec3 p0, p1, p2;
        bvh_triangle_vertices(hr.tri, p0, p1, p2);
        n = normalize(cross(p1 - p0, p2 - p0));
        n = dot(n, dirs[r]) > 0.0 ? -n : n;
      }
      imageStore(out_normal, int(3u * pixel), uvec4(floatBitsToUint(n.x)));
      imageStore(out_normal, int(3u * pixel + 1u), uvec4(floatBitsToUint(n.y)));
      imageStore(out_normal, int(3u * pixel + 2u), uvec4(floatBitsToUint(n.z)));
    }
  }
}
