#pragma once
// Remap: the virtual camera Psi and its inverse, and in general any camera model -> any model.
//
// For each output pixel centre: unproject with the output camera, rotate by input_from_output
// (the orientation of the output camera in the input camera's frame), project with the input
// camera, sample the input image. Pixels whose ray the input camera does not see (outside its
// model's domain, its fov limit or its image) are 0 and 0 in the mask (255 elsewhere).
// Sampling: nearest, bilinear or bicubic (Catmull-Rom) around pixel centres (i + 0.5, j + 0.5);
// an equirect input wraps across the +-180 degree seam and across the poles (the row above row 0
// is row 0 shifted by half a turn); other inputs clamp to their edge.
//
// RemapCpu is the reference implementation (double precision, one pixel at a time); Remapper
// runs the same operation on the GPU, on batches of images and output cameras in one submission.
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
}

enum class Interp { Nearest = 0, Bilinear = 1, Bicubic = 2 };
std::string_view InterpName(Interp);
std::optional<Interp> InterpFromName(std::string_view);  // "nearest", "bilinear", "bicubic"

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

// GPU remap on a vircam::gpu::Context. Pipelines are built on first use per (input model, output
// model, interpolation, channels, pixel type) and cached. Not thread-safe: one Remapper per
// thread (they may share a Context).
class Remapper {
 public:
  explicit Remapper(gpu::Context& context);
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
    // width * height).
    std::span<std::byte> image_into = {};
    std::span<std::byte> mask_into = {};
  };

  // All jobs in one submission. Results are in job order. Throws std::invalid_argument for a bad
  // job (input index, size mismatch) and std::runtime_error when an image is larger than the
  // device can bind (the message gives the sizes and the device limit: images are bound as
  // R32_UINT texel buffers, so the limit is 4 x maxTexelBufferElements bytes, 512 MiB on
  // lavapipe).
  std::vector<RemapResult> Run(std::span<const Input> inputs, std::span<const Job> jobs);

  RemapResult Run(const Image& input, const Camera& input_camera, const RemapOutput& output);

  // Throws std::runtime_error if an input image of this size and type is more than the device can
  // bind (Run checks it too; a caller can check before reading a large file).
  void RequireInputFits(int width, int height, int channels, PixelType type) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vircam
