// The installed package in use, as an application would use it: the high-level API (cameras, the
// GPU remap on a device vircam creates) with no Vulkan header, checked against the CPU reference;
// then adopt.cpp's host-owned device. Exit code 0 when every check passed.
#include <cmath>
#include <cstdio>
#include <string>

#include "engine/core/camera_file.h"
#include "engine/core/rotation.h"
#include "engine/gpu/gpu.h"
#include "engine/ops/remap.h"
#include "host/io/image_io.h"

#ifdef VK_VERSION_1_0
#error "the high-level API must not need Vulkan headers"
#endif

namespace package_test {

// A smooth image of the ray direction, seen by an equirect: the remap of it is easy to compare.
vircam::Image SmoothPanorama(int width, int height) {
  const vircam::Camera cam = vircam::Camera::Equirect(width, height);
  vircam::Image im(width, height, 1, vircam::PixelType::F32);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const vircam::Vec3 d = *cam.unproject({x + 0.5, y + 0.5});
      im.at<float>(x, y, 0) = float(0.5 + 0.3 * d.x() - 0.2 * d.y() * d.z());
    }
  return im;
}

// GPU against RemapCpu: values within 1e-3 where both see the ray, masks equal but for at most
// 1% of pixels (the rim, where float and double round differently). Returns the failures.
int Compare(const vircam::RemapResult& gpu, const vircam::RemapResult& cpu, const char* what) {
  int bad_mask = 0, bad_value = 0, valid = 0;
  for (int y = 0; y < gpu.image.height; ++y)
    for (int x = 0; x < gpu.image.width; ++x) {
      const bool a = gpu.mask.at<uint8_t>(x, y, 0) == 255, b = cpu.mask.at<uint8_t>(x, y, 0) == 255;
      bad_mask += a != b;
      if (a && b) {
        ++valid;
        bad_value += !(std::abs(gpu.image.at<float>(x, y, 0) - cpu.image.at<float>(x, y, 0)) <= 1e-3f);
      }
    }
  const int pixels = gpu.image.width * gpu.image.height;
  const bool ok = bad_value == 0 && bad_mask * 100 <= pixels && valid * 2 > pixels;
  std::printf("%s: %d valid pixels, %d values off by > 1e-3, %d mask differences: %s\n", what, valid, bad_value,
              bad_mask, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}

int RemapOn(vircam::Gpu& gpu, const char* what) {
  const vircam::Image pano = SmoothPanorama(128, 64);
  const vircam::Camera from = vircam::Camera::Equirect(128, 64);
  // fisheye3's model at a test's size
  const vircam::Camera to(64, 52, vircam::DoubleSphereModel{16, 16, 32, 26, -0.18, 0.59}, 195.0);
  const vircam::RemapOutput out{to, vircam::RotationFromYawPitchRoll(30, 10, 0), vircam::Interp::Bilinear};
  vircam::Remapper remapper(gpu.context());
  return Compare(remapper.Run(pano, from, out), vircam::RemapCpu(pano, from, out), what);
}

int AdoptedDevice();  // adopt.cpp

}  // namespace package_test

int main() {
  int failures = 0;
  try {
    vircam::Gpu gpu;
    std::printf("vircam::Gpu on %s\n", gpu.device_name().c_str());
    failures += package_test::RemapOn(gpu, "remap on vircam's own device");
  } catch (const std::exception& e) {
    std::printf("FAILED: %s\n", e.what());
    ++failures;
  }
  failures += package_test::AdoptedDevice();
  return failures == 0 ? 0 : 1;
}
