// The C++ side of the Python camera tests (test_camera.py): Camera::project / unproject of a
// camera spec on points read from a file, so the bindings can be compared value for value.
//   vircam_camera_grid SPEC project   IN OUT    IN: N x 3 float64 rays;   OUT: N x 3 (u, v, valid)
//   vircam_camera_grid SPEC unproject IN OUT    IN: N x 2 float64 pixels; OUT: N x 4 (x, y, z, valid)
// Invalid results are NaN, valid is 0 or 1. Raw little-endian float64, row-major.
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "engine/core/camera_file.h"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: vircam_camera_grid SPEC project|unproject IN OUT\n");
    return 2;
  }
  try {
    const vircam::Camera camera = vircam::ResolveCamera(argv[1]);
    const std::string mode = argv[2];
    std::ifstream in(argv[3], std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<double> v(bytes.size() / sizeof(double));
    std::copy(bytes.begin(), bytes.begin() + v.size() * sizeof(double), reinterpret_cast<char*>(v.data()));
    std::vector<double> out;
    if (mode == "project") {
      for (size_t i = 0; i + 2 < v.size(); i += 3) {
        const auto px = camera.project({v[i], v[i + 1], v[i + 2]});
        out.insert(out.end(), {px ? px->x() : NAN, px ? px->y() : NAN, px ? 1.0 : 0.0});
      }
    } else if (mode == "unproject") {
      for (size_t i = 0; i + 1 < v.size(); i += 2) {
        const auto ray = camera.unproject({v[i], v[i + 1]});
        out.insert(out.end(), {ray ? ray->x() : NAN, ray ? ray->y() : NAN, ray ? ray->z() : NAN, ray ? 1.0 : 0.0});
      }
    } else {
      std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
      return 2;
    }
    std::ofstream o(argv[4], std::ios::binary);
    o.write(reinterpret_cast<const char*>(out.data()), std::streamsize(out.size() * sizeof(double)));
    return o ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vircam_camera_grid: %s\n", e.what());
    return 1;
  }
}
