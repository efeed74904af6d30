#include "host/dataset/loc360.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include "engine/core/camera_file.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using Names = std::vector<std::string>;

void Touch(const fs::path& p, const std::string& content = "") {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << content;
}

const char* kPoseJson = "{}\n";

void ExpectError(const std::function<void()>& fn, const std::string& prefix, const std::string& reason) {
  try {
    fn();
    ADD_FAILURE() << "no exception; expected " << prefix << " ... " << reason;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << "message: " << msg << "\nexpected prefix: " << prefix;
    EXPECT_NE(msg.find(reason), std::string::npos) << "message: " << msg << "\nexpected reason: " << reason;
  }
}

// A scene in 360Loc's layout, with the distractors a real folder has.
void MakeScene(const fs::path& root) {
  fs::create_directories(root / "camera_config");
  WriteCameraFile(root / "camera_config/pinhole.yaml", *CameraPreset("pinhole"));
  WriteCameraFile(root / "camera_config/fisheye2.yaml", *CameraPreset("fisheye2"));
  Touch(root / "camera_config/README.md", "not a camera");
  Touch(root / "pose/360_mapping_gt.txt");
  Touch(root / "pose/query_gt_360_day.txt");
  Touch(root / "pose/notes.md");

  const fs::path map = root / "mapping/daytime_360_0";
  Touch(map / "camera_pose.json", kPoseJson);
  Touch(map / "image/b.jpg");
  Touch(map / "image/a.jpg");
  Touch(map / "image/C.JPG");
  Touch(map / "image/.a.jpg.tmp.1.2.jpg");  // an atomic write's temp file: not an image
  Touch(map / "image/Thumbs.db");
  Touch(root / "mapping/.DS_Store");

  Touch(root / "query_360/nighttime_360_0/camera_pose.json", kPoseJson);
  Touch(root / "query_360/nighttime_360_0/image/q1.jpg");
  Touch(root / "query_360/daytime_360_1/camera_pose.json", kPoseJson);
  Touch(root / "query_360/daytime_360_1/image/q0.jpg");
  // Crop sequences ship poses only; their images are rendered by the user.
  Touch(root / "query_pinhole/nighttime_pinhole_1/camera_pose.json", kPoseJson);
  Touch(root / "query_fisheye2/daytime_fisheye2_0/camera_pose.json", kPoseJson);
  Touch(root / "query_fisheye2/daytime_fisheye2_0/image/q0_0.png");
  Touch(root / "README.md");
  fs::create_directories(root / "other/not_a_sequence");
}

TEST(Loc360, DiscoversASceneInTheReleaseLayout) {
  TempDir dir;
  const fs::path root = dir / "atrium";
  MakeScene(root);
  const Loc360Scene scene = OpenLoc360Scene(root);

  EXPECT_EQ(scene.root, root);
  ASSERT_EQ(scene.cameras.size(), 2u);
  EXPECT_EQ(scene.cameras.at("pinhole"), *CameraPreset("pinhole"));
  EXPECT_EQ(scene.cameras.at("fisheye2"), *CameraPreset("fisheye2"));
  EXPECT_EQ(scene.pose_files,
            (std::vector<fs::path>{root / "pose/360_mapping_gt.txt", root / "pose/query_gt_360_day.txt"}));

  struct Want {
    Loc360Kind kind;
    const char* group;
    const char* name;
    const char* camera;
    TimeOfDay time;
    int index;
    Names images;
  };
  const std::vector<Want> want = {
      {Loc360Kind::Mapping, "mapping", "daytime_360_0", "360", TimeOfDay::Day, 0, {"C.JPG", "a.jpg", "b.jpg"}},
      {Loc360Kind::Query360, "query_360", "daytime_360_1", "360", TimeOfDay::Day, 1, {"q0.jpg"}},
      {Loc360Kind::Query360, "query_360", "nighttime_360_0", "360", TimeOfDay::Night, 0, {"q1.jpg"}},
      {Loc360Kind::QueryCamera, "query_fisheye2", "daytime_fisheye2_0", "fisheye2", TimeOfDay::Day, 0, {"q0_0.png"}},
      {Loc360Kind::QueryCamera, "query_pinhole", "nighttime_pinhole_1", "pinhole", TimeOfDay::Night, 1, {}},
  };
  ASSERT_EQ(scene.sequences.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    const Loc360Sequence& s = scene.sequences[i];
    SCOPED_TRACE(s.dir.string());
    EXPECT_EQ(s.kind, want[i].kind);
    EXPECT_EQ(s.group, want[i].group);
    EXPECT_EQ(s.name, want[i].name);
    EXPECT_EQ(s.camera, want[i].camera);
    EXPECT_EQ(s.time, want[i].time);
    EXPECT_EQ(s.index, want[i].index);
    EXPECT_EQ(s.dir, root / want[i].group / want[i].name);
    EXPECT_EQ(s.camera_pose_json, s.dir / "camera_pose.json");
    EXPECT_EQ(s.image_dir, s.dir / "image");
    EXPECT_EQ(s.images, want[i].images);
  }

  EXPECT_EQ(scene.Find(Loc360Kind::Query360).size(), 2u);
  ASSERT_EQ(scene.Find(Loc360Kind::QueryCamera, "pinhole").size(), 1u);
  EXPECT_EQ(scene.Find(Loc360Kind::QueryCamera, "pinhole")[0]->name, "nighttime_pinhole_1");
  EXPECT_TRUE(scene.Find(Loc360Kind::QueryCamera, "fisheye1").empty());
}

TEST(Loc360, AMappingOnlySceneIsFine) {
  TempDir dir;
  Touch(dir / "mapping/daytime_360_2/camera_pose.json", kPoseJson);
  Touch(dir / "mapping/daytime_360_2/image/0001.jpg");
  const Loc360Scene scene = OpenLoc360Scene(dir.path());
  EXPECT_TRUE(scene.cameras.empty());
  EXPECT_TRUE(scene.pose_files.empty());
  ASSERT_EQ(scene.sequences.size(), 1u);
  EXPECT_EQ(scene.sequences[0].index, 2);
  EXPECT_EQ(scene.sequences[0].images, Names{"0001.jpg"});
}

TEST(Loc360, CameraOrPresetPrefersTheScenesFile) {
  TempDir dir;
  Touch(dir / "camera_config/pinhole.yaml", "imgw: 40\nimgh: 30\nfx: 25\nfy: 25\ncx: 20\ncy: 15\n");
  const Loc360Scene scene = OpenLoc360Scene(dir.path());
  EXPECT_EQ(scene.CameraOrPreset("pinhole").width(), 40);                          // the scene's file
  EXPECT_EQ(scene.CameraOrPreset("fisheye3").width(), CameraPreset("fisheye3")->width());  // a preset
  try {
    scene.CameraOrPreset("nosuch");
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nosuch"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("preset"), std::string::npos) << e.what();
  }
}

TEST(Loc360, ASequenceWithoutImagesNeedsNoPoseFile) {
  TempDir dir;
  fs::create_directories(dir / "query_fisheye1/daytime_fisheye1_0");
  const Loc360Scene scene = OpenLoc360Scene(dir.path());
  ASSERT_EQ(scene.sequences.size(), 1u);
  EXPECT_FALSE(scene.sequences[0].camera_pose_json.has_value());
  EXPECT_TRUE(scene.sequences[0].images.empty());
}

TEST(Loc360, MalformedScenesAreRejectedNamingThePath) {
  {
    TempDir dir;
    fs::create_directories(dir / "mapping/day_360_0");
    ExpectError([&] { OpenLoc360Scene(dir.path()); }, (dir / "mapping/day_360_0").string() + ": ",
                "sequence name is not <daytime|nighttime>_<camera>_<k>");
  }
  {
    TempDir dir;
    fs::create_directories(dir / "query_pinhole/daytime_fisheye1_0");
    ExpectError([&] { OpenLoc360Scene(dir.path()); }, (dir / "query_pinhole/daytime_fisheye1_0").string() + ": ",
                "sequence of camera \"fisheye1\" in query_pinhole/, which holds camera \"pinhole\"");
  }
  {
    TempDir dir;
    fs::create_directories(dir / "mapping/daytime_pinhole_0");
    ExpectError([&] { OpenLoc360Scene(dir.path()); }, (dir / "mapping/daytime_pinhole_0").string() + ": ",
                "which holds camera \"360\"");
  }
  {
    TempDir dir;
    Touch(dir / "query_360/nighttime_360_3/image/x.jpg");
    Touch(dir / "query_360/nighttime_360_3/image/y.jpg");
    ExpectError([&] { OpenLoc360Scene(dir.path()); }, (dir / "query_360/nighttime_360_3").string() + ": ",
                "has 2 images in image/ but no camera_pose.json");
  }
  {
    TempDir dir;
    fs::create_directories(dir / "query_fish-eye/daytime_fish-eye_0");
    ExpectError([&] { OpenLoc360Scene(dir.path()); }, (dir / "query_fish-eye").string() + ": ",
                "query folder is not query_<camera>");
  }
  {
    TempDir dir;
    // A bad camera file does not stop the scene from opening: it is kept with its reason, and
    // asking for that camera gives the file's error, never the preset of the same name.
    Touch(dir / "camera_config/fisheye1.yaml", "imgw: 1280\nimgh: 1024\nfx: -3\nfy: 3\ncx: 640\ncy: 512\nxi: 0\nalpha: 0.5\n");
    Touch(dir / "camera_config/pinhole.yaml", "imgw: 40\nimgh: 30\nfx: 25\nfy: 25\ncx: 20\ncy: 15\n");
    const Loc360Scene scene = OpenLoc360Scene(dir.path());
    EXPECT_EQ(scene.cameras.count("fisheye1"), 0u);
    EXPECT_EQ(scene.cameras.count("pinhole"), 1u);
    ASSERT_EQ(scene.camera_errors.count("fisheye1"), 1u);
    EXPECT_EQ(scene.camera_errors.at("fisheye1").file, dir / "camera_config/fisheye1.yaml");
    EXPECT_NE(scene.camera_errors.at("fisheye1").reason.find("focal length must be positive"), std::string::npos)
        << scene.camera_errors.at("fisheye1").reason;
    ExpectError([&] { scene.CameraOrPreset("fisheye1"); }, (dir / "camera_config/fisheye1.yaml").string() + ": ", "focal length");
    EXPECT_EQ(scene.MissingCameraReason("fisheye1"), scene.camera_errors.at("fisheye1").message());
    EXPECT_EQ(scene.MissingCameraReason("nosuch"), (dir / "camera_config/nosuch.yaml").string() + ": no such camera file");
  }
  {
    TempDir dir;
    Touch(dir / "file");
    ExpectError([&] { OpenLoc360Scene(dir / "file"); }, (dir / "file").string() + ": ", "not a directory");
    ExpectError([&] { OpenLoc360Scene(dir / "missing"); }, (dir / "missing").string() + ": ", "not a directory");
  }
}

TEST(Loc360, SequenceNames) {
  const auto parsed = [](const char* s) { return ParseLoc360SequenceName(s); };
  ASSERT_TRUE(parsed("daytime_360_0"));
  EXPECT_EQ(parsed("daytime_360_0")->time, TimeOfDay::Day);
  EXPECT_EQ(parsed("daytime_360_0")->camera, "360");
  EXPECT_EQ(parsed("daytime_360_0")->index, 0);
  ASSERT_TRUE(parsed("nighttime_fisheye2_1"));
  EXPECT_EQ(parsed("nighttime_fisheye2_1")->time, TimeOfDay::Night);
  EXPECT_EQ(parsed("nighttime_fisheye2_1")->camera, "fisheye2");
  EXPECT_EQ(parsed("nighttime_fisheye2_1")->index, 1);
  EXPECT_EQ(parsed("daytime_pinhole_12")->index, 12);
  for (const char* bad : {"", "daytime", "daytime_360", "evening_360_0", "Daytime_360_0", "daytime__0", "daytime_360_",
                          "daytime_360_x", "daytime_360_-1", "daytime_fish_eye_0", "daytime_360_1234567890"})
    EXPECT_FALSE(parsed(bad)) << bad;
  EXPECT_EQ(TimeOfDayName(TimeOfDay::Day), "day");
  EXPECT_EQ(TimeOfDayName(TimeOfDay::Night), "night");
}

TEST(Loc360, KindNamesRoundTripInEnumOrder) {
  const std::vector<std::string_view> names = Loc360KindNames();
  const Loc360Kind kinds[] = {Loc360Kind::Mapping, Loc360Kind::Query360, Loc360Kind::QueryCamera};
  ASSERT_EQ(names.size(), std::size(kinds));
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(names[i], Loc360KindName(kinds[i]));
    EXPECT_EQ(Loc360KindFromName(names[i]), kinds[i]) << names[i];
  }
  EXPECT_EQ(Loc360KindName(Loc360Kind::Query360), "query_360");
}

TEST(Loc360, AnUnknownKindNameListsTheValidOnes) {
  for (const char* bad : {"query", "", "query_pinhole", "Mapping"}) {
    try {
      Loc360KindFromName(bad);
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "kind '" + std::string(bad) + "': use mapping, query_360 or query_camera");
    }
  }
}

}  // namespace
}  // namespace vircam
