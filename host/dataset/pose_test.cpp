#include "host/dataset/pose.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::ListFiles;
using testing::TempDir;
using Files = std::vector<std::filesystem::path>;

// The error `fn` throws must start with `prefix` (file, or file:line) and contain `reason`.
template <class E = std::runtime_error>
void ExpectError(const std::function<void()>& fn, const std::string& prefix, const std::string& reason) {
  try {
    fn();
    ADD_FAILURE() << "no exception; expected " << prefix << " ... " << reason;
  } catch (const E& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << "message: " << msg << "\nexpected prefix: " << prefix;
    EXPECT_NE(msg.find(reason), std::string::npos) << "message: " << msg << "\nexpected reason: " << reason;
  }
}

// The reference camera, worked out by hand: centre (1, 2, 3) in a z-up world, looking along world
// +x. Its axes in world coordinates are z (forward) = +x, y (down) = -z, x (right) = y × z = -y, so
// world_from_cam's rotation has these as columns:
//   R_wc = [ 0  0  1 ]      q_wc = (0.5, -0.5, 0.5, -0.5)  (w = sqrt(1 + trace)/2 = 1/2,
//          [-1  0  0 ]                                      x = (R21 - R12)/4w, ...)
//          [ 0 -1  0 ]
// cam_from_world: R_cw = R_wc^T, q_cw = (0.5, 0.5, -0.5, 0.5), t = -R_cw c = -(-2, -3, 1) = (2, 3, -1).
const char* kRefJson =
    "{\n  \"ref.jpg\": [[0, 0, 1, 1], [-1, 0, 0, 2], [0, -1, 0, 3], [0, 0, 0, 1]]\n}\n";
const char* kRefTxt = "ref.jpg 1 2 3 0.5 -0.5 0.5 -0.5\n";
const char* kRefHloc = "ref.jpg 0.5 0.5 -0.5 0.5 2 3 -1\n";

void ExpectReferencePose(const PoseList& poses) {
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_EQ(poses[0].name, "ref.jpg");
  const Pose& p = poses[0].pose;
  Eigen::Matrix3d r_cw;
  r_cw << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  EXPECT_LE((p.cam_from_world().linear() - r_cw).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((p.translation - Eigen::Vector3d(2, 3, -1)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((p.center_in_world() - Eigen::Vector3d(1, 2, 3)).cwiseAbs().maxCoeff(), 1e-12);
  // What the pose means, independent of any matrix above: a point 1 m ahead along world +x is on
  // the optical axis at depth 1; a point above the camera (world +z) is up in the image (-y).
  EXPECT_LE((p.cam_from_world() * Eigen::Vector3d(2, 2, 3) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
  EXPECT_LE((p.cam_from_world() * Eigen::Vector3d(1, 2, 4) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
  EXPECT_LE((p.world_from_cam() * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 1, 3)).norm(), 1e-12);
}

TEST(Pose, HandWrittenReferenceReadsTheSameInEveryFormat) {
  TempDir dir;
  testing::WriteTextFile(dir / "camera_pose.json", kRefJson);
  testing::WriteTextFile(dir / "ref.txt", kRefTxt);
  testing::WriteTextFile(dir / "ref_hloc.txt", kRefHloc);
  ExpectReferencePose(ReadPoses(dir / "camera_pose.json", PoseFormat::Loc360Json));
  ExpectReferencePose(ReadPoses(dir / "ref.txt", PoseFormat::Loc360Txt));
  ExpectReferencePose(ReadPoses(dir / "ref_hloc.txt", PoseFormat::Hloc));
}

TEST(Pose, ConversionsBetweenFormatsGiveTheHandWrittenFiles) {
  // Every number of the reference is exact in binary, so each conversion must give the other
  // hand-written file byte for byte.
  const std::pair<PoseFormat, const char*> files[] = {
      {PoseFormat::Loc360Json, kRefJson}, {PoseFormat::Loc360Txt, kRefTxt}, {PoseFormat::Hloc, kRefHloc}};
  for (const auto& [from, from_text] : files)
    for (const auto& [to, to_text] : files)
      EXPECT_EQ(PosesToText(PosesFromText(from_text, from, "ref"), to), to_text)
          << PoseFormatName(from) << " -> " << PoseFormatName(to);
}

TEST(Pose, PoseMethodsAgree) {
  const Pose p = PosesFromText(kRefHloc, PoseFormat::Hloc, "ref")[0].pose;
  const Pose a = Pose::FromCamFromWorld(p.cam_from_world());
  const Pose b = Pose::FromWorldFromCam(p.world_from_cam());
  const Pose c = Pose::FromWorldFromCam(p.rotation.conjugate(), p.center_in_world());
  for (const Pose& q : {a, b, c}) {
    EXPECT_LE(q.rotation.angularDistance(p.rotation), 1e-12);
    EXPECT_LE((q.translation - p.translation).norm(), 1e-12);
  }
  EXPECT_TRUE((p.cam_from_world() * p.world_from_cam()).matrix().isIdentity(1e-12));
}

PoseList RandomPoses(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(-100, 100);
  PoseList poses;
  for (int i = 0; i < n; ++i) {
    Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    // Names out of sorted order: the writers must keep the given order.
    poses.push_back({"frame_" + std::to_string((i * 7919) % n) + ".jpg", Pose{q, {u(rng), u(rng), u(rng)}}});
  }
  return poses;
}

TEST(Pose, WriteReadRoundTrips) {
  TempDir dir;
  const PoseList poses = RandomPoses(200, 42);
  for (PoseFormat f : {PoseFormat::Loc360Json, PoseFormat::Loc360Txt, PoseFormat::Hloc}) {
    SCOPED_TRACE(std::string(PoseFormatName(f)));
    const auto path = dir / ("poses_" + std::string(PoseFormatName(f)));
    WritePoses(path, poses, f);
    const PoseList back = ReadPoses(path, f);
    ASSERT_EQ(back.size(), poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      const Pose &p = poses[i].pose, &b = back[i].pose;
      ASSERT_EQ(back[i].name, poses[i].name);
      if (f == PoseFormat::Hloc) {  // stores exactly what Pose stores: the same doubles back
        EXPECT_EQ(b.rotation.coeffs(), p.rotation.coeffs());
        EXPECT_EQ(b.translation, p.translation);
      } else {  // rounding of c = -R^T t (and of matrix <-> quaternion in json): a few ulps
        if (f == PoseFormat::Loc360Txt) {
          EXPECT_EQ(b.rotation.coeffs(), p.rotation.coeffs());
        }
        EXPECT_LE(b.rotation.angularDistance(p.rotation), 1e-15);
        EXPECT_LE((b.translation - p.translation).norm(), 1e-12);  // |t| ~ 100
        EXPECT_LE((b.center_in_world() - p.center_in_world()).norm(), 1e-12);
      }
    }
    // hloc: read -> write reproduces the file byte for byte.
    if (f == PoseFormat::Hloc) {
      EXPECT_EQ(PosesToText(back, f), testing::ReadTextFile(path));
    }
  }
  EXPECT_EQ(ListFiles(dir.path()), (Files{"poses_360loc-json", "poses_360loc-txt", "poses_hloc"}));
}

TEST(Pose, EmptyListsRoundTrip) {
  for (PoseFormat f : {PoseFormat::Loc360Json, PoseFormat::Loc360Txt, PoseFormat::Hloc})
    EXPECT_TRUE(PosesFromText(PosesToText({}, f), f, "empty").empty());
  EXPECT_EQ(PosesToText({}, PoseFormat::Loc360Json), "{}\n");
}

TEST(Pose, TextFormatsSkipBlankLinesAndCommentsAndKeepOrder) {
  const std::string text =
      "# 360Loc-style header\n"
      "\n"
      "b.jpg\t1 2 3   0.5 -0.5 0.5 -0.5\r\n"
      "   # indented comment\n"
      "   \t\n"
      "ref.jpg 1 2 3 0.5 -0.5 0.5 -0.5";  // no final newline
  const PoseList poses = PosesFromText(text, PoseFormat::Loc360Txt, "t.txt");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].name, "b.jpg");
  ExpectReferencePose({poses[1]});
}

TEST(Pose, JsonKeepsFileOrder) {
  const PoseList poses = PosesFromText(
      R"({"z.jpg": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "a.jpg": [[1,0,0,5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})",
      PoseFormat::Loc360Json, "j");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].name, "z.jpg");
  EXPECT_EQ(poses[1].name, "a.jpg");
  EXPECT_EQ(poses[1].pose.center_in_world(), Eigen::Vector3d(5, 0, 0));
}

TEST(Pose, NearlyUnitQuaternionsAreNormalized) {
  // 6-decimal files: |q| is off 1 by ~1e-6, well inside the 1e-3 limit.
  const PoseList poses = PosesFromText("a 0 0 0 1.0001 0 0 0.0001\n", PoseFormat::Hloc, "h");
  EXPECT_NEAR(poses[0].pose.rotation.norm(), 1.0, 1e-15);
}

TEST(Pose, TextErrorsNameFileLineAndReason) {
  const auto read = [](const std::string& text, PoseFormat f) {
    return [text, f] { PosesFromText(text, f, "dir/p.txt"); };
  };
  const PoseFormat txt = PoseFormat::Loc360Txt, hloc = PoseFormat::Hloc;
  ExpectError(read("# c\na 1 2 3 1 0 0\n", txt), "dir/p.txt:2: ", "expected 8 fields (name x y z qw qx qy qz), got 7");
  ExpectError(read("a 1 0 0 0 1 2 3 4\n", hloc), "dir/p.txt:1: ", "expected 8 fields (name qw qx qy qz tx ty tz), got 9");
  ExpectError(read("a 1 2 x3 1 0 0 0\n", txt), "dir/p.txt:1: ", "field 4 is not a number: \"x3\"");
  ExpectError(read("a 1 2 3 1 0 0 0,\n", txt), "dir/p.txt:1: ", "field 8 is not a number: \"0,\"");
  ExpectError(read("a 1 2 nan 1 0 0 0\n", txt), "dir/p.txt:1: ", "field 4 is not a finite number: \"nan\"");
  ExpectError(read("a 1 0 0 0 inf 0 0\n", hloc), "dir/p.txt:1: ", "field 6 is not a finite number");
  ExpectError(read("a 1 2 3 0 0 0 0\n", txt), "dir/p.txt:1: ", "zero quaternion");
  ExpectError(read("\na 1 2 3 0 0 0 2\n", txt), "dir/p.txt:2: ", "quaternion (qw qx qy qz) has norm 2, not 1");
  // A 360Loc txt line read as hloc: (x y z qw) lands in the quaternion's slots.
  ExpectError(read(kRefTxt, hloc), "dir/p.txt:1: ", "is this a 360loc-txt file?");
  ExpectError(read(kRefHloc, txt), "dir/p.txt:1: ", "is this a hloc file?");
  ExpectError(read("a 0 0 0 1 0 0 0\nb 0 0 0 1 0 0 0\n# x\na 0 0 0 1 0 0 0\n", hloc), "dir/p.txt:4: ",
              "duplicate name \"a\" (first on line 1)");
}

TEST(Pose, JsonErrorsNameFileAndEntryAndReason) {
  const auto read = [](const std::string& text) { return [text] { PosesFromText(text, PoseFormat::Loc360Json, "s/camera_pose.json"); }; };
  const std::string id = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
  ExpectError(read("{\n\"a\": " + id + ",\n\"b\": [[1,0,0,0],\n}"), "s/camera_pose.json:4: ", "not valid JSON");
  ExpectError(read(R"({"a": [[1,0,0,1e999],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})"), "s/camera_pose.json", "not valid JSON");
  ExpectError(read("[" + id + "]"), "s/camera_pose.json: ", "expected a JSON object");
  ExpectError(read(R"({"a": [[1,0,0],[0,1,0],[0,0,1]]})"), "s/camera_pose.json: entry \"a\": ", "expected a 4x4 matrix");
  ExpectError(read(R"({"a": [[1,0,0,0],[0,1,0,0],[0,0,1,"0"],[0,0,0,1]]})"), "s/camera_pose.json: entry \"a\": ",
              "expected a 4x4 matrix");
  ExpectError(read(R"({"a": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0.1,1]]})"), "s/camera_pose.json: entry \"a\": ",
              "last row must be 0 0 0 1, got 0 0 0.1 1");
  ExpectError(read(R"({"a": [[1,0,0,0],[0,1,0,0],[0,0,1.001,0],[0,0,0,1]]})"), "s/camera_pose.json: entry \"a\": ",
              "rotation is not orthonormal");
  ExpectError(read(R"({"a": [[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})"), "s/camera_pose.json: entry \"a\": ",
              "(a reflection)");
  ExpectError(read("{\"a\": " + id + ", \"b\": " + id + ", \"a\": " + id + "}"), "s/camera_pose.json: ",
              "duplicate entry \"a\"");
  ExpectError(read("{\"\": " + id + "}"), "s/camera_pose.json: entry \"\": ", "empty name");
  // Within the tolerances: accepted, and made exactly a rotation.
  const PoseList ok = PosesFromText(R"({"a": [[1,0,0,0],[0,1,0.00005,0],[0,0,1,0],[0,0,1e-7,1]]})",
                                    PoseFormat::Loc360Json, "ok");
  EXPECT_NEAR(ok[0].pose.rotation.norm(), 1.0, 1e-15);
}

TEST(Pose, ReadErrorsNameTheFile) {
  TempDir dir;
  ExpectError([&] { ReadPoses(dir / "missing.json", PoseFormat::Loc360Json); }, (dir / "missing.json").string() + ": ",
              "cannot open");
  testing::WriteTextFile(dir / "bad.txt", "a 1 2\n");
  ExpectError([&] { ReadPoses(dir / "bad.txt", PoseFormat::Hloc); }, (dir / "bad.txt").string() + ":1: ",
              "expected 8 fields");
}

// ReadPosesKeepingBad: the entries whose numbers are wrong keep their place, with the reason
// ReadPoses gives; good entries read as ReadPoses reads them; file-level errors still throw.
TEST(Pose, KeepingBadMarksWrongNumbersAndStillThrowsForTheFile) {
  TempDir dir;
  testing::WriteTextFile(dir / "p.txt", "a 1 0 0 0 1 2 3\nb 1 0 0 0 nan 2 3\nc 0.9 0.9 0.9 0.9 1 2 3\nd 0 0 0 1 4 5 6\n");
  std::vector<std::string> bad;
  const PoseList p = ReadPosesKeepingBad(dir / "p.txt", PoseFormat::Hloc, bad);
  ASSERT_EQ(p.size(), 4u);
  ASSERT_EQ(bad.size(), 4u);
  EXPECT_EQ(bad[0], "");
  EXPECT_EQ(bad[1], "line 2 (\"b\"): field 6 is not a finite number: \"nan\"");
  EXPECT_NE(bad[2].find("line 3 (\"c\"): quaternion (qw qx qy qz) has norm 1.8, not 1"), std::string::npos) << bad[2];
  EXPECT_EQ(bad[3], "");
  const PoseList strict = PosesFromText("a 1 0 0 0 1 2 3\nd 0 0 0 1 4 5 6\n", PoseFormat::Hloc, "x");
  EXPECT_EQ(p[0].name, "a");
  EXPECT_EQ(p[3].name, "d");
  EXPECT_TRUE(p[0].pose.rotation.coeffs() == strict[0].pose.rotation.coeffs() && p[0].pose.translation == strict[0].pose.translation);
  EXPECT_TRUE(p[3].pose.rotation.coeffs() == strict[1].pose.rotation.coeffs() && p[3].pose.translation == strict[1].pose.translation);
  EXPECT_TRUE(p[1].pose.translation.allFinite()) << "a bad entry holds no NaN";

  testing::WriteTextFile(dir / "p.json", R"({"a": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "b": [[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,1]],
                                             "c": [[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})");
  ReadPosesKeepingBad(dir / "p.json", PoseFormat::Loc360Json, bad);
  ASSERT_EQ(bad.size(), 3u);
  EXPECT_EQ(bad[0], "");
  EXPECT_EQ(bad[1], "entry \"b\": rotation is not orthonormal (max |R^T R - I| = 3)");
  EXPECT_NE(bad[2].find("entry \"c\": rotation has determinant -1 (a reflection)"), std::string::npos) << bad[2];

  testing::WriteTextFile(dir / "bad.txt", "a 1 0 0 0 1 2 3\nb 1 2\n");
  ExpectError([&] { ReadPosesKeepingBad(dir / "bad.txt", PoseFormat::Hloc, bad); }, (dir / "bad.txt").string() + ":2: ",
              "expected 8 fields");
  testing::WriteTextFile(dir / "other.txt", "a 1 2 3 1 0 0 0\nb 1 2 3 0 0 0 1\n");  // 360loc-txt, read as hloc
  ExpectError([&] { ReadPosesKeepingBad(dir / "other.txt", PoseFormat::Hloc, bad); }, (dir / "other.txt").string() + ":1: ",
              "is this a 360loc-txt file?");
  testing::WriteTextFile(dir / "dup.txt", "a 1 0 0 0 nan 2 3\na 1 0 0 0 1 2 3\n");
  ExpectError([&] { ReadPosesKeepingBad(dir / "dup.txt", PoseFormat::Hloc, bad); }, (dir / "dup.txt").string() + ":2: ",
              "duplicate name");
}

TEST(Pose, UnwritableNamesAreRejectedBeforeAnythingIsWritten) {
  TempDir dir;
  const Pose p;
  ExpectError<std::invalid_argument>([&] { WritePoses(dir / "a.txt", {{"has space.jpg", p}}, PoseFormat::Hloc); },
                                     "pose name \"has space.jpg\"", "cannot hold it");
  ExpectError<std::invalid_argument>([&] { WritePoses(dir / "a.txt", {{"#x", p}}, PoseFormat::Loc360Txt); }, "pose name",
                                     "starts with '#'");
  ExpectError<std::invalid_argument>([&] { WritePoses(dir / "a.json", {{"x", p}, {"x", p}}, PoseFormat::Loc360Json); },
                                     "duplicate pose name \"x\"", "");
  ExpectError<std::invalid_argument>([&] { WritePoses(dir / "a.json", {{"", p}}, PoseFormat::Loc360Json); },
                                     "pose with an empty name", "");
  EXPECT_EQ(ListFiles(dir.path()), Files{});
  // JSON holds any name, escaped.
  WritePoses(dir / "b.json", {{"with \"quote\" and space.jpg", p}}, PoseFormat::Loc360Json);
  EXPECT_EQ(ReadPoses(dir / "b.json", PoseFormat::Loc360Json)[0].name, "with \"quote\" and space.jpg");
}

TEST(Pose, WriteReplacesAtomicallyAndLeavesOnlyTheFile) {
  TempDir dir;
  testing::WriteTextFile(dir / "p.txt", "old content\n");
  WritePoses(dir / "p.txt", PosesFromText(kRefHloc, PoseFormat::Hloc, "ref"), PoseFormat::Hloc);
  EXPECT_EQ(testing::ReadTextFile(dir / "p.txt"), kRefHloc);
  EXPECT_EQ(ListFiles(dir.path()), Files{"p.txt"});
}

TEST(Pose, FormatNames) {
  for (PoseFormat f : {PoseFormat::Loc360Json, PoseFormat::Loc360Txt, PoseFormat::Hloc})
    EXPECT_EQ(PoseFormatFromName(PoseFormatName(f)), f);
  EXPECT_EQ(PoseFormatFromName("360loc-json"), PoseFormat::Loc360Json);
  EXPECT_EQ(PoseFormatFromName("360loc-txt"), PoseFormat::Loc360Txt);
  EXPECT_EQ(PoseFormatFromName("hloc"), PoseFormat::Hloc);
  ExpectError<std::invalid_argument>([] { PoseFormatFromName("colmap"); }, "unknown pose format \"colmap\"",
                                     "360loc-json, 360loc-txt or hloc");
}

}  // namespace
}  // namespace vircam
