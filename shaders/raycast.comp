#version 450
// Ray-mesh depth: for each pixel centre, unproject with the camera (a specialization constant, as
// in remap.comp), rotate into the world, and find the closest hit in the BVH with
// shaders/bvh_traverse.glsl (the CPU reference's tests and node order, engine/core/bvh.cpp
// Intersect, with leaves tested later; the GPU tests check that both give the same hits). Each
// workgroup covers an 8 x 8 tile, its tile row spread by shared/tile_order.h.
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
#include "bvh_traverse.glsl"

layout(local_size_x = RAYCAST_TILE_X, local_size_y = RAYCAST_TILE_Y) in;
layout(constant_id = 0) const int MODEL = 0;
layout(constant_id = 1) const int HAS_FOV = 0;
layout(constant_id = 2) const int KIND = RAYCAST_RANGE;
layout(constant_id = 5) const int WANT_BARY = 0;
layout(constant_id = 6) const int WANT_NORMAL = 0;

layout(std140, set = 0, binding = 0) uniform ParamsBuffer { RaycastParams job; };
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 0, r32ui) uniform writeonly uimageBuffer out_depth;
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 1, r32ui) uniform writeonly uimageBuffer out_id;
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 2, r32ui) uniform writeonly uimageBuffer out_bary;
layout(set = 0, binding = BVH_BINDING + BVH_BINDING_COUNT + 3, r32ui) uniform writeonly uimageBuffer out_normal;

bool cam_unproject_px(vec2 px, out vec3 ray) {
  CameraParams c = job.cam;
  if (HAS_FOV == 0) c.cos_half_fov = -2.0;  // no fov limit: lets the check fold away
  if (MODEL == CAM_EQUIRECT) return equirect_unproject(c, px, ray);
  if (MODEL == CAM_PINHOLE) return pinhole_unproject(c, px, ray);
  if (MODEL == CAM_DOUBLE_SPHERE) return ds_unproject(c, px, ray);
  if (MODEL == CAM_KANNALA_BRANDT) return kb_unproject(c, px, ray);
  if (MODEL == CAM_CUBE) return cube_unproject(c, px, ray);
  if (MODEL == CAM_UNIFIED) return ucm_unproject(c, px, ray);
  if (MODEL == CAM_EXT_UNIFIED) return eucm_unproject(c, px, ray);
  if (MODEL == CAM_RADTAN) return rt_unproject(c, px, ray);
  return fov_unproject(c, px, ray);
}

void main() {
  uint x = gl_GlobalInvocationID.x;
  uint y = spread_tile_row(gl_WorkGroupID.y, job.tile_row_stride, gl_NumWorkGroups.y) * uint(RAYCAST_TILE_Y) +
           gl_LocalInvocationID.y;
  uint w = uint(job.cam.width);
  if (x >= w || y >= uint(job.cam.height)) return;
  uint pixel = y * w + x;
  vec3 ray;
  bool ok = cam_unproject_px(vec2(float(x) + 0.5, float(y) + 0.5), ray);
  vec3 dir = vec3(job.r00 * ray.x + job.r01 * ray.y + job.r02 * ray.z, job.r10 * ray.x + job.r11 * ray.y + job.r12 * ray.z,
                  job.r20 * ray.x + job.r21 * ray.y + job.r22 * ray.z);
  BvhHit h;
  h.tri = BVH_NO_HIT;
  bool hit = ok && bvh_closest_hit(vec3(job.cx, job.cy, job.cz), dir, job.t_min, job.t_max, h);
  float depth = hit ? (KIND == RAYCAST_Z ? h.t * ray.z : h.t) : 0.0;
  imageStore(out_depth, int(pixel), uvec4(floatBitsToUint(depth)));
  imageStore(out_id, int(pixel), uvec4(hit ? bvh_mesh_triangle(h.tri) : BVH_NO_HIT));
  if (WANT_BARY != 0) {
    imageStore(out_bary, int(2u * pixel), uvec4(floatBitsToUint(hit ? h.u : 0.0)));
    imageStore(out_bary, int(2u * pixel + 1u), uvec4(floatBitsToUint(hit ? h.v : 0.0)));
  }
  if (WANT_NORMAL != 0) {
    vec3 n = vec3(0.0);
    if (hit) {
      vec3 p0, p1, p2;
      bvh_triangle_vertices(h.tri, p0, p1, p2);
      n = normalize(cross(p1 - p0, p2 - p0));
      n = dot(n, dir) > 0.0 ? -n : n;
    }
    imageStore(out_normal, int(3u * pixel), uvec4(floatBitsToUint(n.x)));
    imageStore(out_normal, int(3u * pixel + 1u), uvec4(floatBitsToUint(n.y)));
    imageStore(out_normal, int(3u * pixel + 2u), uvec4(floatBitsToUint(n.z)));
  }
}
