// vircam crop (host/views/crop.h) on a tiny synthetic 360Loc scene made here: analytic panoramas with
// hand-chosen frame poses and crop poses world_from_crop = world_from_frame * R(yaw, pitch, roll),
// so each crop must equal the CPU reference remap with exactly that rotation, whatever formula the
// code uses. Outputs are PNG (CropOptions::extension) where pixels are compared (GPU vs CPU within
// 1 level), JPEG (360Loc's) where bytes are compared across runs (resume).
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera.h"
#include "engine/core/rotation.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "host/views/crop.h"
#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "tests/support/gpu_fixture.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::ListFiles;

struct ExpectedCrop {
  std::string group, seq, name;  // "query_pinhole", "daytime_pinhole_0", "frame_001_0"
  std::string frame;             // "frame_001"
  Camera camera;
  Mat3 frame_from_crop;
  fs::path out(const fs::path& root, const std::string& ext) const {
    return root / group / seq / "image" / (name + "." + ext);
  }
};

const Camera kPano = Camera::Equirect(128, 64);
const Camera kPinhole(48, 36, PinholeModel{30, 30, 24, 18});
const Camera kFisheye(40, 40, DoubleSphereModel{12, 12, 20, 20, -0.2, 0.6});

nlohmann::ordered_json Matrix(const Mat3& r, const Vec3& c) {
  nlohmann::ordered_json m = nlohmann::ordered_json::array();
  for (int i = 0; i < 3; ++i) m.push_back({r(i, 0), r(i, 1), r(i, 2), c[i]});
  m.push_back({0, 0, 0, 1});
  return m;
}

// The scene: query_360/daytime_360_0 with frames frame_001 and frame_002 (PNG), two pinhole crops
// and one fisheye1 crop per frame. Returns the crops.
std::vector<ExpectedCrop> MakeScene(const fs::path& root) {
  testing::WriteTextFile(root / "camera_config" / "pinhole.yaml", "model: pinhole\nimgw: 48\nimgh: 36\nfx: 30\nfy: 30\ncx: 24\ncy: 18\n");
  testing::WriteTextFile(root / "camera_config" / "fisheye1.yaml",
            "model: double_sphere\nimgw: 40\nimgh: 40\nfx: 12\nfy: 12\ncx: 20\ncy: 20\nxi: -0.2\nalpha: 0.6\n");
  const fs::path seq360 = root / "query_360" / "daytime_360_0";
  fs::create_directories(seq360 / "image");
  const Image pano = testing::RenderAnalytic(kPano, 3, PixelType::U8);
  struct F {
    std::string name;
    Mat3 world_from_frame;
    Vec3 centre;
  };
  const F frames[] = {{"frame_001", RotationFromYawPitchRoll(30, 5, -3), {1, 2, 3}},
                      {"frame_002", RotationFromYawPitchRoll(-100, -8, 2), {-4, 0.5, 7}}};
  nlohmann::ordered_json frame_json = nlohmann::ordered_json::object();
  for (const F& f : frames) {
    WriteImage(seq360 / "image" / (f.name + ".png"), pano);
    frame_json[f.name + ".jpg"] = Matrix(f.world_from_frame, f.centre);
  }
  testing::WriteTextFile(seq360 / "camera_pose.json", frame_json.dump(2));

  struct C {
    std::string camera;
    Camera cam;
    std::vector<std::array<double, 3>> ypr;  // per frame, in order
  };
  const C cams[] = {{"pinhole", kPinhole, {{40, 10, 0}, {-120, -15, 5}, {170, 0, 0}, {0, 30, -10}}},
                    {"fisheye1", kFisheye, {{90, 0, 0}, {-60, 20, 0}}}};
  std::vector<ExpectedCrop> out;
  for (const C& c : cams) {
    const std::string group = "query_" + c.camera, seq = "daytime_" + c.camera + "_0";
    nlohmann::ordered_json crops = nlohmann::ordered_json::object();
    const size_t per_frame = c.ypr.size() / 2;
    for (size_t i = 0; i < c.ypr.size(); ++i) {
      const F& f = frames[i / per_frame];
      const std::string name = f.name + "_" + std::to_string(i % per_frame);
      const Mat3 r = RotationFromYawPitchRoll(c.ypr[i][0], c.ypr[i][1], c.ypr[i][2]);
      crops[name + ".jpg"] = Matrix(f.world_from_frame * r, f.centre);
      out.push_back({group, seq, name, f.name, c.cam, r});
    }
    testing::WriteTextFile(root / group / seq / "camera_pose.json", crops.dump(2));
  }
  return out;
}

// Every file in the scene's crop image folders (sorted).
std::vector<fs::path> CropOutputs(const fs::path& root) {
  std::vector<fs::path> all;
  for (const fs::path& p : ListFiles(root))
    if (p.begin()->string().rfind("query_", 0) == 0 && p.begin()->string() != "query_360" && p.parent_path().filename() == "image")
      all.push_back(p);
  return all;
}

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class CropGpu : public testing::GpuTest {
 protected:
  testing::TempDir dir_;
};

TEST_F(CropGpu, EveryCropEqualsTheReferenceRemapOfItsFrame) {
  const auto crops = MakeScene(dir_.path());
  CropOptions opt;
  opt.extension = "png";
  std::vector<std::string> done;
  opt.on_sequence = [&](const CropSequenceCounts& c) { done.push_back(c.group + "/" + c.name); };
  const CropSummary s = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  EXPECT_TRUE(s.ok()) << s.failures.front().message();
  EXPECT_EQ(s.written, crops.size());
  EXPECT_EQ(s.skipped, 0u);
  EXPECT_EQ(s.failed, 0u);
  EXPECT_EQ(s.frames_read, 2u);  // one decode per frame for all cameras
  EXPECT_EQ(done, (std::vector<std::string>{"query_fisheye1/daytime_fisheye1_0", "query_pinhole/daytime_pinhole_0"}));
  ASSERT_EQ(s.sequences.size(), 2u);
  EXPECT_EQ(s.sequences[1].written, 4u);

  const Image pano = ReadImage(dir_ / "query_360/daytime_360_0/image/frame_001.png");
  for (const ExpectedCrop& c : crops) {
    SCOPED_TRACE(c.group + "/" + c.name);
    const Image got = ReadImage(c.out(dir_.path(), "png"));
    const RemapResult ref = RemapCpu(pano, kPano, {c.camera, c.frame_from_crop, Interp::Bilinear});
    ASSERT_EQ(got.width, c.camera.width());
    ASSERT_EQ(got.height, c.camera.height());
    // Within 1 level wherever the reference sees the ray (a pixel on the fisheye's domain edge may
    // differ in validity between float and double).
    int off = 0, n = 0;
    for (int y = 0; y < got.height; ++y)
      for (int x = 0; x < got.width; ++x)
        for (int k = 0; k < 3; ++k) {
          ++n;
          if (std::abs(got.get(x, y, k) - ref.image.get(x, y, k)) > 1.0) ++off;
        }
    if (c.camera.width() == kPinhole.width())
      EXPECT_EQ(off, 0);
    else
      EXPECT_LE(off, n / 100);
  }
  // Exactly the crops, named as 360Loc names them, and no temp files.
  std::vector<fs::path> want;
  for (const ExpectedCrop& c : crops) want.push_back(fs::path(c.group) / c.seq / "image" / (c.name + ".png"));
  std::sort(want.begin(), want.end());
  EXPECT_EQ(CropOutputs(dir_.path()), want);
}

TEST_F(CropGpu, CamerasOptionChoosesTheSequences) {
  MakeScene(dir_.path());
  CropOptions opt;
  opt.cameras = {"fisheye1"};
  const CropSummary s = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.written, 2u);
  EXPECT_EQ(CropOutputs(dir_.path()), (std::vector<fs::path>{"query_fisheye1/daytime_fisheye1_0/image/frame_001_0.jpg",
                                                             "query_fisheye1/daytime_fisheye1_0/image/frame_002_0.jpg"}));
  opt.cameras = {"fisheye9"};
  EXPECT_THROW(RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx()), std::invalid_argument);
}

TEST_F(CropGpu, RerunSkipsAndResumesWithTheSameBytes) {
  const auto crops = MakeScene(dir_.path());
  CropOptions opt;  // JPEG, as 360Loc
  const CropSummary first = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first.written, crops.size());
  std::map<fs::path, std::string> bytes;
  for (const ExpectedCrop& c : crops) bytes[c.out(dir_.path(), "jpg")] = Bytes(c.out(dir_.path(), "jpg"));
  // JPEG output is still the reference remap, to JPEG's precision.
  const Image pano = ReadImage(dir_ / "query_360/daytime_360_0/image/frame_002.png");
  const RemapResult ref = RemapCpu(pano, kPano, {kPinhole, crops[2].frame_from_crop, Interp::Bilinear});
  EXPECT_GE(testing::Psnr(ReadImage(crops[2].out(dir_.path(), "jpg")), ref.image, 255), 35.0);

  const CropSummary second = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  EXPECT_TRUE(second.ok());
  EXPECT_EQ(second.written, 0u);
  EXPECT_EQ(second.skipped, crops.size());
  EXPECT_EQ(second.frames_read, 0u);
  for (const auto& [p, b] : bytes) EXPECT_EQ(Bytes(p), b) << p;

  const fs::path gone = crops[1].out(dir_.path(), "jpg");
  fs::remove(gone);
  const CropSummary third = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  EXPECT_TRUE(third.ok());
  EXPECT_EQ(third.written, 1u);
  EXPECT_EQ(third.skipped, crops.size() - 1);
  EXPECT_EQ(third.frames_read, 1u);
  for (const auto& [p, b] : bytes) EXPECT_EQ(Bytes(p), b) << p;

  opt.force = true;
  const CropSummary forced = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  EXPECT_EQ(forced.written, crops.size());
  for (const auto& [p, b] : bytes) EXPECT_EQ(Bytes(p), b) << p;
}

TEST_F(CropGpu, TruncatedFrameFailsItsCropsAndTheOthersFinish) {
  const auto crops = MakeScene(dir_.path());
  const fs::path bad = dir_ / "query_360/daytime_360_0/image/frame_002.png";
  fs::resize_file(bad, fs::file_size(bad) / 2);
  std::vector<std::string> reported;
  CropOptions opt;
  opt.on_failure = [&](const CropFailure& f) { reported.push_back(f.message()); };
  const CropSummary s = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  EXPECT_FALSE(s.ok());
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_EQ(s.failures[0].file, bad);
  EXPECT_EQ(s.failures[0].crops, 3u);  // frame_002's: two pinhole, one fisheye1
  EXPECT_EQ(reported.size(), 1u);
  EXPECT_NE(reported[0].find(bad.string()), std::string::npos);
  EXPECT_EQ(s.written, 3u);
  EXPECT_EQ(s.failed, 3u);
  std::vector<fs::path> want;
  for (const ExpectedCrop& c : crops)
    if (c.frame == "frame_001") want.push_back(fs::path(c.group) / c.seq / "image" / (c.name + ".jpg"));
  std::sort(want.begin(), want.end());
  EXPECT_EQ(CropOutputs(dir_.path()), want);
  for (const fs::path& p : ListFiles(dir_.path())) EXPECT_NE(p.filename().string()[0], '.') << p;  // no temp files
}

TEST_F(CropGpu, MissingFrameAndMalformedPoseAreReportedPerCrop) {
  MakeScene(dir_.path());
  // A crop of a frame that does not exist, a crop whose 4x4 is not a rotation, and a frame whose
  // name has an underscore and is the prefix of another frame's name (longest prefix wins).
  const fs::path json = dir_ / "query_pinhole/daytime_pinhole_0/camera_pose.json";
  nlohmann::ordered_json crops = nlohmann::ordered_json::parse(Bytes(json));
  crops["frame_009_0.jpg"] = Matrix(Mat3::Identity(), Vec3::Zero());
  crops["frame_001_7.jpg"] = Matrix(2 * Mat3::Identity(), Vec3::Zero());
  crops["frame_001_0_a_0.jpg"] = Matrix(Mat3::Identity(), Vec3::Zero());
  testing::WriteTextFile(json, crops.dump());
  const fs::path json360 = dir_ / "query_360/daytime_360_0/camera_pose.json";
  nlohmann::ordered_json frames = nlohmann::ordered_json::parse(Bytes(json360));
  frames["frame_001_0_a.jpg"] = Matrix(RotationFromYawPitchRoll(45, 0, 0), Vec3::Zero());
  testing::WriteTextFile(json360, frames.dump());
  WriteImage(dir_ / "query_360/daytime_360_0/image/frame_001_0_a.png", testing::RenderAnalytic(kPano, 3, PixelType::U8));

  CropOptions opt;
  opt.cameras = {"pinhole"};
  opt.extension = "png";
  const CropSummary s = RenderQueryCrops(OpenLoc360Scene(dir_.path()), opt, ctx());
  EXPECT_EQ(s.written, 5u);
  EXPECT_EQ(s.failed, 2u);
  ASSERT_EQ(s.failures.size(), 2u);
  std::string all = s.failures[0].message() + "\n" + s.failures[1].message();
  EXPECT_NE(all.find("frame_009_0"), std::string::npos) << all;
  EXPECT_NE(all.find("orthonormal"), std::string::npos) << all;
  EXPECT_EQ(s.failures[0].file, json);
  // frame_001_0_a_0 (world_from_crop = I) was cut from frame_001_0_a (world_from_frame = yaw 45),
  // so frame_from_crop = yaw -45; frame_001 (also a prefix) would give another rotation.
  const Image got = ReadImage(dir_ / "query_pinhole/daytime_pinhole_0/image/frame_001_0_a_0.png");
  const RemapResult ref = RemapCpu(testing::RenderAnalytic(kPano, 3, PixelType::U8), kPano,
                                   {kPinhole, RotationFromYawPitchRoll(-45, 0, 0), Interp::Bilinear});
  EXPECT_LE(testing::MaxAbsDiff(got, ref.image), 1.0);
}

}  // namespace
}  // namespace vircam

namespace vircam {
namespace {

TEST_F(CropGpu, ShardsTogetherGiveTheSingleRunByteForByte) {
  const auto crops = MakeScene(dir_.path());
  // Scene "whole" renders in one run; scene "sharded" (a copy) in three shards, one with a broken
  // frame pose file so that an unowned failure shows it is reported once.
  const fs::path whole = dir_ / "whole", sharded = dir_ / "sharded";
  fs::create_directories(whole);
  for (const auto& e : fs::directory_iterator(dir_.path()))
    if (e.path() != whole) fs::rename(e.path(), whole / e.path().filename());
  fs::copy(whole, sharded, fs::copy_options::recursive);
  CropOptions opt;
  const CropSummary one = RenderQueryCrops(OpenLoc360Scene(whole), opt, ctx());
  ASSERT_TRUE(one.ok());
  size_t written = 0, frames = 0;
  for (size_t i = 0; i < 3; ++i) {
    opt.shard = Shard{i, 3};
    const CropSummary s = RenderQueryCrops(OpenLoc360Scene(sharded), opt, ctx());
    EXPECT_TRUE(s.ok());
    written += s.written;
    frames += s.frames;
    EXPECT_LE(s.frames, 1u) << "2 frames over 3 shards";
  }
  EXPECT_EQ(written, one.written);
  EXPECT_EQ(frames, one.frames);
  EXPECT_EQ(CropOutputs(sharded), CropOutputs(whole));
  for (const fs::path& p : CropOutputs(whole)) EXPECT_EQ(Bytes(sharded / p), Bytes(whole / p)) << p;

  // A crop pose file that is not json: its crops fail, reported by shard 0 alone.
  testing::WriteTextFile(sharded / "query_pinhole/daytime_pinhole_0/camera_pose.json", "{not json");
  opt.force = true;
  size_t failures = 0;
  for (size_t i = 0; i < 3; ++i) {
    opt.shard = Shard{i, 3};
    failures += RenderQueryCrops(OpenLoc360Scene(sharded), opt, ctx()).failures.size();
  }
  EXPECT_EQ(failures, 1u);
}

}  // namespace
}  // namespace vircam

namespace vircam {
namespace {

std::map<fs::path, std::string> TreeBytes(const fs::path& root) {
  std::map<fs::path, std::string> m;
  for (const fs::path& p : ListFiles(root)) m[p] = Bytes(root / p);
  return m;
}

TEST_F(CropGpu, SampleIsDeterministicAcrossRunsThreadsAndShardsAndItsPosesRenderItsImages) {
  MakeScene(dir_.path());
  const Loc360Scene scene = OpenLoc360Scene(dir_.path());
  CropOptions opt;
  opt.sample.count = 3;
  opt.sample.seed = 11;
  opt.extension = "png";
  opt.cameras = {"fisheye1", "fisheye3"};  // fisheye3: no camera file in the scene, so the preset
  opt.sample.out = dir_ / "a";
  const CropSummary a = RenderQueryCrops(scene, opt, ctx());
  ASSERT_TRUE(a.ok()) << a.failures[0].message();
  EXPECT_EQ(a.written, 2u * 2 * 3);  // 2 frames x 2 cameras x 3
  // Another run: one thread each, one frame per submission, in two shards.
  opt.sample.out = dir_ / "b";
  opt.stream.decode_threads = opt.stream.encode_threads = 1;
  opt.stream.max_frames_per_submit = 1;
  for (size_t i = 0; i < 2; ++i) {
    opt.shard = Shard{i, 2};
    EXPECT_TRUE(RenderQueryCrops(scene, opt, ctx()).ok());
  }
  const auto ta = TreeBytes(dir_ / "a"), tb = TreeBytes(dir_ / "b");
  EXPECT_EQ(ta, tb);
  ASSERT_TRUE(ta.count("query_fisheye3/daytime_fisheye3_0/image/frame_002_2.png"));
  ASSERT_TRUE(ta.count("query_fisheye3/daytime_fisheye3_0/camera_pose_hloc.txt"));
  ASSERT_TRUE(ta.count("camera_config/fisheye3.yaml"));
  // Another seed: other rotations.
  opt.shard = {};
  opt.sample.seed = 12;
  opt.sample.out = dir_ / "c";
  EXPECT_TRUE(RenderQueryCrops(scene, opt, ctx()).ok());
  EXPECT_NE(Bytes(dir_ / "c/query_fisheye1/daytime_fisheye1_0/camera_pose.json"),
            Bytes(dir_ / "a/query_fisheye1/daytime_fisheye1_0/camera_pose.json"));

  // The written poses are the images': the shipped-crop path, given the original frames and the
  // sampled poses and cameras, renders the very same bytes.
  const fs::path again = dir_ / "again";
  fs::create_directories(again);
  fs::copy(dir_ / "query_360", again / "query_360", fs::copy_options::recursive);
  fs::copy(dir_ / "a", again, fs::copy_options::recursive);
  for (const char* cam : {"fisheye1", "fisheye3"})
    fs::remove_all(again / ("query_" + std::string(cam)) / ("daytime_" + std::string(cam) + "_0") / "image");
  CropOptions shipped;
  shipped.extension = "png";
  const CropSummary s = RenderQueryCrops(OpenLoc360Scene(again), shipped, ctx());
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.written, a.written);
  for (const auto& [p, bytes] : ta)
    if (p.extension() == ".png") {
      EXPECT_EQ(Bytes(again / p), bytes) << p;
    }
  // And the hloc file has the same poses: crop_from_world = crop_from_frame * frame_from_world.
  const PoseList json = ReadPoses(dir_ / "a/query_fisheye1/daytime_fisheye1_0/camera_pose.json", PoseFormat::Loc360Json);
  const PoseList hloc = ReadPoses(dir_ / "a/query_fisheye1/daytime_fisheye1_0/camera_pose_hloc.txt", PoseFormat::Hloc);
  ASSERT_EQ(json.size(), 6u);
  ASSERT_EQ(hloc.size(), 6u);
  for (size_t i = 0; i < json.size(); ++i) {
    EXPECT_EQ(json[i].name, hloc[i].name);
    EXPECT_LT(json[i].pose.rotation.angularDistance(hloc[i].pose.rotation), 1e-9);
    EXPECT_LT((json[i].pose.center_in_world() - hloc[i].pose.center_in_world()).norm(), 1e-9);
  }
}

TEST_F(CropGpu, SampleOptionsAreChecked) {
  MakeScene(dir_.path());
  const Loc360Scene scene = OpenLoc360Scene(dir_.path());
  CropOptions opt;
  opt.sample.count = 2;
  EXPECT_THROW(RenderQueryCrops(scene, opt, ctx()), std::invalid_argument);  // no out
  opt.sample.out = dir_ / "o";
  opt.cameras = {"nosuchcamera"};
  EXPECT_THROW(RenderQueryCrops(scene, opt, ctx()), std::invalid_argument);
  opt.cameras = {};
  opt.sample.distribution.pitch_max = 100;
  EXPECT_THROW(RenderQueryCrops(scene, opt, ctx()), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
