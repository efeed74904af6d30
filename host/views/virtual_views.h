#pragma once
// The paper's virtual-camera image sets, streamed through host/stream/frame_pipeline.h
// (docs/cli.md, `vircam vc1` and `vircam vc2`).
//
// VC1 (query side): every image of every query_<cam>/<seq>/image/ folder, painted back onto the
// sphere (Ψ⁻¹) with its camera camera_config/<cam>.yaml: an equirect `sphere` (any size) in the
// crop's own orientation (input_from_output = I), so the crop's pose is the equirect's pose. Out:
//   out/query_<cam>/<seq>/image/<name>.<ext>   the equirect (0 where the camera sees nothing)
//   out/query_<cam>/<seq>/mask/<name>.png      255 where it sees, else 0
//   out/query_<cam>/<seq>/camera_pose.json     the sequence's poses, copied
//
// VC2 (reference side): every image of every mapping/<seq>/image/ folder (the 360° references)
// expanded into the views that VC2 retrieval compares a query against (similarity = max over a
// reference's group of views):
//   - a cube map: faces front, right, back, left, up[, down] (Vc2Options::cube_faces 6, or 5 without
//     the bottom face as in the paper's supplement), 90° pinhole faces of cube_size²;
//   - for each camera in `cameras` (camera_config/ names or presets), `yaws` views at evenly spaced
//     yaws (0, 360/yaws, ...) and pitch 0.
//   out/<group>/<seq>/<stem>/<view>.<ext>      view = cube_front, ..., fisheye2_yaw090, ...
//   out/vc2_index.json                         every view: its file, its reference image, its
//                                              camera and reference_from_view (the rotation)
//   out/camera_config/<camera>.yaml            the cameras of the views (cube_face included)
//
// Both: shards over the input images (in the order above), resume (a view whose image exists is
// skipped unless `force`; VC1 writes the mask first, so an existing image implies its mask), a
// failure (unreadable image, size that does not match the camera) fails that image's views alone.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "engine/core/camera.h"
#include "engine/ops/remap.h"
#include "host/dataset/loc360.h"
#include "host/stream/frame_pipeline.h"
#include "host/jobs/job.h"

namespace vircam {

namespace gpu {
class Context;
}

struct ViewJobOptions {
  std::filesystem::path out;
  std::vector<std::string> cameras;  // VC1: the query_<cam> cameras (empty: all); VC2: the virtual cameras
  Interp interp = Interp::Bilinear;
  std::string extension = "jpg";     // the views' format (masks are always PNG)
  int jpeg_quality = 95;
  bool force = false;
  Shard shard;
  StreamOptions stream;              // memory, threads, batch (its callbacks are set by the job)
  std::function<void(const StreamFailure&)> on_failure;
  std::function<void(const StreamProgress&)> on_progress;
};

struct ViewJobSummary {
  size_t inputs = 0;        // input images in this shard with views to write
  size_t inputs_read = 0;   // of those, read and remapped
  size_t written = 0, skipped = 0, failed = 0;  // views
  size_t submissions = 0, peak_reserved_bytes = 0, stale_temps_removed = 0;
  double seconds = 0;
  std::vector<StreamFailure> failures;
  bool ok() const { return failures.empty(); }
  // The run in the job layer's summary (docs/cli.md, "Summary"): counts in views; details: input
  // images, submissions, peak memory. Sets everything but command, input, output and device.
  void Fill(JobSummary& out) const;
};

struct Vc1Options {
  Camera sphere = Camera::Equirect(2048, 1024);  // the output; any model works (an equirect is VC1)
};

struct Vc2Options {
  int cube_faces = 6;  // 6, or 5 (no bottom face)
  int cube_size = 512;
  int yaws = 4;        // views per camera in `cameras`
};

// Throw std::invalid_argument for options that do not fit (unknown camera, bad extension, ...).
ViewJobSummary RenderVc1(const Loc360Scene& scene, const Vc1Options& vc1, const ViewJobOptions& options, gpu::Context& context);
ViewJobSummary RenderVc2(const Loc360Scene& scene, const Vc2Options& vc2, const ViewJobOptions& options, gpu::Context& context);

// The cube map's faces: name and reference_from_face (front looks along +z, right along +x, up
// along -y; each face's x axis points right and y down as seen from inside the cube).
struct CubeFace {
  std::string name;
  Mat3 reference_from_face;
};
std::vector<CubeFace> CubeFaces(int count);  // 6 or 5
Camera CubeFaceCamera(int size);              // 90° pinhole, size x size

}  // namespace vircam
