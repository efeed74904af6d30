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
// All crops of one 360° frame, over all chosen cameras, are one Remapper::Run on one upload, and
// the frame is decoded once. An existing output is skipped unless `force` (so a rerun resumes;
// the output of a given input is deterministic, so a resumed run gives the same bytes).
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
#include <string>
#include <vector>

#include "engine/ops/remap.h"
#include "host/dataset/loc360.h"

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
  size_t frames_read = 0;                     // 360° frames decoded
  size_t written = 0, skipped = 0, failed = 0;
  bool ok() const { return failures.empty(); }
};

struct CropOptions {
  std::vector<std::string> cameras;  // empty: every query_<cam> camera found
  Interp interp = Interp::Bilinear;
  int jpeg_quality = 95;
  std::string extension = "jpg";     // output extension without the dot: jpg (360Loc's) or png, ...
  bool force = false;                // re-render outputs that exist
  // Called as things happen (may be empty): each failure, and each crop sequence when it is done.
  std::function<void(const CropFailure&)> on_failure;
  std::function<void(const CropSequenceCounts&)> on_sequence;
};

CropSummary RenderQueryCrops(const Loc360Scene& scene, const CropOptions& options, gpu::Context& context);

}  // namespace vircam
