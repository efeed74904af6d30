// vircam_bench_batch: the C++ side of python_remap_bench.py. Times Remapper::Run on a batch (N
// input equirects x K rotations to one output camera, one submission) the way a C++ user calls it:
// Images in, RemapResults (new Images, with masks) out. Prints one line per call and the median.
//
// Usage: vircam_bench_batch --inputs N --views K --width W --height H --to SPEC --calls M [--warmup M] [--serve]
// --serve: after the warm-up, prints "ready" and then runs one call per line read from stdin,
// printing its time, until end of input (so another process can interleave its calls with these).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "engine/core/camera_file.h"
#include "engine/core/rotation.h"
#include "engine/gpu/gpu.h"
#include "engine/ops/remap.h"

int main(int argc, char** argv) {
  int inputs = 4, views = 4, width = 2048, height = 1024, calls = 5, warmup = 1;
  std::string to = "pinhole";
  bool serve = false;
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--serve") {
      serve = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "vircam_bench_batch: %s needs a value\n", a.c_str());
      return 1;
    }
    const std::string v = argv[i + 1];
    if (a == "--inputs") inputs = std::stoi(v);
    else if (a == "--views") views = std::stoi(v);
    else if (a == "--width") width = std::stoi(v);
    else if (a == "--height") height = std::stoi(v);
    else if (a == "--to") to = v;
    else if (a == "--calls") calls = std::stoi(v);
    else if (a == "--warmup") warmup = std::stoi(v);
    else {
      std::fprintf(stderr, "vircam_bench_batch: unknown option %s\n", a.c_str());
      return 1;
    }
  }
  try {
    vircam::Gpu gpu;
    vircam::Remapper remapper(gpu.context());
    const vircam::Camera src = vircam::Camera::Equirect(width, height);
    const vircam::Camera dst = vircam::ResolveCamera(to);
    std::mt19937 rng(1);
    std::vector<vircam::Image> images;
    for (int i = 0; i < inputs; ++i) {
      images.emplace_back(width, height, 3, vircam::PixelType::U8);
      for (auto& b : images.back().data) b = std::byte(rng() & 0xff);
    }
    std::vector<vircam::Remapper::Input> in;
    for (const auto& im : images) in.push_back({&im, src});
    std::vector<vircam::Remapper::Job> jobs;
    for (int i = 0; i < inputs; ++i)
      for (int k = 0; k < views; ++k)
        jobs.push_back({size_t(i), {dst, vircam::RotationFromYawPitchRoll(90.0 * k, 10, 0), vircam::Interp::Bilinear}});
    auto call = [&] {
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<vircam::RemapResult> r = remapper.Run(in, jobs);
      return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    };
    if (serve) {
      for (int c = 0; c < warmup; ++c) call();
      std::printf("ready\n");
      std::fflush(stdout);
      for (std::string line; std::getline(std::cin, line);) {
        std::printf("%.3f\n", call());
        std::fflush(stdout);
      }
      return 0;
    }
    std::vector<double> ms;
    for (int c = 0; c < warmup + calls; ++c) {
      const double t = call();
      if (c >= warmup) {
        ms.push_back(t);
        std::printf("call %d: %.1f ms\n", c - warmup, t);
      }
    }
    std::sort(ms.begin(), ms.end());
    std::printf("median %.1f ms\n", ms[ms.size() / 2]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vircam_bench_batch: %s\n", e.what());
    return 1;
  }
}
