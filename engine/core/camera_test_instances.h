#pragma once
// The cameras property tests run over: every model, parameters on both sides of the unified
// models' alpha = 1/2 switch, positive and negative xi, radtan domains that end at the cap and
// inside the image, cube maps of both layouts, with and without a fov limit. Every model of the registry
// (shaders/shared/camera_models.h) must be here: CameraRegistry.EveryModelHasTestInstances.
#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/camera.h"

namespace vircam::testing {

inline std::vector<Camera> CameraTestInstances() {
  return {
      Camera(4096, 2048, EquirectModel{}),
      Camera(64, 32, EquirectModel{}),
      Camera(1920, 1200, PinholeModel{1047.7, 1047.7, 960, 600}),
      Camera(640, 480, PinholeModel{500.5, 498.25, 322.1, 241.7}),
      Camera(1280, 1024, DoubleSphereModel{313.6, 313.6, 640, 512, -0.18, 0.59}, 195.0),
      Camera(1280, 1024, DoubleSphereModel{313.6, 313.6, 640, 512, -0.18, 0.59}),
      Camera(800, 800, DoubleSphereModel{260, 262, 401, 398, 0.6, 0.7}),
      Camera(800, 800, DoubleSphereModel{200, 200, 400, 400, -0.5, 0.3}),
      Camera(800, 800, DoubleSphereModel{150, 150, 400, 400, 0.9, 0.2}),
      Camera(800, 800, DoubleSphereModel{150, 150, 400, 400, 0.0, 1.0}),
      Camera(1000, 1000, KannalaBrandtModel{250, 250, 500, 500, {0.02, -0.005, 0.001, -0.0001}}),
      Camera(1000, 800, KannalaBrandtModel{320, 318, 498, 402, {-0.01, 0.03, -0.01, 0.001}}, 190.0),
      // Nearly flat d(theta) around 75 degrees (d' ~ 0.04): plain Newton stalls there.
      Camera(800, 800, KannalaBrandtModel{150, 150, 400, 400, {-0.35, 0.06, -0.001, 0}}),
      Camera(800, 800, UnifiedModel{300, 300, 400, 400, 0.6}),
      Camera(800, 800, UnifiedModel{300, 300, 400, 400, 0.4}),
      Camera(800, 800, ExtUnifiedModel{300, 300, 400, 400, 0.62, 1.1}),
      Camera(800, 800, ExtUnifiedModel{260, 260, 400, 400, 0.3, 0.8}),
      // A typical OpenCV calibration (the domain is the cap), and strong barrel distortion whose
      // domain ends inside the image (its corners are invalid).
      Camera(640, 480, RadTanModel{500.5, 498.25, 322.1, 241.7, -0.28, 0.07, 1e-4, -2e-4, 0}),
      Camera(1280, 960, RadTanModel{600, 602, 641, 479, -0.35, 0.12, 0.002, -0.001, -0.015}),
      Camera(1000, 800, RadTanModel{420, 420, 500, 400, -0.3, 0.02, 0.01, -0.006, 0}, 120.0),
      // FOV near equidistant (w = 0.9), and w = 2 covering almost the whole sphere.
      Camera(800, 800, FovModel{300, 300, 400, 400, 0.9}),
      Camera(1000, 800, FovModel{250, 252, 501, 398, 2.0}),
      Camera(800, 800, FovModel{230, 230, 400, 400, 2.0}, 200.0),
      // Cube maps: horizon and dice, and a fov limit that cuts the side faces.
      Camera(96, 16, CubeModel{}),
      Camera(64, 48, CubeModel{CubeLayout::Dice}),
      Camera(240, 40, CubeModel{}, 170.0),
  };
}

// The registry's models that no camera of `cameras` has (tests over "every model" assert none).
inline std::vector<std::string_view> ModelsMissingFrom(const std::vector<Camera>& cameras) {
  std::vector<std::string_view> missing;
  for (std::string_view name : CameraModelNames())
    if (std::none_of(cameras.begin(), cameras.end(), [&](const Camera& c) { return c.model_name() == name; }))
      missing.push_back(name);
  return missing;
}

inline std::string CameraTestName(size_t index, const Camera& c) {
  return std::string(c.model_name()) + "_" + std::to_string(index);
}

}  // namespace vircam::testing
