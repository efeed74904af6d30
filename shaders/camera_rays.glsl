// Pixel rays of the per-pixel ray kernels (shaders/raycast.comp, shaders/render.comp), one
// definition for both. The camera model is specialization constant 0 (MODEL, a CAM_* of
// shared/camera_math.h) and 1 (HAS_FOV: the camera has a field-of-view limit), declared here, so a
// shader including this keeps its own ids above 1. Include after shared/camera_math.h and
// bvh_traverse.glsl (packets of BVH_PACKET rays).
#ifndef VIRCAM_CAMERA_RAYS_GLSL
#define VIRCAM_CAMERA_RAYS_GLSL

layout(constant_id = 0) const int MODEL = 0;
layout(constant_id = 1) const int HAS_FOV = 0;

// One plain `if` per model on MODEL (shared/camera_math.h's CAM_DEFINE_UNPROJECT, from the model
// registry), folded when the pipeline is created.
CAM_DEFINE_UNPROJECT(cam_model_unproject, MODEL)

bool cam_unproject_px(CameraParams c, vec2 px, out vec3 ray) {
  if (HAS_FOV == 0) c.cos_half_fov = -2.0;  // no fov limit: lets the check fold away
  return cam_model_unproject(c, px, ray);
}

// The rays through the pixel centres of a packet: BVH_PACKET pixels, packet_x per row, from
// (x0, y0). rays: camera frame; dirs: world frame, world_from_cam's rotation given by its rows;
// valid: the camera sees a ray there and the pixel lies in the image.
void camera_packet_rays(CameraParams cam, vec3 row0, vec3 row1, vec3 row2, uint x0, uint y0, uint packet_x,
                        out vec3 rays[BVH_PACKET], out vec3 dirs[BVH_PACKET], out bool valid[BVH_PACKET]) {
  for (int r = 0; r < BVH_PACKET; ++r) {
    uint x = x0 + uint(r) % packet_x, y = y0 + uint(r) / packet_x;
    vec3 ray;
    valid[r] = cam_unproject_px(cam, vec2(float(x) + 0.5, float(y) + 0.5), ray) && x < uint(cam.width) &&
               y < uint(cam.height);
    rays[r] = ray;
    dirs[r] = vec3(row0.x * ray.x + row0.y * ray.y + row0.z * ray.z, row1.x * ray.x + row1.y * ray.y + row1.z * ray.z,
                   row2.x * ray.x + row2.y * ray.y + row2.z * ray.z);
  }
}

#endif
