// The GPU remap (engine/ops/remap.h): one texel buffer per image (read through a uniform texel
// buffer view; outputs and masks written through storage texel buffer views), one RemapParams per
// job in a uniform buffer, one dispatch per job, all jobs in one submission.
#include "engine/ops/remap.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <optional>
#include <map>
#include <thread>
#include <stdexcept>
#include <string>
#include <compare>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/shaders.h"

namespace vircam {

namespace shared::f32 {
#include "shaders/shared/remap_layout.h"
}  // namespace shared::f32
using GpuRemapParams = shared::f32::RemapParams;
static_assert(sizeof(GpuRemapParams) == 256);
static_assert(offsetof(GpuRemapParams, src_levels) == 176);
static_assert(offsetof(GpuRemapParams, level_offset) == 192);
static_assert(offsetof(GpuRemapParams, dst) == 64);
static_assert(offsetof(GpuRemapParams, r00) == 128);
static_assert(offsetof(GpuRemapParams, r20) == 160);

namespace {

constexpr uint64_t kPixelsPerInvocation = REMAP_PIXELS_PER_INVOCATION;
constexpr uint32_t kWorkgroupSize = REMAP_WORKGROUP_SIZE;

uint64_t RoundUp(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

std::string ImageDesc(int w, int h, int c, PixelType t) {
  return std::to_string(w) + "x" + std::to_string(h) + "x" + std::to_string(c) + " " + PixelTypeName(t);
}
std::string ImageDesc(const ImageView& im) { return ImageDesc(im.width, im.height, im.channels, im.type); }

const char* ShaderFor(PixelType t) {
  switch (t) {
    case PixelType::U8: return "remap_u8";
    case PixelType::U16: return "remap_u16";
    case PixelType::F32: return "remap_f32";
  }
  return "";
}

// 8-bit RGB inputs are stored on the device as RGBx, one word per pixel: the kernel's input loads
// are gathers, its largest cost on CPU drivers, and this halves them (one load per tap instead
// of two) for the most common input, at the price of a wider copy on upload.
bool ExpandsToRgbx(int channels, PixelType type) { return channels == 3 && type == PixelType::U8; }

// Words of an input image's texel buffer: RGBx for 8-bit RGB; one spare word for 16-bit RGB,
// whose kernel reads two whole words per pixel, one past the last byte for the last pixel.
uint64_t InputWords(uint64_t width, uint64_t height, int channels, PixelType type) {
  if (ExpandsToRgbx(channels, type)) return width * height;
  const uint64_t bytes = width * height * uint64_t(channels) * BytesPerChannel(type);
  return RoundUp(bytes, 4) / 4 + (channels == 3 && type == PixelType::U16 ? 1 : 0);
}

// Rows [y0, y1) of an 8-bit RGB image into RGBx words.
void ExpandRows(const ImageView& im, int y0, int y1, uint32_t* dst) {
  const uint8_t* src = im.ptr<uint8_t>() + size_t(y0) * im.row_bytes();
  uint32_t* out = dst + size_t(y0) * im.width;
  const size_t n = size_t(y1 - y0) * im.width;
  for (size_t i = 0; i < n; ++i, src += 3) out[i] = uint32_t(src[0]) | uint32_t(src[1]) << 8 | uint32_t(src[2]) << 16;
}

// Rows [y0, y1) of an image into its device layout at `dst` (InputPixels).
void CopyRows(const ImageView& im, int y0, int y1, const Remapper::InputPixels& dst) {
  if (ExpandsToRgbx(im.channels, im.type)) {
    ExpandRows(im, y0, y1, reinterpret_cast<uint32_t*>(dst.data));
    return;
  }
  for (int y = y0; y < y1; ++y)
    std::memcpy(dst.data + size_t(y) * dst.row_stride, im.data + size_t(y) * im.row_bytes(), im.row_bytes());
}

void RequireInputFitsOn(const gpu::Context& ctx, int width, int height, int channels, PixelType type) {
  const uint64_t bytes = uint64_t(width) * uint64_t(height) * uint64_t(channels) * BytesPerChannel(type);
  gpu::RequireTexelBufferElements(ctx, InputWords(width, height, channels, type),
                                  "input image " + ImageDesc(width, height, channels, type) + " (" +
                                      std::to_string(bytes >> 20) + " MiB)");
}

// Where each mip level starts in the pyramid's buffer, in pixels: multiples of 4, so that every
// level begins on a word for every format (a kernel invocation writes 4 whole pixels).
struct MipLayout {
  int levels = 1;
  std::array<uint32_t, REMAP_MAX_LEVELS> offset{};
  uint64_t pixels = 0;  // in all levels, with the padding
};
MipLayout MipLayoutFor(int width, int height) {
  MipLayout m;
  m.levels = MipLevelCount(width, height);
  for (int l = 0; l < m.levels; ++l) {
    m.offset[l] = uint32_t(m.pixels);
    m.pixels += RoundUp(uint64_t(width >> l) * uint64_t(height >> l), 4);
  }
  return m;
}

const char* MipShaderFor(PixelType t) {
  switch (t) {
    case PixelType::U8: return "mip_u8";
    case PixelType::U16: return "mip_u16";
    case PixelType::F32: return "mip_f32";
  }
  return "";
}

GpuRemapParams MakeParams(const Camera& src, const RemapOutput& out, const MipLayout* mips) {
  GpuRemapParams p{};
  p.src_levels = mips ? mips->levels : 1;
  if (mips) std::copy(mips->offset.begin(), mips->offset.end(), p.level_offset);
  p.src = src.gpu_params();
  p.dst = out.camera.gpu_params();
  const Mat3& r = out.input_from_output;
  p.r00 = float(r(0, 0)), p.r01 = float(r(0, 1)), p.r02 = float(r(0, 2));
  p.r10 = float(r(1, 0)), p.r11 = float(r(1, 1)), p.r12 = float(r(1, 2));
  p.r20 = float(r(2, 0)), p.r21 = float(r(2, 1)), p.r22 = float(r(2, 2));
  return p;
}

// The device memory of a view's plan: two words per output pixel, the output rounded up to whole
// invocations as the kernel writes it.
uint64_t PlanBytes(const Camera& out) { return RoundUp(uint64_t(out.width()) * out.height(), kPixelsPerInvocation) * 8; }

// What a view's positions depend on: both cameras (model, parameters, fov limit) and the rotation,
// i.e. the parameter block without the mip layout, and the kernel's fov specializations.
std::string PlanKey(const Camera& src, const RemapOutput& out) {
  const GpuRemapParams p = MakeParams(src, out, nullptr);
  std::string key(reinterpret_cast<const char*>(&p), sizeof(p));
  key.push_back(char(src.fov_limit_deg().has_value()));
  key.push_back(char(out.camera.fov_limit_deg().has_value()));
  return key;
}

}  // namespace

// One view of a plan: its positions, R32G32_UINT texels (x and y float bits) read by the kernel.
struct PlanView {
  RemapOutput output;
  gpu::Buffer buffer;
  gpu::BufferView view;  // R32G32_UINT: what the kernel reads
  uint64_t bytes = 0;
};

struct Remapper::Plan::State {
  Camera input_camera;
  std::vector<std::unique_ptr<PlanView>> views;
  size_t bytes = 0;
};

Remapper::Plan::Plan() = default;
Remapper::Plan::~Plan() = default;
Remapper::Plan::Plan(Plan&&) noexcept = default;
Remapper::Plan& Remapper::Plan::operator=(Plan&&) noexcept = default;
size_t Remapper::Plan::views() const { return state_ ? state_->views.size() : 0; }
size_t Remapper::Plan::bytes() const { return state_ ? state_->bytes : 0; }
const Camera& Remapper::Plan::input_camera() const {
  if (!state_) throw std::logic_error("empty remap plan");
  return state_->input_camera;
}
const RemapOutput& Remapper::Plan::view(size_t i) const {
  if (i >= views()) throw std::out_of_range("remap plan view " + std::to_string(i) + " of " + std::to_string(views()));
  return state_->views[i]->output;
}

struct Remapper::ResidentImage::State {
  int width, height, channels;
  PixelType type;
  gpu::Buffer buffer;
  gpu::BufferView view;
  // The mip pyramid ("aa"), level 0 included: built on the device the first time an "aa" job
  // reads this input, then kept with it.
  // Split (RemapperOptions::max_pyramid_texels): level 0 stays in `buffer` above and this one
  // holds levels 1..; `layout` is what the kernel is given (offsets counted from level 1 then).
  struct Pyramid {
    MipLayout layout;
    gpu::Buffer buffer;
    gpu::BufferView view;
    bool split = false;
  };
  std::optional<Pyramid> pyramid = std::nullopt;
};

Remapper::ResidentImage::ResidentImage() = default;
Remapper::ResidentImage::~ResidentImage() = default;
Remapper::ResidentImage::ResidentImage(ResidentImage&&) noexcept = default;
Remapper::ResidentImage& Remapper::ResidentImage::operator=(ResidentImage&&) noexcept = default;
int Remapper::ResidentImage::width() const { return state_ ? state_->width : 0; }
int Remapper::ResidentImage::height() const { return state_ ? state_->height : 0; }
int Remapper::ResidentImage::channels() const { return state_ ? state_->channels : 0; }
PixelType Remapper::ResidentImage::type() const { return state_ ? state_->type : PixelType::U8; }

struct Remapper::Impl {
  Impl(gpu::Context& c, const RemapperOptions& o) : ctx(c), options(o) {}
  gpu::Context& ctx;
  RemapperOptions options;
  size_t in_place = 0;  // outputs_written_in_place
  // The kernel's specialization constants -> pipeline.
  struct Key {
    int src_model, dst_model, interp, channels, type, mask, src_fov, dst_fov, plan, mip_split;
    auto operator<=>(const Key&) const = default;
  };
  std::map<Key, gpu::ComputePipeline> pipelines;
  std::map<std::pair<int, int>, gpu::ComputePipeline> mip_pipelines;  // (channels, type)

  // What the kernel binds where a job reads or writes nothing: 16 bytes, as either kind of texel
  // buffer, one texel or two words.
  struct Dummy {
    gpu::Buffer buffer;
    gpu::BufferView r32, rg32;
  };
  std::optional<Dummy> dummy;
  const Dummy& GetDummy() {
    if (!dummy) {
      gpu::Buffer b(ctx, {.size = 16,
                          .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                          .memory = gpu::MemoryUsage::DeviceLocal, .name = "remap unused binding"});
      gpu::BufferView r32(ctx, b, VK_FORMAT_R32_UINT, 4);
      gpu::BufferView rg32(ctx, b, VK_FORMAT_R32G32_UINT, 8);
      dummy.emplace(Dummy{std::move(b), std::move(r32), std::move(rg32)});
    }
    return *dummy;
  }

  // Automatic plans (RemapperOptions::plan_cache_bytes): key (PlanKey) -> plan, with the call
  // that last used it; and how often each view without a plan has been seen (bounded: cleared
  // when it grows past kSeenLimit keys, which only delays a plan).
  struct CachedPlan {
    std::unique_ptr<PlanView> view;
    uint64_t last_use = 0;
  };
  std::map<std::string, CachedPlan> plan_cache;
  uint64_t plan_cache_bytes = 0;
  struct Seen {
    size_t count = 0;
    uint64_t pixels = 0;  // output pixels of the view, over its sightings
  };
  std::map<std::string, Seen> seen;
  static constexpr size_t kSeenLimit = 4096;
  uint64_t calls = 0;

  // The positions of `views` of an image from `src`, in one submission.
  std::vector<std::unique_ptr<PlanView>> BuildPlanViews(const Camera& src, std::span<const RemapOutput* const> views) {
    std::vector<std::unique_ptr<PlanView>> out;
    if (views.empty()) return out;
    std::vector<GpuRemapParams> blocks;
    for (const RemapOutput* v : views) {
      const uint64_t bytes = PlanBytes(v->camera);
      gpu::RequireTexelBufferElements(ctx, bytes / 4, "remap plan of a " + std::to_string(v->camera.width()) + "x" +
                                                          std::to_string(v->camera.height()) + " view");
      auto pv = std::make_unique<PlanView>(PlanView{
          *v,
          gpu::Buffer(ctx, gpu::BufferDesc{.size = bytes,
                                           .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                                           .memory = gpu::MemoryUsage::DeviceLocal,
                                           .name = "remap plan " + std::to_string(v->camera.width()) + "x" +
                                                   std::to_string(v->camera.height())}),
          {},
          bytes});
      pv->view = gpu::BufferView(ctx, pv->buffer, VK_FORMAT_R32G32_UINT, 8);
      out.push_back(std::move(pv));
      blocks.push_back(MakeParams(src, *v, nullptr));
    }
    const gpu::UniformBlocks params = gpu::UploadUniformBlocks(ctx, std::span<const GpuRemapParams>(blocks), "remap plan params");
    const Dummy& d = GetDummy();
    std::vector<gpu::BufferView> words;  // the R32_UINT views the kernel writes
    gpu::DescriptorArena arena(ctx, uint32_t(views.size()));
    std::vector<gpu::DescriptorSet> sets;
    std::vector<const gpu::ComputePipeline*> pipes;
    words.reserve(views.size());
    for (size_t k = 0; k < views.size(); ++k) {
      words.emplace_back(ctx, out[k]->buffer, VK_FORMAT_R32_UINT, 4);
      pipes.push_back(&Pipeline(src, views[k]->camera, Interp::Nearest, 1, PixelType::U8, false, REMAP_PLAN_BUILD));
      gpu::DescriptorSet set = arena.Allocate(*pipes.back());
      set.Bind(0, params.buffer, params.offset(k), sizeof(GpuRemapParams));
      set.Bind(1, d.r32);
      set.Bind(2, d.rg32);
      set.Bind(3, d.r32);
      set.Bind(4, words.back());
      set.Bind(5, d.r32);
      sets.push_back(set);
    }
    ctx.Submit([&](VkCommandBuffer cmd) {
      for (size_t k = 0; k < views.size(); ++k) {
        const Camera& oc = views[k]->camera;
        const uint32_t groups =
            gpu::DivUp(gpu::DivUp(uint64_t(oc.width()) * oc.height(), uint32_t(kPixelsPerInvocation)), kWorkgroupSize);
        const uint32_t gx = std::min<uint32_t>(groups, 32768);
        gpu::Dispatch(cmd, *pipes[k], sets[k], nullptr, 0, gx, gpu::DivUp(groups, gx), 1);
      }
      gpu::ComputeToComputeBarrier(cmd);
    });
    return out;
  }

  // Fills plan_of[j] for the jobs whose view repeats: in this call, or seen by an earlier one.
  void AutoPlans(std::span<const Input> inputs, std::span<const Job> jobs, std::vector<const PlanView*>& plan_of) {
    if (options.plan_cache_bytes == 0) return;
    ++calls;
    std::map<std::string, std::vector<size_t>> groups;
    for (size_t j = 0; j < jobs.size(); ++j)
      if (!plan_of[j] && jobs[j].output.interp != Interp::Aa)
        groups[PlanKey(inputs[jobs[j].input].camera, jobs[j].output)].push_back(j);
    std::vector<std::pair<std::string, const std::vector<size_t>*>> build;
    for (const auto& [key, js] : groups) {
      auto it = plan_cache.find(key);
      if (it != plan_cache.end()) {
        it->second.last_use = calls;
        for (size_t j : js) plan_of[j] = it->second.view.get();
        continue;
      }
      if (seen.size() >= kSeenLimit && !seen.count(key)) seen.clear();
      Seen& n = seen[key];
      const Camera& oc = jobs[js[0]].output.camera;
      n.count += js.size();
      n.pixels += js.size() * uint64_t(oc.width()) * uint64_t(oc.height());
      if (n.count < 2) continue;
      // The first plan of a model pair compiles the kernel's BUILD and RUN specializations
      // (~0.2 s each on lavapipe): made only once the view's pixels would repay that.
      const Camera& src = inputs[jobs[js[0]].input].camera;
      const Key build_key{src.model_id(), oc.model_id(), int(Interp::Nearest), 1, int(PixelType::U8), 0,
                          int(src.fov_limit_deg().has_value()), int(oc.fov_limit_deg().has_value()), REMAP_PLAN_BUILD};
      if (!pipelines.count(build_key) && n.pixels < options.plan_after_pixels) continue;
      const uint64_t bytes = PlanBytes(oc);
      if (bytes > options.plan_cache_bytes) continue;
      try {  // a view too large for a plan's texel buffer runs the direct kernel
        gpu::RequireTexelBufferElements(ctx, bytes / 4, "remap plan");
      } catch (const std::runtime_error&) {
        continue;
      }
      // Make room: drop the least recently used plans that this call does not use.
      while (plan_cache_bytes + bytes > options.plan_cache_bytes) {
        auto lru = plan_cache.end();
        for (auto e = plan_cache.begin(); e != plan_cache.end(); ++e)
          if (e->second.last_use < calls && (lru == plan_cache.end() || e->second.last_use < lru->second.last_use)) lru = e;
        if (lru == plan_cache.end()) break;
        plan_cache_bytes -= lru->second.view->bytes;
        plan_cache.erase(lru);
      }
      if (plan_cache_bytes + bytes > options.plan_cache_bytes) continue;
      plan_cache_bytes += bytes;  // reserved now, so that the next view sees it
      build.emplace_back(key, &js);
    }
    // One submission per input camera (a plan's positions depend on it).
    for (size_t b = 0; b < build.size();) {
      const Camera& src = inputs[jobs[(*build[b].second)[0]].input].camera;
      size_t e = b;
      std::vector<const RemapOutput*> views;
      while (e < build.size() && inputs[jobs[(*build[e].second)[0]].input].camera == src)
        views.push_back(&jobs[(*build[e++].second)[0]].output);
      std::vector<std::unique_ptr<PlanView>> made = BuildPlanViews(src, views);
      for (size_t k = 0; k < made.size(); ++k) {
        const auto& [key, js] = build[b + k];
        seen.erase(key);
        for (size_t j : *js) plan_of[j] = made[k].get();
        plan_cache[key] = CachedPlan{std::move(made[k]), calls};
      }
      b = e;
    }
  }

  // Builds `im`'s mip pyramid on the device if it has none: a copy of level 0, then one
  // dispatch per level, each reading the level before it. A pyramid larger than one texel buffer
  // may be is split: level 0 is read from the input's own buffer, levels 1.. from a second one.
  void EnsurePyramid(ResidentImage::State& im) {
    if (im.pyramid) return;
    const MipLayout layout = MipLayoutFor(im.width, im.height);
    const uint64_t words = InputWords(layout.pixels, 1, im.channels, im.type);
    const uint64_t limit = options.max_pyramid_texels ? options.max_pyramid_texels : ctx.info().max_texel_buffer_elements;
    const bool split = words > limit && layout.levels > 1;
    // Offsets are multiples of 4 pixels, so a pixel offset is a whole word offset in every layout.
    const uint64_t level0_words = ExpandsToRgbx(im.channels, im.type)
                                      ? layout.offset[1]
                                      : uint64_t(layout.offset[1]) * uint64_t(im.channels) * BytesPerChannel(im.type) / 4;
    const uint64_t buffer_words = split ? words - level0_words : words;
    const std::string what = "the mip pyramid of input image " + ImageDesc(im.width, im.height, im.channels, im.type) +
                             (split ? " (interp aa: levels 1.., 1/3 of the image)" : " (interp aa: 4/3 of the image)");
    if (options.max_pyramid_texels && buffer_words > limit)
      throw std::runtime_error(what + " needs " + std::to_string(buffer_words) + " texels of a texel buffer, more than max_pyramid_texels (" +
                               std::to_string(limit) + ")");
    gpu::RequireTexelBufferElements(ctx, buffer_words, what);
    MipLayout kernel_layout = layout;
    if (split)
      for (int l = 1; l < layout.levels; ++l) kernel_layout.offset[l] = layout.offset[l] - layout.offset[1];
    ResidentImage::State::Pyramid pyr{kernel_layout,
                                      gpu::Buffer(ctx, gpu::BufferDesc{.size = 4 * buffer_words,
                                                                       .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
                                                                                VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                                                                       .memory = gpu::MemoryUsage::DeviceLocal,
                                                                       .name = "remap mip pyramid " + ImageDesc(im.width, im.height, im.channels, im.type)}),
                                      {},
                                      split};
    pyr.view = gpu::BufferView(ctx, pyr.buffer, VK_FORMAT_R32_UINT, 4);
    if (layout.levels > 1) {
      auto key = std::make_pair(im.channels, int(im.type));
      auto it = mip_pipelines.find(key);
      if (it == mip_pipelines.end()) {
        gpu::ComputePipelineDesc desc{.spirv = gpu::FindShader(MipShaderFor(im.type)),
                                      .texel_buffers = 1,
                                      .storage_texel_buffers = 1,
                                      .push_constant_bytes = 16,
                                      .specialization = {{0, uint32_t(im.channels)}},
                                      .name = std::string(MipShaderFor(im.type))};
        it = mip_pipelines.emplace(key, gpu::ComputePipeline(ctx, desc)).first;
      }
      const gpu::ComputePipeline& pipe = it->second;
      gpu::DescriptorArena arena(ctx, 2);
      gpu::DescriptorSet set = arena.Allocate(pipe);  // level l - 1 and level l in the pyramid's buffer
      set.Bind(0, pyr.view);
      set.Bind(1, pyr.view);
      gpu::DescriptorSet first_set = set;  // level 0 -> level 1: from the input's buffer when split
      if (split) {
        first_set = arena.Allocate(pipe);
        first_set.Bind(0, im.view);
        first_set.Bind(1, pyr.view);
      }
      ctx.Submit([&](VkCommandBuffer cmd) {
        if (!split) {
          VkBufferCopy region{0, 0, im.buffer.size()};
          vkCmdCopyBuffer(cmd, im.buffer.handle(), pyr.buffer.handle(), 1, &region);
          gpu::TransferToComputeBarrier(cmd);
        }
        for (int l = 1; l < layout.levels; ++l) {
          const uint32_t src_first = l == 1 ? 0u : kernel_layout.offset[l - 1];
          struct { uint32_t src_first, dst_first; int32_t src_width, src_height; } push{
              src_first, kernel_layout.offset[l], im.width >> (l - 1), im.height >> (l - 1)};
          const uint32_t groups = gpu::DivUp(uint64_t(im.width >> l) * uint64_t(im.height >> l), 256);
          const uint32_t gx = std::min<uint32_t>(groups, 32768);
          gpu::Dispatch(cmd, pipe, l == 1 ? first_set : set, push, gx, gpu::DivUp(groups, gx), 1);
          gpu::ComputeToComputeBarrier(cmd);
        }
      });
    } else {
      ctx.Submit([&](VkCommandBuffer cmd) {
        VkBufferCopy region{0, 0, im.buffer.size()};
        vkCmdCopyBuffer(cmd, im.buffer.handle(), pyr.buffer.handle(), 1, &region);
        gpu::PipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                             VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT);
      });
    }
    im.pyramid = std::move(pyr);
  }

  // plan: REMAP_PLAN_NONE, _BUILD or _RUN (a plan's reader does not depend on the output camera).
  const gpu::ComputePipeline& Pipeline(const Camera& src, const Camera& dst, Interp interp, int channels,
                                       PixelType type, bool mask, int plan, bool mip_split = false) {
    const bool reads_plan = plan == REMAP_PLAN_RUN;
    const Key key{src.model_id(), reads_plan ? 0 : dst.model_id(), int(interp), channels, int(type), int(mask),
                  int(src.fov_limit_deg().has_value()), reads_plan ? 0 : int(dst.fov_limit_deg().has_value()), plan,
                  int(mip_split)};
    auto it = pipelines.find(key);
    if (it != pipelines.end()) return it->second;
    gpu::ComputePipelineDesc desc{
        .spirv = gpu::FindShader(ShaderFor(type)),
        .uniform_buffers = 1,          // binding 0: RemapParams
        .texel_buffers = 3,            // bindings 1-3: the input image's words, the plan's positions,
                                       // a split pyramid's levels 1..
        .storage_texel_buffers = 2,    // bindings 4, 5: the output image's and the mask's words
        .push_constant_bytes = 0,
        .specialization = {{0, uint32_t(key.src_model)},
                           {1, uint32_t(key.dst_model)},
                           {2, uint32_t(key.interp)},
                           {3, uint32_t(key.channels)},
                           {4, uint32_t(key.mask)},
                           {5, uint32_t(key.src_fov)},
                           {6, uint32_t(key.dst_fov)},
                           {7, uint32_t(key.plan)},
                           {8, uint32_t(key.mip_split)}},
        .name = std::string(ShaderFor(type)),
    };
    return pipelines.emplace(key, gpu::ComputePipeline(ctx, desc)).first->second;
  }
};

Remapper::Remapper(gpu::Context& context, const RemapperOptions& options)
    : impl_(std::make_unique<Impl>(context, options)) {}
Remapper::~Remapper() = default;
Remapper::Remapper(Remapper&&) noexcept = default;
Remapper& Remapper::operator=(Remapper&&) noexcept = default;

void Remapper::RequireInputFits(int width, int height, int channels, PixelType type) const {
  RequireInputFitsOn(impl_->ctx, width, height, channels, type);
}

size_t Remapper::InputBytes(int width, int height, int channels, PixelType type) {
  return 4 * InputWords(width, height, channels, type);
}

Remapper::ResidentImage Remapper::UploadWith(gpu::Context& ctx, int width, int height, int channels, PixelType type,
                                             const std::function<void(const InputPixels&)>& write) {
  return UploadWith(ctx, width, height, channels, type, write, gpu::TransferPath::Auto);
}

Remapper::ResidentImage Remapper::UploadWith(gpu::Context& ctx, int width, int height, int channels, PixelType type,
                                             const std::function<void(const InputPixels&)>& write, gpu::TransferPath path) {
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4)
    throw std::invalid_argument("remap input " + ImageDesc(width, height, channels, type) + " is not an image");
  RequireInputFitsOn(ctx, width, height, channels, type);
  gpu::Buffer buffer(ctx, gpu::BufferDesc{.size = InputBytes(width, height, channels, type),
                                          .usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                                          .memory = gpu::MemoryUsage::DeviceLocal,
                                          .name = "remap input " + ImageDesc(width, height, channels, type)});
  const size_t pixel_stride = ExpandsToRgbx(channels, type) ? 4 : size_t(channels) * BytesPerChannel(type);
  // Mapped device memory where there is such (written in place), else pinned staging.
  gpu::UploadToBufferWith(ctx, buffer, buffer.size(), [&](std::byte* dst) {
    write(InputPixels{dst, pixel_stride, pixel_stride * size_t(width)});
  }, 0, path);
  gpu::BufferView view(ctx, buffer, VK_FORMAT_R32_UINT, 4);
  ResidentImage r;
  r.state_ = std::make_unique<ResidentImage::State>(
      ResidentImage::State{width, height, channels, type, std::move(buffer), std::move(view)});
  return r;
}

Remapper::ResidentImage Remapper::Upload(const ImageView& im) {
  if (im.data == nullptr) throw std::invalid_argument("remap input " + ImageDesc(im) + " has no pixels");
  return UploadWith(impl_->ctx, im.width, im.height, im.channels, im.type, [&](const InputPixels& dst) {
    // Two threads: the copy (for 8-bit RGB, the expansion to RGBx) is a pass over the whole image.
    std::thread half([&] { CopyRows(im, 0, im.height / 2, dst); });
    CopyRows(im, im.height / 2, im.height, dst);
    half.join();
  });
}

Remapper::Plan Remapper::MakePlan(const Camera& input_camera, std::span<const RemapOutput> views) {
  std::vector<const RemapOutput*> ptrs;
  for (size_t k = 0; k < views.size(); ++k) {
    if (views[k].interp == Interp::Aa)
      throw std::invalid_argument("remap plan view " + std::to_string(k) + ": plans do not cover interp aa (it runs the direct kernel)");
    ptrs.push_back(&views[k]);
  }
  Plan plan;
  plan.state_ = std::make_unique<Plan::State>(Plan::State{input_camera, impl_->BuildPlanViews(input_camera, ptrs), 0});
  for (const auto& v : plan.state_->views) plan.state_->bytes += v->bytes;
  return plan;
}

std::vector<RemapResult> Remapper::Run(const Plan& plan, std::span<const Input> inputs, bool want_mask) {
  std::vector<Job> jobs;
  for (size_t i = 0; i < inputs.size(); ++i)
    for (size_t k = 0; k < plan.views(); ++k) {
      Job job{i, plan.view(k), want_mask};
      job.plan = &plan;
      job.plan_view = k;
      jobs.push_back(job);
    }
  return Run(inputs, jobs);
}

size_t Remapper::outputs_written_in_place() const { return impl_->in_place; }
size_t Remapper::cached_plans() const { return impl_->plan_cache.size(); }
size_t Remapper::cached_plan_bytes() const { return impl_->plan_cache_bytes; }

RemapResult Remapper::Run(const Image& input, const Camera& input_camera, const RemapOutput& output) {
  Input in{&input, input_camera};
  Job job{0, output, true};
  return std::move(Run({&in, 1}, {&job, 1})[0]);
}

std::vector<RemapResult> Remapper::Run(std::span<const Input> inputs, std::span<const Job> jobs) {
  gpu::Context& ctx = impl_->ctx;

  // Check everything before any GPU work, so a bad job fails the whole call cleanly.
  struct Shape {
    int width, height, channels;
    PixelType type;
    size_t pixel_bytes() const { return size_t(channels) * BytesPerChannel(type); }
  };
  std::vector<Shape> shapes;
  for (size_t i = 0; i < inputs.size(); ++i) {
    const Input& in = inputs[i];
    if ((in.image == nullptr) == (in.resident == nullptr || !in.resident->state_))
      throw std::invalid_argument("remap input " + std::to_string(i) + " needs exactly one of an image and a resident image");
    const Shape sh = in.image ? Shape{in.image->width, in.image->height, in.image->channels, in.image->type}
                              : Shape{in.resident->width(), in.resident->height(), in.resident->channels(), in.resident->type()};
    if (sh.width != in.camera.width() || sh.height != in.camera.height())
      throw std::invalid_argument("remap input " + std::to_string(i) + " is " +
                                  ImageDesc(sh.width, sh.height, sh.channels, sh.type) + " but its camera is " +
                                  std::to_string(in.camera.width()) + "x" + std::to_string(in.camera.height()));
    RequireInputFits(sh.width, sh.height, sh.channels, sh.type);
    shapes.push_back(sh);
  }
  // A job with a plan reads its output from the plan; the rest may get an automatic plan.
  std::vector<Job> own_jobs;
  std::vector<const PlanView*> plan_of(jobs.size(), nullptr);
  if (std::any_of(jobs.begin(), jobs.end(), [](const Job& j) { return j.plan != nullptr; })) {
    own_jobs.assign(jobs.begin(), jobs.end());
    for (size_t j = 0; j < jobs.size(); ++j) {
      const Plan* plan = jobs[j].plan;
      if (!plan) continue;
      if (jobs[j].plan_view >= plan->views())
        throw std::invalid_argument("remap job " + std::to_string(j) + " names view " + std::to_string(jobs[j].plan_view) +
                                    " of a plan of " + std::to_string(plan->views()));
      if (jobs[j].input < inputs.size() && !(inputs[jobs[j].input].camera == plan->input_camera()))
        throw std::invalid_argument("remap job " + std::to_string(j) + ": its input's camera is not its plan's input camera");
      plan_of[j] = plan->state_->views[jobs[j].plan_view].get();
      own_jobs[j].output = plan_of[j]->output;
    }
    jobs = own_jobs;
  }
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (jobs[j].input >= inputs.size())
      throw std::invalid_argument("remap job " + std::to_string(j) + " names input " + std::to_string(jobs[j].input) +
                                  " of " + std::to_string(inputs.size()));
    const Camera& oc = jobs[j].output.camera;
    const uint64_t out_pixels = uint64_t(oc.width()) * oc.height();
    if (!jobs[j].image_into.empty() && jobs[j].image_into.size() != out_pixels * shapes[jobs[j].input].pixel_bytes())
      throw std::invalid_argument("remap job " + std::to_string(j) + ": image_into has " +
                                  std::to_string(jobs[j].image_into.size()) + " bytes, the output " +
                                  std::to_string(out_pixels * shapes[jobs[j].input].pixel_bytes()));
    if (!jobs[j].mask_into.empty() && (!jobs[j].want_mask || jobs[j].mask_into.size() != out_pixels))
      throw std::invalid_argument("remap job " + std::to_string(j) + ": mask_into has " +
                                  std::to_string(jobs[j].mask_into.size()) + " bytes, the mask " +
                                  std::to_string(jobs[j].want_mask ? out_pixels : 0));
    uint64_t pixels = RoundUp(out_pixels, kPixelsPerInvocation);
    gpu::RequireTexelBufferElements(ctx, pixels * shapes[jobs[j].input].pixel_bytes() / 4,
                                    "output image " + std::to_string(oc.width()) + "x" + std::to_string(oc.height()));
  }

  impl_->AutoPlans(inputs, jobs, plan_of);

  // Inputs not already on the device are uploaded for this call only.
  std::vector<ResidentImage> uploaded;
  std::vector<ResidentImage::State*> in_states;
  uploaded.reserve(inputs.size());
  for (const Input& in : inputs) {
    if (in.image) {
      uploaded.push_back(Upload(*in.image));
      in_states.push_back(uploaded.back().state_.get());
    } else {
      in_states.push_back(in.resident->state_.get());
    }
  }
  // "aa" jobs read their input's mip pyramid, built here if it is not already on the device.
  for (const Job& job : jobs)
    if (job.output.interp == Interp::Aa) impl_->EnsurePyramid(*in_states[job.input]);

  std::vector<GpuRemapParams> blocks;
  for (const Job& job : jobs)
    blocks.push_back(MakeParams(inputs[job.input].camera, job.output,
                                job.output.interp == Interp::Aa ? &in_states[job.input]->pyramid->layout : nullptr));
  const gpu::UniformBlocks params = gpu::UploadUniformBlocks(ctx, std::span<const GpuRemapParams>(blocks), "remap params");
  const Impl::Dummy& dummy = impl_->GetDummy();

  std::vector<gpu::Buffer> out_bufs, mask_bufs;
  std::vector<gpu::BufferView> out_views, mask_views;
  out_bufs.reserve(jobs.size()), mask_bufs.reserve(jobs.size());
  out_views.reserve(jobs.size()), mask_views.reserve(jobs.size());
  // The outputs written in place (zero-copy), per job; the rest are copied back after the submit.
  std::vector<std::optional<gpu::OutputTexels>> out_imported(jobs.size()), mask_imported(jobs.size());
  gpu::DescriptorArena arena(ctx, uint32_t(std::max<size_t>(jobs.size(), 1)));
  std::vector<gpu::DescriptorSet> sets;
  std::vector<const gpu::ComputePipeline*> pipes;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    const Shape& im = shapes[job.input];
    const Camera& oc = job.output.camera;
    const uint64_t pixels = RoundUp(uint64_t(oc.width()) * oc.height(), kPixelsPerInvocation);
    const bool import = impl_->options.import_host_memory;
    // The kernel writes whole groups of 4 pixels: imported only where they fit the span.
    if (import) out_imported[j] = gpu::ImportOutputTexels(ctx, job.image_into, pixels * im.pixel_bytes() / 4, "remap output " + std::to_string(j));
    if (!out_imported[j]) {
      out_bufs.emplace_back(ctx, gpu::BufferDesc{.size = pixels * im.pixel_bytes(),
                                                 .usage = VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                                                 .memory = gpu::MemoryUsage::DeviceLocal,
                                                 .name = "remap output " + std::to_string(j)});
      out_views.emplace_back(ctx, out_bufs.back(), VK_FORMAT_R32_UINT, 4);
    }
    if (job.want_mask) {
      if (import) mask_imported[j] = gpu::ImportOutputTexels(ctx, job.mask_into, pixels / 4, "remap mask " + std::to_string(j));
      if (!mask_imported[j]) {
        mask_bufs.emplace_back(ctx, gpu::BufferDesc{.size = pixels, .usage = VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT,
                                                    .memory = gpu::MemoryUsage::DeviceLocal,
                                                    .name = "remap mask " + std::to_string(j)});
        mask_views.emplace_back(ctx, mask_bufs.back(), VK_FORMAT_R32_UINT, 4);
      }
    }
    const ResidentImage::State& in = *in_states[job.input];
    const bool aa = job.output.interp == Interp::Aa, split = aa && in.pyramid->split;
    pipes.push_back(&impl_->Pipeline(inputs[job.input].camera, oc, job.output.interp, im.channels, im.type,
                                     job.want_mask, plan_of[j] ? REMAP_PLAN_RUN : REMAP_PLAN_NONE, split));
    gpu::DescriptorSet set = arena.Allocate(*pipes.back());
    set.Bind(0, params.buffer, params.offset(j), sizeof(GpuRemapParams));
    set.Bind(1, aa && !split ? in.pyramid->view : in.view);
    set.Bind(2, plan_of[j] ? plan_of[j]->view : dummy.rg32);
    set.Bind(3, split ? in.pyramid->view : dummy.r32);
    set.Bind(4, out_imported[j] ? out_imported[j]->view : out_views.back());
    set.Bind(5, !job.want_mask ? dummy.r32 : mask_imported[j] ? mask_imported[j]->view : mask_views.back());
    sets.push_back(set);
  }

  ctx.Submit([&](VkCommandBuffer cmd) {
    for (size_t j = 0; j < jobs.size(); ++j) {
      const Camera& oc = jobs[j].output.camera;
      const uint32_t groups =
          gpu::DivUp(gpu::DivUp(uint64_t(oc.width()) * oc.height(), uint32_t(kPixelsPerInvocation)), kWorkgroupSize);
      const uint32_t gx = std::min<uint32_t>(groups, 32768);
      gpu::Dispatch(cmd, *pipes[j], sets[j], nullptr, 0, gx, gpu::DivUp(groups, gx), 1);
    }
    gpu::ComputeToDownloadBarrier(cmd);
  });

  std::vector<RemapResult> results;
  results.reserve(jobs.size());
  size_t out_index = 0, mask_index = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Shape& im = shapes[jobs[j].input];
    const Camera& oc = jobs[j].output.camera;
    RemapResult r;
    impl_->in_place += size_t(out_imported[j].has_value()) + size_t(mask_imported[j].has_value());
    if (out_imported[j]) {
      // Written in place by the kernel.
    } else if (!jobs[j].image_into.empty()) {
      gpu::DownloadFromBuffer(ctx, out_bufs[out_index++], jobs[j].image_into);
    } else {
      r.image = Image(oc.width(), oc.height(), im.channels, im.type);
      gpu::DownloadFromBuffer(ctx, out_bufs[out_index++], r.image.data);
    }
    if (jobs[j].want_mask && !mask_imported[j]) {
      if (!jobs[j].mask_into.empty()) {
        gpu::DownloadFromBuffer(ctx, mask_bufs[mask_index++], jobs[j].mask_into);
      } else {
        r.mask = Image(oc.width(), oc.height(), 1, PixelType::U8);
        gpu::DownloadFromBuffer(ctx, mask_bufs[mask_index++], r.mask.data);
      }
    }
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace vircam
