// vircam_bench_crop: frames/s of `vircam crop` (host/views/crop.h on the streaming pipeline) against the
// time of its stages measured alone on the same frames, in one run (issue 3's benchmark).
//
// The job: 360Loc's query crops — JPEG 360° frames in (4096x2048 by default), 2 crops x 4 cameras
// (pinhole, fisheye1, fisheye2, fisheye3 presets) per frame out as JPEG (quality 95), bilinear.
// Stages alone, each over all frames, one after the other:
//   decode  each frame straight into its device buffer (Remapper::UploadWith + ReadImageInto:
//           OpenImageIO -> libjpeg-turbo writing the RGBx layout the kernel reads), one thread, as
//           the pipeline does; beside it what that replaced: ReadImage into an Image, then
//           Remapper::Upload of it (a copy, and the RGBx expansion); and what a device whose
//           memory is not host-visible gets: decode into pinned staging, then a device copy
//   remap   Remapper::Run of the frame's 8 crops (compute, download), one submission each,
//           with the automatic remap plans of views that repeat (--fixed-rig)
//   encode  WriteImage of the 8 crops (JPEG q95, atomic: temp + fsync + rename), one thread
// For each stage: wall time and this process's CPU time (all its threads: lavapipe's compute
// threads are in the process). Bounds:
//   CPU-shared bound   cores / (decode + remap + encode CPU seconds per frame): what the stages
//                      cost when every core is busy with one of them (lavapipe: the remap is on the
//                      CPU too);
//   codec floor        cores / (decode + encode CPU seconds per frame): the bound once a GPU
//                      takes the remap off the CPU.
// Then the pipeline (RenderQueryCrops with --force semantics) on the same scene: frames/s and its
// ratio to the bound for the device it ran on (goal >= 0.9).
//
// The pipeline runs twice, interleaved over --reps rounds (best of each): with remap plans (the
// default: a view seen again reuses its positions, engine/ops/remap.h) and with plan_cache_bytes 0.
// With --fixed-rig every frame has the same pose, so its 8 crops repeat from frame to frame (a rig
// fixed on a vehicle) and the plans pay; without it each frame turns by 17 degrees, nothing
// repeats, and the two runs show what the plans' bookkeeping costs.
//
// Usage: vircam_bench_crop [--quick] [--frames N] [--width W] [--fixed-rig] [--reps R] [--device NAME] [--keep DIR]
//   --quick   3 frames of 1024x512 (a smoke run: checks that the pipeline's crops are the stage
//             run's, byte for byte)
//   --frames  frames (default 12); --width equirect width (default 4096; height = width / 2)
//   --keep    build the scene in DIR and leave it (default: a temp folder, removed)
// Exit: 0; 1 for an error; 2 if a pipeline crop differs from the same crop made stage by stage.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/core/camera_file.h"
#include "engine/core/rotation.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "host/views/crop.h"
#include "host/dataset/loc360.h"
#include "host/io/image_io.h"

namespace fs = std::filesystem;
using namespace vircam;

namespace {

struct Times {
  double wall = 0, cpu = 0;
};

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double CpuNow() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
template <class F>
Times Measure(F&& f) {
  const double w0 = Now(), c0 = CpuNow();
  f();
  return {Now() - w0, CpuNow() - c0};
}

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nlohmann::ordered_json Matrix(const Mat3& r, double t) {
  nlohmann::ordered_json m = nlohmann::ordered_json::array();
  for (int i = 0; i < 3; ++i) m.push_back({r(i, 0), r(i, 1), r(i, 2), t * (i + 1)});
  m.push_back({0, 0, 0, 1});
  return m;
}

// A textured panorama: smooth colour gradients, a grid and per-frame noise, so that JPEG does the
// work it does on a photo (flat images encode and decode faster than real ones).
Image Panorama(int w, int f) {
  Image im(w, w / 2, 3, PixelType::U8);
  uint32_t s = 0x9e3779b9u * uint32_t(f + 1);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      s = s * 1664525u + 1013904223u;
      const int noise = int(s >> 27) - 16;
      const double u = double(x) / w, v = double(y) / im.height;
      const bool line = (x + 7 * f) % 64 < 2 || y % 48 < 2;
      for (int c = 0; c < 3; ++c) {
        const double g = 128 + 90 * std::sin(6.283 * (u * (c + 1) + v * (2 - c)) + f) + (line ? 60 : 0) + noise;
        im.at<uint8_t>(x, y, c) = uint8_t(std::clamp(g, 0.0, 255.0));
      }
    }
  return im;
}

const char* kCameras[] = {"pinhole", "fisheye1", "fisheye2", "fisheye3"};

// The scene: query_360/daytime_360_0 with `frames` JPEGs, and 2 crops per camera per frame.
void MakeScene(const fs::path& root, int frames, int width, bool fixed_rig) {
  nlohmann::ordered_json frame_poses;
  std::vector<nlohmann::ordered_json> crops(4);
  for (int f = 0; f < frames; ++f) {
    char name[16];
    std::snprintf(name, sizeof name, "%05d", f);
    WriteImage(root / "query_360/daytime_360_0/image" / (std::string(name) + ".jpg"), Panorama(width, f), {95});
    const Mat3 wf = RotationFromYawPitchRoll(fixed_rig ? 0.0 : 17.0 * f, 0, 0);
    frame_poses[std::string(name) + ".jpg"] = Matrix(wf, f);
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 2; ++k)
        crops[c][std::string(name) + "_" + std::to_string(k) + ".jpg"] =
            Matrix(wf * RotationFromYawPitchRoll(-150 + 90 * c + 45 * k, 10.0 * k - 5, 0), f);
  }
  auto write = [](const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  };
  write(root / "query_360/daytime_360_0/camera_pose.json", frame_poses.dump());
  for (int c = 0; c < 4; ++c) {
    fs::create_directories(root / "camera_config");
    WriteCameraFile(root / "camera_config" / (std::string(kCameras[c]) + ".yaml"), *CameraPreset(kCameras[c]));
    write(root / ("query_" + std::string(kCameras[c])) / ("daytime_" + std::string(kCameras[c]) + "_0") / "camera_pose.json",
          crops[c].dump());
  }
}

int Run(int argc, char** argv) {
  int frames = 12, width = 4096, reps = 1;
  std::string device, keep;
  bool quick = false, fixed_rig = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--quick") quick = true;
    else if (a == "--frames") frames = std::stoi(value());
    else if (a == "--width") width = std::stoi(value());
    else if (a == "--device") device = value();
    else if (a == "--fixed-rig") fixed_rig = true;
    else if (a == "--reps") reps = std::stoi(value());
    else if (a == "--keep") keep = value();
    else throw std::invalid_argument("unknown option " + a + " (see the comment at the top of tools/bench/crop_bench.cpp)");
  }
  if (quick) frames = 3, width = 1024;
  if (frames < 1 || width < 64 || width % 2 || reps < 1)
    throw std::invalid_argument("--frames >= 1, an even --width >= 64, --reps >= 1");

  fs::path root;
  if (keep.empty()) {
    std::string t = (fs::temp_directory_path() / "vircam_bench_crop_XXXXXX").string();
    if (!::mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
    root = t;
  } else {
    root = keep;
  }
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      if (!p.empty()) fs::remove_all(p);
    }
  } cleanup{keep.empty() ? root : fs::path()};

  std::printf("vircam_bench_crop: %d frames %dx%d JPEG q95 -> 2 crops x 4 cameras (pinhole, fisheye1-3), bilinear, JPEG q95; %s\n",
              frames, width, width / 2, fixed_rig ? "fixed rig (the same 8 views every frame)" : "each frame turned by 17 deg");
  MakeScene(root, frames, width, fixed_rig);
  const Loc360Scene scene = OpenLoc360Scene(root);
  gpu::Context ctx({.device = device});
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("device: %s; %u hardware threads; decoder: OpenImageIO %s -> libjpeg-turbo\n", ctx.info().name.c_str(), cores,
              "(jpeg plugin)");

  // The jobs, exactly as the crop planner makes them.
  std::vector<fs::path> inputs;
  std::vector<std::vector<std::pair<RemapOutput, fs::path>>> views(static_cast<size_t>(frames));
  {
    nlohmann::json fp = nlohmann::json::parse(Bytes(root / "query_360/daytime_360_0/camera_pose.json"));
    for (int f = 0; f < frames; ++f) {
      char name[16];
      std::snprintf(name, sizeof name, "%05d", f);
      inputs.push_back(root / "query_360/daytime_360_0/image" / (std::string(name) + ".jpg"));
      auto rot = [](const nlohmann::json& m) {
        Mat3 r;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) r(i, j) = m[i][j].get<double>();
        return r;
      };
      const Mat3 wf = rot(fp[std::string(name) + ".jpg"]);
      for (int c = 0; c < 4; ++c) {
        const fs::path seq = root / ("query_" + std::string(kCameras[c])) / ("daytime_" + std::string(kCameras[c]) + "_0");
        nlohmann::json cp = nlohmann::json::parse(Bytes(seq / "camera_pose.json"));
        for (int k = 0; k < 2; ++k) {
          const std::string crop = std::string(name) + "_" + std::to_string(k);
          views[size_t(f)].push_back({{scene.cameras.at(kCameras[c]), wf.transpose() * rot(cp[crop + ".jpg"]), Interp::Bilinear},
                                      root / "stages" / (std::string(kCameras[c]) + "_" + crop + ".jpg")});
        }
      }
    }
  }

  // Stages alone. The pipeline decodes each frame straight into its device buffer (in place:
  // Remapper::UploadWith + ReadImageInto); decode into an Image and then upload it (a copy, and
  // for 8-bit RGB the RGBx expansion) is what it did before, measured beside it.
  std::vector<Image> decoded;
  const Times decode = Measure([&] {
    for (const fs::path& p : inputs) decoded.push_back(ReadImage(p));
  });
  Remapper remapper(ctx);
  std::vector<Remapper::ResidentImage> uploaded;
  const Times upload = Measure([&] {
    for (const Image& im : decoded) uploaded.push_back(remapper.Upload(im));
  });
  uploaded.clear();
  decoded.clear();
  std::vector<Remapper::ResidentImage> resident;
  const Times decode_in_place = Measure([&] {
    for (const fs::path& p : inputs) {
      const ImageInfo info = ProbeImage(p);
      resident.push_back(Remapper::UploadWith(ctx, info.width, info.height, info.channels, info.type, [&](const Remapper::InputPixels& px) {
        ReadImageInto(p, info, px.data, px.pixel_stride, px.row_stride);
      }));
    }
  });
  // What a device whose memory is not host-visible (a discrete GPU) gets: the decoder writes into
  // a pinned staging buffer, then the device copies it (on lavapipe that copy is the driver's
  // memcpy, so this is an upper bound of its host side).
  const Times decode_staged = Measure([&] {
    for (const fs::path& p : inputs) {
      const ImageInfo info = ProbeImage(p);
      Remapper::UploadWith(ctx, info.width, info.height, info.channels, info.type, [&](const Remapper::InputPixels& px) {
        ReadImageInto(p, info, px.data, px.pixel_stride, px.row_stride);
      }, gpu::TransferPath::Staging);
    }
  });
  std::vector<std::vector<RemapResult>> remapped;
  {
    const Remapper::Input in{nullptr, Camera::Equirect(width, width / 2), &resident[0]};
    const Remapper::Job job{0, views[0][0].first, false};
    remapper.Run(std::span(&in, 1), std::span(&job, 1));  // pipelines built, untimed
  }
  const Times remap = Measure([&] {
    for (int f = 0; f < frames; ++f) {
      const Remapper::Input in{nullptr, Camera::Equirect(width, width / 2), &resident[size_t(f)]};
      std::vector<Remapper::Job> jobs;
      for (const auto& v : views[size_t(f)]) jobs.push_back({0, v.first, false});
      remapped.push_back(remapper.Run(std::span(&in, 1), jobs));
    }
  });
  resident.clear();
  const Times encode = Measure([&] {
    for (int f = 0; f < frames; ++f)
      for (size_t k = 0; k < views[size_t(f)].size(); ++k) WriteImage(views[size_t(f)][k].second, remapped[size_t(f)][k].image, {95});
  });
  remapped.clear();

  // The pipeline, with and without remap plans, alternating; the best of `reps` of each.
  CropOptions opt;
  opt.force = true;
  CropSummary sum;
  Times pipe{1e30, 0}, pipe_direct{1e30, 0};
  for (int r = 0; r < reps; ++r)
    for (const bool plans : {false, true}) {
      opt.stream.plan_cache_bytes = plans ? RemapperOptions{}.plan_cache_bytes : 0;
      const Times t = Measure([&] { sum = RenderQueryCrops(scene, opt, ctx); });
      if (!sum.ok() || sum.written != size_t(8 * frames)) {
        std::fprintf(stderr, "pipeline run failed: %zu written, %zu failures%s%s\n", sum.written, sum.failures.size(),
                     sum.failures.empty() ? "" : ": ", sum.failures.empty() ? "" : sum.failures[0].message().c_str());
        return 1;
      }
      Times& best = plans ? pipe : pipe_direct;
      if (t.wall < best.wall) best = t;
    }
  // The pipeline's crops are the stage run's, byte for byte.
  int differ = 0;
  for (int f = 0; f < frames; ++f)
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 2; ++k) {
        char name[16];
        std::snprintf(name, sizeof name, "%05d_%d", f, k);
        const fs::path a = root / ("query_" + std::string(kCameras[c])) / ("daytime_" + std::string(kCameras[c]) + "_0") / "image" /
                           (std::string(name) + ".jpg");
        differ += Bytes(a) != Bytes(root / "stages" / (std::string(kCameras[c]) + "_" + name + ".jpg"));
      }

  const double n = frames;
  auto row = [&](const char* what, const Times& t) {
    std::printf("  %-28s %8.1f ms/frame wall  %8.1f ms/frame CPU\n", what, 1e3 * t.wall / n, 1e3 * t.cpu / n);
  };
  std::printf("stages alone (sequential, on the same frames):\n");
  row("decode into the device", decode_in_place);
  row("remap (8 crops, 1 submit)", remap);
  row("encode (8 JPEGs, 1 thread)", encode);
  std::printf("  before in-place decoding:\n");
  row("  decode into an Image", decode);
  row("  upload it (copy, RGBx)", upload);
  std::printf("  a device without host-visible memory:\n");
  row("  decode via pinned staging", decode_staged);
  std::printf("in-place decoding saves %.1f ms/frame wall, %.1f ms/frame CPU (decode + upload against decode into the device)\n",
              1e3 * (decode.wall + upload.wall - decode_in_place.wall) / n, 1e3 * (decode.cpu + upload.cpu - decode_in_place.cpu) / n);
  const double cpu_all = (decode_in_place.cpu + remap.cpu + encode.cpu) / n, cpu_codec = (decode_in_place.cpu + encode.cpu) / n;
  const double bound = cores / cpu_all, floor = cores / cpu_codec;
  const double fps = n / pipe.wall;
  const bool cpu_device = ctx.info().type == VK_PHYSICAL_DEVICE_TYPE_CPU;
  std::printf("bounds: CPU-shared %.2f frames/s (%u cores / %.1f ms CPU per frame); codec floor %.2f frames/s\n", bound, cores,
              1e3 * cpu_all, floor);
  std::printf("pipeline: %.2f frames/s (%.1f ms/frame wall, %.1f ms/frame CPU = %.0f%% of %u cores; %zu submissions, "
              "peak %.0f MiB in flight)\n",
              fps, 1e3 * pipe.wall / n, 1e3 * pipe.cpu / n, 100 * pipe.cpu / pipe.wall / cores, cores, sum.submissions,
              double(sum.peak_reserved_bytes) / (1 << 20));
  std::printf("ratio: pipeline / %s = %.2f (goal >= 0.90)\n", cpu_device ? "CPU-shared bound" : "codec floor",
              fps / (cpu_device ? bound : floor));
  std::printf("pipeline without remap plans (plan_cache_bytes 0): %.2f frames/s (%.1f ms/frame wall, %.1f ms/frame CPU); "
              "with plans / without: %.2fx\n",
              n / pipe_direct.wall, 1e3 * pipe_direct.wall / n, 1e3 * pipe_direct.cpu / n, pipe_direct.wall / pipe.wall);
  std::printf("pipeline vs stages run one after the other: %.2fx\n", (decode_in_place.wall + remap.wall + encode.wall) / pipe.wall);
  if (differ) {
    std::fprintf(stderr, "%d pipeline crops differ from the stage run's\n", differ);
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vircam_bench_crop: error: %s\n", e.what());
    return 1;
  }
}
