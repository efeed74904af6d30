// The GPU remap against the CPU reference (every model pair, formats, interpolations, batches),
// against the analytic function (seam and poles), the shared camera math on the GPU against the
// double-precision C++ (<= 0.01 px), and the device-limit error. Runs with validation on.
#include <cstring>

#include <gtest/gtest.h>

#include "engine/core/camera_test_instances.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/shaders.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

using testing::Analytic;
using testing::RenderAnalytic;

std::vector<Camera> SmallCameras() { return testing::SmallCameras(1); }

struct Diff {
  double max_abs = 0;       // over pixels valid in both
  double mask_mismatch = 0;  // fraction of pixels whose validity differs
};

Diff Compare(const RemapResult& gpu, const RemapResult& cpu) {
  Diff d;
  size_t mismatch = 0, n = size_t(cpu.image.width) * cpu.image.height;
  for (int y = 0; y < cpu.image.height; ++y)
    for (int x = 0; x < cpu.image.width; ++x) {
      bool g = gpu.mask.at<uint8_t>(x, y, 0) != 0, c = cpu.mask.at<uint8_t>(x, y, 0) != 0;
      if (g != c) ++mismatch;
      if (!g || !c) continue;
      for (int k = 0; k < cpu.image.channels; ++k)
        d.max_abs = std::max(d.max_abs, double(std::abs(gpu.image.get(x, y, k) - cpu.image.get(x, y, k))));
    }
  d.mask_mismatch = double(mismatch) / double(n);
  return d;
}

class RemapGpu : public testing::GpuTest {};

// Every input model x every output model x three rotations, as one batch (one submission),
// against the CPU reference. Inputs are the analytic function, so the only differences are
// float rounding: <= 1 level, validity differing on <= 1% of the pixels (those on the domain's
// rim, where float and double may decide differently).
TEST_F(RemapGpu, EveryModelPairMatchesCpuReference) {
  Remapper remapper(ctx());
  auto cams = SmallCameras();
  std::vector<Image> images;
  for (const Camera& c : cams) images.push_back(RenderAnalytic(c, 3, PixelType::U8));
  std::vector<Remapper::Input> inputs;
  for (size_t i = 0; i < cams.size(); ++i) inputs.push_back({&images[i], cams[i]});
  std::vector<Remapper::Job> jobs;
  const double rotations[][3] = {{0, 0, 0}, {180, 10, 0}, {-60, 85, 30}};
  for (size_t i = 0; i < cams.size(); ++i)
    for (const Camera& out : cams)
      for (const auto& r : rotations)
        jobs.push_back({i, RemapOutput{out, RotationFromYawPitchRoll(r[0], r[1], r[2]), Interp::Bilinear}});
  auto results = remapper.Run(inputs, jobs);
  ASSERT_EQ(results.size(), jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) {
    RemapResult cpu = RemapCpu(images[jobs[j].input], cams[jobs[j].input], jobs[j].output);
    Diff d = Compare(results[j], cpu);
    EXPECT_LE(d.max_abs, 1.0) << cams[jobs[j].input].Describe() << " -> " << jobs[j].output.camera.Describe();
    EXPECT_LE(d.mask_mismatch, 0.01) << cams[jobs[j].input].Describe() << " -> " << jobs[j].output.camera.Describe();
  }
}

// Pixel types, channel counts and interpolations against the CPU reference on a real panorama
// crop (high-frequency content, so a wrong tap or weight shows).
TEST_F(RemapGpu, FormatsAndInterpolationsMatchCpuReference) {
  Remapper remapper(ctx());
  Camera pano(128, 64, EquirectModel{});
  Camera fish(56, 48, DoubleSphereModel{17, 17, 28, 24, -0.18, 0.59}, 195.0);
  const Mat3 rot = RotationFromYawPitchRoll(170, -40, 15);
  struct Case { PixelType type; int channels; Interp interp; double tol; };
  const Case cases[] = {
      {PixelType::U8, 1, Interp::Nearest, 0},     {PixelType::U8, 3, Interp::Bilinear, 1},
      {PixelType::U8, 4, Interp::Bicubic, 1},     {PixelType::U8, 2, Interp::Bilinear, 1},
      {PixelType::U16, 3, Interp::Bilinear, 1},   {PixelType::U16, 1, Interp::Bicubic, 1},
      {PixelType::F32, 1, Interp::Bilinear, 1e-3}, {PixelType::F32, 4, Interp::Bicubic, 1e-3},
  };
  for (const Case& c : cases) {
    Image img(pano.width(), pano.height(), c.channels, c.type);
    uint32_t state = 12345;  // deterministic noise: every neighbour differs
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        for (int k = 0; k < c.channels; ++k) {
          state = state * 1664525u + 1013904223u;
          double v = (state >> 8) / double(1 << 24);
          if (c.type == PixelType::U8) img.at<uint8_t>(x, y, k) = uint8_t(v * 255);
          if (c.type == PixelType::U16) img.at<uint16_t>(x, y, k) = uint16_t(v * 65535);
          if (c.type == PixelType::F32) img.at<float>(x, y, k) = float(v);
        }
    RemapOutput out{fish, rot, c.interp};
    RemapResult gpu = remapper.Run(img, pano, out);
    RemapResult cpu = RemapCpu(img, pano, out);
    // Noise multiplies the float-vs-double difference of the sample position (~1e-4 px) by the
    // neighbour contrast (up to the full range): U8 stays within 1 level plus rounding, U16 and
    // F32 are bounded relative to their range.
    Diff d = Compare(gpu, cpu);
    const double peak = testing::PeakOf(c.type);
    const double tol = c.type == PixelType::U16 ? 0.002 * peak : c.tol;  // U16: 0.2% of range
    if (c.interp == Interp::Nearest) {
      // Nearest may pick the neighbour where the position is within float error of a pixel edge.
      size_t differ = 0, n = 0;
      for (int y = 0; y < fish.height(); ++y)
        for (int x = 0; x < fish.width(); ++x)
          if (cpu.mask.at<uint8_t>(x, y, 0) && gpu.mask.at<uint8_t>(x, y, 0)) {
            ++n;
            differ += gpu.image.at<uint8_t>(x, y, 0) != cpu.image.at<uint8_t>(x, y, 0);
          }
      EXPECT_LE(double(differ), 0.002 * double(n) + 1) << "nearest";
    } else {
      EXPECT_LE(d.max_abs, tol) << PixelTypeName(c.type) << " x" << c.channels << " " << InterpName(c.interp);
    }
    EXPECT_LE(d.mask_mismatch, 0.01);
  }
}

// The GPU crop of an 8-bit analytic panorama equals the function at each output ray up to
// 8-bit rounding (input and output quantization: <= 1 level, plus interpolation error ~0.03),
// including rotations across the seam and at both poles.
TEST_F(RemapGpu, CropsMatchAnalyticFunction) {
  Remapper remapper(ctx());
  Camera pano(1024, 512, EquirectModel{});
  Image img = RenderAnalytic(pano, 3, PixelType::U8);
  std::vector<Camera> outs = {Camera(64, 64, PinholeModel{1200, 1200, 32, 32}),
                              Camera(96, 80, DoubleSphereModel{30, 30, 48, 40, -0.18, 0.59}, 195.0),
                              Camera(96, 96, KannalaBrandtModel{28, 28, 48, 48, {0.02, -0.005, 0.001, -0.0001}})};
  const double rotations[][3] = {{180, 0, 0}, {0, 90, 0}, {0, -90, 0}, {179.9, 89.9, 30}, {-120, 30, -10}};
  Remapper::Input in{&img, pano};
  std::vector<Remapper::Job> jobs;
  for (const Camera& c : outs)
    for (const auto& r : rotations) jobs.push_back({0, {c, RotationFromYawPitchRoll(r[0], r[1], r[2]), Interp::Bilinear}});
  auto results = remapper.Run({&in, 1}, jobs);
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Camera& oc = jobs[j].output.camera;
    double worst = 0;
    int n = 0;
    for (int y = 0; y < oc.height(); ++y)
      for (int x = 0; x < oc.width(); ++x) {
        if (!results[j].mask.at<uint8_t>(x, y, 0)) continue;
        auto want = Analytic(jobs[j].output.input_from_output * *oc.unproject({x + 0.5, y + 0.5}), 255.0);
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(results[j].image.get(x, y, c) - want[c]));
        ++n;
      }
    EXPECT_GT(n, 1000);
    EXPECT_LE(worst, 1.1) << oc.Describe();
  }
}

// The batch API gives the same bytes as one job at a time.
TEST_F(RemapGpu, BatchEqualsSingleRuns) {
  Remapper remapper(ctx());
  Camera pano(64, 32, EquirectModel{});
  Image a = RenderAnalytic(pano, 3, PixelType::U8), b = RenderAnalytic(pano, 3, PixelType::U8);
  for (auto& v : b.data) v = std::byte(255 - int(v));
  std::vector<Remapper::Input> inputs = {{&a, pano}, {&b, pano}};
  std::vector<Remapper::Job> jobs;
  for (size_t i = 0; i < 2; ++i)
    for (double yaw : {0.0, 90.0, 200.0})
      jobs.push_back({i, {Camera(40, 30, PinholeModel{20, 20, 20, 15}), RotationFromYawPitchRoll(yaw, 5, 0)}, yaw != 90.0});
  auto batch = remapper.Run(inputs, jobs);
  for (size_t j = 0; j < jobs.size(); ++j) {
    RemapResult single = remapper.Run(*inputs[jobs[j].input].image, pano, jobs[j].output);
    EXPECT_EQ(batch[j].image.data, single.image.data) << j;
    if (jobs[j].want_mask) {
      EXPECT_EQ(batch[j].mask.data, single.mask.data) << j;
    } else {
      EXPECT_TRUE(batch[j].mask.empty());
    }
  }
}

TEST_F(RemapGpu, InputLargerThanTheDeviceCanBindIsAClearError) {
  // Images are bound as R32_UINT texel buffers: 4 bytes x maxTexelBufferElements at most.
  const uint64_t limit_bytes = uint64_t(ctx().limits().maxTexelBufferElements) * 4;
  // The smallest 2-channel float equirect above the limit.
  int h = 1024;
  while (uint64_t(2 * h) * h * 2 * 4 <= limit_bytes) h *= 2;
  if (2 * h > 65536) GTEST_SKIP() << "device binds more than any image vircam accepts";
  Remapper remapper(ctx());
  try {
    remapper.RequireInputFits(2 * h, h, 2, PixelType::F32);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("maxTexelBufferElements"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::to_string(2 * h) + "x" + std::to_string(h)), std::string::npos) << e.what();
  }
  // Half that size fits (and Run takes it: checked on a 1-row-smaller image elsewhere would take
  // seconds; RequireInputFits is what Run calls first).
  EXPECT_NO_THROW(remapper.RequireInputFits(2 * h, h / 2, 2, PixelType::F32));
}

// ---- the shared camera math on the GPU vs the same header in double ----

struct EvalParams {
  shared::f32::CameraParams cam;
  uint32_t count;
  uint32_t pad[3];
};

class CameraMathGpu : public testing::GpuTest, public ::testing::WithParamInterface<Camera> {};

TEST_P(CameraMathGpu, ProjectAndUnprojectAgreeWithDoubleWithin001Px) {
  const Camera& cam = GetParam();
  // Dense pixel grid (unproject) and the rays of those pixels plus rays all over the sphere (project).
  std::vector<float> px_in, ray_in;
  std::vector<Vec2> pxs;
  std::vector<Vec3> rays;
  for (int j = 0; j <= 60; ++j)
    for (int i = 0; i <= 60; ++i) pxs.emplace_back(cam.width() * (i + 0.013) / 60.3, cam.height() * (j + 0.029) / 60.3);
  for (const Vec2& p : pxs) {
    px_in.insert(px_in.end(), {float(p.x()), float(p.y()), 0.f});
    if (auto r = cam.unproject(p)) rays.push_back(*r);
  }
  for (int a = 0; a < 90; ++a)
    for (int b = 1; b < 45; ++b) {
      double lon = (a + 0.3) * 2 * M_PI / 90, lat = -M_PI / 2 + b * M_PI / 45;
      rays.emplace_back(std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon));
    }
  for (const Vec3& r : rays) ray_in.insert(ray_in.end(), {float(r.x()), float(r.y()), float(r.z())});

  auto run = [&](const std::vector<float>& in, bool unproject) {
    const uint32_t n = uint32_t(in.size() / 3);
    EvalParams ep{cam.gpu_params(), n, {}};
    gpu::Buffer pb(ctx(), {.size = sizeof ep, .name = "eval params"});
    gpu::Buffer ib(ctx(), {.size = in.size() * 4, .name = "eval in"});
    gpu::Buffer ob(ctx(), {.size = size_t(n) * 16, .name = "eval out"});
    gpu::UploadToBuffer(ctx(), pb, std::as_bytes(std::span(&ep, 1)));
    gpu::UploadToBuffer(ctx(), ib, std::as_bytes(std::span(in)));
    gpu::ComputePipeline pipe(ctx(), {.spirv = gpu::FindShader("camera_eval"), .storage_buffers = 3,
                                      .specialization = {{0, uint32_t(cam.model_id())}, {1, uint32_t(unproject)}},
                                      .name = "camera_eval"});
    gpu::DescriptorArena arena(ctx());
    gpu::DescriptorSet set = arena.Allocate(pipe);
    set.Bind(0, pb).Bind(1, ib).Bind(2, ob);
    ctx().Submit([&](VkCommandBuffer cmd) {
      gpu::Dispatch(cmd, pipe, set, nullptr, 0, gpu::DivUp(n, 64), 1, 1);
      gpu::ComputeToHostBarrier(cmd);
    });
    std::vector<float> out(size_t(n) * 4);
    gpu::DownloadFromBuffer(ctx(), ob, std::as_writable_bytes(std::span(out)));
    return out;
  };

  // unproject: the GPU's ray, projected in double, lands within 0.01 px of the pixel.
  auto out = run(px_in, true);
  size_t agree = 0, both = 0;
  for (size_t i = 0; i < pxs.size(); ++i) {
    auto ref = cam.unproject(pxs[i]);
    bool gpu_ok = out[4 * i + 3] > 0.5f;
    agree += gpu_ok == ref.has_value();
    if (!gpu_ok || !ref) continue;
    ++both;
    auto back = cam.project(Vec3(out[4 * i], out[4 * i + 1], out[4 * i + 2]));
    ASSERT_TRUE(back.has_value()) << cam.Describe();
    EXPECT_LT((*back - pxs[i]).norm(), 0.01) << cam.Describe() << " px " << pxs[i].transpose();
  }
  EXPECT_GE(double(agree), 0.995 * double(pxs.size())) << cam.Describe();
  EXPECT_GT(both, 100u);

  // project: the GPU's pixel within 0.01 px of double's.
  out = run(ray_in, false);
  agree = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    auto ref = cam.project(rays[i]);
    bool gpu_ok = out[4 * i + 3] > 0.5f;
    agree += gpu_ok == ref.has_value();
    if (!gpu_ok || !ref) continue;
    // Pixels within half an image of the image: farther out (rays grazing a pinhole's or a
    // unified model's rim) pixels grow without bound and float's relative error with them.
    if (ref->x() < -cam.width() / 2.0 || ref->y() < -cam.height() / 2.0 || ref->x() > 1.5 * cam.width() ||
        ref->y() > 1.5 * cam.height())
      continue;
    Vec2 g(out[4 * i], out[4 * i + 1]);
    if (cam.is_equirect() && std::abs(g.x() - ref->x()) > cam.width() / 2.0) g.x() += g.x() < ref->x() ? cam.width() : -cam.width();
    EXPECT_LT((g - *ref).norm(), 0.01) << cam.Describe() << " ray " << rays[i].transpose();
  }
  EXPECT_GE(double(agree), 0.995 * double(rays.size())) << cam.Describe();
}

INSTANTIATE_TEST_SUITE_P(AllModels, CameraMathGpu, ::testing::ValuesIn(testing::CameraTestInstances()),
                         [](const auto& info) { return testing::CameraTestName(info.index, info.param); });

}  // namespace
}  // namespace vircam
