#include "host/localize/synthetic.h"

#include <cmath>
#include <algorithm>
#include <random>
#include <stdexcept>

namespace vircam {

SyntheticCorrespondences MakeSyntheticCorrespondences(const Camera& camera, const Pose& cam_from_world,
                                                      const SyntheticCorrespondenceOptions& o) {
  if (o.count < 0 || !(o.outlier_fraction >= 0 && o.outlier_fraction <= 1) || !(o.min_depth > 0) ||
      !(o.max_depth >= o.min_depth) || !(o.pixel_noise >= 0))
    throw std::invalid_argument("MakeSyntheticCorrespondences: bad options");
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> ux(0, camera.width()), uy(0, camera.height()), ud(o.min_depth, o.max_depth);
  std::normal_distribution<double> noise(0, o.pixel_noise > 0 ? o.pixel_noise : 1);
  const Eigen::Isometry3d world_from_cam = cam_from_world.world_from_cam();
  // A valid pixel and its ray.
  auto draw = [&](Vec2& px) {
    for (;;) {
      px = Vec2(ux(rng), uy(rng));
      if (auto r = camera.unproject(px)) return *r;
    }
  };
  SyntheticCorrespondences s;
  const int outliers = int(std::lround(o.outlier_fraction * o.count));
  for (int i = 0; i < o.count; ++i) {
    Vec2 px;
    const Vec3 ray = draw(px);
    Vec3 p_in_cam = ray * ud(rng);
    const bool inlier = i >= outliers;
    if (!inlier) {  // another pixel's point: a wrong match
      Vec2 other;
      p_in_cam = draw(other) * ud(rng);
    }
    Vec3 bearing = ray;
    if (o.pixel_noise > 0) {
      const Vec2 noisy = px + Vec2(noise(rng), noise(rng));
      if (camera.in_image(noisy))
        if (auto r = camera.unproject(noisy)) bearing = *r;
    }
    s.bearings_in_cam.push_back(bearing.normalized());
    s.points_in_world.push_back(world_from_cam * p_in_cam);
    s.inlier.push_back(inlier);
  }
  // Outliers first, then shuffled together, so their places carry no information.
  std::vector<size_t> perm(s.inlier.size());
  for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  SyntheticCorrespondences out;
  for (size_t i : perm) {
    out.bearings_in_cam.push_back(s.bearings_in_cam[i]);
    out.points_in_world.push_back(s.points_in_world[i]);
    out.inlier.push_back(s.inlier[i]);
  }
  return out;
}

}  // namespace vircam
