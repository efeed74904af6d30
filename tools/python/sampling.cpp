// The Python module's query sampling and crops (host/views/query_sampling.h, host/views/crop.h,
// `vircam crop`).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/rotation.h"
#include "engine/gpu/gpu.h"
#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "host/jobs/shard.h"
#include "host/views/crop.h"
#include "host/views/query_sampling.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

RotationDistribution DistributionArg(bool so3, std::pair<double, double> pitch, std::pair<double, double> roll) {
  RotationDistribution d;
  if (so3) d.kind = RotationDistribution::Kind::SO3;
  d.pitch_min = pitch.first, d.pitch_max = pitch.second;
  d.roll_min = roll.first, d.roll_max = roll.second;
  d.Check();
  return d;
}

// The key `vircam crop --sample` draws the rotations of a frame's crops under (host/views/crop.cpp).
std::string QueryKey(const std::string& camera, const std::string& sequence, const std::string& frame) {
  return camera + "/" + sequence + "/" + frame;
}

}  // namespace

void BindSampling(py::module_& m) {
  // ---- query sampling (host/views/query_sampling.h, `vircam crop --sample`) ----
  m.def("sample_uniform", &SampleUniform, "seed"_a, "key"_a, "j"_a, "i"_a,
        "The generator of `vircam crop --sample` (host/views/query_sampling.h): the i-th double in [0, 1) of the\n"
        "stream of (seed, key, j): 64-bit FNV-1a of key, mixed with seed and j by SplitMix64; the top 53\n"
        "bits / 2^53. A pure function: no state is carried between calls.");
  m.def("sample_rotation", [](uint64_t seed, const std::string& key, uint64_t j, bool so3,
                              std::pair<double, double> pitch, std::pair<double, double> roll) {
        return SampleRotation(seed, key, j, DistributionArg(so3, pitch, roll));
      }, "seed"_a, "key"_a, "j"_a, py::kw_only(), "so3"_a = false, "pitch"_a = std::make_pair(-30.0, 30.0),
      "roll"_a = std::make_pair(-10.0, 10.0),
      "The j-th rotation frame_from_crop (3x3, = c_from_v) for `key` under `seed`: yaw uniform in\n"
      "[-180, 180), pitch uniform in pitch = (min, max), roll uniform in roll = (min, max) degrees\n"
      "(Ry(yaw) Rx(pitch) Rz(roll), docs/conventions.md), or with so3=True uniform on SO(3) (Shoemake).\n"
      "ValueError for min > max, |pitch| > 90 or |roll| > 180 (the CLI's --pitch / --roll checks).");
  m.def("query_sampling_key", &QueryKey, "camera"_a, "sequence"_a, "frame"_a,
        "The key `vircam crop --sample` draws a frame's crops under: \"<camera>/<query_360 sequence>/<frame stem>\",\n"
        "e.g. \"fisheye2/daytime_360_1/00042\".");
  m.def("sample_query_rotations", [](uint64_t seed, const std::string& camera, const std::string& sequence,
                                     const std::string& frame, int count, bool so3, std::pair<double, double> pitch,
                                     std::pair<double, double> roll) {
        if (count < 0) throw py::value_error("count must be >= 0");
        const RotationDistribution d = DistributionArg(so3, pitch, roll);
        const std::string key = QueryKey(camera, sequence, frame);
        py::array_t<double> out(std::vector<py::ssize_t>{count, 3, 3});
        for (int j = 0; j < count; ++j) {
          const Mat3 r = SampleRotation(seed, key, uint64_t(j), d);
          for (int i = 0; i < 9; ++i) out.mutable_data()[9 * j + i] = r(i / 3, i % 3);
        }
        return out;
      }, "seed"_a, "camera"_a, "sequence"_a, "frame"_a, "count"_a, py::kw_only(), "so3"_a = false,
      "pitch"_a = std::make_pair(-30.0, 30.0), "roll"_a = std::make_pair(-10.0, 10.0),
      "The rotations frame_from_crop (count, 3, 3) of the crops <frame>_0 .. <frame>_<count-1> that\n"
      "`vircam crop --sample count --seed seed [--pitch ..] [--roll ..] [--so3]` renders for camera `camera`\n"
      "from frame `frame` (its image name without extension) of query_360 sequence `sequence`. Each crop's\n"
      "pose is crop_from_world = frame_from_crop^T frame_from_world, at the frame's centre.");

  m.def("crop", [](const py::object& scene_arg, const std::vector<std::string>& cameras, const std::string& interp,
                   int quality, const std::string& ext, bool force, int sample, const std::optional<std::filesystem::path>& out,
                   uint64_t seed, std::pair<double, double> pitch, std::pair<double, double> roll, bool so3,
                   const std::optional<std::filesystem::path>& images, const std::optional<std::filesystem::path>& poses,
                   const std::string& format, const std::string& sequence, const std::string& shard, int64_t memory,
                   int threads, int batch, py::object gpu) {
        // The command line's checks, with its messages (ValueError where it exits 2).
        CropOptions o;
        o.cameras = cameras;
        o.interp = InterpArg(interp);
        if (quality < 1 || quality > 100) throw py::value_error("quality must be in 1..100");
        o.jpeg_quality = quality;
        o.extension = ext;
        o.force = force;
        if (sample < 0) throw py::value_error("sample must be >= 0");
        if (sample == 0 && (out || so3 || images)) throw py::value_error("out, so3 and images go with sample=N");
        if (scene_arg.is_none() == !images.has_value()) throw py::value_error("give either scene or images (with sample)");
        if (images) {
          if (!poses) throw py::value_error("images needs poses=FILE");
          if (cameras.empty()) throw py::value_error("images needs cameras (presets, e.g. ['pinhole', 'fisheye2'])");
          o.sample.plain = PlainFrames{*images, *poses, PoseFormatFromName(format), sequence};
        }
        o.sample.count = sample;
        if (out) o.sample.out = *out;
        o.sample.seed = seed;
        o.sample.distribution = DistributionArg(so3, pitch, roll);
        o.shard = Shard::Parse(shard);
        if (memory < 0) throw py::value_error("memory must be >= 0 bytes");
        o.stream.memory_budget = size_t(memory);
        if (threads < 0 || batch < 1) throw py::value_error("threads must be >= 0 and batch >= 1");
        o.stream.decode_threads = o.stream.encode_threads = threads;
        o.stream.max_frames_per_submit = size_t(batch);
        Loc360Scene scene;
        std::string scene_name;
        if (images) {
          scene.root = *images;
          scene_name = images->string();
        } else if (py::isinstance<Loc360Scene>(scene_arg)) {
          scene = scene_arg.cast<Loc360Scene>();
          scene_name = scene.root.string();
        } else {
          scene_name = scene_arg.cast<std::filesystem::path>().string();
          scene = OpenLoc360Scene(scene_name);
        }
        if (gpu.is_none()) gpu = DefaultGpu();
        if (!py::isinstance<Gpu>(gpu)) throw py::type_error("gpu must be a vircam.Gpu");
        Gpu& g = gpu.cast<Gpu&>();
        std::string json;
        {
          py::gil_scoped_release release;
          const CropSummary s = RenderQueryCrops(scene, o, g.context());
          json = CropSummaryJson(s, scene_name, o.shard, g.device_name());
        }
        return py::module_::import("json").attr("loads")(json);
      }, "scene"_a = py::none(), py::kw_only(), "cameras"_a = std::vector<std::string>{}, "interp"_a = "bilinear",
      "quality"_a = 95, "ext"_a = "jpg", "force"_a = false, "sample"_a = 0, "out"_a = py::none(), "seed"_a = 0,
      "pitch"_a = std::make_pair(-30.0, 30.0), "roll"_a = std::make_pair(-10.0, 10.0), "so3"_a = false,
      "images"_a = py::none(), "poses"_a = py::none(), "format"_a = "hloc", "sequence"_a = "daytime_360_0",
      "shard"_a = "0/1", "memory"_a = 0, "threads"_a = 0, "batch"_a = 8, "gpu"_a = py::none(),
      R"doc(`vircam crop` (docs/cli.md) in-process: a 360Loc scene's crop queries rendered from its 360° query frames.

  scene     a scene folder or a vircam.Loc360Scene: renders each query_<cam>/<seq>/camera_pose.json
            entry from its query_360 frame into query_<cam>/<seq>/image/ (360Loc's process.py).
  cameras   the cameras (default all found); interp, quality (JPEG), ext ("jpg", "png", "tif"),
            force (re-render existing outputs; default: skip them, so a rerun resumes).
  sample=N, out=DIR  instead: N random crops per 360° frame per camera, written as a scene of its own
            (DIR/query_<cam>/<seq>/image/<frame>_<j>.<ext>, camera_pose.json, camera_pose_hloc.txt,
            DIR/camera_config/<cam>.yaml); seed, pitch=(min, max), roll=(min, max) degrees or so3=True
            choose the rotations (sample_query_rotations gives them without rendering).
  images=DIR, poses=FILE, format, sequence  with sample: the plain form, a folder of equirect images and
            one pose file instead of a scene (cameras then name presets).
  shard="I/N", memory (bytes in flight, 0: a quarter of RAM, at most 8G), threads, batch: as the CLI's.
  gpu       a vircam.Gpu (default: the module's default Gpu).

Returns the run's summary, the --summary JSON as a dict: "ok", "crops" (written / skipped / failed),
"sequences", "failures" (file, reason, crops), ... Bad input never stops the run: each failure is in
the summary, nothing partial is written. ValueError for what the CLI calls a usage error (unknown
camera, bad shard, out without sample, ...); RuntimeError for an unreadable scene.)doc");
}

}  // namespace vircam::python
