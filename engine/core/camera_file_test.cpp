// Camera files: exact YAML / JSON round trips for every model, 360Loc's form, one test per error
// (each message names the file and the reason), atomic writes, the presets against the rules that
// define them (docs/cameras.md), and camera specs.
#include "engine/core/camera_file.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

#include "engine/core/camera_test_instances.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

constexpr double kDeg = std::numbers::pi / 180.0;

// A fresh directory, removed with its contents at the end of the test.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = (fs::temp_directory_path() / "vircam_camera_file_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  const fs::path& path() const { return path_; }
  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  fs::path path_;
};

// The message ReadCameraFile throws for `text` written to `name` (empty if it did not throw).
std::string ReadError(const ScratchDir& dir, const std::string& name, const std::string& text) {
  testing::WriteTextFile(dir / name, text);
  try {
    ReadCameraFile(dir / name);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string ResolveError(std::string_view spec, std::optional<std::pair<int, int>> size = std::nullopt) {
  try {
    ResolveCamera(spec, size);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

bool StartsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// Every model, with and without a fov limit, plus numbers whose shortest form is awkward
// (thirds, tenths, exponents) so "exact" is tested where it is hard.
std::vector<Camera> RoundTripCameras() {
  std::vector<Camera> cams = testing::CameraTestInstances();
  cams.push_back(Camera(1000, 800, KannalaBrandtModel{1000.0 / 3, 0.1 + 0.2, 500.5, 399.25, {0.1, 1.0 / 3, -1e-5, 2e-7}},
                        std::numbers::pi * 60));
  cams.push_back(Camera(640, 480, PinholeModel{1e3 / 7, 1e3 / 7, 320, 240}, 100.0 / 3));
  cams.push_back(Camera(4096, 2048, EquirectModel{}, 190.0));
  return cams;
}

TEST(CameraFile, YamlAndJsonRoundTripsAreExactForEveryModel) {
  ScratchDir dir;
  int i = 0;
  for (const Camera& cam : RoundTripCameras()) {
    for (const char* ext : {".yaml", ".yml", ".json"}) {
      const fs::path path = dir / ("cam" + std::to_string(i) + ext);
      WriteCameraFile(path, cam);
      Camera back = ReadCameraFile(path);
      EXPECT_TRUE(back == cam) << path << "\nwrote " << cam.Describe() << "\nread  " << back.Describe() << "\n"
                               << testing::ReadTextFile(path);
    }
    EXPECT_TRUE(CameraFromYaml(CameraToYaml(cam), "text") == cam) << cam.Describe();
    EXPECT_TRUE(CameraFromJson(CameraToJson(cam), "text") == cam) << cam.Describe();
    ++i;
  }
  // Only the files themselves: no temp files left behind.
  EXPECT_EQ(dir.Names().size(), 3 * RoundTripCameras().size());
}

TEST(CameraFile, YamlIsWrittenIn360LocKeyOrder) {
  Camera ds(1280, 1024, DoubleSphereModel{313.5, 313.5, 640, 512, -0.18, 0.59}, 195.0);
  EXPECT_EQ(CameraToYaml(ds),
            "model: double_sphere\nimgw: 1280\nimgh: 1024\nfx: 313.5\nfy: 313.5\ncx: 640\ncy: 512\n"
            "xi: -0.18\nalpha: 0.59\nfov: 195\n");
  EXPECT_EQ(CameraToYaml(Camera::Equirect(4096, 2048)), "model: equirect\nimgw: 4096\nimgh: 2048\n");
  Camera eucm(800, 800, ExtUnifiedModel{300, 300, 400, 400, 0.62, 1.1});
  EXPECT_EQ(CameraToYaml(eucm),
            "model: extended_unified\nimgw: 800\nimgh: 800\nfx: 300\nfy: 300\ncx: 400\ncy: 400\nalpha: 0.62\n"
            "beta: 1.1\n");
  // Exponents get a '.', as YAML 1.1 floats need (PyYAML, which 360Loc's tool reads with, would
  // otherwise read "1e-05" as a string).
  EXPECT_EQ(CameraToYaml(Camera(640, 480, RadTanModel{500, 500, 320, 240, -0.28, 0.07, 0.001, -0.002, 0.5})),
            "model: pinhole_radtan\nimgw: 640\nimgh: 480\nfx: 500\nfy: 500\ncx: 320\ncy: 240\nk1: -0.28\n"
            "k2: 0.07\np1: 0.001\np2: -0.002\nk3: 0.5\n");
  EXPECT_EQ(CameraToYaml(Camera(800, 800, FovModel{300, 300, 400, 400, 0.9})),
            "model: fov\nimgw: 800\nimgh: 800\nfx: 300\nfy: 300\ncx: 400\ncy: 400\nw: 0.9\n");
  Camera kb(100, 100, KannalaBrandtModel{50, 50, 50, 50, {1e-5, 0, 0, 0}});
  EXPECT_NE(CameraToYaml(kb).find("k1: 1.0e-05\n"), std::string::npos) << CameraToYaml(kb);
  EXPECT_EQ(CameraToJson(Camera(8, 4, EquirectModel{})), "{\n  \"model\": \"equirect\",\n  \"imgw\": 8,\n  \"imgh\": 4\n}\n");
}

TEST(CameraFile, Reads360LocYamlWithOpenCvHeaderAndNoModel) {
  ScratchDir dir;
  // As in 360Loc's camera_config/: no model key, optionally OpenCV's header, extra keys ignored.
  testing::WriteTextFile(dir / "fisheye1.yaml",
            "%YAML:1.0\n---\nimgw: 1280\nimgh: 1024\nfx: 320.25\nfy: 321.5\ncx: 639.5\ncy: 511.5\n"
            "xi: -0.2\nalpha: 0.6\ncamera_name: fisheye1\n");
  Camera ds = ReadCameraFile(dir / "fisheye1.yaml");
  EXPECT_TRUE(ds == Camera(1280, 1024, DoubleSphereModel{320.25, 321.5, 639.5, 511.5, -0.2, 0.6})) << ds.Describe();

  testing::WriteTextFile(dir / "pinhole.yml", "%YAML:1.0\nimgw: 1920\nimgh: 1200\nfx: 1047.7\nfy: 1047.7\ncx: 960\ncy: 600\n");
  Camera ph = ReadCameraFile(dir / "pinhole.yml");
  EXPECT_TRUE(ph == Camera(1920, 1200, PinholeModel{1047.7, 1047.7, 960, 600})) << ph.Describe();

  // The header becomes an empty line: yaml's line numbers stay the file's.
  std::string e = ReadError(dir, "late.yaml", "%YAML:1.0\nimgw: 1280\nimgh: 1024\nfx: abc\n");
  EXPECT_NE(e.find("late.yaml:4:"), std::string::npos) << e;

  testing::WriteTextFile(dir / "cam.json", R"({"imgw": 1280, "imgh": 1024, "fx": 300, "fy": 300, "cx": 640, "cy": 512,
                                  "xi": -0.18, "alpha": 0.59, "fov": 195, "note": "ignored"})");
  Camera js = ReadCameraFile(dir / "cam.json");
  EXPECT_TRUE(js == Camera(1280, 1024, DoubleSphereModel{300, 300, 640, 512, -0.18, 0.59}, 195.0)) << js.Describe();
}

TEST(CameraFile, ErrorsNameTheFileAndTheReason) {
  ScratchDir dir;
  std::string all_models;
  for (std::string_view name : CameraModelNames()) all_models += (all_models.empty() ? "" : ", ") + std::string(name);
  const std::string ds = "model: double_sphere\nimgw: 1280\nimgh: 1024\ncx: 640\ncy: 512\nxi: -0.18\n";
  struct Case {
    const char* name;
    std::string text;
    std::string reason;
  } cases[] = {
      {"alpha.yaml", ds + "fx: 300\nfy: 300\nalpha: 1.5\n",
       "double_sphere camera: alpha must be in [0, 1] (alpha=1.500000)"},
      {"xi.yaml", "imgw: 100\nimgh: 100\nfx: 50\nfy: 50\ncx: 50\ncy: 50\nxi: 2\nalpha: 0.5\n",
       "double_sphere camera: xi must be in [-1, 1] (xi=2.000000)"},
      {"negfx.yaml", ds + "fx: -100\nfy: 300\nalpha: 0.59\n", "double_sphere camera: focal length must be positive"},
      {"nofy.yaml", ds + "fx: 300\nalpha: 0.59\n", "missing key 'fy'"},
      {"nofy.json", R"({"model": "pinhole", "imgw": 10, "imgh": 10, "fx": 5, "cx": 5, "cy": 5})", "missing key 'fy'"},
      {"abc.yaml", ds + "fx: abc\nfy: 300\nalpha: 0.59\n", ":7:5: 'fx' must be a number, got 'abc'"},
      {"quoted.yaml", ds + "fx: \"300\"\nfy: 300\nalpha: 0.59\n", "'fx' must be a number, got '300'"},
      {"list.yaml", ds + "fx: [1, 2]\nfy: 300\nalpha: 0.59\n", "'fx' must be a number"},
      {"empty_value.yaml", ds + "fx:\nfy: 300\nalpha: 0.59\n", "'fx' has no value"},
      {"abc.json", R"({"imgw": 10, "imgh": 10, "fx": "abc", "fy": 5, "cx": 5, "cy": 5})",
       "'fx' must be a number, got \"abc\""},
      // Every model of the registry, in its order (a model added there is listed without editing this).
      {"model.yaml", "model: fisheye\nimgw: 10\nimgh: 10\n", "unknown camera model 'fisheye' (known: " + all_models + ")"},
      {"model.json", R"({"model": "ds", "imgw": 10, "imgh": 10})", "unknown camera model 'ds' (known: equirect,"},
      {"size.yaml", "model: equirect\nimgw: 100.5\nimgh: 50\n", "'imgw' must be a positive whole number"},
      {"equi.yaml", "model: equirect\nimgw: 100\nimgh: 100\n",
       "equirect camera: an equirect image must be twice as wide as high (got 100x100)"},
      {"fov.yaml", "model: equirect\nimgw: 100\nimgh: 50\nfov: 400\n", "fov must be in (0, 360] degrees"},
      {"beta.yaml", "model: extended_unified\nimgw: 10\nimgh: 10\nfx: 5\nfy: 5\ncx: 5\ncy: 5\nalpha: 0.5\n",
       "missing key 'beta' (a extended_unified camera needs imgw, imgh, fx, fy, cx, cy, alpha, beta)"},
      {"lonexi.yaml", "imgw: 10\nimgh: 10\nfx: 5\nfy: 5\ncx: 5\ncy: 5\nxi: 0.1\n", "has 'xi' but not 'alpha'"},
      {"parse.yaml", "imgw: 1280\nimgh: [1024\nfx: 3\n", "YAML parse error"},
      {"parse.json", "{\"imgw\": 1280,", "JSON parse error"},
      {"scalar.yaml", "just text\n", "expected a mapping of camera keys"},
      {"empty.yaml", "", "empty camera file"},
      {"cam.txt", "imgw: 1\n", "unknown camera file extension '.txt' (use .yaml, .yml or .json)"},
      {"radtan.yaml", "model: pinhole_radtan\nimgw: 10\nimgh: 10\nfx: 5\nfy: 5\ncx: 5\ncy: 5\nk1: 0\nk2: 0\np1: 0\np2: 0\n",
       "missing key 'k3' (a pinhole_radtan camera needs imgw, imgh, fx, fy, cx, cy, k1, k2, p1, p2, k3)"},
      {"fovw.yaml", "model: fov\nimgw: 10\nimgh: 10\nfx: 5\nfy: 5\ncx: 5\ncy: 5\nw: 4\n",
       "fov camera: w must be in (0, pi) radians (w=4.000000)"},
  };
  for (const Case& c : cases) {
    const std::string e = ReadError(dir, c.name, c.text);
    const std::string path = (dir / c.name).string();
    EXPECT_TRUE(StartsWith(e, path)) << c.name << ": " << e;
    EXPECT_NE(e.find(c.reason), std::string::npos) << c.name << ": " << e;
  }
  // The Camera constructor's reason follows the path directly.
  EXPECT_EQ(ReadError(dir, "alpha.yaml", cases[0].text),
            (dir / "alpha.yaml").string() + ": double_sphere camera: alpha must be in [0, 1] (alpha=1.500000)");
  // A parse error says where (line 2 of the file, 1-based).
  EXPECT_TRUE(StartsWith(ReadError(dir, "parse.yaml", cases[17].text), (dir / "parse.yaml").string() + ":"));
  std::string parse = ReadError(dir, "parse.yaml", cases[17].text);
  EXPECT_NE(parse.find(":3:"), std::string::npos) << parse;  // yaml-cpp reports the missing ']' on line 3

  try {
    ReadCameraFile(dir / "missing.yaml");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "missing.yaml").string() + ": no such file");
  }
}

TEST(CameraFile, WritesAtomicallyAndLeavesNothingOnError) {
  ScratchDir dir;
  const Camera cam = *CameraPreset("fisheye3");

  // Replacing an existing file: the new content, and only the file itself in the directory.
  testing::WriteTextFile(dir / "cam.yaml", "old content\n");
  WriteCameraFile(dir / "cam.yaml", cam);
  EXPECT_EQ(testing::ReadTextFile(dir / "cam.yaml"), CameraToYaml(cam));
  EXPECT_EQ(dir.Names(), std::vector<std::string>{"cam.yaml"});

  // Into a missing directory: an error naming the file, nothing created.
  try {
    WriteCameraFile(dir / "no_such_dir" / "cam.yaml", cam);
    ADD_FAILURE() << "no error writing into a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(StartsWith(e.what(), (dir / "no_such_dir" / "cam.yaml").string() + ": cannot create a temp file"))
        << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "no_such_dir"));

  // The rename fails (the destination is a non-empty directory): the temp file is removed.
  fs::create_directory(dir / "taken.yaml");
  testing::WriteTextFile(dir / "taken.yaml" / "keep", "x");
  try {
    WriteCameraFile(dir / "taken.yaml", cam);
    ADD_FAILURE() << "no error writing over a directory";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(StartsWith(e.what(), (dir / "taken.yaml").string() + ": cannot replace the file")) << e.what();
  }
  EXPECT_EQ(dir.Names(), (std::vector<std::string>{"cam.yaml", "taken.yaml"}));
  EXPECT_TRUE(fs::is_directory(dir / "taken.yaml"));

  // An unknown extension fails before anything is written.
  EXPECT_THROW(WriteCameraFile(dir / "cam.txt", cam), std::runtime_error);
  EXPECT_EQ(dir.Names(), (std::vector<std::string>{"cam.yaml", "taken.yaml"}));
}

// ---- presets: the paper's Table 2, and the rules in docs/cameras.md ----

TEST(CameraPresets, AreTheEmbeddedAssetFiles) {
  EXPECT_EQ(CameraPresetNames(), (std::vector<std::string>{"360", "pinhole", "fisheye1", "fisheye2", "fisheye3"}));
  for (const std::string& name : CameraPresetNames()) {
    const fs::path file = fs::path(VIRCAM_SOURCE_DIR) / "assets" / "cameras" / (name + ".yaml");
    ASSERT_TRUE(CameraPresetText(name)) << name;
    // The library's copy is the file (a stale build would differ).
    EXPECT_EQ(std::string(*CameraPresetText(name)), testing::ReadTextFile(file)) << name;
    std::optional<Camera> preset = CameraPreset(name);
    ASSERT_TRUE(preset) << name;
    EXPECT_TRUE(*preset == ReadCameraFile(file)) << name;
    // Each file writes down its rule.
    EXPECT_NE(testing::ReadTextFile(file).find("# "), std::string::npos) << name;
  }
  EXPECT_FALSE(CameraPreset("fisheye4"));
  EXPECT_FALSE(CameraPresetText(""));
}

TEST(CameraPresets, Equirect360) {
  Camera c = *CameraPreset("360");
  EXPECT_TRUE(c == Camera::Equirect(4096, 2048)) << c.Describe();
  EXPECT_EQ(c.field_of_view_deg(), 360.0);
}

TEST(CameraPresets, PinholeHas85DegreesHorizontally) {
  Camera c = *CameraPreset("pinhole");
  ASSERT_TRUE(std::holds_alternative<PinholeModel>(c.model()));
  const auto& m = std::get<PinholeModel>(c.model());
  EXPECT_EQ(c.width(), 1920);
  EXPECT_EQ(c.height(), 1200);
  EXPECT_EQ(m.fx, 1047.7);
  EXPECT_EQ(m.fy, 1047.7);
  EXPECT_EQ(m.cx, 960.0);
  EXPECT_EQ(m.cy, 600.0);
  EXPECT_NEAR(m.fx, 960 / std::tan(42.5 * kDeg), 0.05);            // the rule, rounded to 0.1
  EXPECT_NEAR(2 * std::atan(960 / m.fx) / kDeg, 85.0, 0.01);        // horizontal FoV
  // The ray at 42.5 degrees to the right lands on the right edge, half a pixel-rounding away.
  auto px = c.project(Vec3(std::sin(42.5 * kDeg), 0, std::cos(42.5 * kDeg)));
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x(), 1920.0, 0.1);
  EXPECT_FALSE(c.fov_limit_deg());
  // field_of_view_deg is the diagonal one: larger.
  EXPECT_NEAR(c.field_of_view_deg(), 2 * std::atan(std::hypot(960.0, 600.0) / m.fx) / kDeg, 0.01);
  EXPECT_GT(c.field_of_view_deg(), 94.0);
}

class CameraFisheyePreset : public ::testing::TestWithParam<std::pair<const char*, double>> {};

TEST_P(CameraFisheyePreset, FollowsTheRule) {
  const auto [name, fov] = GetParam();
  Camera c = *CameraPreset(name);
  ASSERT_TRUE(std::holds_alternative<DoubleSphereModel>(c.model())) << name;
  const auto& m = std::get<DoubleSphereModel>(c.model());
  EXPECT_EQ(c.width(), 1280);
  EXPECT_EQ(c.height(), 1024);
  EXPECT_EQ(m.xi, -0.18);
  EXPECT_EQ(m.alpha, 0.59);
  EXPECT_EQ(m.fx, m.fy);
  EXPECT_EQ(m.cx, 640.0);
  EXPECT_EQ(m.cy, 512.0);
  EXPECT_EQ(c.fov_limit_deg(), fov);

  // The rule's closed form, rounded to 0.01.
  const double theta = fov / 2 * kDeg;
  const double zs = m.xi + std::cos(theta);
  const double d2 = std::hypot(std::sin(theta), zs);
  EXPECT_GT(zs, -(1 - m.alpha) / m.alpha * d2) << "the FoV/2 ray must be inside the DS domain";
  const double fx = 640 / (std::sin(theta) / (m.alpha * d2 + (1 - m.alpha) * zs));
  EXPECT_NEAR(m.fx, fx, 0.005 + 1e-9);
  EXPECT_EQ(m.fx, std::round(fx * 100) / 100);

  // The FoV/2 ray lands 640 px from the centre in every direction (taken a hair inside the fov
  // limit, which sits exactly on it); a little farther out it is masked.
  auto ray_at = [](double t, double phi) {
    return Vec3(std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi), std::cos(t));
  };
  for (double phi_deg : {0.0, 33.0, 90.0, 180.0, 270.0}) {
    auto px = c.project(ray_at(theta - 1e-9, phi_deg * kDeg));
    ASSERT_TRUE(px) << name << " phi " << phi_deg;
    EXPECT_NEAR((*px - Vec2(640, 512)).norm(), 640.0, 0.5) << name << " phi " << phi_deg;
    EXPECT_FALSE(c.project(ray_at(theta + 1e-3, phi_deg * kDeg))) << name << " phi " << phi_deg;
  }
  // The left and right edge centres see the FoV's edge: field_of_view_deg is the preset's FoV.
  EXPECT_NEAR(c.field_of_view_deg(), fov, 0.25) << name;
}

INSTANTIATE_TEST_SUITE_P(CameraTable2, CameraFisheyePreset,
                         ::testing::Values(std::pair{"fisheye1", 120.0}, std::pair{"fisheye2", 150.0},
                                           std::pair{"fisheye3", 195.0}),
                         [](const auto& info) { return std::string(info.param.first); });

// ---- camera specs ----

TEST(CameraResolve, EverySpecForm) {
  for (const std::string& name : CameraPresetNames())
    EXPECT_TRUE(ResolveCamera(name) == *CameraPreset(name)) << name;

  EXPECT_TRUE(ResolveCamera("equirect", std::pair{2048, 1024}) == Camera::Equirect(2048, 1024));
  EXPECT_TRUE(ResolveCamera("equirect:1024x512") == Camera::Equirect(1024, 512));
  EXPECT_TRUE(ResolveCamera("equirect:64X32", std::pair{2048, 1024}) == Camera::Equirect(64, 32));

  ScratchDir dir;
  const Camera cam(640, 480, PinholeModel{500, 500, 320, 240});
  WriteCameraFile(dir / "mine.json", cam);
  EXPECT_TRUE(ResolveCamera((dir / "mine.json").string()) == cam);

  EXPECT_EQ(ResolveError("equirect"), "camera 'equirect': equirect needs a size: use equirect:WxH");
  EXPECT_EQ(ResolveError("equirect:4096"),
            "camera 'equirect:4096': bad equirect size '4096': use equirect:WxH, e.g. equirect:4096x2048");
  EXPECT_NE(ResolveError("equirect:100x100").find("twice as wide as high"), std::string::npos);
  EXPECT_EQ(ResolveError("foo"),
            "unknown camera 'foo': not a preset (360, pinhole, fisheye1, fisheye2, fisheye3), not equirect[:WxH] "
            "or cube:S[:dice], and no such file");
  EXPECT_TRUE(StartsWith(ResolveError((dir / "missing.yaml").string()), "unknown camera '"));
  // A file that exists but is bad reports the file's error.
  testing::WriteTextFile(dir / "bad.yaml", "model: pinhole\nimgw: 10\nimgh: 10\nfx: 5\ncx: 5\ncy: 5\n");
  EXPECT_EQ(ResolveError((dir / "bad.yaml").string()),
            (dir / "bad.yaml").string() + ": missing key 'fy' (a pinhole camera needs imgw, imgh, fx, fy, cx, cy)");
}

}  // namespace
}  // namespace vircam
