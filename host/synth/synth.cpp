#include "host/synth/synth.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <optional>
#include <thread>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/core/bvh.h"
#include "engine/core/camera_file.h"
#include "engine/core/scene_io.h"
#include "engine/gpu/context.h"
#include "host/io/atomic_file.h"
#include "host/io/contact_sheet.h"
#include "host/lidar/lidar_scan.h"
#include "engine/core/lidar.h"
#include "host/views/crop.h"
#include "host/dataset/loc360.h"
#include "host/io/image_io.h"
#include "host/synth/scene_gltf.h"
#include "host/synth/textures.h"

namespace vircam::synth {
namespace {

namespace fs = std::filesystem;

uint64_t Fnv1a(std::string_view s) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

std::string FrameName(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%05zu.jpg", i);
  return buf;
}

// A closed polyline (or an open one), walked by arc length.
struct Loop {
  std::vector<Vec2f> points;
  std::vector<double> start;  // arc length at each point
  double length = 0;
  bool open = false;
  explicit Loop(const std::vector<Vec2f>& p, bool open_polyline = false) : points(p), open(open_polyline) {
    for (size_t i = 0; i + (open ? 1 : 0) < p.size(); ++i) {
      start.push_back(length);
      length += (p[(i + 1) % p.size()] - p[i]).cast<double>().norm();
    }
  }
  // Position and unit tangent at arc length s (wrapped; an open one's clamped to its ends).
  std::pair<Vec2f, Vec2f> At(double s) const {
    if (open) {
      s = std::clamp(s, 0.0, length);
    } else {
      s = std::fmod(s, length);
      if (s < 0) s += length;
    }
    size_t i = size_t(std::upper_bound(start.begin(), start.end(), s) - start.begin()) - 1;
    const Vec2f a = points[i], b = points[(i + 1) % points.size()];
    const double seg = (b - a).cast<double>().norm();
    const float t = float((s - start[i]) / seg);
    return {a + (b - a) * t, (b - a).normalized()};
  }
};

// A query trajectory: `count` poses at phase `phase` (0..1 of a step), `offset` to the route's left.
Trajectory QueryTrajectory(const SynthScene& scene, const SynthOptions& o, const std::string& sequence, int count,
                           double phase, double offset, uint64_t tag) {
  const Loop loop(scene.route, scene.route_open);
  Rng rng(MixSeed(o.seed, tag));
  Trajectory t{sequence, {}};
  for (int i = 0; i < count; ++i) {
    const double s = loop.length * (double(i) + phase + rng.Uniform(-0.15, 0.15)) / count;
    const auto [p, dir] = loop.At(s);
    const Vec2f left(-dir.y(), dir.x());
    // Keep out of obstacles: fall back toward the route (which is walkable) if needed.
    Vec2f q = p + left * float(offset + rng.Uniform(-0.15, 0.15));
    for (int k = 0; k < 8 && !scene.walkable.Contains(q, 0.4f); ++k) q = p + (q - p) * 0.5f;
    if (!scene.walkable.Contains(q, 0.4f)) q = p;
    const double heading = rng.Uniform(-M_PI, M_PI);
    const float height = scene.eye_height + float(rng.Uniform(-0.1, 0.1));
    const Pose upright = UprightPose(q, height, heading);
    // Small pitch and roll of the hand-held camera: world_from_cam = world_from_upright · upright_from_cam.
    const Mat3 upright_from_cam = RotationFromYawPitchRoll(0, rng.Uniform(-o.query_pitch_deg, o.query_pitch_deg),
                                                           rng.Uniform(-o.query_roll_deg, o.query_roll_deg));
    const Eigen::Quaterniond r_wc = upright.rotation.conjugate() * Eigen::Quaterniond(upright_from_cam);
    t.poses.push_back({FrameName(size_t(i)), Pose::FromWorldFromCam(r_wc.normalized(), upright.center_in_world())});
  }
  return t;
}

// pose/*.txt names: the image's path from the scene root, as hloc spells it.
PoseList Prefixed(const PoseList& poses, const std::string& prefix) {
  PoseList out;
  for (const NamedPose& p : poses) out.push_back({prefix + p.name, p.pose});
  return out;
}

}  // namespace

void SynthOptions::Check() const {
  if (out.empty()) throw std::invalid_argument("synth: --out is required");
  if (frames < 1 || frames > 100000) throw std::invalid_argument("synth: --frames must be in 1..100000");
  if (width < 16 || width > 16384 || width % 2) throw std::invalid_argument("synth: --width must be even, 16..16384");
  if (queries < 0) throw std::invalid_argument("synth: --queries must be >= 0");
  if (crops_per_frame < 0) throw std::invalid_argument("synth: crops per frame must be >= 0");
  if (camera_scale < 0) throw std::invalid_argument("synth: camera scale must be >= 0");
  for (const std::string& c : cameras)
    if (!CameraPreset(c) || c == "360")
      throw std::invalid_argument("synth: camera '" + c + "' is not a virtual-camera preset (pinhole, fisheye1, fisheye2, fisheye3)");
  crop_rotation.Check();
  if (!(night_noise >= 0 && night_noise <= 1)) throw std::invalid_argument("synth: night noise must be in [0, 1]");
  if (jpeg_quality < 1 || jpeg_quality > 100) throw std::invalid_argument("synth: JPEG quality must be in 1..100");
  if (batch < 1) throw std::invalid_argument("synth: batch must be >= 1");
  if (!lidar.empty()) LidarPreset(lidar);  // throws naming the presets
  if (!(lidar_speed_mps > 0 && lidar_speed_mps <= 100)) throw std::invalid_argument("synth: lidar speed must be in (0, 100] m/s");
}

LidarRig PlanLidarRig(const SynthScene& scene, const SynthOptions& o, const Trajectory& mapping, double period) {
  if (mapping.poses.empty()) throw std::invalid_argument("synth: the lidar rig needs mapping frames");
  LidarRig rig;
  rig.speed_mps = o.lidar_speed_mps;
  rig.lidar_from_camera.linear() = LidarFromCameraAxes();
  // The lidar's centre 0.15 m above the camera's (camera -y is up): t = -R c.
  rig.lidar_from_camera.translation() = Eigen::Vector3d::Zero() - LidarFromCameraAxes() * Eigen::Vector3d(0, -0.15, 0);
  // Frames are equal steps of the route apart (PlanTrajectories); the rig walks the route itself
  // between them (so it stays in the walkable area round a corner), turning from one frame's
  // heading to the next's.
  const Loop loop(scene.route, scene.route_open);
  const double step = loop.length / double(o.frames);
  const double s0 = loop.length * (scene.route_open ? 0.5 : 0.0) / o.frames;
  for (size_t k = 0; k < mapping.poses.size(); ++k) rig.frame_times_s.push_back(double(k) * step / o.lidar_speed_mps);
  const Eigen::Isometry3d camera_from_lidar = rig.lidar_from_camera.inverse();
  const double last = rig.frame_times_s.back();
  // Scans until one starts at or after the last frame, so that every frame lies between two scan
  // starts (a ground-truth pipeline interpolates each frame's pose between them: a last frame
  // after the last scan was left 0.45 m off), and one more, because a scan is deskewed with the
  // step to the next one. The rig stands at the last frame for them: the last scan of a run has
  // no next one, and one taken while the rig walked on and turned registered 0.65 m / 7.7 degrees
  // off (docs/ground_truth.md).
  const size_t scans = size_t(std::ceil(last / period - 1e-9)) + 2;
  const size_t n = mapping.poses.size();
  size_t k = 0;
  for (size_t j = 0; j < scans; ++j) {
    const double t = double(j) * period;
    while (k + 2 < n && t > rig.frame_times_s[k + 1]) ++k;
    Eigen::Isometry3d world_from_camera = mapping.poses[k].pose.world_from_cam();
    if (k + 1 < n) {  // past the last frame f is 1: the rig stands there
      const double f = std::clamp((t - rig.frame_times_s[k]) / (rig.frame_times_s[k + 1] - rig.frame_times_s[k]), 0.0, 1.0);
      world_from_camera = InterpolatePose(world_from_camera, mapping.poses[k + 1].pose.world_from_cam(), f);
      // On the route: at a frame's time exactly the frame's own position (the same arithmetic).
      const double s = f == 0 ? loop.length * (double(k) + (scene.route_open ? 0.5 : 0.0)) / o.frames
                       : f == 1 ? loop.length * (double(k + 1) + (scene.route_open ? 0.5 : 0.0)) / o.frames
                                : s0 + o.lidar_speed_mps * t;
      const Vec2f p = loop.At(s).first;
      world_from_camera.translation() = Eigen::Vector3d(p.x(), scene.eye_height, p.y());
    }
    rig.world_from_lidar.push_back(world_from_camera * camera_from_lidar);
  }
  return rig;
}

Pose UprightPose(const Vec2f& xz, float height, double heading) {
  // Camera axes in the world (y up): z forward along the heading, y down, x = y × z (right).
  const Eigen::Vector3d z(std::sin(heading), 0, std::cos(heading)), y(0, -1, 0);
  Eigen::Matrix3d r_wc;
  r_wc.col(0) = y.cross(z);
  r_wc.col(1) = y;
  r_wc.col(2) = z;
  return Pose::FromWorldFromCam(Eigen::Quaterniond(r_wc).normalized(), Eigen::Vector3d(xz.x(), height, xz.y()));
}

SynthPlan PlanTrajectories(const SynthScene& scene, const SynthOptions& o) {
  if (scene.route.size() < 2) throw std::invalid_argument("synth: scene '" + scene.name + "' has no route");
  SynthPlan plan;
  const Loop loop(scene.route, scene.route_open);
  plan.mapping.sequence = "daytime_360_0";
  for (int i = 0; i < o.frames; ++i) {
    // An open route: the middles of `frames` equal steps from its start to its end.
    const auto [p, dir] = loop.At(loop.length * (i + (scene.route_open ? 0.5 : 0.0)) / o.frames);
    plan.mapping.poses.push_back({FrameName(size_t(i)), UprightPose(p, scene.eye_height, std::atan2(dir.x(), dir.y()))});
  }
  const int q = o.queries > 0 ? o.queries : std::max(1, o.frames / 2);
  const double offset = o.query_offset_m > 0 ? o.query_offset_m : scene.query_offset;
  plan.day = QueryTrajectory(scene, o, "daytime_360_1", q, 0.37, offset, 11);
  plan.night = QueryTrajectory(scene, o, "nighttime_360_1", q, 0.71, -offset, 12);
  return plan;
}

RenderOptions DayRenderOptions(const SynthScene& scene) {
  RenderOptions r;
  r.lighting.ambient = scene.day_ambient;
  r.lighting.use_scene_lights = true;
  r.lighting.shadows = true;
  r.lighting.exposure = 1.0f;
  r.lighting.tone = ToneCurve::Filmic;
  r.background = scene.day_background;
  return r;
}

RenderOptions NightRenderOptions(const SynthScene& scene) {
  RenderOptions r;
  r.lighting.ambient = scene.night_ambient;
  r.lighting.use_scene_lights = false;
  r.lighting.extra_lights = scene.night_lights;
  r.lighting.shadows = true;
  r.lighting.exposure = 1.2f;  // the camera's auto exposure opens up a little at night
  r.lighting.tone = ToneCurve::Filmic;
  r.background = scene.night_background;
  r.want_depth = false;
  return r;
}

void ApplyNightSensor(Image& rgb, uint64_t seed, const std::string& key, float noise) {
  if (rgb.type != PixelType::U8 || rgb.channels != 3) throw std::invalid_argument("ApplyNightSensor: need U8 RGB");
  Rng rng(MixSeed(seed, Fnv1a(key)));
  const float tint[3] = {1.0f, 0.86f, 0.66f};  // sodium lamps and a warm white balance
  uint8_t* p = rgb.ptr<uint8_t>();
  const size_t n = size_t(rgb.width) * size_t(rgb.height) * 3;
  for (size_t i = 0; i < n; ++i) {
    const float v = float(p[i]) / 255.f * tint[i % 3];
    // Shot noise grows with the signal, read noise does not: sigma = noise * (0.5 + sqrt(v)).
    const float sigma = noise * (0.5f + std::sqrt(v));
    const float out = v + sigma * float(rng.Normal());
    p[i] = uint8_t(std::lround(std::clamp(out, 0.f, 1.f) * 255.f));
  }
}

Camera ScaledPreset(const std::string& name, double scale) {
  const std::optional<Camera> preset = CameraPreset(name);
  if (!preset) throw std::invalid_argument("no camera preset '" + name + "'");
  const int w = std::max(8, int(std::lround(preset->width() * scale)));
  const int h = std::max(8, int(std::lround(preset->height() * scale)));
  const double sx = double(w) / preset->width(), sy = double(h) / preset->height();
  CameraModel m = preset->model();
  std::visit(
      [&](auto& model) {
        if constexpr (requires { model.fx; model.fy; model.cx; model.cy; }) {
          model.fx *= sx;
          model.fy *= sy;
          model.cx *= sx;
          model.cy *= sy;
        } else {
          throw std::invalid_argument("camera preset '" + name + "' has no focal length to scale");
        }
      },
      m);
  return Camera(w, h, m, preset->fov_limit_deg());
}

SynthScene LoadSynthScene(const SynthOptions& options) {
  const auto names = SynthSceneNames();
  if (std::find(names.begin(), names.end(), options.scene) != names.end()) return MakeSynthScene(options.scene, options.seed);
  const fs::path path(options.scene);
  if (!fs::exists(path))
    throw std::runtime_error(options.scene + ": no such scene file (and not a procedural scene: atrium, concourse, hall)");
  auto fail = [&](const std::string& why) -> void { throw std::runtime_error(options.scene + ": " + why); };
  SynthScene s;
  s.name = path.stem().string();
  s.scene = ReadScene(path);
  Eigen::Vector3f lo = s.scene.mesh.positions[0], hi = lo;
  for (const auto& p : s.scene.mesh.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const WalkableArea::Rect bounds{{lo.x(), lo.z()}, {hi.x(), hi.z()}};
  auto inside = [&](const Vec2f& p) {
    return p.x() >= bounds.lo.x() && p.x() <= bounds.hi.x() && p.y() >= bounds.lo.y() && p.y() <= bounds.hi.y();
  };
  if (const std::optional<SceneWalk> walk = ReadSceneWalk(path)) {
    // The file says where to walk (what `vircam synth --gltf` writes): it must be inside the scene.
    for (const Vec2f& p : walk->route)
      if (!inside(p))
        fail("vircam_synth route point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
             ") is outside the scene's bounds (x " + std::to_string(lo.x()) + ".." + std::to_string(hi.x()) + ", z " +
             std::to_string(lo.z()) + ".." + std::to_string(hi.z()) + ")");
    if (!(walk->eye_height >= lo.y() && walk->eye_height <= hi.y()))
      fail("vircam_synth eye_height " + std::to_string(walk->eye_height) + " is outside the scene's heights (" +
           std::to_string(lo.y()) + ".." + std::to_string(hi.y()) + ")");
    s.route = walk->route;
    s.eye_height = walk->eye_height;
    s.walkable = walk->walkable;
    if (s.walkable.regions.empty()) s.walkable.regions.push_back(bounds);
  } else {
    // A file that says nothing about where to walk: a rectangle around the centre at a quarter of
    // the extent, eye height (1.6 m, or half the height of a lower scene) above the lowest point
    // (a floor, y up as glTF's); queries anywhere inside the bounds.
    const Vec2f c((lo.x() + hi.x()) / 2, (lo.z() + hi.z()) / 2), e((hi.x() - lo.x()) / 4, (hi.z() - lo.z()) / 4);
    s.route = {{c.x() - e.x(), c.y() - e.y()}, {c.x() + e.x(), c.y() - e.y()}, {c.x() + e.x(), c.y() + e.y()},
               {c.x() - e.x(), c.y() + e.y()}};
    s.walkable.regions.push_back(bounds);
    s.eye_height = lo.y() + std::min(1.6f, 0.5f * (hi.y() - lo.y()));
  }
  // Day: every light of the file; night: its lamps (point, spot and area lights), no sun.
  for (const Light& l : s.scene.lights)
    if (l.kind != Light::Kind::Directional) s.night_lights.push_back(l);
  return s;
}

SynthSummary Synthesize(const SynthOptions& o, gpu::Context& context,
                        const std::function<void(const std::string&)>& on_message, Job* job_in) {
  o.Check();
  std::optional<Job> own_job;
  if (job_in == nullptr) own_job.emplace("synth", JobOptions{}, "frames");
  Job& job = job_in ? *job_in : *own_job;
  const auto t0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& m) {
    if (on_message) on_message(m);
  };
  const SynthScene scene = LoadSynthScene(o);
  const SynthPlan plan = PlanTrajectories(scene, o);
  SynthSummary summary;
  summary.scene = scene.name;
  fs::create_directories(o.out);

  const Camera equirect = Camera::Equirect(o.width, o.width / 2);
  const Bvh bvh = BuildBvh(scene.scene.mesh);
  // The GPU renderer if it can take the scene (and was not ruled out), else the CPU reference.
  std::optional<Renderer> renderer;
  std::optional<Renderer::SceneData> device_scene;
  if (o.backend != SynthOptions::Backend::Cpu) {
    try {
      renderer.emplace(context);
      device_scene.emplace(renderer->Upload(scene.scene, bvh));
    } catch (const std::runtime_error& e) {
      if (o.backend == SynthOptions::Backend::Gpu) throw;
      say(std::string("synth: GPU renderer unavailable (") + e.what() + "), rendering on the CPU");
      device_scene.reset();
      renderer.reset();
    }
  }
  summary.renderer = device_scene ? "gpu" : "cpu";
  const int threads = o.threads > 0 ? o.threads : std::max(1, int(std::thread::hardware_concurrency()));
  auto run = [&](const std::vector<RenderJob>& jobs, const RenderOptions& ro) {
    if (device_scene) return renderer->Run(*device_scene, jobs, ro);
    std::vector<RenderResult> out(jobs.size());
    std::vector<std::exception_ptr> errors(jobs.size());
    std::atomic<size_t> next{0};
    auto worker = [&] {
      for (size_t i; (i = next++) < jobs.size();) {
        try {
          out[i] = RenderCpu(scene.scene, bvh, jobs[i], ro);
        } catch (...) {
          errors[i] = std::current_exception();
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < std::min<int>(threads, int(jobs.size())); ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
    return out;
  };
  WriteOptions jpeg;
  jpeg.jpeg_quality = o.jpeg_quality;

  // The job's items: every 360° frame, day queries, night queries, then references.
  struct FrameItem {
    const Trajectory* trajectory;
    size_t index;
    fs::path dir;
    bool night, depth;
  };
  RenderOptions day = DayRenderOptions(scene);
  RenderOptions day_depth = day;
  day_depth.want_depth = true;
  day.want_depth = false;
  const RenderOptions night = NightRenderOptions(scene);
  std::vector<FrameItem> frames;
  std::vector<JobItem> items;
  auto add = [&](const Trajectory& t, const fs::path& dir, bool is_night, bool depth) {
    for (size_t i = 0; i < t.poses.size(); ++i) {
      const std::string& name = t.poses[i].name;
      JobItem item{t.sequence + "/" + name, {dir / "image" / name}};
      if (depth) item.outputs.push_back(dir / "depth" / (fs::path(name).stem().string() + ".exr"));
      frames.push_back({&t, i, dir, is_night, depth});
      items.push_back(std::move(item));
    }
  };
  add(plan.day, o.out / "query_360" / plan.day.sequence, false, false);
  add(plan.night, o.out / "query_360" / plan.night.sequence, true, false);
  add(plan.mapping, o.out / "mapping" / plan.mapping.sequence, false, true);
  // Every name synth writes is its own; only a symlinked folder already inside --out could lead out
  // of it (host/jobs/job.h, CheckInsideFolder): then the run is refused before anything is written.
  {
    std::vector<fs::path> paths;
    for (const JobItem& item : items) paths.insert(paths.end(), item.outputs.begin(), item.outputs.end());
    for (const Trajectory* t : {&plan.mapping, &plan.day, &plan.night})
      paths.push_back(o.out / (t == &plan.mapping ? "mapping" : "query_360") / t->sequence / "camera_pose.json");
    for (const char* dir : {"pose", "camera_config", "scene"}) paths.push_back(o.out / dir / "-");
    for (const std::string& cam : o.cameras)
      for (const char* time : {"daytime_", "nighttime_"}) paths.push_back(o.out / ("query_" + cam) / (time + cam + "_1") / "image" / "-");
    for (const fs::path& p : paths) CheckInsideFolder(o.out, p);
  }
  job.summary().input = o.scene;
  job.summary().output = o.out.string();
  job.summary().device = summary.renderer == "gpu" ? context.info().name : "the CPU reference";
  const std::vector<size_t> todo = job.Plan(items);

  say("synth: " + scene.name + " (" + std::to_string(scene.scene.mesh.triangle_count()) + " triangles), " +
      std::to_string(plan.mapping.poses.size()) + " references, " + std::to_string(plan.day.poses.size()) +
      " day + " + std::to_string(plan.night.poses.size()) + " night queries at " + std::to_string(o.width) + "x" +
      std::to_string(o.width / 2));
  // This shard's frames still to write, in batches of one trajectory (one set of render options).
  size_t done = 0, frames_failed = 0;
  for (size_t b = 0; b < todo.size();) {
    const FrameItem& first = frames[todo[b]];
    size_t e = b;
    while (e < todo.size() && e - b < size_t(o.batch) && frames[todo[e]].trajectory == first.trajectory) ++e;
    const RenderOptions& ro = first.depth ? day_depth : first.night ? night : day;
    std::vector<RenderJob> jobs;
    for (size_t k = b; k < e; ++k) jobs.push_back({equirect, frames[todo[k]].trajectory->poses[frames[todo[k]].index].pose.cam_from_world()});
    std::vector<RenderResult> results = run(jobs, ro);
    for (size_t k = b; k < e; ++k) {
      const FrameItem& f = frames[todo[k]];
      const std::string& name = f.trajectory->poses[f.index].name;
      RenderResult& r = results[k - b];
      try {
        if (f.night) ApplyNightSensor(r.rgb, o.seed, f.trajectory->sequence + "/" + name, o.night_noise);
        WriteImage(f.dir / "image" / name, r.rgb, jpeg);
        if (f.depth) WriteImage(f.dir / "depth" / (fs::path(name).stem().string() + ".exr"), r.depth);
        job.Written();
      } catch (const std::exception& ex) {
        if (!job.options().log) say(std::string("synth: frame failed: ") + ex.what());  // else Fail prints it
        job.Fail({f.dir / "image" / name, ex.what()});
        ++frames_failed;
      }
    }
    done += e - b;
    job.Progress(done, todo.size());
    b = e;
  }
  for (const auto& [t, dir] : {std::pair{&plan.mapping, o.out / "mapping" / plan.mapping.sequence},
                               std::pair{&plan.day, o.out / "query_360" / plan.day.sequence},
                               std::pair{&plan.night, o.out / "query_360" / plan.night.sequence}})
    WritePoses(dir / "camera_pose.json", t->poses, PoseFormat::Loc360Json);
  summary.mapping = plan.mapping.poses.size();
  summary.day = plan.day.poses.size();
  summary.night = plan.night.poses.size();

  // Pose files of the 360° sequences.
  WritePoses(o.out / "pose" / "360_mapping_gt.txt", Prefixed(plan.mapping.poses, "mapping/" + plan.mapping.sequence + "/image/"),
             PoseFormat::Loc360Txt);
  WritePoses(o.out / "pose" / "query_gt_360_day.txt", Prefixed(plan.day.poses, "query_360/" + plan.day.sequence + "/image/"),
             PoseFormat::Loc360Txt);
  WritePoses(o.out / "pose" / "query_gt_360_night.txt",
             Prefixed(plan.night.poses, "query_360/" + plan.night.sequence + "/image/"), PoseFormat::Loc360Txt);

  // Virtual cameras and their crop poses: crop_from_world = crop_from_frame · frame_from_world.
  const double scale = o.camera_scale > 0 ? o.camera_scale : o.width / 2048.0;
  if (!o.cameras.empty()) fs::create_directories(o.out / "camera_config");
  for (const std::string& cam : o.cameras) {
    WriteCameraFile(o.out / "camera_config" / (cam + ".yaml"), ScaledPreset(cam, scale));
    for (const Trajectory* t : {&plan.day, &plan.night}) {
      const bool is_night = t == &plan.night;
      const std::string seq = std::string(is_night ? "nighttime_" : "daytime_") + cam + "_1";
      PoseList crops;
      for (const NamedPose& frame : t->poses) {
        const std::string stem = fs::path(frame.name).stem().string();
        for (int j = 0; j < o.crops_per_frame; ++j) {
          const Mat3 frame_from_crop = SampleRotation(o.seed, cam + "/" + t->sequence + "/" + stem, uint64_t(j), o.crop_rotation);
          Eigen::Isometry3d crop_from_frame = Eigen::Isometry3d::Identity();
          crop_from_frame.linear() = frame_from_crop.transpose();
          crops.push_back({stem + "_" + std::to_string(j) + ".jpg",
                           Pose::FromCamFromWorld(crop_from_frame * frame.pose.cam_from_world())});
        }
      }
      fs::create_directories(o.out / ("query_" + cam) / seq);
      WritePoses(o.out / ("query_" + cam) / seq / "camera_pose.json", crops, PoseFormat::Loc360Json);
      PoseList named;
      for (const NamedPose& c : crops) named.push_back({"query_" + cam + "/" + seq + "/image/" + c.name, c.pose});
      WritePoses(o.out / "pose" / ("query_gt_" + cam + (is_night ? "_night.txt" : "_day.txt")), named,
                 PoseFormat::Loc360Txt);
    }
  }
  if (o.write_gltf && job.options().shard.index == 0) {
    // The scene with its night lamps too, and where to walk, so that `--scene` on this file
    // synthesises along the same route (docs/synth.md).
    Scene file = scene.scene;
    file.lights.insert(file.lights.end(), scene.night_lights.begin(), scene.night_lights.end());
    const SceneWalk walk{scene.route, scene.eye_height, scene.walkable};
    WriteSceneGltf(file, o.out / "scene" / (scene.name + ".gltf"), &walk);
  }

  nlohmann::ordered_json crop_counts = {{"written", 0}, {"skipped", 0}, {"failed", 0}};
  // The crops, through the streaming crop path (what `vircam crop` runs on this folder).
  if (!o.cameras.empty() && o.crops_per_frame > 0) {
    CropOptions co;
    co.cameras = o.cameras;
    co.jpeg_quality = o.jpeg_quality;
    co.force = job.options().force;
    co.shard = job.options().shard;  // the crops of this shard's 360° queries (the items' order)
    co.on_failure = [&](const CropFailure& f) { say("synth: crop failed: " + f.message()); };
    const CropSummary cs = RenderQueryCrops(OpenLoc360Scene(o.out), co, context);
    summary.crops = cs.written;
    summary.failures = cs.failed;
    // The crops are the second unit of the job: their counts in its details, their failures in
    // its failures (already printed by on_failure).
    JobSummary& js = job.summary();
    for (const CropFailure& f : cs.failures) js.failures.push_back({f.file, f.reason, f.crops});
    js.stale_temps_removed += cs.stale_temps_removed;
    crop_counts = {{"written", cs.written}, {"skipped", cs.skipped}, {"failed", cs.failed}};
  }
  job.summary().details =
      nlohmann::ordered_json{{"renderer", summary.renderer}, {"scene", scene.name}, {"crops", crop_counts}}.dump();
  summary.failures += frames_failed;
  // The small files every shard writes whole: the temps a killed writer of them left.
  for (const fs::path& dir : {o.out / "pose", o.out / "camera_config", o.out / "scene"}) job.RemoveStaleTempsIn(dir);
  for (const Trajectory* t : {&plan.mapping, &plan.day, &plan.night})
    job.RemoveStaleTempsIn(o.out / (t == &plan.mapping ? "mapping" : "query_360") / t->sequence);
  for (const std::string& cam : o.cameras)
    for (const char* time : {"daytime_", "nighttime_"}) job.RemoveStaleTempsIn(o.out / ("query_" + cam) / (time + cam + "_1"));
  if (!o.lidar.empty()) {
    // The rig's scans: a unit of their own (their counts in the details, their failures in the
    // job's), split by the same shard.
    LidarRunOptions lo{.model = LidarPreset(o.lidar), .seed = o.seed};
    const LidarRig rig = PlanLidarRig(scene, o, plan.mapping, lo.model.period_s());
    const fs::path dir = o.out / "lidar";
    const LidarScanner scanner(scene.scene.mesh, TriangleAlbedo(scene.scene), summary.renderer == "gpu" ? &context : nullptr);
    Job scans("synth", job.options(), "scans");
    scans.summary().input = o.scene;
    WriteLidarRun(scanner, rig.world_from_lidar, lo, dir, scans);
    const Eigen::Quaterniond q(rig.lidar_from_camera.linear());
    const Eigen::Vector3d t = rig.lidar_from_camera.translation() + Eigen::Vector3d::Zero();  // no -0
    nlohmann::ordered_json frames = nlohmann::ordered_json::array();
    for (size_t k = 0; k < plan.mapping.poses.size(); ++k)
      frames.push_back({{"name", "mapping/" + plan.mapping.sequence + "/image/" + plan.mapping.poses[k].name},
                        {"time_s", rig.frame_times_s[k]}});
    const nlohmann::ordered_json rig_json = {
        {"lidar", o.lidar},
        {"lidar_from_camera", {{"qw", q.w()}, {"qx", q.x()}, {"qy", q.y()}, {"qz", q.z()},
                               {"tx", t.x()}, {"ty", t.y()}, {"tz", t.z()}}},
        {"lidar_from_camera_matrix", {{rig.lidar_from_camera(0, 0), rig.lidar_from_camera(0, 1), rig.lidar_from_camera(0, 2), t.x()},
                                      {rig.lidar_from_camera(1, 0), rig.lidar_from_camera(1, 1), rig.lidar_from_camera(1, 2), t.y()},
                                      {rig.lidar_from_camera(2, 0), rig.lidar_from_camera(2, 1), rig.lidar_from_camera(2, 2), t.z()},
                                      {0, 0, 0, 1}}},
        {"walking_speed_mps", rig.speed_mps},
        {"scan_period_s", lo.model.period_s()},
        {"scans", rig.world_from_lidar.size()},
        {"scan_start_time_s", "scan j starts at j * scan_period_s"},
        {"mapping_frames", frames}};
    const std::string text = rig_json.dump(2) + "\n";
    WriteFileAtomic(dir / "rig.json", std::as_bytes(std::span(text)));
    const JobSummary& ls = scans.summary();
    JobSummary& js = job.summary();
    for (const JobFailure& f : ls.failures) js.failures.push_back(f);
    js.stale_temps_removed += ls.stale_temps_removed;
    summary.scans = ls.written;
    summary.failures += ls.failed;
    nlohmann::ordered_json details = nlohmann::ordered_json::parse(js.details);
    details["lidar"] = {{"preset", o.lidar}, {"written", ls.written}, {"skipped", ls.skipped}, {"failed", ls.failed}};
    js.details = details.dump();
  }
  if (!o.contact_sheet.empty()) WriteImage(o.contact_sheet, SynthContactSheet(o.out), jpeg);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

Image SynthContactSheet(const fs::path& dataset, int tile_height) {
  const Loc360Scene scene = OpenLoc360Scene(dataset);
  std::vector<std::vector<Image>> rows(3);  // reference + depth; day 360 + crops; night 360 + crops
  auto first = [&](const Loc360Sequence* s, std::vector<Image>& row) {
    if (s && !s->images.empty()) row.push_back(ReadImage(s->image_dir / s->images[0]));
  };
  const auto mapping = scene.Find(Loc360Kind::Mapping);
  if (!mapping.empty() && !mapping[0]->images.empty()) {
    first(mapping[0], rows[0]);
    const fs::path depth_path = mapping[0]->dir / "depth" / (fs::path(mapping[0]->images[0]).stem().string() + ".exr");
    if (fs::exists(depth_path)) rows[0].push_back(DepthPreview(ReadImage(depth_path)));
  }
  for (Loc360Kind kind : {Loc360Kind::Query360, Loc360Kind::QueryCamera})
    for (const Loc360Sequence* s : scene.Find(kind)) first(s, rows[s->time == TimeOfDay::Day ? 1 : 2]);
  std::vector<std::vector<const Image*>> ptrs(rows.size());
  bool any = false;
  for (size_t r = 0; r < rows.size(); ++r)
    for (const Image& t : rows[r]) ptrs[r].push_back(&t), any = true;
  if (!any) throw std::runtime_error(dataset.string() + ": no images for a contact sheet");
  return MakeContactGrid(ptrs, tile_height);
}

}  // namespace vircam::synth
