// Simulated lidar runs (host/lidar/lidar_scan.h): casting, the PLY files, the run's folder.
#include "host/lidar/lidar_scan.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/core/shared_math.h"
#include "engine/ops/raycast.h"
#include "host/dataset/pose.h"
#include "host/io/atomic_file.h"
#include "host/lidar/lidar_ply.h"

namespace vircam {

namespace shared::f32 {
#include "shaders/shared/render_math.h"
}  // namespace shared::f32

namespace fs = std::filesystem;

std::vector<float> TriangleAlbedo(const Scene& scene) {
  const auto luminance = [](const Eigen::Vector3d& c) { return 0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z(); };
  std::vector<double> texture_mean(scene.textures.size(), 1.0);
  for (size_t t = 0; t < scene.textures.size(); ++t) {
    const Image& im = scene.textures[t].image;
    if (im.empty() || im.type != PixelType::U8 || im.channels < 3) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    const size_t n = size_t(im.width) * im.height;
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k)
        sum[k] += shared::f32::srgb_to_linear(float(im.ptr<uint8_t>()[i * im.channels + k]) / 255.f);
    texture_mean[t] = luminance(sum / double(n));
  }
  std::vector<double> material(scene.materials.size(), 1.0);
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    const Material& mat = scene.materials[m];
    double a = luminance(mat.base_color.head<3>().cast<double>());
    if (mat.base_color_texture >= 0 && size_t(mat.base_color_texture) < texture_mean.size())
      a *= texture_mean[mat.base_color_texture];
    material[m] = std::clamp(a, 0.0, 1.0);
  }
  std::vector<float> albedo(scene.mesh.triangle_count(), 1.f);
  for (size_t i = 0; i < albedo.size() && i < scene.triangle_material.size(); ++i)
    if (scene.triangle_material[i] < material.size()) albedo[i] = float(material[scene.triangle_material[i]]);
  return albedo;
}

struct LidarScanner::Impl {
  const Mesh& mesh;
  std::vector<float> albedo;
  Bvh bvh;
  std::unique_ptr<Raycaster> raycaster;
  Raycaster::Scene scene;
};

LidarScanner::LidarScanner(const Mesh& mesh, std::vector<float> triangle_albedo, gpu::Context* context)
    : impl_(std::make_unique<Impl>(Impl{mesh, std::move(triangle_albedo), BuildBvh(mesh), nullptr, {}})) {
  if (context) {
    impl_->raycaster = std::make_unique<Raycaster>(*context);
    impl_->scene = impl_->raycaster->Upload(impl_->bvh);
  }
}
LidarScanner::~LidarScanner() = default;
const Bvh& LidarScanner::bvh() const { return impl_->bvh; }

std::vector<LidarScan> LidarScanner::Scan(const LidarModel& model, std::span<const Eigen::Isometry3d> start,
                                          std::span<const Eigen::Isometry3d> end, const LidarScanOptions& o) const {
  model.Check();
  if (start.size() != end.size()) throw std::invalid_argument("lidar: as many scan ends as starts are needed");
  const size_t per_scan = size_t(model.columns) * model.beams();
  std::vector<CastRay> rays;
  rays.reserve(per_scan * start.size());
  for (size_t i = 0; i < start.size(); ++i) {
    const std::vector<CastRay> r = LidarScanRays(model, start[i], end[i]);
    rays.insert(rays.end(), r.begin(), r.end());
  }
  const std::vector<RayListHit> hits =
      impl_->raycaster ? impl_->raycaster->CastRays(impl_->scene, rays) : CastRaysCpu(impl_->bvh, rays);
  std::vector<LidarScan> scans;
  for (size_t i = 0; i < start.size(); ++i) {
    LidarScanOptions oi = o;
    oi.scan_index = o.scan_index + i;
    scans.push_back(LidarScanFromHits(model, start[i], std::span(rays).subspan(i * per_scan, per_scan),
                                      std::span(hits).subspan(i * per_scan, per_scan), impl_->mesh, impl_->albedo, oi));
  }
  return scans;
}

// ---- runs --------------------------------------------------------------------------------------

void WriteLidarRun(const LidarScanner& scanner, std::span<const Eigen::Isometry3d> world_from_sensor,
                   const LidarRunOptions& o, const fs::path& dir, Job& job) {
  o.model.Check();
  if (o.batch < 1) throw std::invalid_argument("lidar: batch must be >= 1");
  if (world_from_sensor.empty()) throw std::invalid_argument("lidar: the trajectory has no poses");
  for (size_t k = 0; k < world_from_sensor.size(); ++k)
    if (!world_from_sensor[k].matrix().allFinite())
      throw std::invalid_argument("lidar: trajectory pose " + std::to_string(k) + " has a number that is not finite");
  job.summary().input = job.summary().input.empty() ? "trajectory" : job.summary().input;
  job.summary().output = dir.string();
  // The small files, whole from every shard.
  job.RemoveStaleTempsIn(dir);
  PoseList poses;
  std::vector<JobItem> items;
  char name[32];
  for (size_t k = 0; k < world_from_sensor.size(); ++k) {
    std::snprintf(name, sizeof name, "scans/%05zu.ply", k);
    poses.push_back({name, Pose::FromCamFromWorld(world_from_sensor[k].inverse())});
    items.push_back({name, {dir / name}});
  }
  WritePoses(dir / "poses.txt", poses, PoseFormat::Hloc);
  const LidarModel& m = o.model;
  const nlohmann::json meta = {{"preset", m.name},
                               {"beams", m.beams()},
                               {"elevations_deg", m.elevations_deg},
                               {"columns", m.columns},
                               {"azimuth_step_deg", m.azimuth_step_deg()},
                               {"rate_hz", m.rate_hz},
                               {"scan_period_s", m.period_s()},
                               {"min_range_m", m.min_range_m},
                               {"max_range_m", m.max_range_m},
                               {"range_noise_m", m.range_noise_m},
                               {"dropout", m.dropout},
                               {"seed", o.seed},
                               {"points_frame", o.deskew ? "scan_start" : "firing_time"},
                               {"frame", "x forward, y left, z up (lidar_from_camera_axes: docs/conventions.md)"},
                               {"scans", world_from_sensor.size()}};
  const std::string text = meta.dump(2) + "\n";
  WriteFileAtomic(dir / "lidar.json", std::as_bytes(std::span(text)));

  const std::vector<size_t> todo = job.Plan(items);
  size_t points = 0;
  ForEachBatch(todo.size(), size_t(o.batch), [&](size_t b, size_t e) {
    // Consecutive scans share one submission only where their indices are consecutive (the
    // noise is keyed by the index, so any grouping gives the same scans).
    for (size_t i = b; i < e;) {
      size_t j = i + 1;
      while (j < e && todo[j] == todo[j - 1] + 1) ++j;
      std::vector<Eigen::Isometry3d> start, end;
      for (size_t q = i; q < j; ++q) {
        const size_t k = todo[q];
        start.push_back(world_from_sensor[k]);
        end.push_back(world_from_sensor[std::min(k + 1, world_from_sensor.size() - 1)]);
      }
      const std::vector<LidarScan> scans = scanner.Scan(m, start, end, {o.seed, todo[i], o.deskew});
      for (size_t q = i; q < j; ++q) {
        const JobItem& item = items[todo[q]];
        try {
          const LidarScan& s = scans[q - i];
          if (s.size() == 0) {
            char why[160];
            std::snprintf(why, sizeof why, "no returns: no geometry within %g m of the sensor (or every return dropped)",
                          m.max_range_m);
            throw std::runtime_error(why);
          }
          WriteLidarPly(item.outputs[0], s);
          points += s.size();
          job.Written();
        } catch (const std::exception& ex) {
          job.Fail({item.outputs[0], std::string("scan \"") + item.name + "\": " + ex.what()});
        }
      }
      i = j;
    }
    job.Progress(e, todo.size());
  });
  job.summary().details = nlohmann::json{{"points", points}, {"preset", m.name}}.dump();
}

}  // namespace vircam
