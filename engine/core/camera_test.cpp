// Camera models: golden values from an independent implementation (tests/data/conventions),
// dense round trips, validity against the round-trip definition, and parameter checks.
#include "engine/core/camera.h"

#include <fstream>
#include <numbers>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera_test_instances.h"
#include "engine/core/rotation.h"

namespace vircam {
namespace {

nlohmann::json Vectors() {
  std::ifstream f(std::string(VIRCAM_SOURCE_DIR) + "/tests/data/conventions/vectors.json");
  EXPECT_TRUE(f.good()) << "missing tests/data/conventions/vectors.json";
  return nlohmann::json::parse(f);
}

Camera CameraFromVectors(const nlohmann::json& c, const std::string& model) {
  const auto& p = c.contains("params") ? c["params"] : c;
  auto d = [&](const char* k) { return p[k].get<double>(); };
  int w = p["imgw"], h = p["imgh"];
  std::optional<double> fov;
  if (p.contains("fov")) fov = p["fov"].get<double>();
  if (model == "equirect") return Camera(w, h, EquirectModel{}, fov);
  if (model == "pinhole") return Camera(w, h, PinholeModel{d("fx"), d("fy"), d("cx"), d("cy")}, fov);
  if (model == "double_sphere")
    return Camera(w, h, DoubleSphereModel{d("fx"), d("fy"), d("cx"), d("cy"), d("xi"), d("alpha")}, fov);
  throw std::runtime_error("unknown model in vectors.json: " + model);
}

Vec3 JVec3(const nlohmann::json& j) { return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }
Vec2 JVec2(const nlohmann::json& j) { return Vec2(j[0].get<double>(), j[1].get<double>()); }

double AngleBetween(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

TEST(CameraGolden, Rotations) {
  const auto vectors = Vectors();
  for (const auto& r : vectors["rotations"]) {
    Mat3 m = RotationFromYawPitchRoll(r["ypr_deg"][0].get<double>(), r["ypr_deg"][1].get<double>(), r["ypr_deg"][2].get<double>());
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(m(i, j), r["c_from_v"][i][j].get<double>(), 1e-12) << r["ypr_deg"];
  }
}

TEST(CameraGolden, UnprojectAndProject) {
  int checked = 0;
  const auto vectors = Vectors();
  for (const auto& c : vectors["cameras"]) {
    Camera cam = CameraFromVectors(c, c["model"]);
    for (const auto& s : c["unproject"]) {
      auto ray = cam.unproject(JVec2(s["px"]));
      bool valid = !s.contains("valid") || s["valid"].get<bool>();
      ASSERT_EQ(ray.has_value(), valid) << cam.Describe() << " px " << s["px"];
      if (valid) {
        EXPECT_LT(AngleBetween(*ray, JVec3(s["ray"])), 1e-6) << cam.Describe() << " px " << s["px"];
      }
      ++checked;
    }
    if (!c.contains("project")) continue;
    for (const auto& s : c["project"]) {
      auto px = cam.project(JVec3(s["ray"]));
      ASSERT_EQ(px.has_value(), s["valid"].get<bool>()) << cam.Describe() << " ray " << s["ray"];
      if (px) {
        EXPECT_LT((*px - JVec2(s["px"])).norm(), 1e-3) << cam.Describe() << " ray " << s["ray"];
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
}

TEST(CameraGolden, RemapSamples) {
  int checked = 0;
  const auto vectors = Vectors();
  for (const auto& r : vectors["remap"]) {
    ASSERT_EQ(r["rotation_is"], "input_from_output");
    Camera in = CameraFromVectors(r["input"], r["input"].value("model", "equirect"));
    Camera out = CameraFromVectors(r["output"], r["output"].contains("xi") ? "double_sphere" : "pinhole");
    Mat3 input_from_output = RotationFromYawPitchRoll(r["ypr_deg"][0].get<double>(), r["ypr_deg"][1].get<double>(), r["ypr_deg"][2].get<double>());
    for (const auto& s : r["samples"]) {
      Vec2 centre = JVec2(s["out_pixel"]) + Vec2(0.5, 0.5);
      auto ray_out = out.unproject(centre);
      ASSERT_EQ(ray_out.has_value(), s["valid"].get<bool>()) << centre.transpose();
      if (!ray_out) continue;
      auto px = in.project(input_from_output * *ray_out);
      ASSERT_TRUE(px.has_value());
      EXPECT_LT((*px - JVec2(s["in_px"])).norm(), 1e-3) << centre.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 10);
}

class CameraProperty : public ::testing::TestWithParam<Camera> {};

// A pixel on the boundary of two cube-map tiles is on the edge of two faces (or of a face and a
// dice's empty tile): its ray projects onto either, not necessarily onto this pixel. Like the
// equirect's poles, such pixels are degenerate and skipped.
bool OnCubeTileEdge(const Camera& cam, const Vec2& px) {
  if (!std::holds_alternative<CubeModel>(cam.model())) return false;
  const double s = 2 * cam.params().fx;  // the face size (fx is each face's focal length, s / 2)
  return std::fmod(px.x(), s) == 0 || std::fmod(px.y(), s) == 0;
}

// Every valid pixel's ray projects back onto the pixel.
TEST_P(CameraProperty, PixelRoundTrip) {
  const Camera& cam = GetParam();
  int valid = 0;
  for (int j = 0; j <= 64; ++j)
    for (int i = 0; i <= 64; ++i) {
      Vec2 px(cam.width() * (i + 0.0) / 64.0, cam.height() * (j + 0.0) / 64.0);
      if (cam.is_equirect() && (j == 0 || j == 64)) continue;  // the poles have no longitude
      if (OnCubeTileEdge(cam, px)) continue;
      auto ray = cam.unproject(px);
      if (!ray) continue;
      ++valid;
      EXPECT_NEAR(ray->norm(), 1.0, 1e-12);
      auto back = cam.project(*ray);
      ASSERT_TRUE(back.has_value()) << cam.Describe() << " px " << px.transpose();
      // 1e-6 rad expressed at the model's scale: compare rays, not pixels.
      auto ray2 = cam.unproject(*back);
      ASSERT_TRUE(ray2.has_value());
      EXPECT_LT(AngleBetween(*ray, *ray2), 1e-9) << cam.Describe() << " px " << px.transpose();
      EXPECT_LT((*back - px).norm(), 1e-6 * std::max(cam.width(), cam.height())) << cam.Describe();
    }
  EXPECT_GT(valid, 100) << cam.Describe();
}

// A ray is reported valid iff it round-trips (the exact domain), over a dense sphere grid.
TEST_P(CameraProperty, ValidityIsRoundTrip) {
  const Camera& cam = GetParam();
  int valid = 0, invalid = 0;
  for (int a = 0; a < 180; ++a)
    for (int b = 0; b <= 90; ++b) {
      double lon = (a + 0.37) * 2 * M_PI / 180, lat = -M_PI / 2 + (b + 0.21) * M_PI / 91;
      Vec3 ray(std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon));
      shared::f64::real2 raw;
      bool reported = shared::f64::cam_project(cam.model_id(), cam.params(), {ray.x(), ray.y(), ray.z()}, raw);
      // Independent of the reported flag: unproject the formula's pixel (without the fov limit,
      // which is applied to the ray itself) and compare.
      auto nofov = cam.params();
      nofov.cos_half_fov = -2;
      shared::f64::real3 back;
      bool unp = std::isfinite(raw.x) && std::isfinite(raw.y) &&
                 shared::f64::cam_unproject(cam.model_id(), nofov, raw, back);
      double err = unp ? AngleBetween(ray, {back.x, back.y, back.z}) : M_PI;
      bool in_fov = !cam.fov_limit_deg() || ray.z() >= std::cos(*cam.fov_limit_deg() * M_PI / 360);
      if (err < 1e-7 && in_fov) {
        EXPECT_TRUE(reported) << cam.Describe() << " ray " << ray.transpose() << " err " << err;
        ++valid;
      } else if (err > 1e-4 || !in_fov) {
        EXPECT_FALSE(reported) << cam.Describe() << " ray " << ray.transpose() << " err " << err;
        ++invalid;
      }
    }
  EXPECT_GT(valid, 100) << cam.Describe();
}

// Float (what the GPU computes) agrees with double to well under 0.01 px.
TEST_P(CameraProperty, FloatMatchesDouble) {
  const Camera& cam = GetParam();
  auto pf = cam.gpu_params();
  double worst = 0;
  for (int j = 1; j < 32; ++j)
    for (int i = 1; i < 32; ++i) {
      Vec2 px(cam.width() * i / 32.0, cam.height() * j / 32.0);
      auto ray = cam.unproject(px);
      if (!ray || OnCubeTileEdge(cam, px)) continue;
      shared::f32::real2 q;
      if (!shared::f32::cam_project(cam.model_id(), pf, {float(ray->x()), float(ray->y()), float(ray->z())}, q))
        continue;  // at the very edge of the domain float may disagree on validity
      worst = std::max(worst, (Vec2(q.x, q.y) - px).norm());
    }
  EXPECT_LT(worst, 0.01) << cam.Describe();
}

INSTANTIATE_TEST_SUITE_P(AllModels, CameraProperty, ::testing::ValuesIn(testing::CameraTestInstances()),
                         [](const auto& info) { return testing::CameraTestName(info.index, info.param); });

TEST(CameraCheck, RejectsImpossibleParameters) {
  auto fails = [](auto make, const std::string& needle) {
    try {
      make();
      ADD_FAILURE() << "no exception, expected: " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  fails([] { Camera(100, 100, PinholeModel{-5, 5, 50, 50}); }, "focal length must be positive");
  fails([] { Camera(100, 100, DoubleSphereModel{50, 50, 50, 50, 0.1, 1.5}); }, "alpha must be in [0, 1]");
  fails([] { Camera(100, 100, DoubleSphereModel{50, 50, 50, 50, -1.2, 0.5}); }, "xi must be in [-1, 1]");
  fails([] { Camera(100, 100, ExtUnifiedModel{50, 50, 50, 50, 0.5, 0.0}); }, "beta must be positive");
  fails([] { Camera(0, 100, PinholeModel{5, 5, 50, 50}); }, "image size");
  fails([] { Camera(300, 100, EquirectModel{}); }, "twice as wide");
  fails([] { Camera(100, 100, PinholeModel{5, 5, 50, 50}, 400.0); }, "fov must be in");
  fails([] { Camera(100, 100, RadTanModel{50, 0, 50, 50, -0.2, 0, 0, 0, 0}); }, "focal length must be positive");
  fails([] { Camera(100, 100, RadTanModel{50, 50, 50, 50, -0.2, 0, NAN, 0, 0}); }, "k1, k2, p1, p2, k3 must be finite");
  fails([] { Camera(100, 100, FovModel{50, 50, 50, 50, 0.0}); }, "w must be in (0, pi)");
  fails([] { Camera(100, 100, FovModel{50, 50, 50, 50, 3.2}); }, "w must be in (0, pi)");
  fails([] { Camera(100, 100, FovModel{50, 50, 50, 50, INFINITY}); }, "w must be in (0, pi)");
}

TEST(CameraFov, PinholeAndFisheye) {
  // 85 degrees horizontally: fx = (W/2) / tan(42.5 deg); the diagonal fov is larger.
  double fx = 960 / std::tan(42.5 * M_PI / 180);
  Camera pin(1920, 1200, PinholeModel{fx, fx, 960, 600});
  double diag = 2 * std::atan(std::hypot(960.0, 600.0) / fx) * 180 / M_PI;
  EXPECT_NEAR(pin.field_of_view_deg(), diag, 0.01);
  // A fov limit caps a fisheye's field of view.
  Camera ds(1280, 1024, DoubleSphereModel{313, 313, 640, 512, -0.18, 0.59}, 195.0);
  EXPECT_NEAR(ds.field_of_view_deg(), 195.0, 0.2);
}

TEST(CameraKannalaBrandt, ValidPast90Degrees) {
  Camera kb(1000, 1000, KannalaBrandtModel{250, 250, 500, 500, {0.02, -0.005, 0.001, -0.0001}});
  Vec3 ray(std::sin(100 * M_PI / 180), 0, std::cos(100 * M_PI / 180));  // 100 deg off axis
  auto px = kb.project(ray);
  ASSERT_TRUE(px.has_value());
  // Independent: d(theta) evaluated here, not by the shared header.
  double t = 100 * M_PI / 180, d = t * (1 + 0.02 * t * t - 0.005 * std::pow(t, 4) + 0.001 * std::pow(t, 6) -
                                        0.0001 * std::pow(t, 8));
  EXPECT_NEAR(px->x(), 500 + 250 * d, 1e-9);
  EXPECT_NEAR(px->y(), 500, 1e-9);
  auto back = kb.unproject(*px);
  ASSERT_TRUE(back.has_value());
  EXPECT_LT(AngleBetween(*back, ray), 1e-9);
}

TEST(CameraFovModel, RayAtAngleLandsAtTheFormulasRadius) {
  // Devernay & Faugeras: r_d = atan(2 tan(w/2) tan(theta)) / w for theta < 90 degrees, and its
  // continuation past 90 degrees (pi minus the angle, mirrored), evaluated here.
  for (double w : {0.9, 2.0}) {
    Camera cam(1000, 1000, FovModel{250, 260, 500, 480, w});
    for (double deg : {0.5, 10.0, 45.0, 80.0, 90.0, 100.0, 150.0, 179.0}) {
      const double theta = deg * M_PI / 180, phi = 0.7;
      Vec3 ray(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      double rd = deg < 90    ? std::atan(2 * std::tan(w / 2) * std::tan(theta)) / w
                  : deg == 90 ? M_PI / (2 * w)
                              : (M_PI - std::atan(2 * std::tan(w / 2) * std::tan(M_PI - theta))) / w;
      auto px = cam.project(ray);
      ASSERT_TRUE(px.has_value()) << w << " " << deg;
      EXPECT_NEAR(px->x(), 500 + 250 * rd * std::cos(phi), 1e-9) << w << " " << deg;
      EXPECT_NEAR(px->y(), 480 + 260 * rd * std::sin(phi), 1e-9) << w << " " << deg;
      auto back = cam.unproject(*px);
      ASSERT_TRUE(back.has_value());
      EXPECT_LT(AngleBetween(*back, ray), 1e-9) << w << " " << deg;
    }
    // w = 2 atan(1/2) is the equidistant fisheye r_d = theta.
    Camera equi(1000, 1000, FovModel{250, 250, 500, 500, 2 * std::atan(0.5)});
    auto px = equi.project(Vec3(std::sin(1.2), 0, std::cos(1.2)));
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(px->x(), 500 + 250 * 1.2 / (2 * std::atan(0.5)), 1e-9);
    // Only -z is outside the domain; pixels beyond r_d = pi/w see nothing.
    EXPECT_FALSE(cam.project(Vec3(0, 0, -1)).has_value());
    EXPECT_TRUE(cam.unproject({500 + 250 * (M_PI / w) * 0.999, 480}).has_value());
    EXPECT_FALSE(cam.unproject({500 + 250 * (M_PI / w) * 1.001, 480}).has_value());
  }
}

// A lens whose d(theta) is nearly flat around 75 degrees (d' ~ 0.04): Newton alone stalls there
// and stopped 1e-7 rad short; every pixel must come back to itself within 1e-6 px.
TEST(CameraKannalaBrandt, NearlyFlatDistortionConverges) {
  Camera kb(800, 800, KannalaBrandtModel{150, 150, 400, 400, {-0.35, 0.06, -0.001, 0}});
  int checked = 0;
  for (int j = 0; j <= 200; ++j)
    for (int i = 0; i <= 200; ++i) {
      Vec2 px(4.0 * i, 4.0 * j);
      auto ray = kb.unproject(px);
      ASSERT_TRUE(ray.has_value());
      auto back = kb.project(*ray);
      ASSERT_TRUE(back.has_value());
      EXPECT_LT((*back - px).norm(), 1e-6) << px.transpose();
      ++checked;
    }
  EXPECT_EQ(checked, 201 * 201);
}

}  // namespace
}  // namespace vircam
