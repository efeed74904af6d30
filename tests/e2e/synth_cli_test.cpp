// `vircam synth` end to end on a tiny dataset (hall, 4 references at 128 x 64): the 360Loc layout
// reads back through OpenLoc360Scene and the pose readers; the same seed gives the same bytes and
// another seed other images; every reference pixel's depth, back-projected with its GT pose, lies
// on the scene's mesh (a point-triangle distance over a grid, independent of ray casting); crop
// poses satisfy crop_from_world = crop_from_frame · frame_from_world with the sampler's rotations;
// `vircam crop` on the dataset regenerates the very same crop bytes.
#include <cmath>
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera_file.h"
#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "host/views/query_sampling.h"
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

// ---- vircam synth --scene FILE ----------------------------------------------------------------

// A closed box room x in [-3, 3], y in [0, 2.5], z in [-2, 2] (faces towards the inside, one grey
// material, a lamp under the ceiling), written by hand as glTF JSON + .bin; `synth` is put in the
// scene's extras as "vircam_synth" when given. Returns the .gltf's path.
constexpr double kRoomX = 3, kRoomY = 2.5, kRoomZ = 2;
fs::path WriteBoxRoom(const fs::path& dir, const nlohmann::json& synth = nullptr) {
  std::vector<float> pos;
  std::vector<uint32_t> idx;
  auto quad = [&](std::array<float, 12> v) {
    const uint32_t b = uint32_t(pos.size() / 3);
    pos.insert(pos.end(), v.begin(), v.end());
    idx.insert(idx.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  };
  const float X = float(kRoomX), Y = float(kRoomY), Z = float(kRoomZ);
  quad({-X, 0, -Z, -X, 0, Z, X, 0, Z, X, 0, -Z});   // floor
  quad({-X, Y, -Z, X, Y, -Z, X, Y, Z, -X, Y, Z});   // ceiling
  quad({-X, 0, -Z, X, 0, -Z, X, Y, -Z, -X, Y, -Z});  // z = -Z
  quad({-X, 0, Z, -X, Y, Z, X, Y, Z, X, 0, Z});     // z = +Z
  quad({-X, 0, -Z, -X, Y, -Z, -X, Y, Z, -X, 0, Z});  // x = -X
  quad({X, 0, -Z, X, 0, Z, X, Y, Z, X, Y, -Z});     // x = +X
  std::string bin(reinterpret_cast<const char*>(pos.data()), pos.size() * 4);
  bin.append(reinterpret_cast<const char*>(idx.data()), idx.size() * 4);
  std::ofstream(dir / "room.bin", std::ios::binary) << bin;
  nlohmann::json j = {
      {"asset", {{"version", "2.0"}}},
      {"extensionsUsed", {"KHR_lights_punctual"}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0, 1}}}}},
      {"nodes", {{{"mesh", 0}}, {{"translation", {0.5, 2.3, 0.2}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"material", 0}}}}}}},
      {"materials", {{{"name", "grey"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.6, 0.6, 0.6, 1.0}}}}}}},
      {"buffers", {{{"uri", "room.bin"}, {"byteLength", bin.size()}}}},
      {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", pos.size() * 4}},
                       {{"buffer", 0}, {"byteOffset", pos.size() * 4}, {"byteLength", idx.size() * 4}}}},
      {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"type", "VEC3"}, {"count", pos.size() / 3},
                      {"min", {-X, 0, -Z}}, {"max", {X, Y, Z}}},
                     {{"bufferView", 1}, {"componentType", 5125}, {"type", "SCALAR"}, {"count", idx.size()}}}},
  };
  j["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "point"}, {"intensity", 3.0}}};
  if (!synth.is_null()) j["scenes"][0]["extras"]["vircam_synth"] = synth;
  testing::WriteTextFile(dir / "room.gltf", j.dump(1));
  return dir / "room.gltf";
}

std::string SynthFile(const fs::path& scene, const fs::path& out) {
  return testing::VircamCommand("synth --scene " + ShellQuote(scene.string()) + " --frames 3 --width 64 --cameras pinhole --out " +
                                ShellQuote(out.string()));
}

// Distance from p to the closed polyline `loop` in the ground plane (x, z).
double ToLoop(const std::vector<Eigen::Vector2d>& loop, const Eigen::Vector2d& p) {
  double best = INFINITY;
  for (size_t i = 0; i < loop.size(); ++i) {
    const Eigen::Vector2d a = loop[i], b = loop[(i + 1) % loop.size()];
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  return best;
}

// The references of a dataset from the box room: every pixel has a depth (the room is closed), its
// back-projection lies on one of the room's six planes (1e-4 m) within the room; the cameras stand
// on `route` at `eye` height, upright; the queries stand inside the room.
void CheckBoxRoomDataset(const fs::path& root, const std::vector<Eigen::Vector2d>& route, double eye) {
  const PoseList poses = ReadPoses(root / "mapping/daytime_360_0/camera_pose.json", PoseFormat::Loc360Json);
  ASSERT_EQ(poses.size(), 3u);
  const Camera cam = Camera::Equirect(64, 32);
  double worst = 0;
  size_t hits = 0;
  for (const NamedPose& np : poses) {
    const V3 c = np.pose.center_in_world();
    EXPECT_NEAR(c.y(), eye, 1e-6) << np.name;
    EXPECT_LT(ToLoop(route, {c.x(), c.z()}), 1e-5) << np.name << " at " << c.transpose();
    EXPECT_LT((np.pose.world_from_cam().linear().col(1) - V3(0, -1, 0)).norm(), 1e-9);
    const Image depth = ReadImage(root / "mapping/daytime_360_0/depth" / (fs::path(np.name).stem().string() + ".exr"));
    ASSERT_EQ(depth.width, 64);
    for (int y = 0; y < depth.height; ++y)
      for (int x = 0; x < depth.width; ++x) {
        const float d = depth.at<float>(x, y, 0);
        ASSERT_GT(d, 0.f) << "a ray left the closed room at " << x << "," << y;
        const V3 p = np.pose.world_from_cam() * (*cam.unproject({x + 0.5, y + 0.5}) * double(d));
        const double off_plane = std::min({std::abs(p.y()), std::abs(p.y() - kRoomY), std::abs(std::abs(p.x()) - kRoomX),
                                           std::abs(std::abs(p.z()) - kRoomZ)});
        const double outside = std::max({std::abs(p.x()) - kRoomX, std::abs(p.z()) - kRoomZ, -p.y(), p.y() - kRoomY, 0.0});
        worst = std::max({worst, off_plane, outside});
        ++hits;
      }
  }
  EXPECT_EQ(hits, 3u * 64 * 32);
  EXPECT_LE(worst, 1e-4);
  for (const char* seq : {"daytime_360_1", "nighttime_360_1"}) {
    const PoseList q = ReadPoses(root / "query_360" / seq / "camera_pose.json", PoseFormat::Loc360Json);
    ASSERT_FALSE(q.empty()) << seq;
    for (const NamedPose& np : q) {
      const V3 c = np.pose.center_in_world();
      EXPECT_LT(std::abs(c.x()), kRoomX - 0.3) << seq << " " << np.name;
      EXPECT_LT(std::abs(c.z()), kRoomZ - 0.3) << seq << " " << np.name;
      EXPECT_GT(c.y(), 0.5);
      EXPECT_LT(c.y(), kRoomY);
    }
  }
  EXPECT_EQ(ReadImage(root / "query_pinhole/daytime_pinhole_1/image/00000_0.jpg").channels, 3);
}

TEST(SynthCliFile, AGltfRoomWithoutAWalkGetsTheDefaultRoute) {
  testing::TempDir dir;
  const fs::path room = WriteBoxRoom(dir.path());
  const auto r = RunCommand(SynthFile(room, dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("room"), std::string::npos) << r.out;
  // The default: the rectangle at a quarter of the extent around the centre, eye height half the
  // room's 2.5 m (a scene lower than 3.2 m) above the floor.
  CheckBoxRoomDataset(dir / "out", {{-1.5, -1}, {1.5, -1}, {1.5, 1}, {-1.5, 1}}, 1.25);
}

TEST(SynthCliFile, AGltfRoomWithAWalkFollowsIt) {
  testing::TempDir dir;
  const std::vector<Eigen::Vector2d> route = {{-2, -1.2}, {2, -1.2}, {2, 1.2}, {-2, 1.2}};
  const fs::path room = WriteBoxRoom(dir.path(), {{"route", {{-2, -1.2}, {2, -1.2}, {2, 1.2}, {-2, 1.2}}},
                                                  {"eye_height", 1.0},
                                                  {"walkable", {{-2.6, -1.6, 2.6, 1.6}}}});
  const auto r = RunCommand(SynthFile(room, dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  CheckBoxRoomDataset(dir / "out", route, 1.0);
}

TEST(SynthCliFile, BadScenesAreClearErrorsAndWriteNothing) {
  testing::TempDir dir;
  auto expect_error = [&](const fs::path& scene, const std::string& needle) {
    SCOPED_TRACE(scene.filename().string());
    const auto r = RunCommand(SynthFile(scene, dir / "out"));
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find(scene.filename().string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << "output written for a bad scene";
  };
  expect_error(dir / "missing.gltf", "no such scene file");
  testing::WriteTextFile(dir / "notes.gltf", "these are my notes, not glTF\n");
  expect_error(dir / "notes.gltf", "glTF");
  testing::WriteTextFile(dir / "empty.glb", "");
  expect_error(dir / "empty.glb", "empty");
  // A walk outside the scene is refused rather than rendered from outside the walls.
  fs::create_directories(dir / "far");
  const fs::path far = WriteBoxRoom(dir / "far", {{"route", {{0, 0}, {10, 0}}}});
  expect_error(far, "outside the scene's bounds");
  fs::create_directories(dir / "nopoints");
  const fs::path bad_route = WriteBoxRoom(dir / "nopoints", {{"route", {{0, 0}}}});
  expect_error(bad_route, "at least 2 points");
}

// --gltf writes the scene with its walk: synthesising from that file follows the same route at
// the same height (the references' poses are the procedural scene's, bit for bit in the files).
TEST(SynthCliFile, TheWrittenGltfWalksTheSameRoute) {
  testing::TempDir dir;
  auto r = RunCommand(testing::VircamCommand("synth --scene hall --frames 2 --width 32 --cameras '' --gltf --out " +
                                             ShellQuote((dir / "a").string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(testing::VircamCommand("synth --scene " + ShellQuote((dir / "a/scene/hall.gltf").string()) +
                                        " --frames 2 --width 32 --cameras '' --out " + ShellQuote((dir / "b").string())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"mapping/daytime_360_0/camera_pose.json", "query_360/daytime_360_1/camera_pose.json",
                        "query_360/nighttime_360_1/camera_pose.json"})
    EXPECT_EQ(ReadTextFile(dir / "b" / f), ReadTextFile(dir / "a" / f)) << f;
  // The same geometry, so the same depth maps.
  EXPECT_EQ(ReadTextFile(dir / "b/mapping/daytime_360_0/depth/00000.exr"),
            ReadTextFile(dir / "a/mapping/daytime_360_0/depth/00000.exr"));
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
