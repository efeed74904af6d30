// The lidar scanner on the GPU (Raycaster::CastRays) against the same scans cast on the CPU
// (CastRaysCpu): a moving VLP-16 and HDL-32 in a procedural scene give the same returns.
#include <gtest/gtest.h>

#include "host/lidar/lidar_scan.h"
#include "host/synth/scenes.h"
#include "tests/support/gpu_fixture.h"

namespace vircam {
namespace {

using testing::GpuTest;

class LidarGpu : public GpuTest {};

// Same returns (ring, time, intensity exactly: they depend only on which triangle was hit) and
// points within 1e-5 relative, for two consecutive scans in one submission with noise and dropout.
TEST_F(LidarGpu, ScansEqualTheCpuCaster) {
  const synth::SynthScene hall = synth::MakeSynthScene("hall", 0);
  const std::vector<float> albedo = TriangleAlbedo(hall.scene);
  const LidarScanner gpu(hall.scene.mesh, albedo, &ctx());
  const LidarScanner cpu(hall.scene.mesh, albedo, nullptr);
  for (const char* preset : {"vlp16", "hdl32"}) {
    LidarModel m = LidarPreset(preset);
    m.dropout = 0.1;
    std::vector<Eigen::Isometry3d> start(2, Eigen::Isometry3d::Identity()), end(2, Eigen::Isometry3d::Identity());
    start[0].translation() = Eigen::Vector3d(0, 1.7, 0);
    end[0].translation() = start[1].translation() = Eigen::Vector3d(0.12, 1.7, 0.02);
    end[1].translation() = Eigen::Vector3d(0.24, 1.7, 0.03);
    end[1].linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const LidarScanOptions o{.seed = 5, .scan_index = 10};
    const std::vector<LidarScan> g = gpu.Scan(m, start, end, o), c = cpu.Scan(m, start, end, o);
    ASSERT_EQ(g.size(), 2u);
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(g[k].size(), c[k].size()) << preset;
      EXPECT_GT(g[k].size(), size_t(m.beams()) * m.columns / 2);
      EXPECT_EQ(g[k].ring, c[k].ring);
      EXPECT_EQ(g[k].time, c[k].time);
      EXPECT_EQ(g[k].intensity, c[k].intensity);
      for (size_t i = 0; i < g[k].size(); ++i)
        ASSERT_NEAR((g[k].points[i] - c[k].points[i]).norm(), 0.f, 1e-5f * (1 + c[k].points[i].norm())) << i;
    }
  }
}

}  // namespace
}  // namespace vircam
