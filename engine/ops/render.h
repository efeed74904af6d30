#pragma once
// Shaded rendering of a Scene (engine/core/scene.h): for every pixel of a camera at a pose, the
// closest hit of its ray against the scene's BVH, shaded. RGB and depth come from the same ray, so
// a colour edge and a depth edge fall on the same pixels.
//
// Conventions (docs/rendering.md):
//   - rays exactly as engine/ops/raycast.h: the camera model's unproject of the pixel centre
//     (i + 0.5, j + 0.5), rotated by world_from_cam, from the camera centre; depth as RaycastResult
//     (range or z, 0 on a miss), mask 255 on a hit;
//   - albedo = material.base_color · texture(uv) · vertex colour (scene.h), linear RGB;
//   - linear radiance = emissive + albedo · (ambient + Σ_lights E · max(0, n·l) · visible), with
//     E = colour · intensity for a directional light and colour · intensity / d² · window(d, range)
//     for a point light (KHR_lights_punctual's window), times the extension's cone falloff for a
//     spot light; an area light is the sum over its n × n fixed stratified samples (each with
//     its own shadow ray: soft shadows) of L · A / n² · cos θ_light / d²; no 1/π: a directional light of intensity 1
//     straight onto an albedo-1 surface gives 1. n is the interpolated vertex normal if the mesh
//     has normals, else the geometric normal, turned to face the ray (surfaces are two-sided);
//     visible is 0 if a shadow ray towards the light hits anything (when shadows are on and the
//     light casts them), else 1;
//   - display value = sRGB-encode(tone(exposure · radiance)), rounded to 8 bits;
//   - textures: mip-mapped trilinear (filtered in linear RGB), wrapping (REPEAT); the level from a
//     ray cone (Akenine-Möller et al. 2021): the pixel's spread angle (the angle to the rays of the
//     neighbouring pixel centres, the camera model's local angular resolution) × hit distance /
//     |cos incidence|, against the texel size from the triangle's UV-to-world area ratio;
//   - alpha is ignored (opaque surfaces).
//
// RenderCpu is the reference (one pixel at a time, float, the math of shaders/shared/render_math.h);
// Renderer runs shaders/render.comp on batches of poses, one submission each.
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/bvh.h"
#include "engine/core/camera.h"
#include "engine/core/image.h"
#include "engine/core/scene.h"
#include "engine/ops/raycast.h"

namespace vircam {

namespace gpu {
class Context;
}

// Tone curves applied to exposure · radiance before sRGB encoding.
enum class ToneCurve {
  Clamp = 0,     // min(x, 1): linear, what the analytic tests compare against
  Reinhard = 1,  // x / (1 + x)
  Filmic = 2,    // Narkowicz's ACES fit: x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), clamped to 1
};
std::string_view ToneCurveName(ToneCurve);
std::optional<ToneCurve> ToneCurveFromName(std::string_view);  // "clamp", "reinhard", "filmic"

struct RenderLighting {
  Eigen::Vector3f ambient = Eigen::Vector3f::Constant(0.3f);  // linear irradiance, added unshadowed
  bool use_scene_lights = true;       // the scene's lights (Scene::lights)
  std::vector<Light> extra_lights;    // added to them
  bool shadows = true;                // shadow rays for lights with casts_shadows
  float exposure = 1.f;               // multiplies radiance before the tone curve
  ToneCurve tone = ToneCurve::Filmic;
  void Check() const;  // throws std::invalid_argument
};

struct RenderOptions {
  RenderLighting lighting;
  DepthKind depth_kind = DepthKind::Range;
  bool want_depth = true;
  // Display colour (0..1, written as is: not tone-mapped) of pixels whose ray hits nothing or
  // which have no ray; their mask is 0.
  Eigen::Vector3f background = Eigen::Vector3f::Zero();
  bool mipmaps = true;  // false: bilinear from level 0 (for comparisons; aliases far away)
  void Check() const;   // throws std::invalid_argument
};

struct RenderJob {
  Camera camera;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
};

struct RenderResult {
  Image rgb;    // U8, 3 channels, sRGB-encoded
  Image depth;  // F32, 1 channel, metres, as RaycastResult (empty unless want_depth)
  Image mask;   // U8, 1 channel: 255 where the ray hit
};

// Throws std::invalid_argument for bad options or a scene that does not fit its BVH / itself
// (material or texture index out of range, attribute counts that differ from the vertex count).
// `bvh` must be BuildBvh(scene.mesh).
RenderResult RenderCpu(const Scene& scene, const Bvh& bvh, const RenderJob& job, const RenderOptions& options = {});

struct RendererOptions {
  // Zero-copy outputs: each depth map is allocated first and its memory imported as the buffer the
  // kernel writes (VK_EXT_external_memory_host, where the device can import it), and the packed
  // RGBA words are read where they lie when their buffer is mapped (lavapipe, integrated GPUs).
  // Elsewhere both are downloaded; the bytes are the same either way. false: always download
  // (to compare the two: vircam_bench_depth's render rows).
  bool import_host_memory = true;
};

// GPU rendering on a vircam::gpu::Context. Not thread-safe: one Renderer per thread.
class Renderer {
 public:
  explicit Renderer(gpu::Context& context, const RendererOptions& options = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  // A scene on the device (BVH, shading attributes, materials, mip-mapped textures, the scene's
  // lights), uploaded once for many Run calls. Move-only; destroy it before the Context.
  class SceneData {
   public:
    SceneData();
    ~SceneData();
    SceneData(SceneData&&) noexcept;
    SceneData& operator=(SceneData&&) noexcept;
    uint64_t device_bytes() const;

   private:
    friend class Renderer;
    struct State;
    std::unique_ptr<State> state_;
  };
  // Throws as RenderCpu for a bad scene, std::runtime_error if it does not fit the device.
  SceneData Upload(const Scene& scene, const Bvh& bvh);

  // Every job in one submission; results in job order.
  std::vector<RenderResult> Run(const SceneData& scene, std::span<const RenderJob> jobs,
                                const RenderOptions& options = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vircam
