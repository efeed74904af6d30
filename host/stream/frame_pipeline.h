#pragma once
// The streaming pipeline (docs/architecture.md): many input frames, each cut into many output views by
// the GPU remap, with the stages overlapped and the memory bounded.
//
//   decode workers ──► GPU thread ──► encode workers ──► atomic writes (temp + rename)
//   (ProbeImage,        (several        (pixel type and
//    ReadImage)          frames per      channel conversion,
//                        submission)     WriteImage)
//
// - One decode feeds every view of its frame; frames are taken in task order.
// - Memory: before a frame is decoded, the bytes of its decoded image and of all its views'
//   results are reserved against `memory_budget` and given back as the GPU finishes with the input
//   and as each view is written. A frame larger than the whole budget still runs, alone. At most
//   `max_frames_in_flight` frames are between their decode and their last write, so that small
//   frames do not pile up in the queues until the byte budget stops them (thousands of them:
//   the memory then grew with the run, docs/reliability.md "Soak").
// - The GPU thread puts every frame that is decoded and waiting (up to `max_frames_per_submit`)
//   into one Remapper::Run; while it waits for the device, the workers decode the next frames and
//   encode the previous ones.
// - Nothing is lost: a frame that fails to read or remap fails its views alone (a batch that
//   fails is retried frame by frame, so one bad frame does not fail its neighbours), a view that
//   fails to write fails alone; each failure is reported with the file and the reason, and every
//   other view is still written. Outputs are written atomically (host/io/atomic_file.h), so a run
//   killed at any moment leaves only complete outputs.
// - Deterministic: a view's bytes depend only on its input, camera, rotation and options — not on
//   thread counts, batching or order — so a resumed or sharded run gives the same bytes.
//
// The caller plans the work (which frames, which views, which outputs exist already) and counts
// the outcomes through the callbacks; see host/views/crop.cpp.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/camera.h"
#include "engine/ops/remap.h"
#include "host/io/image_io.h"
#include "host/stream/byte_size.h"

namespace vircam {

namespace gpu {
class Context;
}

struct ViewTask {
  RemapOutput output;                         // camera, input_from_output, interpolation
  std::filesystem::path image;                // where the view is written (format from the extension)
  std::optional<std::filesystem::path> mask;  // also write its validity mask (U8 PNG) here
  size_t tag = 0;                             // the caller's label (e.g. its sequence), passed back
};

struct FrameTask {
  std::filesystem::path input;
  // The input's camera; nullopt: an equirect of the image's size (a 360° frame).
  std::optional<Camera> input_camera;
  std::vector<ViewTask> views;
};

struct StreamFailure {
  std::filesystem::path file;  // the file at fault: the frame's input, or a view's output
  std::string reason;
  std::vector<size_t> tags;    // the tags of the views it made fail (one per view)
  std::string message() const { return file.string() + ": " + reason; }
};

struct StreamProgress {
  size_t frames_done = 0, frames_total = 0;  // a frame is done when all its views are written or failed
  size_t views_done = 0, views_total = 0;
  double seconds = 0;  // since the pipeline started
};

struct StreamStats {
  size_t frames = 0, frames_failed = 0;  // frames_failed: frames whose input could not be read or remapped
  size_t views_written = 0, views_failed = 0;
  size_t submissions = 0;                // Remapper::Run calls
  double seconds = 0;                    // wall clock of the whole run
  size_t peak_reserved_bytes = 0;        // the most memory reserved at once (<= budget, or one frame)
  size_t peak_frames_in_flight = 0;      // <= max_frames_in_flight
};

struct StreamOptions {
  size_t memory_budget = 0;  // bytes of decoded frames and results in flight; 0: DefaultMemoryBudget()
  int decode_threads = 0;    // 0: the number of hardware threads
  int encode_threads = 0;    // 0: the number of hardware threads
  size_t max_frames_per_submit = 8;
  // Frames decoded and not yet all written; 0: 4 x max_frames_per_submit (one batch waiting, one
  // on the device, one being encoded, and a spare).
  size_t max_frames_in_flight = 0;
  // The remap plans the GPU thread's Remapper may keep for views that repeat across frames (a
  // fixed rig; RemapperOptions::plan_cache_bytes): device memory, not counted in memory_budget.
  size_t plan_cache_bytes = RemapperOptions{}.plan_cache_bytes;
  WriteOptions write;
  // Called from pipeline threads, one call at a time (never concurrently); may be empty.
  std::function<void(const StreamFailure&)> on_failure;
  std::function<void(const ViewTask&)> on_written;
  std::function<void(const StreamProgress&)> on_progress;  // after each frame is done
  void Check() const;  // throws std::invalid_argument saying what is wrong
};

// A quarter of the physical memory, at most 8 GiB and at least 256 MiB.
size_t DefaultMemoryBudget();


// Runs every task; returns when all are done. Throws only for bad options (std::invalid_argument);
// everything that goes wrong with a frame or a view is a StreamFailure.
StreamStats RunFramePipeline(const std::vector<FrameTask>& tasks, const StreamOptions& options, gpu::Context& context);

}  // namespace vircam
