#include "host/localize/features.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "host/io/image_io.h"

namespace vircam {
namespace {

cv::Mat GreyU8(const Image& image) {
  Image g = GreyImage(image);
  return cv::Mat(g.height, g.width, CV_8UC1, g.data.data()).clone();
}

}  // namespace

Image GreyImage(const Image& image) {
  Image g = image;
  if (g.channels == 2 || g.channels == 4) g = ConvertChannels(g, g.channels == 2 ? 1 : 3);
  if (g.channels == 3) g = ConvertChannels(g, 1);
  if (g.type != PixelType::U8) g = ConvertPixelType(g, PixelType::U8);
  return g;
}

void FeatureOptions::Check() const {
  if (max_width < 0) throw std::invalid_argument("features: max_width must be >= 0");
  if (max_features < 0) throw std::invalid_argument("features: max_features must be >= 0");
}

void DepthLiftOptions::Check() const {
  if (!(max_relative_step > 0)) throw std::invalid_argument("depth lift: max_relative_step must be > 0");
}

Features ExtractFeatures(const Image& image, const FeatureOptions& options) { return ExtractFeatures(image, options, Image()); }

Features ExtractFeatures(const Image& image, const FeatureOptions& options, const Image& mask) {
  options.Check();
  if (!mask.empty() && (mask.width != image.width || mask.height != image.height || mask.channels != 1 || mask.type != PixelType::U8))
    throw std::invalid_argument("features: the mask must be one 8-bit channel of the image's size");
  cv::Mat grey = GreyU8(image);
  cv::Mat cv_mask;
  if (!mask.empty()) cv_mask = cv::Mat(mask.height, mask.width, CV_8UC1, const_cast<std::byte*>(mask.data.data())).clone();
  double scale = 1.0;  // full-image pixels per detection pixel
  if (options.max_width > 0 && grey.cols > options.max_width) {
    const int h = std::max(1, int(std::lround(double(grey.rows) * options.max_width / grey.cols)));
    cv::Mat small;
    cv::resize(grey, small, cv::Size(options.max_width, h), 0, 0, cv::INTER_AREA);
    scale = double(grey.cols) / options.max_width;
    grey = small;
    if (!cv_mask.empty()) {
      cv::Mat m;
      cv::resize(cv_mask, m, grey.size(), 0, 0, cv::INTER_NEAREST);
      cv_mask = m;
    }
  }
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(options.max_features);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  sift->detectAndCompute(grey, cv_mask, kps, desc);  // an empty mask: everywhere
  Features f;
  f.dim = 128;
  f.keypoints.reserve(kps.size());
  f.descriptors.resize(kps.size() * 128);
  for (size_t i = 0; i < kps.size(); ++i) {
    f.keypoints.emplace_back((kps[i].pt.x + 0.5) * scale, (kps[i].pt.y + 0.5) * scale);
    const float* d = desc.ptr<float>(int(i));
    float* out = f.descriptors.data() + i * 128;
    if (options.root_sift) {
      double l1 = 0;
      for (int k = 0; k < 128; ++k) l1 += std::abs(d[k]);
      for (int k = 0; k < 128; ++k) out[k] = l1 > 0 ? float(std::sqrt(std::abs(d[k]) / l1)) : 0.f;
    } else {
      std::copy(d, d + 128, out);
    }
  }
  return f;
}

std::vector<Match> MatchFeatures(const Features& query, const Features& reference, double ratio) {
  if (!(ratio > 0 && ratio <= 1)) throw std::invalid_argument("match: ratio must be in (0, 1]");
  if (query.dim != reference.dim) throw std::invalid_argument("match: descriptor sizes differ");
  std::vector<Match> out;
  if (query.size() < 2 || reference.size() < 2) return out;
  const cv::Mat q(int(query.size()), query.dim, CV_32F, const_cast<float*>(query.descriptors.data()));
  const cv::Mat r(int(reference.size()), reference.dim, CV_32F, const_cast<float*>(reference.descriptors.data()));
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> qr, rq;
  matcher.knnMatch(q, r, qr, 2);
  matcher.knnMatch(r, q, rq, 2);
  auto passes = [&](const std::vector<cv::DMatch>& m) {
    return m.size() == 2 ? m[0].distance < ratio * m[1].distance : m.size() == 1;
  };
  for (const auto& m : qr) {
    if (m.empty() || !passes(m)) continue;
    const auto& back = rq[size_t(m[0].trainIdx)];
    if (back.empty() || !passes(back) || back[0].trainIdx != m[0].queryIdx) continue;
    out.push_back({m[0].queryIdx, m[0].trainIdx});
  }
  std::sort(out.begin(), out.end(), [](const Match& a, const Match& b) { return a.query < b.query; });
  return out;
}

std::optional<Eigen::Vector3d> LiftReferencePoint(const Camera& camera, const Pose& cam_from_world, const Image& depth,
                                                  const Eigen::Vector2d& px, const DepthLiftOptions& options) {
  if (depth.channels != 1 || depth.type != PixelType::F32)
    throw std::invalid_argument("depth lift: the depth map must be one float channel");
  const auto ray = camera.unproject(px);
  if (!ray) return std::nullopt;
  // The keypoint in depth-map pixels (the map covers the same field as the image).
  const double dx = px.x() * depth.width / camera.width(), dy = px.y() * depth.height / camera.height();
  const int ix = int(std::floor(dx)), iy = int(std::floor(dy));
  if (ix < 0 || iy < 0 || ix >= depth.width || iy >= depth.height) return std::nullopt;
  const float d = depth.at<float>(ix, iy, 0);
  if (!(d > 0) || !std::isfinite(d)) return std::nullopt;
  float lo = d, hi = d;
  for (int y = std::max(0, iy - 1); y <= std::min(depth.height - 1, iy + 1); ++y)
    for (int x = ix - 1; x <= ix + 1; ++x) {
      // An equirect wraps across the seam; other cameras stop at the border.
      int xx = x;
      if (camera.is_equirect()) xx = (x + depth.width) % depth.width;
      else if (x < 0 || x >= depth.width) continue;
      const float v = depth.at<float>(xx, y, 0);
      if (!(v > 0) || !std::isfinite(v)) return std::nullopt;  // next to a hole: an edge too
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if ((hi - lo) / lo > options.max_relative_step) return std::nullopt;
  return cam_from_world.world_from_cam() * (*ray * double(d));
}

size_t AddCorrespondences(const Camera& query_camera, const Features& query, const Camera& reference_camera,
                          const Pose& reference_cam_from_world, const Features& reference, const Image& reference_depth,
                          const std::vector<Match>& matches, Correspondences2D3D& out, const DepthLiftOptions& options) {
  options.Check();
  size_t added = 0;
  for (const Match& m : matches) {
    const Eigen::Vector2d& qpx = query.keypoints.at(size_t(m.query));
    const auto bearing = query_camera.unproject(qpx);
    if (!bearing) continue;
    const auto p = LiftReferencePoint(reference_camera, reference_cam_from_world, reference_depth,
                                      reference.keypoints.at(size_t(m.reference)), options);
    if (!p) continue;
    out.bearings_in_cam.push_back(bearing->normalized());
    out.points_in_world.push_back(*p);
    out.query_pixels.push_back(qpx);
    ++added;
  }
  return added;
}

}  // namespace vircam
