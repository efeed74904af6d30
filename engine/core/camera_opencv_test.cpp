// The radial-tangential model against OpenCV, an independent implementation of the same formula:
// projection against cv::projectPoints, unprojection against cv::undistortPoints (iterated to
// convergence), and the domain bound against d(r radial(r))/dr computed here.
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "engine/core/camera.h"

namespace vircam {
namespace {

cv::Mat CameraMatrix(const RadTanModel& m) { return (cv::Mat_<double>(3, 3) << m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1); }
cv::Mat DistCoeffs(const RadTanModel& m) { return (cv::Mat_<double>(1, 5) << m.k1, m.k2, m.p1, m.p2, m.k3); }

// A typical calibration and strong barrel distortion with large tangential terms.
std::vector<RadTanModel> Models() {
  return {RadTanModel{500.5, 498.25, 322.1, 241.7, -0.28, 0.07, 1e-4, -2e-4, 0},
          RadTanModel{600, 602, 641, 479, -0.35, 0.12, 0.002, -0.001, -0.015},
          RadTanModel{420, 420, 500, 400, -0.3, 0.02, 0.01, -0.006, 0}};
}

TEST(CameraRadTanOpenCv, ProjectMatchesProjectPoints) {
  for (const RadTanModel& m : Models()) {
    Camera cam(1280, 960, m);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<cv::Point3d> pts;
    std::vector<Vec2> ours;
    while (pts.size() < 2000) {
      Vec3 p(u(rng), u(rng), u(rng) + 1.2);
      auto px = cam.project(p);
      if (!px) continue;
      pts.emplace_back(p.x(), p.y(), p.z());
      ours.push_back(*px);
    }
    std::vector<cv::Point2d> cv_px;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(m), DistCoeffs(m), cv_px);
    for (size_t i = 0; i < pts.size(); ++i) {
      EXPECT_NEAR(ours[i].x(), cv_px[i].x, 1e-9 * (1 + std::abs(cv_px[i].x))) << cam.Describe();
      EXPECT_NEAR(ours[i].y(), cv_px[i].y, 1e-9 * (1 + std::abs(cv_px[i].y))) << cam.Describe();
    }
  }
}

TEST(CameraRadTanOpenCv, UnprojectMatchesUndistortPoints) {
  for (const RadTanModel& m : Models()) {
    Camera cam(1280, 960, m);
    std::vector<cv::Point2d> pxs;
    for (int j = 0; j <= 48; ++j)
      for (int i = 0; i <= 64; ++i) pxs.emplace_back(1280.0 * i / 64, 960.0 * j / 48);
    std::vector<cv::Point2d> und;
    // Fixed-point iteration as OpenCV does it, but run to convergence (its default is 5 steps).
    cv::undistortPoints(pxs, und, CameraMatrix(m), DistCoeffs(m), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
    std::vector<cv::Point3d> back3;
    for (const auto& q : und) back3.emplace_back(q.x, q.y, 1.0);
    std::vector<cv::Point2d> reproj;
    cv::projectPoints(back3, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(m), DistCoeffs(m), reproj);
    int compared = 0, ours_valid = 0;
    for (size_t i = 0; i < pxs.size(); ++i) {
      auto ray = cam.unproject({pxs[i].x, pxs[i].y});
      ours_valid += ray.has_value();
      // OpenCV has no domain: compare where its answer reprojects onto the pixel (it converged)
      // and lies inside ours (outside it the distortion folds and the preimage is not unique).
      const bool cv_converged = std::hypot(reproj[i].x - pxs[i].x, reproj[i].y - pxs[i].y) < 1e-6;
      const bool cv_inside = std::hypot(und[i].x, und[i].y) < cam.params().r_max * (1 - 1e-9);
      if (!cv_converged || !cv_inside) continue;
      ASSERT_TRUE(ray.has_value()) << cam.Describe() << " px " << pxs[i];
      EXPECT_NEAR(ray->x() / ray->z(), und[i].x, 1e-9) << cam.Describe() << " px " << pxs[i];
      EXPECT_NEAR(ray->y() / ray->z(), und[i].y, 1e-9) << cam.Describe() << " px " << pxs[i];
      ++compared;
    }
    EXPECT_GT(compared, 500) << cam.Describe();
    EXPECT_GE(ours_valid, compared) << cam.Describe();
  }
}

TEST(CameraRadTan, DomainEndsWhereTheRadialDistortionStopsIncreasing) {
  // Without tangential terms r_max is where d(r radial(r))/dr falls to 1/20, evaluated here.
  const double k1 = -0.35, k2 = 0.12, k3 = -0.015;
  Camera cam(1280, 960, RadTanModel{600, 600, 640, 480, k1, k2, 0, 0, k3});
  auto slope = [&](double r) {
    double u = r * r;
    return 1 + 3 * k1 * u + 5 * k2 * u * u + 7 * k3 * u * u * u;
  };
  const double r_max = cam.params().r_max;
  EXPECT_NEAR(slope(r_max), 0.05, 1e-9);
  for (double r = 0; r < r_max; r += 1e-3) EXPECT_GT(slope(r), 0.05) << r;
  // Just inside is valid, just outside is not (both ways round).
  for (double phi : {0.0, 1.0, 2.5, 4.0}) {
    for (double f : {1 - 1e-6, 1 + 1e-6}) {
      Vec3 ray = Vec3(f * r_max * std::cos(phi), f * r_max * std::sin(phi), 1).normalized();
      auto px = cam.project(ray);
      EXPECT_EQ(px.has_value(), f < 1) << phi << " " << f;
      shared::f64::real2 raw;
      shared::f64::cam_project(cam.model_id(), cam.params(), {ray.x(), ray.y(), ray.z()}, raw);
      auto back = cam.unproject({raw.x, raw.y});
      if (f < 1) {
        ASSERT_TRUE(back.has_value());
        EXPECT_LT((*back - ray).norm(), 1e-9);
      }
    }
  }
  // The image corners are past the domain: invalid, where cv::undistortPoints returns a point.
  EXPECT_FALSE(cam.unproject({0, 0}).has_value());
  EXPECT_TRUE(cam.unproject({640, 480}).has_value());
  // A typical calibration never folds: its domain is the cap, 10 (84.3 degrees).
  EXPECT_EQ(Camera(640, 480, Models()[0]).params().r_max, 10.0);
}

}  // namespace
}  // namespace vircam
