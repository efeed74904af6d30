// The parts of `vircam synth` that need no device: trajectories, scaled presets, the night sensor,
// and feature richness on CPU renderings (RenderCpu, the renderer's reference) of each default
// scene: SIFT finds enough keypoints in every reference, and a night twin at the same pose still
// matches its reference.
#include "host/synth/synth.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ostream>
#include <thread>

#include <gtest/gtest.h>

#include "engine/core/bvh.h"
#include "engine/core/camera_file.h"
#include "engine/ops/raycast.h"
#include "host/localize/features.h"

namespace vircam::synth {
namespace {

TEST(SynthPlan, TrajectoriesAreWalkableUprightAndDistinct) {
  const SynthScene s = MakeConcourse(1);
  SynthOptions o;
  o.out = "unused";
  o.frames = 12;
  o.seed = 9;
  const SynthPlan p = PlanTrajectories(s, o);
  ASSERT_EQ(p.mapping.poses.size(), 12u);
  ASSERT_EQ(p.day.poses.size(), 6u);
  ASSERT_EQ(p.night.poses.size(), 6u);
  EXPECT_EQ(p.mapping.sequence, "daytime_360_0");
  EXPECT_EQ(p.day.sequence, "daytime_360_1");
  EXPECT_EQ(p.night.sequence, "nighttime_360_1");
  for (const Trajectory* t : {&p.mapping, &p.day, &p.night})
    for (const NamedPose& np : t->poses) {
      const Eigen::Vector3d c = np.pose.center_in_world();
      EXPECT_TRUE(s.walkable.Contains({float(c.x()), float(c.z())}, 0.39f)) << t->sequence << " " << np.name;
      const Eigen::Vector3d down = np.pose.world_from_cam().linear().col(1);
      if (t == &p.mapping) {
        EXPECT_NEAR(c.y(), 1.6, 1e-6);
        EXPECT_LT((down - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
      } else {
        EXPECT_NEAR(c.y(), 1.6, 0.1 + 1e-6);
        // Pitch and roll within 5 and 3 degrees: the camera's down axis within ~5.9 degrees of world down.
        EXPECT_GT(-down.y(), std::cos((5.9) * M_PI / 180));
      }
    }
  // Day and night queries stay on their own side of the route: never at the same place.
  for (const auto& d : p.day.poses)
    for (const auto& n : p.night.poses) EXPECT_GT((d.pose.center_in_world() - n.pose.center_in_world()).norm(), 0.5);
  // Same seed: same plan; another seed: other queries.
  const SynthPlan again = PlanTrajectories(s, o);
  EXPECT_EQ(again.day.poses[3].pose.translation, p.day.poses[3].pose.translation);
  o.seed = 10;
  EXPECT_NE(PlanTrajectories(s, o).day.poses[3].pose.translation, p.day.poses[3].pose.translation);
}

TEST(SynthPlan, UprightPoseLooksAlongTheHeading) {
  // Heading 90 degrees: forward is world +x, right is world +z (forward x up, y up), down is -y.
  const Pose p = UprightPose({1, 2}, 1.6f, M_PI / 2);
  const Eigen::Matrix3d r = p.world_from_cam().linear();
  EXPECT_LT((r.col(2) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((r.col(0) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
  EXPECT_LT((r.col(1) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
  EXPECT_LT((p.center_in_world() - Eigen::Vector3d(1, 1.6, 2)).norm(), 1e-6);  // 1.6f
}

TEST(SynthCameras, ScaledPresetKeepsTheFieldOfView) {
  for (const char* name : {"pinhole", "fisheye1", "fisheye2", "fisheye3"}) {
    const Camera full = *CameraPreset(name), half = ScaledPreset(name, 0.25);
    EXPECT_EQ(half.width(), int(std::lround(full.width() * 0.25)));
    EXPECT_EQ(half.height(), int(std::lround(full.height() * 0.25)));
    EXPECT_NEAR(half.field_of_view_deg(), full.field_of_view_deg(), 1.0) << name;
  }
}

TEST(SynthNight, SensorIsSeededAndShiftsTowardOrange) {
  Image grey(64, 64, 3, PixelType::U8);
  std::fill(grey.data.begin(), grey.data.end(), std::byte{128});
  Image a = grey, b = grey, c = grey;
  ApplyNightSensor(a, 1, "x", 0.03f);
  ApplyNightSensor(b, 1, "x", 0.03f);
  ApplyNightSensor(c, 1, "y", 0.03f);
  EXPECT_EQ(a.data, b.data);
  EXPECT_NE(a.data, c.data);
  double mean[3] = {0, 0, 0}, var = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int k = 0; k < 3; ++k) mean[k] += a.get(x, y, k) / (64.0 * 64.0);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) var += std::pow(a.get(x, y, 0) - mean[0], 2) / (64.0 * 64.0);
  EXPECT_NEAR(mean[0], 128, 1.5);
  EXPECT_NEAR(mean[2], 128 * 0.66, 1.5);
  // sigma = 0.03 * (0.5 + sqrt(0.502)) * 255 = 9.25 grey levels.
  EXPECT_NEAR(std::sqrt(var), 0.03 * (0.5 + std::sqrt(128 / 255.0)) * 255, 0.6);
}

// Feature richness on CPU renderings (RenderCpu). The mission's numbers are for 1024 x 512:
// >= 500 SIFT keypoints in a reference, >= 50 day/night matches at the same pose. Rendering that
// size takes seconds per image on the CPU, so ctest runs the atrium at it and every scene at a
// smaller size, whose thresholds were measured (docs/synth.md has the numbers); on request the
// full size for every scene and every reference:
//   VIRCAM_SYNTH_ALL_SCENES=1 build/tests/vircam_unit_tests --gtest_filter='*SynthFeatures*'
//   VIRCAM_SYNTH_EVERY_REFERENCE=1 build/tests/vircam_unit_tests --gtest_filter='*SynthFeaturesEveryReference*'
struct FeatureCase {
  std::string scene;
  int width;  // of the equirect rendering; height width / 2
  size_t min_keypoints;
  size_t min_matches;  // day/night; 0: not checked
};
void PrintTo(const FeatureCase& c, std::ostream* os) { *os << c.scene << " " << c.width << "x" << c.width / 2; }
std::string CaseName(const ::testing::TestParamInfo<FeatureCase>& info) {
  std::string name = info.param.scene;  // gtest names: letters, digits and '_' ("hall-periodic")
  std::replace(name.begin(), name.end(), '-', '_');
  return name + "_" + std::to_string(info.param.width);
}
bool Requested(const char* name) {
  const char* v = std::getenv(name);
  return v && std::string(v) == "1";
}

// One reference (reference 1 of the 8-frame route) per scene, day and night at the same pose.
class SynthFeatures : public ::testing::TestWithParam<FeatureCase> {};

TEST_P(SynthFeatures, ReferencesAreFeatureRichAndNightStillMatchesDay) {
  const FeatureCase& c = GetParam();
  const SynthScene s = MakeSynthScene(c.scene, 0);
  SynthOptions o;
  o.out = "unused";
  o.frames = 8;
  const SynthPlan plan = PlanTrajectories(s, o);
  const Bvh bvh = BuildBvh(s.scene.mesh);
  const RenderJob job{Camera::Equirect(c.width, c.width / 2), plan.mapping.poses[1].pose.cam_from_world()};
  RenderOptions day = DayRenderOptions(s);
  day.want_depth = false;
  const RenderResult d = RenderCpu(s.scene, bvh, job, day);
  RenderResult n = RenderCpu(s.scene, bvh, job, NightRenderOptions(s));
  ApplyNightSensor(n.rgb, 0, "night", o.night_noise);
  FeatureOptions fo;
  const Features fd = ExtractFeatures(d.rgb, fo), fn = ExtractFeatures(n.rgb, fo);
  const size_t matches = MatchFeatures(fn, fd).size();
  std::printf("[ synth    ] %s %dx%d reference 1: %zu SIFT keypoints by day, %zu by night, %zu day/night matches\n",
              c.scene.c_str(), c.width, c.width / 2, fd.size(), fn.size(), matches);
  EXPECT_GE(fd.size(), c.min_keypoints);
  EXPECT_GE(matches, c.min_matches);
}

// The other scenes at 512 x 256, measured (SIFT keypoints by day / day-night matches): concourse
// 1210 / 189, hall 1430 / 150 (atrium 729 / 62); asserted >= 800 / 100, a third below the lower.
// hall-periodic (dimmer by night: 20 lamps in a closed 6 m hall): 946 / 93, asserted >= 800 / 60.
std::vector<FeatureCase> FeatureCases() {
  std::vector<FeatureCase> cases = {{"atrium", 1024, 500, 50}};
  for (const std::string& name : SynthSceneNames())
    if (name != "atrium") cases.push_back({name, 512, 800, name == "hall-periodic" ? 60u : 100u});
  if (Requested("VIRCAM_SYNTH_ALL_SCENES"))
    for (const std::string& name : SynthSceneNames())
      if (name != "atrium") cases.push_back({name, 1024, 500, 50});
  return cases;
}
INSTANTIATE_TEST_SUITE_P(Default, SynthFeatures, ::testing::ValuesIn(FeatureCases()), CaseName);

// Every reference of each default scene (the default 8 frames, seed 0) by day. At 1024 x 512 (about
// 6 CPU-seconds per scene, 26 s for the three on 2 busy cores: on request) each has >= 500 SIFT
// keypoints; ctest runs the same at 256 x 128.
class SynthFeaturesEveryReference : public ::testing::TestWithParam<FeatureCase> {};

TEST_P(SynthFeaturesEveryReference, EachHasEnoughSiftKeypoints) {
  const FeatureCase& c = GetParam();
  const SynthScene s = MakeSynthScene(c.scene, 0);
  SynthOptions o;
  o.out = "unused";
  const SynthPlan plan = PlanTrajectories(s, o);
  const Bvh bvh = BuildBvh(s.scene.mesh);
  RenderOptions day = DayRenderOptions(s);
  day.want_depth = false;
  const size_t n = plan.mapping.poses.size();
  std::vector<size_t> counts(n);
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i; (i = next++) < n;) {
      const RenderJob job{Camera::Equirect(c.width, c.width / 2), plan.mapping.poses[i].pose.cam_from_world()};
      counts[i] = ExtractFeatures(RenderCpu(s.scene, bvh, job, day).rgb, FeatureOptions{}).size();
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < std::max(1u, std::thread::hardware_concurrency()); ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  std::vector<size_t> sorted = counts;
  std::sort(sorted.begin(), sorted.end());
  std::string list;
  for (size_t k : counts) list.append(" ").append(std::to_string(k));
  std::printf("[ synth    ] %s: %zu references at %dx%d, SIFT keypoints min %zu, median %.1f, max %zu (each:%s)\n",
              c.scene.c_str(), n, c.width, c.width / 2, sorted.front(),
              n % 2 ? double(sorted[n / 2]) : 0.5 * double(sorted[n / 2 - 1] + sorted[n / 2]), sorted.back(), list.c_str());
  for (size_t i = 0; i < n; ++i) EXPECT_GE(counts[i], c.min_keypoints) << plan.mapping.poses[i].name;
}

// At 256 x 128, measured minima over the 8 references: atrium 203, concourse 304, hall 331 SIFT
// keypoints; asserted >= 150, a quarter below the atrium's.
std::vector<FeatureCase> EveryReferenceCases() {
  std::vector<FeatureCase> cases;
  for (const std::string& name : SynthSceneNames()) cases.push_back({name, 256, 150, 0});
  if (Requested("VIRCAM_SYNTH_EVERY_REFERENCE"))
    for (const std::string& name : SynthSceneNames()) cases.push_back({name, 1024, 500, 0});
  return cases;
}
INSTANTIATE_TEST_SUITE_P(Default, SynthFeaturesEveryReference, ::testing::ValuesIn(EveryReferenceCases()), CaseName);

// Without SIFT, for every reference of every default scene: what makes SIFT come up short is a
// view of sky or of untextured surfaces, so each reference (ray cast at 256 x 128 with
// the CPU BVH) must see textured surfaces in at least 60% of its pixels (measured minima: atrium
// 71.3%, under its open sky; concourse 88.8%; hall 91.5%).
TEST(SynthFeatures, EveryReferenceSeesMostlyTexturedSurfaces) {
  for (const std::string& name : SynthSceneNames()) {
    const SynthScene s = MakeSynthScene(name, 0);
    SynthOptions o;
    o.out = "unused";
    const SynthPlan plan = PlanTrajectories(s, o);
    const Bvh bvh = BuildBvh(s.scene.mesh);
    double lowest = 1;
    for (const NamedPose& np : plan.mapping.poses) {
      const RaycastResult r = RaycastCpu(bvh, RaycastJob{Camera::Equirect(256, 128), np.pose.cam_from_world()});
      size_t textured = 0;
      for (uint32_t t : r.triangle)
        textured += t < s.scene.triangle_material.size() &&
                    s.scene.materials[s.scene.triangle_material[t]].base_color_texture >= 0;
      const double f = double(textured) / double(r.triangle.size());
      lowest = std::min(lowest, f);
      EXPECT_GE(f, 0.6) << name << " " << np.name;
    }
    std::printf("[ synth    ] %s: the least textured of %zu references has textured surfaces in %.1f%% of its pixels\n",
                name.c_str(), plan.mapping.poses.size(), 100 * lowest);
  }
}

}  // namespace
}  // namespace vircam::synth
