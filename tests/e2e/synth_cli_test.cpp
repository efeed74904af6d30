// `vircam synth` end to end on a tiny dataset (hall, 4 references at 128 x 64): the 360Loc layout
// reads back through OpenLoc360Scene and the pose readers; the same seed gives the same bytes and
// another seed other images; every reference pixel's depth, back-projected with its GT pose, lies
// on the scene's mesh (a point-triangle distance over a grid, independent of ray casting); crop
// poses satisfy crop_from_world = crop_from_frame · frame_from_world with the sampler's rotations;
// `vircam crop` on the dataset regenerates the very same crop bytes.
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "engine/core/camera_file.h"
#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "host/image_io.h"
#include "host/query_sampling.h"
#include "host/synth/scenes.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::ListFiles;
using testing::ReadTextFile;
using testing::RunCommand;
using testing::ShellQuote;
using V3 = Eigen::Vector3d;

std::string Synth(const fs::path& out, int seed) {
  return testing::VircamCommand("synth --scene hall --frames 4 --width 128 --seed " + std::to_string(seed) +
                                " --out " + ShellQuote(out.string()));
}

// Closest distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double PointTriangle(const V3& p, const V3& a, const V3& b, const V3& c) {
  const V3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const V3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const V3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

// Triangles binned by their bounding boxes into 1 m cells: the distance from a point to the mesh,
// for points known to be within a few mm of it.
class MeshDistance {
 public:
  explicit MeshDistance(const Mesh& m) : m_(m) {
    for (size_t t = 0; t < m.triangles.size(); ++t) {
      Eigen::Vector3f lo = m.positions[m.triangles[t][0]], hi = lo;
      for (uint32_t i : m.triangles[t]) {
        lo = lo.cwiseMin(m.positions[i]);
        hi = hi.cwiseMax(m.positions[i]);
      }
      lo.array() -= 1e-3f;  // so points a hair off a face's plane find it across a cell border
      hi.array() += 1e-3f;
      for (int x = Cell(lo.x()); x <= Cell(hi.x()); ++x)
        for (int y = Cell(lo.y()); y <= Cell(hi.y()); ++y)
          for (int z = Cell(lo.z()); z <= Cell(hi.z()); ++z) cells_[{x, y, z}].push_back(t);
    }
  }
  double operator()(const V3& p) const {
    double best = INFINITY;
    auto it = cells_.find({Cell(float(p.x())), Cell(float(p.y())), Cell(float(p.z()))});
    if (it == cells_.end()) return best;
    for (size_t t : it->second) {
      auto v = [&](int k) { return m_.positions[m_.triangles[t][size_t(k)]].cast<double>(); };
      best = std::min(best, PointTriangle(p, v(0), v(1), v(2)));
    }
    return best;
  }

 private:
  static int Cell(float v) { return int(std::floor(v)); }
  const Mesh& m_;
  std::map<std::array<int, 3>, std::vector<size_t>> cells_;
};

// One dataset for all the checks (a synth run takes seconds), in a folder of the test's own.
testing::TempDir* g_dir = nullptr;
fs::path Root() { return g_dir->path() / "hall"; }

void ReadsBackAsA360LocScene() {
  const Loc360Scene scene = OpenLoc360Scene(Root());
  EXPECT_EQ(scene.cameras.size(), 4u);
  for (const char* cam : {"pinhole", "fisheye1", "fisheye2", "fisheye3"}) ASSERT_TRUE(scene.cameras.count(cam)) << cam;
  const auto mapping = scene.Find(Loc360Kind::Mapping);
  ASSERT_EQ(mapping.size(), 1u);
  EXPECT_EQ(mapping[0]->name, "daytime_360_0");
  EXPECT_EQ(mapping[0]->images, (std::vector<std::string>{"00000.jpg", "00001.jpg", "00002.jpg", "00003.jpg"}));
  const auto q360 = scene.Find(Loc360Kind::Query360);
  ASSERT_EQ(q360.size(), 2u);
  EXPECT_EQ(q360[0]->name, "daytime_360_1");
  EXPECT_EQ(q360[1]->name, "nighttime_360_1");
  EXPECT_EQ(q360[1]->time, TimeOfDay::Night);
  for (const auto* s : q360) EXPECT_EQ(s->images.size(), 2u);
  const auto crops = scene.Find(Loc360Kind::QueryCamera);
  ASSERT_EQ(crops.size(), 8u);
  for (const auto* s : crops) EXPECT_EQ(s->images.size(), 2u) << s->name;
  // Images have the asked size; pose files read back and agree with camera_pose.json.
  const Image ref = ReadImage(mapping[0]->image_dir / "00000.jpg");
  EXPECT_EQ(ref.width, 128);
  EXPECT_EQ(ref.height, 64);
  const PoseList json = ReadPoses(*mapping[0]->camera_pose_json, PoseFormat::Loc360Json);
  const PoseList txt = ReadPoses(Root() / "pose/360_mapping_gt.txt", PoseFormat::Loc360Txt);
  ASSERT_EQ(json.size(), 4u);
  ASSERT_EQ(txt.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(txt[i].name, "mapping/daytime_360_0/image/" + json[i].name);
    EXPECT_LT((txt[i].pose.center_in_world() - json[i].pose.center_in_world()).norm(), 1e-12);
    // References are upright at 1.6 m: the camera's y axis is world down.
    EXPECT_NEAR(json[i].pose.center_in_world().y(), 1.6, 1e-6);
    EXPECT_LT((json[i].pose.world_from_cam().linear().col(1) - V3(0, -1, 0)).norm(), 1e-9);
  }
  for (const char* f : {"query_gt_360_day.txt", "query_gt_360_night.txt", "query_gt_pinhole_day.txt", "query_gt_fisheye3_night.txt"})
    EXPECT_EQ(ReadPoses(Root() / "pose" / f, PoseFormat::Loc360Txt).size(), 2u) << f;
  // Day and night queries are on different trajectories (and not on the references').
  const PoseList day = ReadPoses(*q360[0]->camera_pose_json, PoseFormat::Loc360Json);
  const PoseList night = ReadPoses(*q360[1]->camera_pose_json, PoseFormat::Loc360Json);
  for (const auto& d : day)
    for (const auto& n : night) EXPECT_GT((d.pose.center_in_world() - n.pose.center_in_world()).norm(), 0.5);
  // No temp files anywhere.
  for (const fs::path& p : ListFiles(Root())) EXPECT_EQ(p.string().find(".tmp."), std::string::npos) << p;
}

void SameSeedSameBytesOtherSeedOtherImages() {
  testing::TempDir other;
  auto r = RunCommand(Synth(other / "same", 3));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto files = ListFiles(Root());
  ASSERT_EQ(ListFiles(other / "same"), files);
  for (const fs::path& f : files) EXPECT_EQ(ReadTextFile(other / "same" / f), ReadTextFile(Root() / f)) << f;
  r = RunCommand(Synth(other / "seed4", 4));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(ListFiles(other / "seed4"), files);
  size_t differ = 0, images = 0;
  for (const fs::path& f : files)
    if (f.extension() == ".jpg") {
      ++images;
      differ += ReadTextFile(other / "seed4" / f) != ReadTextFile(Root() / f);
    }
  EXPECT_EQ(differ, images);
}

void EveryDepthPixelBackProjectsOntoTheMesh() {
  const synth::SynthScene hall = synth::MakeHall(3);
  const MeshDistance distance(hall.scene.mesh);
  const PoseList poses = ReadPoses(Root() / "mapping/daytime_360_0/camera_pose.json", PoseFormat::Loc360Json);
  const Camera cam = Camera::Equirect(128, 64);
  size_t hits = 0;
  double worst = 0;
  for (const NamedPose& np : poses) {
    const Image depth = ReadImage(Root() / "mapping/daytime_360_0/depth" / (fs::path(np.name).stem().string() + ".exr"));
    ASSERT_EQ(depth.type, PixelType::F32);
    ASSERT_EQ(depth.width, 128);
    const Eigen::Isometry3d world_from_cam = np.pose.world_from_cam();
    for (int y = 0; y < depth.height; ++y)
      for (int x = 0; x < depth.width; ++x) {
        const float d = depth.at<float>(x, y, 0);
        if (d == 0) continue;  // the sky through a skylight
        const V3 p = world_from_cam * (*cam.unproject({x + 0.5, y + 0.5}) * double(d));
        worst = std::max(worst, distance(p));
        ++hits;
      }
  }
  EXPECT_GT(hits, 4u * 128 * 64 * 9 / 10);  // a closed hall but for four skylights
  EXPECT_LE(worst, 1e-4) << "over " << hits << " pixels";
}

void CropPosesAreFramePosesTimesTheSampledRotations() {
  const Loc360Scene scene = OpenLoc360Scene(Root());
  RotationDistribution dist{RotationDistribution::Kind::YawPitchRoll, -10, 10, -5, 5};
  size_t checked = 0;
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) {
    const std::string frame_seq = std::string(s->time == TimeOfDay::Night ? "nighttime" : "daytime") + "_360_1";
    const PoseList frames = ReadPoses(Root() / "query_360" / frame_seq / "camera_pose.json", PoseFormat::Loc360Json);
    const PoseList crops = ReadPoses(*s->camera_pose_json, PoseFormat::Loc360Json);
    ASSERT_EQ(crops.size(), frames.size());
    for (size_t i = 0; i < crops.size(); ++i) {
      const std::string stem = fs::path(frames[i].name).stem().string();
      EXPECT_EQ(crops[i].name, stem + "_0.jpg");
      // crop_from_frame = crop_from_world · frame_from_world⁻¹: a rotation about the shared centre,
      // the transpose of the sampler's frame_from_crop.
      const Eigen::Isometry3d crop_from_frame = crops[i].pose.cam_from_world() * frames[i].pose.world_from_cam();
      EXPECT_LT(crop_from_frame.translation().norm(), 1e-9);
      const Mat3 want = SampleRotation(3, s->camera + "/" + frame_seq + "/" + stem, 0, dist).transpose();
      EXPECT_LT((crop_from_frame.linear() - want).cwiseAbs().maxCoeff(), 1e-9) << s->name << " " << crops[i].name;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 16u);
}

void VircamCropRegeneratesTheSameCrops() {
  std::map<fs::path, std::string> before;
  for (const fs::path& f : ListFiles(Root()))
    if (f.string().rfind("query_", 0) == 0 && f.string().rfind("query_360", 0) != 0 && f.extension() == ".jpg")
      before[f] = ReadTextFile(Root() / f);
  ASSERT_EQ(before.size(), 16u);
  const auto r = RunCommand(testing::VircamCommand("crop " + ShellQuote(Root().string()) + " --force"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& [f, bytes] : before) EXPECT_EQ(ReadTextFile(Root() / f), bytes) << f;
}

// Each check is its own function so a failure names it; one test runs them on one dataset.
TEST(SynthCli, WritesAConsistent360LocDataset) {
  testing::TempDir dir;
  g_dir = &dir;
  const auto r = RunCommand(Synth(Root(), 3) + " --contact-sheet " + ShellQuote((dir / "sheet.jpg").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("4 references"), std::string::npos) << r.out;
  // The contact sheet: three rows (reference + depth; day query + its four crops; the same by
  // night) of 128 x 64 equirects and crops (pinhole 120 x 75, fisheyes 80 x 64), none enlarged,
  // 8-pixel gaps around them; each row is 192 + 2 gaps high, rows share the gap between them.
  const Image sheet = ReadImage(dir / "sheet.jpg");
  EXPECT_EQ(sheet.height, 8 + 3 * (192 + 8));
  EXPECT_EQ(sheet.width, 8 + (128 + 8) + (120 + 8) + 3 * (80 + 8));
  for (auto [name, check] : std::initializer_list<std::pair<const char*, void (*)()>>{
           {"reads back", ReadsBackAsA360LocScene},
           {"depth on the mesh", EveryDepthPixelBackProjectsOntoTheMesh},
           {"crop poses", CropPosesAreFramePosesTimesTheSampledRotations},
           {"vircam crop", VircamCropRegeneratesTheSameCrops},
           {"determinism", SameSeedSameBytesOtherSeedOtherImages}}) {
    SCOPED_TRACE(name);
    check();
  }
  g_dir = nullptr;
}

TEST(SynthCliErrors, BadOptionsAreUsageErrors) {
  testing::TempDir dir;
  auto r = RunCommand(testing::VircamCommand("synth --scene hall --width 127 --out " + ShellQuote((dir / "x").string())));
  EXPECT_EQ(r.exit_code, 2);
  r = RunCommand(testing::VircamCommand("synth --scene nowhere.gltf --out " + ShellQuote((dir / "x").string())));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nowhere.gltf"), std::string::npos) << r.err;
  r = RunCommand(testing::VircamCommand("synth --scene hall --cameras pinhole,kinect --out " + ShellQuote((dir / "x").string())));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("kinect"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace vircam

namespace vircam {
namespace {

// The demo's first stage on a tiny dataset: the dataset reads back and the contact sheet has the
// grid's three rows (the localization stages are the localize / eval tests' business).
TEST(DemoCli, SynthesisesADatasetAndItsContactSheet) {
  testing::TempDir dir;
  const auto r = testing::RunCommand(testing::VircamCommand("demo --frames 2 --width 128 --no-localize --out " +
                                                            testing::ShellQuote(dir.path().string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Loc360Scene scene = OpenLoc360Scene(dir.path() / "dataset");
  ASSERT_EQ(scene.Find(Loc360Kind::Mapping).size(), 1u);
  EXPECT_EQ(scene.Find(Loc360Kind::Mapping)[0]->images.size(), 2u);
  const Image sheet = ReadImage(dir.path() / "contact_sheet.jpg");
  EXPECT_EQ(sheet.height, 8 + 3 * (192 + 8));
}

}  // namespace
}  // namespace vircam
