// vircam register / fuse / depth-error: ground truth from lidar scans and its error
// (docs/cli.md, docs/ground_truth.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/dataset/pose.h"
#include "host/groundtruth/depth_error.h"
#include "host/groundtruth/registration.h"
#include "host/groundtruth/scan.h"
#include "host/groundtruth/trajectory_error.h"
#include "host/groundtruth/tsdf.h"
#include "host/io/atomic_file.h"
#include "host/io/image_io.h"
#include "host/lidar/lidar_scan.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {
namespace {

namespace fs = std::filesystem;
namespace gt = vircam::groundtruth;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<LidarScan> ReadScans(const gt::ScanFolder& folder) {
  std::vector<LidarScan> scans;
  for (size_t i = 0; i < folder.poses.size(); ++i) scans.push_back(gt::ReadScan(folder.ScanPath(i)));
  return scans;
}

// Whether the folder's points need deskewing, from lidar.json (or --no-deskew).
bool WantsDeskew(const gt::ScanFolder& folder, bool no_deskew) {
  if (no_deskew || folder.points_frame == "scan_start") return false;
  if (!(folder.scan_period > 0)) {
    if (folder.points_frame == "firing_time")
      throw std::runtime_error((folder.dir / "lidar.json").string() + ": the points are at their firing times, but no scan_period_s to deskew them");
    return false;
  }
  return true;
}

// A pair "T,R" of non-negative numbers.
std::pair<double, double> NoisePair(const std::vector<double>& v, const std::string& option) {
  if (v.size() != 2 || !(v[0] >= 0) || !(v[1] >= 0) || !std::isfinite(v[0]) || !std::isfinite(v[1]))
    throw UsageError(option + " takes two numbers >= 0: metres,degrees");
  return {v[0], v[1]};
}

nlohmann::json StatsJson(const gt::ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"max", s.max}, {"count", s.count}};
}

void WriteText(const fs::path& path, const std::string& text) {
  WriteFileAtomic(path, std::as_bytes(std::span(text.data(), text.size())));
}

}  // namespace

Runner AddRegisterCommand(CLI::App& app) {
  struct Opts {
    std::string scans, map, out;
    std::vector<double> odometry = {0.02, 0.2}, guess = {0.3, 3.0};
    uint64_t seed = 0;
    double voxel = 0.1;
    bool no_deskew = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand(
      "register", "register lidar scans by point-to-plane ICP: map a scan folder (scan to map), or align it to a map (--map)");
  cmd->add_option("--scans", o->scans, "a scan folder (scans/*.ply, poses.txt, lidar.json: docs/ground_truth.md)")->required();
  cmd->add_option("--map", o->map, "the output folder of an earlier register: align these scans to its map.ply");
  cmd->add_option("--out", o->out, "output folder: poses.txt (estimated, hloc), trajectory_error.json, map.ply (mapping)")->required();
  cmd->add_option("--odometry-noise", o->odometry,
                  "mapping's initial guess: the exact steps with a random walk of this much per scan, metres,degrees (default 0.02,0.2)")
      ->delimiter(',')->expected(2);
  cmd->add_option("--guess-noise", o->guess,
                  "--map's initial guess: each exact pose moved by this much (normal, per axis), metres,degrees (default 0.3,3)")
      ->delimiter(',')->expected(2);
  cmd->add_option("--seed", o->seed, "seed of the guesses' noise (default 0)");
  cmd->add_option("--voxel", o->voxel, "map and ICP source thinning, metres (default 0.1)")->check(CLI::PositiveNumber);
  cmd->add_flag("--no-deskew", o->no_deskew, "register the points as they are (default: deskew raw scans, lidar.json's points_frame)");
  return [o]() -> int {
    const auto t0 = std::chrono::steady_clock::now();
    const gt::ScanFolder folder = gt::OpenScanFolder(o->scans);
    const std::vector<LidarScan> scans = ReadScans(folder);
    gt::MappingOptions options;
    options.map_voxel = o->voxel;
    options.icp.source_voxel = o->voxel;
    options.deskew = WantsDeskew(folder, o->no_deskew);
    AsUsage([&] {
      if (const std::string why = options.Check(); !why.empty()) throw std::invalid_argument(why);
      return 0;
    });
    gt::MappingResult result;
    PoseList guess;
    const bool mapping = o->map.empty();
    if (mapping) {
      const auto [t, r] = NoisePair(o->odometry, "--odometry-noise");
      guess = gt::DriftingGuess(folder.poses, t, r, o->seed);
      result = gt::MapScans(scans, guess, folder.scan_period, options);
    } else {
      const auto [t, r] = NoisePair(o->guess, "--guess-noise");
      guess = gt::PerturbedGuess(folder.poses, t, r, o->seed);
      const LidarScan map = gt::ReadScan(fs::path(o->map) / "map.ply");
      result = gt::LocalizeScans(scans, guess, folder.scan_period, gt::ToDouble(map), options);
    }
    fs::create_directories(o->out);
    gt::WriteScanPoses(o->out, result.poses);
    if (mapping) {
      LidarScan map;
      for (const Eigen::Vector3d& p : result.map) {
        map.points.push_back(p.cast<float>());
        map.time.push_back(0);
        map.intensity.push_back(0);
        map.ring.push_back(0);
      }
      WriteLidarPly(fs::path(o->out) / "map.ply", map);
    }
    // Against the folder's exact poses: the frames are shared (the map is anchored at the first
    // exact pose, queries are aligned to that map), so the unaligned ATE is the one that counts;
    // the Umeyama-aligned one is what evo / the TUM tools print.
    const gt::TrajectoryError shared = gt::CompareTrajectories(result.poses, folder.poses, false);
    const gt::TrajectoryError aligned = gt::CompareTrajectories(result.poses, folder.poses, true);
    const gt::TrajectoryError before = gt::CompareTrajectories(guess, folder.poses, false);
    double min_fitness = 1;
    for (size_t i = mapping ? 1 : 0; i < result.icp.size(); ++i) min_fitness = std::min(min_fitness, result.icp[i].fitness);
    const nlohmann::json j = {{"schema", "vircam.register.v1"},
                              {"mode", mapping ? "map" : "align"},
                              {"scans", scans.size()},
                              {"deskew", options.deskew},
                              {"ate_m", StatsJson(shared.ate)},
                              {"ate_aligned_m", StatsJson(aligned.ate)},
                              {"rpe_translation_m", StatsJson(shared.rpe_translation)},
                              {"rpe_rotation_deg", StatsJson(shared.rpe_rotation)},
                              {"guess_ate_m", StatsJson(before.ate)},
                              {"min_fitness", min_fitness},
                              {"seconds", Seconds(t0)}};
    WriteText(fs::path(o->out) / "trajectory_error.json", j.dump(2) + "\n");
    std::printf("vircam register: %zu scans (%s, %s) in %.1f s -> %s/poses.txt\n", scans.size(),
                mapping ? "scan to map" : "aligned to the map", options.deskew ? "deskewed" : "not deskewed", Seconds(t0),
                o->out.c_str());
    std::printf("  ATE %.4f m RMSE (max %.4f; Umeyama-aligned %.4f; the guess %.4f); RPE %.4f m, %.4f deg RMSE per scan; min ICP fitness %.3f\n",
                shared.ate.rmse, shared.ate.max, aligned.ate.rmse, before.ate.rmse, shared.rpe_translation.rmse,
                shared.rpe_rotation.rmse, min_fitness);
    return kExitOk;
  };
}

Runner AddFuseCommand(CLI::App& app) {
  struct Opts {
    std::string scans, poses, out;
    gt::TsdfOptions tsdf;
    bool no_deskew = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand("fuse", "fuse registered lidar scans into a mesh (TSDF, marching cubes) as PLY");
  cmd->add_option("--scans", o->scans, "a scan folder (scans/*.ply, poses.txt, lidar.json)")->required();
  cmd->add_option("--poses", o->poses, "the scans' poses (hloc, sensor_from_world; default: the folder's poses.txt), e.g. register's");
  cmd->add_option("--out", o->out, "the mesh to write (.ply)")->required();
  cmd->add_option("--voxel", o->tsdf.voxel, "TSDF voxel, metres (default 0.05)")->check(CLI::PositiveNumber);
  cmd->add_option("--truncation", o->tsdf.truncation, "SDF truncation, metres (default 4 voxels)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--face-size", o->tsdf.face_size, "cube-face depth images' size, pixels (default 256)")->check(CLI::Range(4, 4096));
  cmd->add_option("--splat", o->tsdf.splat_deg, "a point's splat radius, degrees (default 1.2: VLP-16's 2° beams)")->check(CLI::Range(0.01, 20.0));
  cmd->add_option("--max-depth", o->tsdf.max_depth, "points farther are not fused, metres (default 40)")->check(CLI::PositiveNumber);
  cmd->add_flag("--no-deskew", o->no_deskew, "fuse the points as they are (default: deskew raw scans along the poses)");
  return [o]() -> int {
    const auto t0 = std::chrono::steady_clock::now();
    AsUsage([&] {
      if (const std::string why = o->tsdf.Check(); !why.empty()) throw std::invalid_argument(why);
      if (fs::path(o->out).extension() != ".ply") throw std::invalid_argument("--out must be a .ply file");
      return 0;
    });
    const gt::ScanFolder folder = gt::OpenScanFolder(o->scans);
    PoseList poses = folder.poses;
    if (!o->poses.empty()) {
      const PoseList given = ReadPoses(o->poses, PoseFormat::Hloc);
      if (given.size() != folder.poses.size())
        throw std::runtime_error(o->poses + ": " + std::to_string(given.size()) + " poses for " +
                                 std::to_string(folder.poses.size()) + " scans");
      for (size_t i = 0; i < given.size(); ++i)
        if (given[i].name != folder.poses[i].name)
          throw std::runtime_error(o->poses + ": pose " + std::to_string(i + 1) + " is \"" + given[i].name + "\", the folder's is \"" +
                                   folder.poses[i].name + "\"");
      poses = given;
    }
    const bool deskew = WantsDeskew(folder, o->no_deskew);
    std::vector<std::vector<Eigen::Vector3d>> points;
    for (size_t i = 0; i < poses.size(); ++i) {
      const LidarScan scan = gt::ReadScan(folder.ScanPath(i));
      points.push_back(deskew ? gt::Deskew(scan, gt::StepToNext(poses, i), folder.scan_period) : gt::ToDouble(scan));
    }
    gt::FuseStats stats;
    const Mesh mesh = gt::FuseScans(points, poses, o->tsdf, &stats);
    gt::WriteMeshPly(o->out, mesh);
    std::printf("vircam fuse: %zu scans, %zu points (%s), voxel %.3f m -> %s: %zu vertices, %zu triangles in %.1f s\n",
                stats.scans, stats.points, deskew ? "deskewed" : "not deskewed", o->tsdf.voxel, o->out.c_str(),
                mesh.vertex_count(), mesh.triangle_count(), Seconds(t0));
    return kExitOk;
  };
}

Runner AddDepthErrorCommand(CLI::App& app) {
  struct Opts {
    std::string exact, test, images, maps, json;
    float max_depth = 20;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand("depth-error", "the error of depth maps (e.g. from a fused mesh) against exact ones");
  cmd->add_option("--exact", o->exact, "folder of exact depth maps (<name>.exr, vircam depth)")->required();
  cmd->add_option("--test", o->test, "folder of the depth maps to score, the same names")->required();
  cmd->add_option("--images", o->images, "folder of the images (<name>.jpg/.png) to show beside the error maps");
  cmd->add_option("--maps", o->maps, "write <name>.png per pair: image | exact depth | test depth | error map");
  cmd->add_option("--json", o->json, "write the summary as JSON here");
  cmd->add_option("--max-depth", o->max_depth, "depth pictures' far end, metres (default 20)")->check(CLI::PositiveNumber);
  return [o]() -> int {
    std::vector<fs::path> names;
    if (!fs::is_directory(o->exact)) throw std::runtime_error(o->exact + ": not a folder");
    for (const auto& e : fs::recursive_directory_iterator(o->exact))
      if (e.is_regular_file() && e.path().extension() == ".exr" && e.path().filename().string()[0] != '.')
        names.push_back(fs::relative(e.path(), o->exact));
    std::sort(names.begin(), names.end());
    if (names.empty()) throw std::runtime_error(o->exact + ": no .exr depth maps");
    gt::DepthErrorAccumulator acc;
    size_t pixels = 0, failed = 0;
    for (const fs::path& name : names) {
      try {
        const Image exact = ReadImage(fs::path(o->exact) / name);
        const Image test = ReadImage(fs::path(o->test) / name);
        acc.Add(exact, test);
        pixels += size_t(exact.width) * exact.height;
        if (!o->maps.empty()) {
          std::vector<Image> panels;
          if (!o->images.empty()) {
            for (const char* ext : {".jpg", ".png"}) {
              const fs::path p = (fs::path(o->images) / name).replace_extension(ext);
              if (fs::exists(p)) {
                Image im = ConvertChannels(ConvertPixelType(ReadImage(p), PixelType::U8), 3);
                if (im.width == exact.width && im.height == exact.height) panels.push_back(std::move(im));
                break;
              }
            }
          }
          panels.push_back(gt::DepthPicture(exact, o->max_depth));
          panels.push_back(gt::DepthPicture(test, o->max_depth));
          panels.push_back(gt::ErrorMap(exact, test));
          Image sheet(exact.width * int(panels.size()), exact.height, 3, PixelType::U8);
          for (size_t k = 0; k < panels.size(); ++k)
            for (int y = 0; y < exact.height; ++y)
              std::memcpy(&sheet.at<uint8_t>(int(k) * exact.width, y, 0), &panels[k].at<uint8_t>(0, y, 0), size_t(exact.width) * 3);
          WriteImage((fs::path(o->maps) / name).replace_extension(".png"), sheet);
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "vircam depth-error: error: %s: %s\n", name.c_str(), e.what());
        ++failed;
      }
    }
    const gt::DepthErrorSummary s = gt::Summarize(acc, pixels);
    std::printf("vircam depth-error: %zu depth maps (%zu failed): |error| median %.4f m, p95 %.4f m, mean %.4f m; "
                "within 1 cm %.1f%%, within 5 cm %.1f%%; holes %.1f%% of exact hits; extras %.2f%% of pixels\n",
                names.size() - failed, failed, s.median, s.p95, s.mean, 100 * s.within_1cm, 100 * s.within_5cm,
                100 * s.holes, 100 * s.extras);
    if (!o->json.empty()) {
      const nlohmann::json j = {{"schema", "vircam.depth_error.v1"}, {"maps", names.size() - failed}, {"failed", failed},
                                {"median_m", s.median},          {"p95_m", s.p95},                 {"mean_m", s.mean},
                                {"within_1cm", s.within_1cm},    {"within_5cm", s.within_5cm},    {"holes", s.holes},
                                {"extras", s.extras},            {"pixels", s.pixels},            {"both_hit", s.both_hit}};
      WriteText(o->json, j.dump(2) + "\n");
    }
    return failed ? kExitFailure : kExitOk;
  };
}

}  // namespace vircam::cli
