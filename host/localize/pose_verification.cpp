#include "host/localize/pose_verification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>


namespace vircam {
namespace {

// Grey as the features see it (features.h GreyImage), float 0..1, as an OpenCV matrix.
cv::Mat GreyF32(const Image& image) {
  Image g = GreyImage(image);
  cv::Mat out;
  cv::Mat(g.height, g.width, CV_8UC1, g.data.data()).convertTo(out, CV_32F, 1.0 / 255);
  return out;
}

}  // namespace

void PoseVerificationOptions::Check() const {
  if (candidates < 1) throw std::invalid_argument("pose verification: candidates must be >= 1");
  if (reference_width < 16) throw std::invalid_argument("pose verification: reference width must be >= 16");
  if (!(min_coverage >= 0 && min_coverage <= 1)) throw std::invalid_argument("pose verification: min coverage must be in [0, 1]");
  if (!(max_relative_step > 0)) throw std::invalid_argument("pose verification: max relative step must be > 0");
}

VerificationView MakeVerificationView(const Image& image, const Camera& camera, const Pose& cam_from_world,
                                      const Image& depth, const PoseVerificationOptions& options) {
  options.Check();
  const DepthLiftOptions lift{.max_relative_step = options.max_relative_step};
  const cv::Mat grey = GreyF32(image);
  const int w = std::min(options.reference_width, image.width);
  const int h = std::max(1, int(std::lround(double(image.height) * w / image.width)));
  cv::Mat small;
  cv::resize(grey, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  const double sx = double(camera.width()) / w, sy = double(camera.height()) / h;
  VerificationView v;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (auto p = LiftReferencePoint(camera, cam_from_world, depth, {(x + 0.5) * sx, (y + 0.5) * sy}, lift)) {
        v.points_in_world.push_back(p->cast<float>());
        v.values.push_back(small.at<float>(y, x));
      }
  return v;
}

int VerificationCellPixels(const Camera& query_camera, int reference_width) {
  const double sample_deg = 360.0 / reference_width;
  const double pixel_deg = AngularThresholdDeg(query_camera, 1.0);
  return std::max(1, int(std::lround(1.5 * sample_deg / pixel_deg)));
}

VerificationQuery MakeVerificationQuery(const Image& image, const Camera& camera, int cell) {
  if (cell < 1) throw std::invalid_argument("pose verification: cell must be >= 1");
  VerificationQuery q;
  q.camera = camera;
  q.cell = cell;
  q.columns = std::max(1, image.width / cell);
  q.rows = std::max(1, image.height / cell);
  const cv::Mat grey = GreyF32(image);
  cv::Mat small;
  cv::resize(grey(cv::Rect(0, 0, q.columns * cell, q.rows * cell)), small, cv::Size(q.columns, q.rows), 0, 0, cv::INTER_AREA);
  for (int y = 0; y < q.rows; ++y)
    for (int x = 0; x < q.columns; ++x) {
      q.values.push_back(small.at<float>(y, x));
      q.valid.push_back(camera.unproject({(x + 0.5) * cell, (y + 0.5) * cell}).has_value());
    }
  return q;
}

ViewConsistency ScoreViewConsistency(const VerificationQuery& q, const Pose& cam_from_world,
                                     std::span<const VerificationView* const> references) {
  const size_t n = size_t(q.columns) * size_t(q.rows);
  std::vector<float> nearest(n, std::numeric_limits<float>::infinity()), value(n, 0);
  const Eigen::Matrix3f r = cam_from_world.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f t = cam_from_world.translation.cast<float>();
  q.camera.VisitMath([&](const auto& math) {
    for (const VerificationView* ref : references)
      for (size_t i = 0; i < ref->points_in_world.size(); ++i) {
        const Eigen::Vector3f p = r * ref->points_in_world[i] + t;
        const float range = p.norm();
        if (!(range > 1e-3f)) continue;
        const auto px = math.project(p.cast<double>());
        if (!px || !q.camera.in_image(*px)) continue;
        const int cx = int(px->x() / q.cell), cy = int(px->y() / q.cell);
        if (cx < 0 || cy < 0 || cx >= q.columns || cy >= q.rows) continue;
        const size_t k = size_t(cy) * size_t(q.columns) + size_t(cx);
        if (range < nearest[k]) {
          nearest[k] = range;
          value[k] = ref->values[i];
        }
      }
  });
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  size_t covered = 0, valid = 0;
  for (size_t k = 0; k < n; ++k) {
    if (!q.valid[k]) continue;
    ++valid;
    if (!std::isfinite(nearest[k])) continue;
    ++covered;
    const double a = value[k], b = q.values[k];
    sa += a;
    sb += b;
    saa += a * a;
    sbb += b * b;
    sab += a * b;
  }
  ViewConsistency out;
  out.coverage = valid ? double(covered) / double(valid) : 0;
  if (covered < 16) return out;
  const double m = double(covered);
  const double va = saa - sa * sa / m, vb = sbb - sb * sb / m;
  if (va > 0 && vb > 0) out.ncc = (sab - sa * sb / m) / std::sqrt(va * vb);
  return out;
}

size_t ChooseVerifiedCandidate(std::span<const ViewConsistency> scores, const PoseVerificationOptions& options) {
  size_t best = 0;
  for (size_t i = 1; i < scores.size(); ++i)
    if (scores[i].coverage >= options.min_coverage && scores[i].ncc > scores[best].ncc) best = i;
  return best;
}

std::optional<PoseSolution> EstimateQueryPose(const Correspondences2D3D& c, const PoseSolverOptions& solver,
                                              const PoseVerificationOptions& verify, const Image& query_image,
                                              const Camera& query_camera,
                                              std::span<const VerificationView* const> references) {
  verify.Check();
  if (verify.candidates <= 1 || references.empty()) return SolveAbsolutePose(c.bearings_in_cam, c.points_in_world, solver);
  std::vector<PoseSolution> candidates = SolveAbsolutePoseCandidates(c.bearings_in_cam, c.points_in_world, solver, verify.candidates);
  if (candidates.empty()) return std::nullopt;
  if (candidates.size() == 1) return std::move(candidates[0]);
  const VerificationQuery q =
      MakeVerificationQuery(query_image, query_camera, VerificationCellPixels(query_camera, verify.reference_width));
  std::vector<ViewConsistency> scores;
  for (const PoseSolution& s : candidates) scores.push_back(ScoreViewConsistency(q, s.cam_from_world, references));
  return std::move(candidates[ChooseVerifiedCandidate(scores, verify)]);
}

}  // namespace vircam
