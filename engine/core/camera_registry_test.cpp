// The camera-model registry (shaders/shared/camera_models.h): every model is in the lists the
// property, parity and round-trip tests iterate, in docs/cameras.md, and readable from its keys
// (CameraFromKeys) with the errors a user needs.
#include <algorithm>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/core/camera.h"
#include "engine/core/camera_file.h"
#include "engine/core/camera_test_instances.h"

namespace vircam {
namespace {

std::string ReadDoc(const std::string& rel) {
  std::ifstream f(std::string(VIRCAM_SOURCE_DIR) + "/" + rel);
  EXPECT_TRUE(f.good()) << rel;
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string Joined(const std::vector<std::string_view>& v, const std::string& sep) {
  std::string s;
  for (std::string_view x : v) s += (s.empty() ? "" : sep) + std::string(x);
  return s;
}

TEST(CameraRegistry, EveryModelHasTestInstances) {
  // CameraProperty.*, CameraMathGpu.* and the camera-file round trips run over these.
  EXPECT_EQ(Joined(testing::ModelsMissingFrom(testing::CameraTestInstances()), ", "), "");
}

TEST(CameraRegistry, IdsAndNamesFollowTheList) {
  const auto names = CameraModelNames();
  ASSERT_EQ(names.size(), std::variant_size_v<CameraModel>);
  for (size_t i = 0; i < names.size(); ++i) {
    std::optional<CameraModel> m = CameraModelNamed(names[i]);
    ASSERT_TRUE(m) << names[i];
    EXPECT_EQ(m->index(), i) << names[i];
    // The id the GPU sees is the registry's, and the math dispatch knows it.
    std::visit([&](const auto& model) { EXPECT_EQ(kCameraModelId<std::decay_t<decltype(model)>>, int(i)); }, *m);
    EXPECT_EQ(shared::f64::cam_visit(int(i), [](auto math) { return decltype(math)::id; }), int(i));
  }
  EXPECT_EQ(shared::f64::cam_visit(int(names.size()), [](auto math) { return decltype(math)::id; }), -1);
  EXPECT_FALSE(CameraModelNamed("fisheye"));
  EXPECT_EQ(CAM_DOUBLE_SPHERE, 2);  // the ids are part of the GPU interface: never renumbered
  EXPECT_EQ(CAM_CUBE, 8);
}

// docs/cameras.md: one "### name" section per model, in registry order, each saying its keys, and
// the model: line of the file format listing them all.
TEST(CameraRegistry, DocsListEveryModelWithItsKeys) {
  const std::string doc = ReadDoc("docs/cameras.md");
  const size_t models = doc.find("\n## Models\n"), files = doc.find("\n## Camera files\n");
  ASSERT_NE(models, std::string::npos);
  ASSERT_NE(files, std::string::npos);
  std::vector<std::string> sections;
  for (size_t at = doc.find("\n### ", models); at < files; at = doc.find("\n### ", at + 1)) {
    const size_t end = doc.find_first_of(" \n", at + 5);
    sections.push_back(doc.substr(at + 5, end - at - 5));
    // "Keys: `imgw imgh fx fy cx cy`" in the model's section.
    const size_t next = std::min(doc.find("\n### ", at + 1), files);
    std::string body = doc.substr(at, next - at);
    std::replace(body.begin(), body.end(), '\n', ' ');  // a sentence may wrap anywhere
    std::optional<CameraModel> m = CameraModelNamed(sections.back());
    if (!m) continue;  // reported below
    std::string want = "Keys: `imgw imgh";
    for (std::string_view k : CameraModelKeys(*m)) want.append(" ").append(k);
    want += "`";
    EXPECT_NE(body.find(want), std::string::npos) << sections.back() << ": expected " << want;
  }
  const auto all = CameraModelNames();
  const std::vector<std::string_view> names(all.begin(), all.end());
  std::vector<std::string_view> listed(sections.begin(), sections.end());
  EXPECT_EQ(Joined(listed, " "), Joined(names, " "));
  const std::string one_of = "`model:` — one of `" + Joined(names, " ") + "`";
  EXPECT_NE(doc.find(one_of), std::string::npos) << "docs/cameras.md should say: " << one_of;
}

TEST(CameraFromKeys, EveryModelRoundTripsThroughItsKeys) {
  for (const Camera& cam : testing::CameraTestInstances()) {
    std::map<std::string, double, std::less<>> keys;
    for (const auto& [k, v] : CameraModelValues(cam.model())) keys[std::string(k)] = v;
    const Camera back = CameraFromKeys(cam.model_name(), cam.width(), cam.height(), keys, cam.fov_limit_deg());
    EXPECT_TRUE(back == cam) << cam.Describe() << " vs " << back.Describe();
    // The same camera the file reader makes of the same keys.
    EXPECT_TRUE(CameraFromYaml(CameraToYaml(cam), "t") == back) << cam.Describe();
  }
  EXPECT_TRUE(CameraFromKeys("cube", 64, 48, {}) == Camera(64, 48, CubeModel{CubeLayout::Dice}));
  EXPECT_TRUE(CameraFromKeys("pinhole", 64, 48, {{"fx", 30}, {"fy", 31}, {"cx", 32}, {"cy", 24}}) ==
              Camera(64, 48, PinholeModel{30, 31, 32, 24}));
}

TEST(CameraFromKeys, ErrorsSayWhichKeyOrModel) {
  auto error = [](std::string_view model, const std::map<std::string, double, std::less<>>& keys) -> std::string {
    try {
      CameraFromKeys(model, 64, 64, keys);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  const auto all = CameraModelNames();
  const std::vector<std::string_view> names(all.begin(), all.end());
  EXPECT_EQ(error("fisheye", {}), "unknown camera model 'fisheye' (known: " + Joined(names, ", ") + ")");
  EXPECT_EQ(error("pinhole", {{"fx", 20}, {"cx", 32}, {"cy", 32}}),
            "missing key 'fy' (a pinhole camera needs imgw, imgh, fx, fy, cx, cy)");
  EXPECT_EQ(error("pinhole", {{"fx", 20}, {"fy", 20}, {"cx", 32}, {"cy", 32}, {"xi", 0.1}}),
            "unknown key 'xi' for a pinhole camera (its keys: fx, fy, cx, cy)");
  EXPECT_EQ(error("equirect", {{"fx", 20}}), "unknown key 'fx' for a equirect camera (it has no keys beyond the size)");
  EXPECT_EQ(error("double_sphere", {{"fx", 20}, {"fy", 20}, {"cx", 32}, {"cy", 32}, {"xi", 0}, {"alpha", 1.5}}),
            "double_sphere camera: alpha must be in [0, 1] (alpha=1.500000)");
  EXPECT_EQ(error("equirect", {}), "equirect camera: an equirect image must be twice as wide as high (got 64x64)");
}

}  // namespace
}  // namespace vircam
