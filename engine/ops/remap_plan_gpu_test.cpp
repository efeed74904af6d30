// Remap plans (engine/ops/remap.h) against the direct kernel: the same bytes (tolerance 0: a plan
// stores the float positions the direct kernel computes), for pinhole, Double Sphere and equirect
// outputs, from equirect and fisheye inputs, every interpolation a plan covers and every pixel
// type; the automatic plans (made on a view's second use once their pipelines pay, bounded by
// their budget, never for "aa"); and that plans give their device memory back. Runs with validation on.
#include <algorithm>

#include <gtest/gtest.h>

#include "engine/gpu/context.h"
#include "engine/gpu/memory.h"
#include "engine/ops/remap.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

// High-frequency content (a hash per pixel and channel), so that a tap or weight that differs
// changes the output.
Image Noise(int w, int h, int channels, PixelType type) {
  Image im(w, h, channels, type);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        uint32_t v = uint32_t(x) * 73856093u ^ uint32_t(y) * 19349663u ^ uint32_t(c + 1) * 83492791u;
        v = (v ^ (v >> 13)) * 0x5bd1e995u;
        v ^= v >> 15;
        if (type == PixelType::U8) im.at<uint8_t>(x, y, c) = uint8_t(v);
        if (type == PixelType::U16) im.at<uint16_t>(x, y, c) = uint16_t(v);
        if (type == PixelType::F32) im.at<float>(x, y, c) = float(v & 0xffff) / 65535.0f;
      }
  return im;
}

bool SameBytes(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels && a.type == b.type &&
         a.data == b.data;
}

size_t Differing(const Image& a, const Image& b) {
  size_t n = 0;
  for (size_t i = 0; i < std::min(a.data.size(), b.data.size()); ++i) n += a.data[i] != b.data[i];
  return n;
}

std::vector<Camera> Outputs() {
  return {Camera(96, 60, PinholeModel{60, 60, 48, 30}),
          Camera(80, 64, DoubleSphereModel{24, 24, 40, 32, -0.18, 0.59}, 195.0),
          Camera(90, 45, EquirectModel{})};
}

class RemapPlanGpu : public testing::GpuTest {};

// Pinhole, Double Sphere and equirect outputs x rotations (one across the seam and towards a
// pole): from an equirect input with every interpolation a plan covers (8-bit RGB) and the other
// pixel types (bilinear), and from a fisheye input (its border clamps, its fov limits): the
// plan's image and mask are the direct kernel's, byte for byte. (A few cases, not all products:
// each is a pipeline to compile, ~0.3 s on lavapipe.)
TEST_F(RemapPlanGpu, PlanEqualsDirectKernel) {
  RemapperOptions no_auto;
  no_auto.plan_cache_bytes = 0;
  Remapper remapper(ctx(), no_auto);
  const Camera pano(160, 80, EquirectModel{});
  const Camera fisheye(96, 80, DoubleSphereModel{29, 29, 48, 40, -0.18, 0.59}, 195.0);
  struct Case { const Camera* src; int channels; PixelType type; Interp interp; };
  const Case cases[] = {{&pano, 3, PixelType::U8, Interp::Nearest},     {&pano, 3, PixelType::U8, Interp::Bilinear},
                        {&pano, 3, PixelType::U8, Interp::Bicubic},     {&pano, 3, PixelType::U8, Interp::Lanczos3},
                        {&pano, 1, PixelType::U8, Interp::Bilinear},    {&pano, 3, PixelType::U16, Interp::Bilinear},
                        {&pano, 1, PixelType::F32, Interp::Bilinear},   {&fisheye, 3, PixelType::U8, Interp::Bilinear},
                        {&fisheye, 4, PixelType::U8, Interp::Bicubic}};
  const double rotations[][3] = {{0, 0, 0}, {178, 12, 5}, {-60, 80, 30}};
  size_t compared = 0, valid = 0;
  for (const Case& c : cases) {
    const Camera& src = *c.src;
    const Image input = Noise(src.width(), src.height(), c.channels, c.type);
    std::vector<RemapOutput> views;
    for (const Camera& out : Outputs())
      for (const auto& r : rotations) views.push_back({out, RotationFromYawPitchRoll(r[0], r[1], r[2]), c.interp});
    const Remapper::Plan plan = remapper.MakePlan(src, views);
    ASSERT_EQ(plan.views(), views.size());
    const Remapper::Input in{&input, src};
    const std::vector<RemapResult> planned = remapper.Run(plan, {&in, 1});
    ASSERT_EQ(planned.size(), views.size());
    std::vector<Remapper::Job> jobs;
    for (const RemapOutput& v : views) jobs.push_back({0, v});
    const std::vector<RemapResult> direct = remapper.Run({&in, 1}, jobs);
    for (size_t k = 0; k < views.size(); ++k) {
      const std::string what = src.Describe() + " -> " + views[k].camera.Describe() + " " +
                               std::string(InterpName(c.interp)) + " " + std::to_string(c.channels) + "x" +
                               std::string(PixelTypeName(c.type)) + " view " + std::to_string(k);
      EXPECT_TRUE(SameBytes(planned[k].image, direct[k].image))
          << what << ": " << Differing(planned[k].image, direct[k].image) << " bytes differ";
      EXPECT_TRUE(SameBytes(planned[k].mask, direct[k].mask)) << what << ": mask";
      for (std::byte m : direct[k].mask.data) valid += m != std::byte{0};
      ++compared;
    }
  }
  EXPECT_EQ(compared, std::size(cases) * 9);
  EXPECT_GT(valid, compared * 1000);  // the views see the input (a test of nothing would pass too)
  EXPECT_EQ(remapper.cached_plans(), 0u);
}

// A plan's bytes: 8 per output pixel, the output rounded up to 4 pixels.
TEST_F(RemapPlanGpu, PlanBytesAreEightPerPixel) {
  Remapper remapper(ctx());
  const std::vector<RemapOutput> views = {{Camera(96, 60, PinholeModel{60, 60, 48, 30})},
                                          {Camera(7, 5, PinholeModel{6, 6, 3.5, 2.5})}};
  const Remapper::Plan plan = remapper.MakePlan(Camera(160, 80, EquirectModel{}), views);
  EXPECT_EQ(plan.bytes(), 96u * 60 * 8 + 36u * 8);
}

// Jobs that name a plan's views, mixed with direct jobs in one Run, with image_into / mask_into.
TEST_F(RemapPlanGpu, PlanJobsMixWithDirectJobs) {
  Remapper remapper(ctx());
  const Camera src(160, 80, EquirectModel{});
  const Image input = Noise(160, 80, 3, PixelType::U8);
  const std::vector<RemapOutput> views = {{Outputs()[0], RotationFromYawPitchRoll(30, 10, 0)},
                                          {Outputs()[1], RotationFromYawPitchRoll(-120, -30, 10)}};
  const Remapper::Plan plan = remapper.MakePlan(src, views);
  std::vector<std::byte> into(size_t(views[1].camera.width()) * views[1].camera.height() * 3);
  // The plan jobs' `output` is not read: give them another view to show it.
  std::vector<Remapper::Job> jobs(3, Remapper::Job{0, views[0]});
  jobs[1].output = views[0], jobs[1].plan = &plan, jobs[1].plan_view = 1, jobs[1].want_mask = false, jobs[1].image_into = into;
  jobs[2].output = views[1], jobs[2].plan = &plan, jobs[2].plan_view = 0;
  const Remapper::Input in{&input, src};
  const std::vector<RemapResult> r = remapper.Run({&in, 1}, jobs);
  const RemapResult d1 = remapper.Run(input, src, views[1]);
  EXPECT_TRUE(into == d1.image.data);
  EXPECT_TRUE(r[1].image.data.empty());
  EXPECT_TRUE(SameBytes(r[2].image, r[0].image));
  EXPECT_TRUE(SameBytes(r[2].mask, r[0].mask));
}

TEST_F(RemapPlanGpu, RejectsAaAndAnotherInputCamera) {
  Remapper remapper(ctx());
  const Camera src(160, 80, EquirectModel{});
  const RemapOutput aa{Outputs()[0], Mat3::Identity(), Interp::Aa};
  EXPECT_THROW(remapper.MakePlan(src, {&aa, 1}), std::invalid_argument);
  const RemapOutput view{Outputs()[0]};
  const Remapper::Plan plan = remapper.MakePlan(src, {&view, 1});
  const Camera other(128, 64, EquirectModel{});
  const Image input = Noise(128, 64, 3, PixelType::U8);
  const Remapper::Input in{&input, other};
  EXPECT_THROW(remapper.Run(plan, {&in, 1}), std::invalid_argument);
  Remapper::Job job{0, view};
  job.plan = &plan;
  job.plan_view = 1;
  const Remapper::Input in_ok{&input, src};
  EXPECT_THROW(remapper.Run({&in_ok, 1}, {&job, 1}), std::invalid_argument);  // view 1 of 1; and the size
}

// Automatic plans: none for a view seen once, one from its second use on (in the same call or a
// later one), the same bytes as the direct kernel, never for "aa"; at most the budget, least
// recently used dropped first.
TEST_F(RemapPlanGpu, AutomaticPlansForRepeatedViews) {
  const Camera src(160, 80, EquirectModel{});
  const Image input = Noise(160, 80, 3, PixelType::U8);
  const RemapOutput a{Outputs()[0], RotationFromYawPitchRoll(30, 10, 0)};
  const RemapOutput b{Outputs()[1], RotationFromYawPitchRoll(-120, -30, 10)};
  const RemapOutput c{Outputs()[2], RotationFromYawPitchRoll(100, 40, 0), Interp::Bicubic};
  const RemapOutput aa{Outputs()[0], RotationFromYawPitchRoll(30, 10, 0), Interp::Aa};
  RemapperOptions none;
  none.plan_cache_bytes = 0;
  Remapper direct(ctx(), none);
  const RemapResult ra = direct.Run(input, src, a), rb = direct.Run(input, src, b), rc = direct.Run(input, src, c);

  // By default the first plan of a model pair waits for 32 Mpixel of the view (it compiles two
  // pipelines): these small views are seen 3 times and still run direct.
  Remapper cautious(ctx());
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(SameBytes(cautious.Run(input, src, a).image, ra.image));
  EXPECT_EQ(cautious.cached_plans(), 0u);

  RemapperOptions eager;
  eager.plan_after_pixels = 0;
  Remapper remapper(ctx(), eager);
  EXPECT_TRUE(SameBytes(remapper.Run(input, src, a).image, ra.image));
  EXPECT_EQ(remapper.cached_plans(), 0u);  // seen once: direct
  EXPECT_TRUE(SameBytes(remapper.Run(input, src, a).image, ra.image));
  EXPECT_EQ(remapper.cached_plans(), 1u);
  EXPECT_EQ(remapper.cached_plan_bytes(), 96u * 60 * 8);
  const RemapResult again = remapper.Run(input, src, a);
  EXPECT_TRUE(SameBytes(again.image, ra.image));
  EXPECT_TRUE(SameBytes(again.mask, ra.mask));
  // Twice in one call: a plan at once.
  const Remapper::Input in{&input, src};
  const Remapper::Job jobs[] = {{0, b}, {0, b}, {0, aa}, {0, aa}};
  const std::vector<RemapResult> r = remapper.Run({&in, 1}, jobs);
  EXPECT_TRUE(SameBytes(r[0].image, rb.image));
  EXPECT_TRUE(SameBytes(r[1].image, rb.image));
  EXPECT_EQ(remapper.cached_plans(), 2u);  // a and b; never aa

  // A budget for two of the three views: c's plan drops the least recently used (a).
  RemapperOptions small = eager;
  small.plan_cache_bytes = 96 * 60 * 8 + 80 * 64 * 8;
  Remapper bounded(ctx(), small);
  for (const RemapOutput* v : {&a, &a, &b, &b, &c, &c}) bounded.Run(input, src, *v);
  EXPECT_EQ(bounded.cached_plans(), 2u);
  EXPECT_LE(bounded.cached_plan_bytes(), small.plan_cache_bytes);
  EXPECT_TRUE(SameBytes(bounded.Run(input, src, c).image, rc.image));
  EXPECT_TRUE(SameBytes(bounded.Run(input, src, b).image, rb.image));
  EXPECT_TRUE(SameBytes(bounded.Run(input, src, a).image, ra.image));
  EXPECT_LE(bounded.cached_plan_bytes(), small.plan_cache_bytes);
}

// A plan, and a Remapper's automatic plans, give their device memory back.
TEST_F(RemapPlanGpu, PlansAreReleased) {
  const gpu::AllocatorStats before = ctx().allocator().stats();
  {
    RemapperOptions eager;
    eager.plan_after_pixels = 0;
    Remapper remapper(ctx(), eager);
    const Camera src(160, 80, EquirectModel{});
    const Image input = Noise(160, 80, 3, PixelType::U8);
    const RemapOutput view{Outputs()[1], RotationFromYawPitchRoll(10, 20, 30)};
    {
      const Remapper::Plan plan = remapper.MakePlan(src, {&view, 1});
      const Remapper::Input in{&input, src};
      remapper.Run(plan, {&in, 1});
      EXPECT_GT(ctx().allocator().stats().allocated_bytes, before.allocated_bytes + plan.bytes() - 1);
    }
    for (int i = 0; i < 3; ++i) remapper.Run(input, src, view);
    EXPECT_EQ(remapper.cached_plans(), 1u);
  }
  const gpu::AllocatorStats after = ctx().allocator().stats();
  EXPECT_EQ(after.allocation_count, before.allocation_count);
  EXPECT_EQ(after.allocated_bytes, before.allocated_bytes);
}

}  // namespace
}  // namespace vircam
