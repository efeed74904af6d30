#pragma once
// The cameras property tests run over: every model, parameters on both sides of the unified
// models' alpha = 1/2 switch, positive and negative xi, with and without a fov limit.
#include <string>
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
      Camera(800, 800, UnifiedModel{300, 300, 400, 400, 0.6}),
      Camera(800, 800, UnifiedModel{300, 300, 400, 400, 0.4}),
      Camera(800, 800, ExtUnifiedModel{300, 300, 400, 400, 0.62, 1.1}),
      Camera(800, 800, ExtUnifiedModel{260, 260, 400, 400, 0.3, 0.8}),
  };
}

inline std::string CameraTestName(size_t index, const Camera& c) {
  return std::string(c.model_name()) + "_" + std::to_string(index);
}

}  // namespace vircam::testing
