#pragma once
// vircam crop: render a 360Loc scene's virtual-camera (crop) queries from its 360° query frames,
// the drop-in for 360Loc's process.py (docs/cli.md, `vircam crop`).
//
// For every query_<cam>/<seq>/ sequence (seq = <time>_<cam>_<k>) whose camera is chosen:
//   - its camera_pose.json names the crops (`<frame>_<suffix>[.ext]`) and gives their
//     world_from_crop 4x4s; the frames are those of query_360/<time>_360_<k>/ (images in image/
//     and the entries of its camera_pose.json). A crop's frame is the longest frame stem F such
//     that the crop stem starts with F + "_" (frame stems may contain underscores).
//   - each crop is rendered from its frame's image (an equirect of the image's size) with camera
//     camera_config/<cam>.yaml and input_from_output = frame_from_crop = R_wc(frame)^T R_wc(crop),
//     and written to query_<cam>/<seq>/image/<crop stem>.<ext> (atomically: temp + rename).
// The crops stream through host/stream/frame_pipeline.h: each 360° frame is decoded once for all
// its crops over all chosen cameras, several frames go to the device in one submission, and
// decoding, remapping and encoding overlap with memory bounded by `stream.memory_budget`.
// An existing output is skipped unless `force` (so a rerun resumes; the output of a given input is
// deterministic, so a resumed run gives the same bytes); temp files that a killed run left beside
// this run's outputs are removed first.
//
// Shards: the 360° frames of the chosen sequences, in order (query_360 sequence name, then frame
// name), are the work items of `shard` (host/jobs/shard.h); a shard renders the crops of its
// frames. Failures that belong to no frame (a pose file or a camera file that cannot be used) are
// reported by shard 0 only, so the N shards' failures add up to a single run's.
//
// Bad input never stops the run: a frame image that fails to read, a crop whose frame has no
// image or no pose, a malformed pose entry (frame or crop), a camera_pose.json that is not json,
// a crop sequence without its query_360 sequence or its camera file, a failed write: each crop it
// affects is counted failed and the failure (file + reason) is recorded; no partial output is
// left. Only an option error (unknown camera in `cameras`, bad quality or extension) throws
// std::invalid_argument, before anything is done.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/ops/remap.h"
#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "host/views/query_sampling.h"
#include "host/stream/frame_pipeline.h"
#include "host/jobs/job.h"

namespace vircam {

namespace gpu {
class Context;
}

struct CropFailure {
  std::filesystem::path file;  // the file at fault (frame image, pose file, camera file, output)
  std::string reason;
  size_t crops = 0;            // crops it made fail
  std::string message() const { return file.string() + ": " + reason; }
};

struct CropSequenceCounts {
  std::string group;  // "query_pinhole"
  std::string name;   // "daytime_pinhole_1"
  size_t written = 0, skipped = 0, failed = 0;
};

struct CropSummary {
  std::vector<CropSequenceCounts> sequences;  // in scene order
  std::vector<CropFailure> failures;          // in the order they happened
  size_t frames = 0;                          // 360° frames in this shard with crops to render
  size_t frames_read = 0;                     // of those, decoded and remapped
  size_t written = 0, skipped = 0, failed = 0;
  size_t submissions = 0;                     // GPU submissions
  size_t peak_reserved_bytes = 0;             // the pipeline's memory high-water mark
  size_t stale_temps_removed = 0;             // temp files of a killed run, removed
  double seconds = 0;                         // wall clock of the rendering
  bool ok() const { return failures.empty(); }
};

// `vircam crop --sample N`: our own queries instead of the shipped crop poses.
// For every 360° frame (with image and pose) of every query_360/<time>_360_<k>/ sequence and every
// chosen camera (`cameras`, default all of camera_config/; a name that is no camera file there
// may be a preset), `count` rotations frame_from_crop from `distribution` under `seed`
// (host/views/query_sampling.h), rendered to
//   out/query_<cam>/<time>_<cam>_<k>/image/<frame>_<j>.<ext>    j = 0 .. count-1
// with the crops' poses in out/query_<cam>/<time>_<cam>_<k>/camera_pose.json (360Loc form) and
// camera_pose_hloc.txt (hloc form, cam_from_world), and out/camera_config/<cam>.yaml: `out` is a
// 360Loc-layout scene of its own (without query_360/). The same seed gives the same bytes.
// The plain form of a 360° sequence: a folder of equirect images and one pose file in a named format
// (docs/formats.md), treated as query_360/<sequence>/ (image names match pose names by stem).
struct PlainFrames {
  std::filesystem::path images;
  std::filesystem::path poses;
  PoseFormat format = PoseFormat::Hloc;
  std::string sequence = "daytime_360_0";
};

struct CropSampling {
  int count = 0;  // crops per frame per camera; 0: render the shipped crop poses
  std::optional<PlainFrames> plain;  // the frames from a plain folder instead of the scene's query_360/
  uint64_t seed = 0;
  // The same `count` rotations for every frame of a camera (a fixed rig, as on a vehicle; key
  // <camera> instead of <camera>/<sequence>/<frame>): the GPU then reuses one remap plan per
  // view (engine/ops/remap.h) instead of computing the camera math for every frame.
  bool fixed_rig = false;
  RotationDistribution distribution;
  std::filesystem::path out;  // required when count > 0
};

struct CropOptions {
  std::vector<std::string> cameras;  // empty: every query_<cam> camera found
  Interp interp = Interp::Bilinear;
  int jpeg_quality = 95;
  std::string extension = "jpg";     // output extension without the dot: jpg (360Loc's) or png, ...
  bool force = false;                // re-render outputs that exist
  CropSampling sample;               // count > 0: sampled crops instead of the shipped ones
  Shard shard;                       // this run's part of the frames
  StreamOptions stream;              // memory budget, threads, frames per submission (callbacks unused)
  // Called as things happen (may be empty): each failure, and each crop sequence when it is done.
  std::function<void(const CropFailure&)> on_failure;
  std::function<void(const CropSequenceCounts&)> on_sequence;
  std::function<void(const StreamProgress&)> on_progress;
};

// The run in the job layer's summary (host/jobs/job.h; docs/cli.md, "Summary"): counts in crops,
// every failure with its file and reason; details: frames, per-sequence counts, submissions, peak
// memory. Sets everything but command, input, output and device.
void FillJobSummary(const CropSummary& summary, JobSummary& out);

// The run's summary as JSON in its own older form (counts, per-sequence counts, every failure
// with its file and reason, time and frames/s), for the Python module.
std::string CropSummaryJson(const CropSummary& summary, const std::string& scene, const Shard& shard,
                            const std::string& device);

CropSummary RenderQueryCrops(const Loc360Scene& scene, const CropOptions& options, gpu::Context& context);

}  // namespace vircam
