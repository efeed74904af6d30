#include "host/localize/opengv_avx_guard.h"  // first: before Eigen is seen with the wrong alignment
#include "host/localize/pose_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/absolute_pose/methods.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>

namespace vircam {
namespace {

using Vec3 = Eigen::Vector3d;
using opengv::transformation_t;
using SacProblem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;

constexpr double kDegToRad = M_PI / 180.0;

// OpenGV's world_from_camera [R_wc | c] -> cam_from_world: the one place that conversion happens.
Pose PoseFromOpenGv(const transformation_t& world_from_cam) {
  Eigen::Quaterniond q(Eigen::Matrix3d(world_from_cam.leftCols<3>()));
  q.normalize();
  return Pose::FromWorldFromCam(q, world_from_cam.col(3));
}

struct Correspondences {
  opengv::bearingVectors_t bearings;
  opengv::points_t points;
};

Correspondences Copy(std::span<const Vec3> bearings, std::span<const Vec3> points) {
  if (bearings.size() != points.size())
    throw std::invalid_argument("pose solver: " + std::to_string(bearings.size()) + " bearings but " +
                                std::to_string(points.size()) + " points");
  Correspondences c;
  c.bearings.reserve(bearings.size());
  c.points.reserve(points.size());
  for (size_t i = 0; i < bearings.size(); ++i) {
    c.bearings.push_back(bearings[i].normalized());
    c.points.push_back(points[i]);
  }
  return c;
}

// A pose in the form the inlier test wants.
struct Model {
  Pose pose;
  Eigen::Matrix3d r;
  Vec3 t;
  explicit Model(const Pose& p) : pose(p), r(p.rotation.toRotationMatrix()), t(p.translation) {}
  // angle(f, R p + t) <= threshold, as f·q >= cos(threshold) |q| without a square root (f is unit).
  bool Inlier(const Vec3& f, const Vec3& p, double cos_threshold_sq) const {
    const Vec3 q = r * p + t;
    const double d = f.dot(q);
    return d > 0 && d * d >= cos_threshold_sq * q.squaredNorm();
  }
};

std::vector<int> Inliers(const Model& m, const Correspondences& c, double cos_sq) {
  std::vector<int> out;
  for (size_t i = 0; i < c.points.size(); ++i)
    if (m.Inlier(c.bearings[i], c.points[i], cos_sq)) out.push_back(int(i));
  return out;
}

// Wald's SPRT (Matas & Chum 2005): epsilon = the inlier ratio of a good model, delta = that of a
// wrong one. A wrong model is rejected once the likelihood ratio passes A, the decision threshold
// that minimises the expected time for a model costing t_M point tests with m_S models per sample.
struct Sprt {
  double epsilon = 0.1;
  double delta = 0.02;
  double a = 0;
  double inlier_step = 0, outlier_step = 0;  // log-likelihood ratio increments
  double log_a = 0;

  void Update(double eps) {
    epsilon = std::clamp(eps, 2 * delta, 0.99);
    constexpr double kModelCost = 200;  // P3P + bookkeeping, in point tests (measured order of magnitude)
    constexpr double kModelsPerSample = 2;
    const double c = (1 - delta) * std::log((1 - delta) / (1 - epsilon)) + delta * std::log(delta / epsilon);
    const double k = kModelCost * c / kModelsPerSample + 1;
    a = k;
    for (int i = 0; i < 10; ++i) a = k + std::log(a);
    log_a = std::log(a);
    inlier_step = std::log(delta / epsilon);
    outlier_step = std::log((1 - delta) / (1 - epsilon));
  }
};

// Scores `m` on the points in `order`; returns its inlier count, or -1 if the SPRT rejected it.
int SprtCount(const Model& m, const Correspondences& c, const std::vector<int>& order, double cos_sq,
              const Sprt& sprt) {
  double log_lambda = 0;
  int count = 0;
  for (int i : order) {
    if (m.Inlier(c.bearings[size_t(i)], c.points[size_t(i)], cos_sq)) {
      ++count;
      log_lambda += sprt.inlier_step;
    } else {
      log_lambda += sprt.outlier_step;
      if (log_lambda > sprt.log_a) return -1;
    }
  }
  return count;
}

// Non-linear least squares on the inliers' angular residuals: for each bearing f with tangent
// basis (b1, b2), the residual is (b1·u, b2·u) with u = (R p + t)/|R p + t|, i.e. the tangent
// components of the angle between f and the point's direction (≈ the angle for small errors).
// Levenberg-Marquardt with the analytic Jacobian under the left perturbation
// q → exp(ω) q + δt (so R ← exp(ω) R, t ← exp(ω) t + δt). This is the same cost OpenGV's
// optimize_nonlinear minimises up to the residual's form, at a fraction of its time (it
// differentiates numerically): the benchmark shows the two side by side.
Pose RefineOnInliers(const Pose& init, const Correspondences& c, const std::vector<int>& idx) {
  struct Tangent {
    Vec3 b1, b2;
  };
  std::vector<Tangent> basis;
  basis.reserve(idx.size());
  for (int i : idx) {
    const Vec3& f = c.bearings[size_t(i)];
    const Vec3 a = std::abs(f.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    const Vec3 b1 = f.cross(a).normalized();
    basis.push_back({b1, f.cross(b1)});
  }
  Eigen::Matrix3d r = init.rotation.toRotationMatrix();
  Vec3 t = init.translation;
  auto cost = [&](const Eigen::Matrix3d& rr, const Vec3& tt) {
    double sum = 0;
    for (size_t k = 0; k < idx.size(); ++k) {
      const Vec3 u = (rr * c.points[size_t(idx[k])] + tt).normalized();
      sum += std::pow(basis[k].b1.dot(u), 2) + std::pow(basis[k].b2.dot(u), 2);
    }
    return sum;
  };
  double current = cost(r, t);
  double lambda = 1e-3;
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (size_t k = 0; k < idx.size(); ++k) {
      const Vec3 q = r * c.points[size_t(idx[k])] + t;
      const double norm = q.norm();
      const Vec3 u = q / norm;
      Eigen::Matrix<double, 2, 3> b;
      b.row(0) = basis[k].b1.transpose();
      b.row(1) = basis[k].b2.transpose();
      const Eigen::Matrix<double, 2, 3> du = b * (Eigen::Matrix3d::Identity() - u * u.transpose()) / norm;
      Eigen::Matrix<double, 3, 6> dq;
      dq.leftCols<3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;  // −[q]×
      dq.rightCols<3>().setIdentity();
      const Eigen::Matrix<double, 2, 6> j = du * dq;
      const Eigen::Vector2d res = b * u;
      h.noalias() += j.transpose() * j;
      g.noalias() += j.transpose() * res;
    }
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix<double, 6, 6> damped = h;
      damped.diagonal() *= 1 + lambda;
      const Eigen::Matrix<double, 6, 1> step = damped.ldlt().solve(-g);
      if (!step.allFinite()) break;  // degenerate normal equations: keep what we have
      const Vec3 w = step.head<3>();
      const double angle = w.norm();
      const Eigen::Matrix3d dr =
          angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
      const Eigen::Matrix3d r2 = dr * r;
      const Vec3 t2 = dr * t + step.tail<3>();
      const double next = cost(r2, t2);
      if (next < current) {
        improved = true;
        const bool converged = current - next < 1e-12 * current || step.norm() < 1e-12;
        r = r2;
        t = t2;
        current = next;
        lambda = std::max(lambda / 10, 1e-9);
        if (converged) it = 1000;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  Eigen::Quaterniond q(r);
  q.normalize();
  Pose out;
  out.rotation = q;
  out.translation = t;
  return out;
}

// Refinement on the inliers, re-scored, repeated while the inlier set does not shrink and at most
// `rounds` times. Keeps `model`/`inliers` if refinement makes things worse. Returns rounds run.
int Refine(const Correspondences& c, double cos_sq, int rounds, Model& model, std::vector<int>& inliers) {
  int done = 0;
  for (int r = 0; r < rounds && inliers.size() >= 4; ++r) {
    Model refined(RefineOnInliers(model.pose, c, inliers));
    if (!refined.t.allFinite() || !refined.r.allFinite()) break;
    std::vector<int> refined_inliers = Inliers(refined, c, cos_sq);
    ++done;
    if (refined_inliers.size() < inliers.size()) break;
    const bool grew = refined_inliers.size() > inliers.size();
    model = std::move(refined);
    inliers = std::move(refined_inliers);
    if (!grew) break;
  }
  return done;
}

}  // namespace

void PoseSolverOptions::Check() const {
  if (!(threshold_deg > 0 && threshold_deg < 90))
    throw std::invalid_argument("pose solver: threshold_deg must be in (0, 90), got " + std::to_string(threshold_deg));
  if (!(confidence > 0 && confidence < 1))
    throw std::invalid_argument("pose solver: confidence must be in (0, 1), got " + std::to_string(confidence));
  if (max_iterations < 1) throw std::invalid_argument("pose solver: max_iterations must be >= 1");
  if (min_inliers < 4) throw std::invalid_argument("pose solver: min_inliers must be >= 4");
}

double OpenGvThreshold(double angle_deg) { return 1.0 - std::cos(angle_deg * kDegToRad); }

double AngularThresholdDeg(const Camera& camera, double pixels) {
  if (camera.is_equirect()) return pixels * 360.0 / camera.width();
  const auto& p = camera.params();
  const Vec2 centre(p.cx, p.cy);
  const auto a = camera.unproject(centre);
  const auto b = camera.unproject(centre + Vec2(pixels, 0));
  if (!a || !b) throw std::invalid_argument("AngularThresholdDeg: the image centre of " + camera.Describe() + " has no ray");
  return std::acos(std::clamp(a->dot(*b), -1.0, 1.0)) / kDegToRad;
}

int OpenGvUnitEigenAlignBytes() { return EIGEN_MAX_STATIC_ALIGN_BYTES; }

std::vector<int> AngularInliers(const Pose& cam_from_world, std::span<const Vec3> bearings_in_cam,
                                std::span<const Vec3> points_in_world, double threshold_deg) {
  const Correspondences c = Copy(bearings_in_cam, points_in_world);
  const double cos_t = std::cos(threshold_deg * kDegToRad);
  return Inliers(Model(cam_from_world), c, cos_t * cos_t);
}

std::optional<PoseSolution> SolveAbsolutePose(std::span<const Vec3> bearings_in_cam, std::span<const Vec3> points_in_world,
                                              const PoseSolverOptions& options) {
  options.Check();
  const Correspondences c = Copy(bearings_in_cam, points_in_world);
  const int n = int(c.points.size());
  if (n < 4 || n < options.min_inliers) return std::nullopt;
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(c.bearings, c.points);
  const double cos_t = std::cos(options.threshold_deg * kDegToRad);
  const double cos_sq = cos_t * cos_t;

  std::mt19937_64 rng(options.seed);
  std::vector<int> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);  // the SPRT needs the points in random order
  std::uniform_int_distribution<int> pick(0, n - 1);

  Sprt sprt;
  sprt.Update(0.1);
  std::optional<Model> best;
  std::vector<int> best_inliers;
  PoseSolution sol;
  double needed = options.max_iterations;
  const double log_fail = std::log(1 - options.confidence);
  while (sol.iterations < options.max_iterations && sol.iterations < needed) {
    ++sol.iterations;
    int s0 = pick(rng), s1 = pick(rng), s2 = pick(rng);
    while (s1 == s0) s1 = pick(rng);
    while (s2 == s0 || s2 == s1) s2 = pick(rng);
    const opengv::transformations_t candidates =
        opengv::absolute_pose::p3p_kneip(adapter, size_t(s0), size_t(s1), size_t(s2));
    for (const transformation_t& t : candidates) {
      if (!t.allFinite()) continue;
      Model m(PoseFromOpenGv(t));
      const int count = SprtCount(m, c, order, cos_sq, sprt);
      if (count <= int(best_inliers.size())) continue;  // rejected (-1) or not better
      std::vector<int> inliers = Inliers(m, c, cos_sq);
      if (options.local_optimization) sol.local_optimizations += Refine(c, cos_sq, 4, m, inliers);
      if (inliers.size() <= best_inliers.size()) continue;
      best = std::move(m);
      best_inliers = std::move(inliers);
      const double w = double(best_inliers.size()) / n;
      sprt.Update(w);
      // k = log(1 − confidence) / log(1 − P(an all-inlier sample whose model the SPRT keeps)).
      const double p_good = std::pow(w, 3) * (1 - 1 / sprt.a);
      needed = p_good >= 1 ? 1 : p_good <= 0 ? double(options.max_iterations) : log_fail / std::log1p(-p_good);
    }
  }
  if (!best) return std::nullopt;
  if (options.refine) Refine(c, cos_sq, 4, *best, best_inliers);
  if (int(best_inliers.size()) < options.min_inliers) return std::nullopt;
  sol.cam_from_world = best->pose;
  sol.inliers = std::move(best_inliers);
  return sol;
}

std::vector<PoseSolution> SolveAbsolutePoseCandidates(std::span<const Vec3> bearings_in_cam, std::span<const Vec3> points_in_world,
                                                      const PoseSolverOptions& options, int count) {
  std::vector<PoseSolution> out;
  (void)Copy(bearings_in_cam, points_in_world);  // throws for spans of different sizes
  std::vector<bool> explained(points_in_world.size(), false);
  for (int k = 0; k < count; ++k) {
    std::vector<Vec3> b, p;
    for (size_t i = 0; i < explained.size(); ++i)
      if (!explained[i]) {
        b.push_back(bearings_in_cam[i]);
        p.push_back(points_in_world[i]);
      }
    PoseSolverOptions o = options;
    o.seed = options.seed + uint64_t(k);
    auto sol = SolveAbsolutePose(b, p, o);
    if (!sol) break;
    // Its inliers among all the correspondences (the first candidate's are those already).
    if (k > 0) sol->inliers = AngularInliers(sol->cam_from_world, bearings_in_cam, points_in_world, options.threshold_deg);
    for (int i : sol->inliers) explained[size_t(i)] = true;
    out.push_back(std::move(*sol));
  }
  return out;
}

std::vector<int> OpenGvInliers(const Pose& cam_from_world, std::span<const Vec3> bearings_in_cam,
                               std::span<const Vec3> points_in_world, double opengv_threshold) {
  const Correspondences c = Copy(bearings_in_cam, points_in_world);
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(c.bearings, c.points);
  SacProblem problem(adapter, SacProblem::KNEIP, false);
  transformation_t t;
  t.leftCols<3>() = cam_from_world.rotation.conjugate().toRotationMatrix();
  t.col(3) = cam_from_world.center_in_world();
  std::vector<int> inliers;
  problem.selectWithinDistance(t, opengv_threshold, inliers);
  std::sort(inliers.begin(), inliers.end());
  return inliers;
}

std::optional<OpenGvRansacResult> OpenGvRansac(std::span<const Vec3> bearings_in_cam, std::span<const Vec3> points_in_world,
                                               std::optional<double> threshold_deg, bool refine) {
  const Correspondences c = Copy(bearings_in_cam, points_in_world);
  if (c.points.size() < 4) return std::nullopt;
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(c.bearings, c.points);
  opengv::sac::Ransac<SacProblem> ransac;
  ransac.sac_model_ = std::make_shared<SacProblem>(adapter, SacProblem::KNEIP, false);
  if (threshold_deg) ransac.threshold_ = OpenGvThreshold(*threshold_deg);
  if (!ransac.computeModel()) return std::nullopt;
  transformation_t t = ransac.model_coefficients_;
  OpenGvRansacResult r;
  r.inliers = ransac.inliers_;
  r.iterations = ransac.iterations_;
  if (refine && r.inliers.size() >= 4) {
    adapter.setR(t.leftCols<3>());
    adapter.sett(t.col(3));
    t = opengv::absolute_pose::optimize_nonlinear(adapter, r.inliers);
  }
  r.cam_from_world = PoseFromOpenGv(t);
  std::sort(r.inliers.begin(), r.inliers.end());
  return r;
}

}  // namespace vircam
