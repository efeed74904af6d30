// The C++ side of the Python render test (test_render.py): RenderCpu of a scene file for a camera
// at every pose of an hloc pose file, written losslessly, so the bindings can be compared bit for bit.
//   vircam_render_ref SCENE CAMERA POSES OUT_DIR TONE EXPOSURE AMBIENT SHADOWS(0|1) KIND(range|z)
// Writes OUT_DIR/<i>_rgb.png, <i>_depth.exr and <i>_mask.png for the i-th pose.
#include <cstdio>
#include <exception>
#include <string>

#include "engine/core/bvh.h"
#include "engine/core/camera_file.h"
#include "engine/core/scene_io.h"
#include "engine/ops/render.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"

int main(int argc, char** argv) {
  if (argc != 10) {
    std::fprintf(stderr, "usage: vircam_render_ref SCENE CAMERA POSES OUT_DIR TONE EXPOSURE AMBIENT SHADOWS KIND\n");
    return 2;
  }
  try {
    using namespace vircam;
    const Scene scene = ReadScene(argv[1]);
    const Bvh bvh = BuildBvh(scene.mesh);
    const Camera camera = ResolveCamera(argv[2]);
    const PoseList poses = ReadPoses(argv[3], PoseFormat::Hloc);
    const std::string out = argv[4];
    RenderOptions o;
    o.lighting.tone = *ToneCurveFromName(argv[5]);
    o.lighting.exposure = std::stof(argv[6]);
    o.lighting.ambient = Eigen::Vector3f::Constant(std::stof(argv[7]));
    o.lighting.shadows = std::string(argv[8]) == "1";
    o.depth_kind = *DepthKindFromName(argv[9]);
    for (size_t i = 0; i < poses.size(); ++i) {
      const RenderResult r = RenderCpu(scene, bvh, {camera, poses[i].pose.cam_from_world()}, o);
      const std::string stem = out + "/" + std::to_string(i);
      WriteImage(stem + "_rgb.png", r.rgb);
      WriteImage(stem + "_depth.exr", r.depth);
      WriteImage(stem + "_mask.png", r.mask);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vircam_render_ref: %s\n", e.what());
    return 1;
  }
  return 0;
}
