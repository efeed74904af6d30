#pragma once
// Remap: the virtual camera Psi and its inverse, and in general any camera model -> any model.
//
// For each output pixel centre: unproject with the output camera, rotate by input_from_output
// (the orientation of the output camera in the input camera's frame), project with the input
// camera, sample the input image. Pixels whose ray the input camera does not see (outside its
// model's domain, its fov limit or its image) are 0 and 0 in the mask (255 elsewhere).
// Sampling: nearest, bilinear, bicubic (Catmull-Rom) or Lanczos-3 around pixel centres
// (i + 0.5, j + 0.5), or "aa", footprint-adaptive antialiasing: from the Jacobian of the output ->
// input mapping at each pixel (finite differences of the camera math, a quarter pixel apart), a
// grid of trilinear probes of the input's mip pyramid that covers the pixel's footprint
// (shaders/shared/aa_filter.h has the rule), so minified regions are low-passed and magnified
// ones stay bilinear-sharp. An equirect input wraps across the +-180 degree seam and across the
// poles (the row above row 0 is row 0 shifted by half a turn), on every mip level; other inputs
// clamp to their edge.
//
// Mip pyramid: level l + 1 is the 2x2 box average of level l (rounded to the nearest integer for
// 8- and 16-bit images), made while both sides of level l are even (MipLevelCount), so an
// equirect level is again an exact equirect and its wrap and poles stay right. The GPU builds it
// on the device, once per uploaded input, the first time an "aa" job reads that input.
//
// RemapCpu is the reference implementation (double precision, one pixel at a time); Remapper
// runs the same operation on the GPU, on batches of images and output cameras in one submission.
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "engine/core/camera.h"
#include "engine/core/image.h"
#include "engine/core/rotation.h"

namespace vircam {

namespace gpu {
class Context;
enum class TransferPath;  // engine/gpu/buffer.h
}

enum class Interp { Nearest = 0, Bilinear = 1, Bicubic = 2, Aa = 3, Lanczos3 = 4 };
std::string_view InterpName(Interp);
// "nearest", "bilinear", "bicubic", "aa", "lanczos3"
std::optional<Interp> InterpFromName(std::string_view);
// The names above, in enum order (for help texts and error messages).
std::vector<std::string_view> InterpNames();

// Mip levels (level 0 included) that "aa" uses for a width x height input: halving while both
// sides are even, at most 16.
int MipLevelCount(int width, int height);
// The mip pyramid (level 0 is a copy of the image), as the GPU builds it: the CPU reference.
std::vector<Image> MipLevels(const Image& image);

struct RemapOutput {
  Camera camera;
  Mat3 input_from_output = Mat3::Identity();
  Interp interp = Interp::Bilinear;
};

struct RemapResult {
  Image image;  // output camera's size; input's channels and pixel type
  Image mask;   // U8, one channel: 255 where the input sees the ray, else 0
};

// Reference implementation, on the CPU. Throws std::invalid_argument if the image does not match
// the input camera's size.
RemapResult RemapCpu(const Image& input, const Camera& input_camera, const RemapOutput& output);

// Remap plans: the per-pixel input positions of (input camera, output camera, rotation) views,
// computed once on the device and then read by the kernel instead of the camera math, for views
// that repeat (a fixed rig over a video or over every reference of a scene). A plan stores each
// position as two float32 words, 8 bytes per output pixel (a pinhole 1920x1200 view: 18.4 MB),
// written by the same camera math the direct kernel runs, so a plan's outputs are the direct
// kernel's bit for bit (engine/ops/remap_plan_gpu_test.cpp). Why float32 and not CV_16SC2-style
// fixed point or float16: docs/performance.md, "Remap plans". Plans cover every interpolation but
// "aa" (which needs the footprint as well; it always runs the direct kernel).
struct RemapperOptions {
  // Device memory (bytes) that the plans Remapper makes by itself may hold, least recently used
  // dropped first. A view gets an automatic plan at the earliest the second time Run sees it (in
  // one call or over several; plan_after_pixels below), never the first: a view used once runs
  // the direct kernel, which costs less than building a plan. 0 turns automatic plans off. Plans made by MakePlan are the caller's
  // and not counted.
  size_t plan_cache_bytes = size_t(256) << 20;
  // The first automatic plan for a pair of camera models also compiles two pipelines (~0.2 s
  // each on lavapipe, more on a loaded machine): it is made only once the view's output pixels
  // over its sightings reach this (32 Mpixel: 14 frames of the 1920x1200 pinhole, 122 cube faces
  // of 512x512; the camera math a plan saves is ~5-10 ns per pixel there). Later plans of that
  // model pair are made at the second sighting.
  uint64_t plan_after_pixels = uint64_t(32) << 20;
  // The most 32-bit words one texel buffer of an input's mip pyramid ("aa") may hold; 0: the
  // device's maxTexelBufferElements. A pyramid larger than that (a 16384 x 8192 RGB8 panorama's
  // is 4/3 of 2^27 words, over lavapipe's 2^27) keeps level 0 in the input's own buffer and levels
  // 1.. in a second one; the outputs are the same bytes. Tests set it small.
  uint64_t max_pyramid_texels = 0;
  // Zero-copy outputs: a job's image_into / mask_into memory is imported as the buffer the kernel
  // writes (VK_EXT_external_memory_host), so nothing is copied back, where the device can import
  // it: the extension is there (lavapipe, NVIDIA, AMD, Intel), and the kernel's output (whole
  // groups of 4 pixels) fits the span and starts at a texel-buffer offset the device allows
  // within its page. Elsewhere the output is copied into the span as before; the bytes are the
  // same either way. false: always copy (to compare the two).
  bool import_host_memory = true;
};

// GPU remap on a vircam::gpu::Context. Pipelines are built on first use per (input model, output
// model, interpolation, channels, pixel type) and cached. Not thread-safe: one Remapper per
// thread (they may share a Context).
class Remapper {
 public:
  explicit Remapper(gpu::Context& context, const RemapperOptions& options = {});
  ~Remapper();
  Remapper(Remapper&&) noexcept;
  Remapper& operator=(Remapper&&) noexcept;

  // An input image uploaded once and kept on the device for many Run calls (a panorama cut into
  // crops over several calls, an image that several jobs batches read). Move-only; it must be
  // destroyed before the Remapper's Context.
  class ResidentImage {
   public:
    ResidentImage();
    ~ResidentImage();
    ResidentImage(ResidentImage&&) noexcept;
    ResidentImage& operator=(ResidentImage&&) noexcept;
    int width() const;
    int height() const;
    int channels() const;
    PixelType type() const;

   private:
    friend class Remapper;
    struct State;
    std::unique_ptr<State> state_;
  };
  // Throws as Run does for an image larger than the device can bind. The view's pixels are read
  // once, during the call (an Image converts to a view).
  ResidentImage Upload(const ImageView& image);

  // Where UploadWith's caller writes an input's pixels: the device's own layout, so a decoder can
  // write straight into what the kernel reads. 8-bit RGB is RGBx (pixel_stride 4; the fourth byte
  // is never read), every other format tightly packed (pixel_stride = channels x bytes per
  // channel). Rows are row_stride bytes apart.
  struct InputPixels {
    std::byte* data = nullptr;
    size_t pixel_stride = 0, row_stride = 0;
  };
  // An input of this size and format whose pixels `write` puts in place, once, during the call:
  // into the device buffer itself where its memory is host-visible (lavapipe, integrated GPUs),
  // else into a pinned (host-visible) staging buffer that the device then copies from
  // (gpu::UploadToBufferWith); `path` Staging forces that route on a host-visible device, to test
  // it there. Saves Upload's copy (and, for 8-bit RGB, its expansion pass) when the pixels come
  // from a decoder. Thread-safe: decode workers may call it while another thread runs a Remapper
  // on the same context, so their copies overlap that thread's kernels. Throws as Upload does,
  // and what `write` throws.
  static ResidentImage UploadWith(gpu::Context& context, int width, int height, int channels, PixelType type,
                                  const std::function<void(const InputPixels&)>& write);
  static ResidentImage UploadWith(gpu::Context& context, int width, int height, int channels, PixelType type,
                                  const std::function<void(const InputPixels&)>& write, gpu::TransferPath path);
  // The bytes an input of this size and format takes on the device (8-bit RGB as RGBx, rows
  // padded to whole words): what a caller budgeting memory for resident inputs reserves.
  static size_t InputBytes(int width, int height, int channels, PixelType type);

  // A remap plan (above) for one input camera and a rig of views. Move-only; it must be destroyed
  // before the Remapper's Context.
  class Plan {
   public:
    Plan();
    ~Plan();
    Plan(Plan&&) noexcept;
    Plan& operator=(Plan&&) noexcept;
    size_t views() const;
    const Camera& input_camera() const;  // throws std::logic_error on an empty plan
    const RemapOutput& view(size_t i) const;
    size_t bytes() const;  // device memory of the positions: 8 bytes per output pixel

   private:
    friend class Remapper;
    struct State;
    std::unique_ptr<State> state_;
  };
  // The plan of these views of an image from `input_camera`. Throws std::invalid_argument for an
  // "aa" view, std::runtime_error when a view's positions are more than the device can bind.
  Plan MakePlan(const Camera& input_camera, std::span<const RemapOutput> views);

  // Exactly one of `image` (uploaded by Run) and `resident` (already on the device) is set.
  struct Input {
    const Image* image = nullptr;
    Camera camera;
    const ResidentImage* resident = nullptr;
  };
  struct Job {
    size_t input;  // index into the inputs
    RemapOutput output;
    bool want_mask = true;
    // Optional: memory to download the output image (and mask) into, instead of a new Image in
    // the result, which is then empty; e.g. one slice of a caller's batch array. Its size must be
    // exactly the output's bytes (width * height * input channels * bytes per channel; the mask's
    // width * height). Where it can, the kernel writes it directly (import_host_memory above).
    std::span<std::byte> image_into = {};
    std::span<std::byte> mask_into = {};
    // Optional: view `plan_view` of this plan is the output (`output` is then not read); the
    // input's camera must be the plan's input camera.
    const Plan* plan = nullptr;
    size_t plan_view = 0;
  };

  // All jobs in one submission. Results are in job order. Throws std::invalid_argument for a bad
  // job (input index, size mismatch) and std::runtime_error when an image is larger than the
  // device can bind (the message gives the sizes and the device limit: images are bound as
  // R32_UINT texel buffers, so the limit is 4 x maxTexelBufferElements bytes, 512 MiB on
  // lavapipe).
  std::vector<RemapResult> Run(std::span<const Input> inputs, std::span<const Job> jobs);

  RemapResult Run(const Image& input, const Camera& input_camera, const RemapOutput& output);

  // Every input through every view of the plan, in one submission: result i * plan.views() + k
  // is input i seen by view k.
  std::vector<RemapResult> Run(const Plan& plan, std::span<const Input> inputs, bool want_mask = true);

  // Outputs (images and masks) the kernel wrote straight into a job's image_into / mask_into so
  // far (RemapperOptions::import_host_memory); the others were copied there.
  size_t outputs_written_in_place() const;

  // Automatic plans held now (RemapperOptions::plan_cache_bytes), and their bytes.
  size_t cached_plans() const;
  size_t cached_plan_bytes() const;

  // Throws std::runtime_error if an input image of this size and type is more than the device can
  // bind (Run checks it too; a caller can check before reading a large file).
  void RequireInputFits(int width, int height, int channels, PixelType type) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vircam
