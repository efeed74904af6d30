// GPU layout of a ray-list cast (shaders/raycast_rays.comp, engine/ops/raycast.cpp CastRays): rays
// that each have their own origin, direction and range limit (a spinning lidar's firings, each at
// its own pose), one invocation per ray.
//
// Input: a uniform texel buffer (RGBA32UI, floats as their bits), 2 texels per ray:
//   (org x, org y, org z, t_min), (dir x, dir y, dir z, t_max)       = struct CastRay below
// Output: a storage texel buffer (R32UI), 2 words per ray: the range bits (float, metres along the
// unit direction; 0 on a miss) and the mesh triangle hit (0xffffffff: no hit).
// Push constants: RayListPush. Workgroups of RAY_LIST_GROUP rays, spread over a 2D grid
// (groups_x wide) where one row of workgroups cannot hold them all; ray i = (gy * groups_x + gx) *
// RAY_LIST_GROUP + local.
#ifndef VIRCAM_RAY_LIST_LAYOUT_H
#define VIRCAM_RAY_LIST_LAYOUT_H

#define RAY_LIST_GROUP 64
#define RAY_LIST_RAY_TEXELS 2
#define RAY_LIST_RESULT_WORDS 2

#ifdef __cplusplus
struct CastRay {
  float org[3];
  float t_min;  // hits at t <= t_min are ignored
  float dir[3]; // unit length, so t is the range
  float t_max;  // and at t >= t_max
};
struct RayListPush {
  uint32_t count;
  uint32_t groups_x;
};
#endif

#endif
