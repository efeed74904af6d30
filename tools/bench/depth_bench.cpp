// vircam_bench_depth: ray-mesh depth, vircam's BVH + compute kernel (on whatever Vulkan device is
// chosen; lavapipe here) against Embree 3 (Debian's libembree-dev, on 2 threads, coherent
// 16-ray packets), in one process on one scene: BVH build times, Mrays/s and their ratio, and a
// check that both see the same depth. docs/performance.md has the results and the command.
//
// Scene (procedural, seeded): a box room tessellated into a grid plus spheres of random radii
// standing in it; >= 1 M triangles by default. Rays: 2048 x 1024 equirect from several interior
// poses (random yaw). Embree: rtcIntersect16 on 4 x 4 pixel tiles with
// RTC_INTERSECT_CONTEXT_FLAG_COHERENT and mask = 0xFFFFFFFF (Debian builds Embree with ray masks:
// a mask of 0 misses everything), rows of tiles split between 2 std::threads. vircam: one
// Raycaster::Run for all poses (one submission), the scene uploaded before timing; and the same Run
// with its outputs written into caller memory (RaycastJob::into, imported where the device can:
// no download), to measure what the import removes; and the renderer (shaded RGB + depth of the
// same mesh) with its outputs written in place against downloaded (RendererOptions).
// --variant DIR (repeatable) also times DIR/raycast.spv, a kernel variant compiled with
// glslangValidator, in the same run (each side in turn within every repetition), and checks it too:
// kernel changes compare within one process. Beside the wall time it prints this process's CPU
// time, which moves much less with the shared machine's load.
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <ctime>
#include <vector>

#include "engine/core/bvh.h"
#include "engine/core/mesh.h"
#include "engine/core/rotation.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/ops/raycast.h"
#include "engine/ops/render.h"

using namespace vircam;
using Clock = std::chrono::steady_clock;

namespace {

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// This process's CPU time, every thread (lavapipe's and Embree's included): on a shared machine it
// moves less with other processes' load than the wall time does.
double CpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

std::string LoadAvg() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

struct Config {
  int width = 2048, height = 1024, poses = 4, spheres = 200, rings = 40, segments = 64, room_grid = 100, reps = 3;
  int threads = 2;
  int leaf = BvhBuildOptions{}.max_leaf_size;  // --leaf: BVH variants
  float traversal_cost = BvhBuildOptions{}.traversal_cost;  // --traversal-cost
  std::string device;
  std::vector<std::string> variants;  // --variant DIR: kernels from DIR/raycast.spv, timed beside the built-in one
};

Mesh MakeScene(const Config& c, std::vector<Eigen::Vector3d>& centers) {
  const Eigen::Vector3f lo(-20, -4, -20), hi(20, 4, 20);
  Mesh m = MakeBox(lo, hi, c.room_grid);
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<float> ux(-18, 18), uy(-2.5f, 2.5f), ur(0.3f, 1.5f);
  std::vector<std::pair<Eigen::Vector3f, float>> balls;
  for (int i = 0; i < c.spheres; ++i) {
    const Eigen::Vector3f p(ux(rng), uy(rng), ux(rng));
    const float r = ur(rng);
    balls.push_back({p, r});
    m.Append(MakeUvSphere(p, r, c.rings, c.segments));
  }
  // Interior poses: free points (outside every sphere), fixed seed.
  std::uniform_real_distribution<double> px(-15, 15), py(-2, 2);
  while (int(centers.size()) < c.poses) {
    const Eigen::Vector3f p(float(px(rng)), float(py(rng)), float(px(rng)));
    bool free = true;
    for (const auto& [q, r] : balls) free = free && (p - q).norm() > r + 0.3f;
    if (free) centers.push_back(p.cast<double>());
  }
  return m;
}

// The pixel rays as vircam's kernel computes them (float camera math, float rotation).
struct Rays {
  std::vector<float> dx, dy, dz;
};
Rays EquirectRays(const Camera& cam, const Eigen::Matrix3f& world_from_cam) {
  Rays r;
  const size_t n = size_t(cam.width()) * cam.height();
  r.dx.resize(n), r.dy.resize(n), r.dz.resize(n);
  const auto cp = cam.gpu_params();
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      shared::f32::real3 v;
      shared::f32::equirect_unproject(cp, {x + 0.5f, y + 0.5f}, v);
      const Eigen::Vector3f d = world_from_cam * Eigen::Vector3f(v.x, v.y, v.z);
      const size_t i = size_t(y) * cam.width() + x;
      r.dx[i] = d.x(), r.dy[i] = d.y(), r.dz[i] = d.z();
    }
  return r;
}

// Embree: 4x4 tiles, rtcIntersect16, coherent; rows of tiles interleaved over the threads.
void EmbreeTrace(RTCScene scene, const Rays& rays, const Eigen::Vector3f& org, int w, int h, int threads,
                 std::vector<float>& depth) {
  depth.assign(size_t(w) * h, 0.f);
  std::atomic<int> next_row{0};
  auto work = [&] {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    for (int ty; (ty = next_row.fetch_add(1)) < (h + 3) / 4;) {
      for (int tx = 0; tx < (w + 3) / 4; ++tx) {
        for (int k = 0; k < 16; ++k) {
          const int x = tx * 4 + (k & 3), y = ty * 4 + (k >> 2);
          valid[k] = (x < w && y < h) ? -1 : 0;
          const size_t i = valid[k] ? size_t(y) * w + x : 0;
          rh.ray.org_x[k] = org.x(), rh.ray.org_y[k] = org.y(), rh.ray.org_z[k] = org.z();
          rh.ray.dir_x[k] = rays.dx[i], rh.ray.dir_y[k] = rays.dy[i], rh.ray.dir_z[k] = rays.dz[i];
          rh.ray.tnear[k] = 0.f;
          rh.ray.tfar[k] = INFINITY;
          rh.ray.time[k] = 0.f;
          rh.ray.mask[k] = 0xFFFFFFFFu;
          rh.ray.id[k] = unsigned(k);
          rh.ray.flags[k] = 0;
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, scene, &ctx, &rh);
        for (int k = 0; k < 16; ++k) {
          if (!valid[k]) continue;
          const int x = tx * 4 + (k & 3), y = ty * 4 + (k >> 2);
          depth[size_t(y) * w + x] = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar[k] : 0.f;
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

}  // namespace

int main(int argc, char** argv) {
  Config c;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (a == "--quick") {
      quick = true;
      c.width = 256, c.height = 128, c.poses = 2, c.spheres = 20, c.room_grid = 20, c.reps = 1;
    } else if (a == "--width") {
      c.width = std::stoi(next());
    } else if (a == "--height") {
      c.height = std::stoi(next());
    } else if (a == "--poses") {
      c.poses = std::stoi(next());
    } else if (a == "--spheres") {
      c.spheres = std::stoi(next());
    } else if (a == "--reps") {
      c.reps = std::stoi(next());
    } else if (a == "--device") {
      c.device = next();
    } else if (a == "--leaf") {
      c.leaf = std::stoi(next());
    } else if (a == "--traversal-cost") {
      c.traversal_cost = std::stof(next());
    } else if (a == "--variant") {
      c.variants.push_back(next());
      // VIRCAM_SHADER_DIR falls back to the built-in shader for a file it lacks: a variant
      // folder without raycast.spv would time the built-in kernel twice.
      if (!std::filesystem::is_regular_file(std::filesystem::path(c.variants.back()) / "raycast.spv")) {
        std::fprintf(stderr, "--variant %s: no raycast.spv in that folder\n", c.variants.back().c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr,
                   "usage: vircam_bench_depth [--quick] [--width W] [--height H] [--poses N] [--spheres N] [--reps N] "
                   "[--device D] [--leaf N] [--traversal-cost C] [--variant SHADER_DIR]...\n");
      return 2;
    }
  }
  std::printf("vircam_bench_depth%s: load average %s at start\n", quick ? " --quick" : "", LoadAvg().c_str());
  std::vector<Eigen::Vector3d> centers;
  const Mesh mesh = MakeScene(c, centers);
  std::printf("scene:   box room (grid %d) + %d spheres (%dx%d): %zu triangles, %zu vertices\n", c.room_grid, c.spheres,
              c.rings, c.segments, mesh.triangle_count(), mesh.vertex_count());
  std::printf("rays:    %dx%d equirect x %d interior poses = %.2f Mrays per repetition, best of %d\n", c.width, c.height,
              c.poses, double(c.width) * c.height * c.poses / 1e6, c.reps);

  // ---- Embree ----
  const std::string cfg = "threads=" + std::to_string(c.threads);
  RTCDevice dev = rtcNewDevice(cfg.c_str());
  if (!dev) {
    std::fprintf(stderr, "rtcNewDevice failed\n");
    return 1;
  }
  auto te0 = Clock::now();
  RTCScene escene = rtcNewScene(dev);
  rtcSetSceneBuildQuality(escene, RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertex_count()));
  for (size_t i = 0; i < mesh.vertex_count(); ++i) std::memcpy(vb + 3 * i, mesh.positions[i].data(), 12);
  unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                3 * sizeof(unsigned), mesh.triangle_count()));
  std::memcpy(ib, mesh.triangles.data(), mesh.triangle_count() * 12);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(escene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(escene);
  const double embree_build = Seconds(te0, Clock::now());

  // ---- vircam ----
  auto tv0 = Clock::now();
  const Bvh bvh = BuildBvh(mesh, {.max_leaf_size = c.leaf, .traversal_cost = c.traversal_cost, .threads = c.threads});
  const double vircam_build = Seconds(tv0, Clock::now());
  std::printf("bvh:     %zu nodes (4-wide), %zu triangles, binary depth %d (max leaf %d, traversal cost %g)\n",
              bvh.nodes.size(), bvh.triangles.size(), bvh.depth, c.leaf, double(c.traversal_cost));
  gpu::Context ctx({.device = c.device});
  Raycaster rc(ctx);
  auto tu0 = Clock::now();
  const Raycaster::Scene scene = rc.Upload(bvh);
  const double upload = Seconds(tu0, Clock::now());

  const Camera cam = Camera::Equirect(c.width, c.height);
  std::vector<RaycastJob> jobs;
  std::vector<Rays> rays;
  std::vector<Eigen::Matrix3f> rots;
  for (int p = 0; p < c.poses; ++p) {
    const Mat3 world_from_cam = RotationFromYawPitchRoll(37.0 * p, 0, 0);
    Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
    w.linear() = world_from_cam;
    w.translation() = centers[size_t(p)];
    jobs.push_back({cam, w.inverse()});
    rots.push_back(world_from_cam.cast<float>());
    rays.push_back(EquirectRays(cam, rots.back()));
  }

  rc.Run(scene, std::span(jobs.data(), 1));  // warm-up: the pipeline is compiled on first use
  // --variant: one Raycaster per kernel variant, each compiling DIR/raycast.spv in its warm-up
  // (a Raycaster keeps the pipelines it made, so VIRCAM_SHADER_DIR only matters there).
  std::vector<Raycaster> variant_rc;
  const char* env_dir = std::getenv("VIRCAM_SHADER_DIR");
  const std::string saved_dir = env_dir ? env_dir : "";
  for (const std::string& dir : c.variants) {
    setenv("VIRCAM_SHADER_DIR", dir.c_str(), 1);
    variant_rc.emplace_back(ctx);
    variant_rc.back().Run(scene, std::span(jobs.data(), 1));
  }
  if (env_dir) setenv("VIRCAM_SHADER_DIR", saved_dir.c_str(), 1);
  else unsetenv("VIRCAM_SHADER_DIR");
  // vircam again, its depth, mask and triangle ids written straight into caller memory (page-
  // aligned, reused across repetitions, as a caller's arrays would be): imported where the device
  // has VK_EXT_external_memory_host, so nothing is downloaded. Against the plain Run, which
  // downloads into new arrays, it measures what the import removes.
  const size_t pixels = size_t(c.width) * c.height;
  std::vector<std::unique_ptr<std::byte, decltype(&std::free)>> caller_memory;
  auto caller_span = [&](size_t bytes) {
    const size_t rounded = (bytes + 4095) / 4096 * 4096;
    caller_memory.emplace_back(static_cast<std::byte*>(std::aligned_alloc(4096, rounded)), &std::free);
    std::memset(caller_memory.back().get(), 0, rounded);
    return std::span<std::byte>(caller_memory.back().get(), bytes);
  };
  std::vector<RaycastJob> into_jobs = jobs;
  for (RaycastJob& j : into_jobs) j.into = {caller_span(pixels * 4), caller_span(pixels), caller_span(pixels * 4), {}, {}};
  rc.Run(scene, into_jobs);  // warm-up
  const size_t imports_before = gpu::HostImportsMade();
  double best_into = INFINITY, best_into_cpu = INFINITY;
  // Best of reps; all sides run in turn within each repetition so a change in the machine's load
  // hits them alike.
  const size_t sides = 2 + variant_rc.size();  // Embree, vircam, variants
  std::vector<double> best(sides, INFINITY), best_cpu(sides, INFINITY);
  std::vector<std::vector<float>> edepth(size_t(c.poses));
  std::vector<std::vector<RaycastResult>> vres(sides);
  for (int r = 0; r < c.reps; ++r) {
    for (size_t k = 0; k < sides; ++k) {
      const auto a = Clock::now();
      const double ca = CpuSeconds();
      if (k == 0) {
        for (int p = 0; p < c.poses; ++p)
          EmbreeTrace(escene, rays[size_t(p)], centers[size_t(p)].cast<float>(), c.width, c.height, c.threads,
                      edepth[size_t(p)]);
      } else {
        vres[k] = (k == 1 ? rc : variant_rc[k - 2]).Run(scene, jobs);
      }
      best[k] = std::min(best[k], Seconds(a, Clock::now()));
      best_cpu[k] = std::min(best_cpu[k], CpuSeconds() - ca);
    }
    const auto a = Clock::now();
    const double ca = CpuSeconds();
    rc.Run(scene, into_jobs);
    best_into = std::min(best_into, Seconds(a, Clock::now()));
    best_into_cpu = std::min(best_into_cpu, CpuSeconds() - ca);
  }
  const size_t imports = gpu::HostImportsMade() - imports_before;
  size_t into_differ = 0;  // the in-place depth against the plain Run's, byte for byte
  for (int p = 0; p < c.poses; ++p)
    if (std::memcmp(into_jobs[size_t(p)].into.depth.data(), vres[1][size_t(p)].depth.data.data(), pixels * 4) != 0) ++into_differ;
  const double embree_best = best[0], vircam_best = best[1];
  const double mrays = double(c.width) * c.height * c.poses / 1e6;

  // ---- the renderer's outputs, written in place against downloaded ----
  // The same mesh shaded (one grey material, ambient + a sun casting shadow rays) by two
  // Renderers in turn, from the same poses: RendererOptions::import_host_memory on (depth written
  // into its Image, RGBA words read where they lie when mapped) and off (both downloaded).
  Scene shaded;
  shaded.mesh = mesh;
  shaded.triangle_material.assign(mesh.triangle_count(), 0);
  shaded.materials = {Material{.name = "grey", .base_color = Eigen::Vector4f(0.6f, 0.6f, 0.6f, 1.f)}};
  Light sun;
  sun.direction = Eigen::Vector3f(0.3f, 1.f, 0.2f).normalized();
  shaded.lights = {sun};
  Renderer render_in_place(ctx), render_copied(ctx, {.import_host_memory = false});
  const Renderer::SceneData shaded_in_place = render_in_place.Upload(shaded, bvh);
  const Renderer::SceneData shaded_copied = render_copied.Upload(shaded, bvh);
  std::vector<RenderJob> render_jobs;
  for (const RaycastJob& j : jobs) render_jobs.push_back({j.camera, j.cam_from_world});
  render_in_place.Run(shaded_in_place, std::span(render_jobs.data(), 1));  // warm-up: pipelines
  render_copied.Run(shaded_copied, std::span(render_jobs.data(), 1));
  const size_t render_imports_before = gpu::HostImportsMade();
  double render_best[2] = {INFINITY, INFINITY}, render_best_cpu[2] = {INFINITY, INFINITY};
  std::vector<RenderResult> render_out[2];
  for (int r = 0; r < c.reps; ++r)
    for (int k = 0; k < 2; ++k) {
      const auto a = Clock::now();
      const double ca = CpuSeconds();
      render_out[k] = k == 0 ? render_copied.Run(shaded_copied, render_jobs) : render_in_place.Run(shaded_in_place, render_jobs);
      render_best[k] = std::min(render_best[k], Seconds(a, Clock::now()));
      render_best_cpu[k] = std::min(render_best_cpu[k], CpuSeconds() - ca);
    }
  const size_t render_imports = gpu::HostImportsMade() - render_imports_before;
  int render_differ = 0;  // views whose RGB, mask or depth differ between the two
  for (size_t p = 0; p < render_jobs.size(); ++p)
    render_differ += render_out[0][p].rgb.data != render_out[1][p].rgb.data ||
                     render_out[0][p].mask.data != render_out[1][p].mask.data ||
                     render_out[0][p].depth.data != render_out[1][p].depth.data;

  // Check: the same hits, the same depth (the built-in kernel and every variant).
  struct Agreement {
    size_t disagree = 0, hits = 0, far = 0;
  };
  std::vector<Agreement> agree(sides);
  for (size_t k = 1; k < sides; ++k)
    for (int p = 0; p < c.poses; ++p)
      for (size_t i = 0; i < edepth[size_t(p)].size(); ++i) {
        const float e = edepth[size_t(p)][i], v = vres[k][size_t(p)].depth.ptr<float>()[i];
        if ((e > 0) != (v > 0)) {
          ++agree[k].disagree;
          continue;
        }
        if (e > 0) {
          ++agree[k].hits;
          if (std::abs(e - v) > 1e-4f * e) ++agree[k].far;
        }
      }
  const size_t disagree = agree[1].disagree, hits = agree[1].hits, far = agree[1].far;
  const double total = double(c.width) * c.height * c.poses;

  std::printf("vulkan:  %s (%s)\n", ctx.info().name.c_str(), ctx.info().driver.c_str());
  std::printf("embree:  %d.%d.%d, %s, rtcIntersect16 coherent, %d threads\n", RTC_VERSION_MAJOR, RTC_VERSION_MINOR,
              RTC_VERSION_PATCH, cfg.c_str(), c.threads);
  std::printf("\n%-34s %12s %12s\n", "", "Embree", "vircam");
  std::printf("%-34s %12.3f %12.3f   (vircam: BuildBvh on %d threads; upload %.3f s more)\n", "BVH build s", embree_build,
              vircam_build, c.threads, upload);
  std::printf("%-34s %12.3f %12.3f\n", "trace s (all poses)", embree_best, vircam_best);
  std::printf("%-34s %12.3f %12.3f   (this process, all threads)\n", "trace cpu s", best_cpu[0], best_cpu[1]);
  std::printf("%-34s %12.2f %12.2f\n", "Mrays/s", mrays / embree_best, mrays / vircam_best);
  std::printf("%-34s %25.3fx\n", "vircam / Embree (Mrays/s)", embree_best / vircam_best);
  std::printf("%-34s %25.3fx\n", "vircam / Embree (cpu time)", best_cpu[0] / best_cpu[1]);
  // The kernel writes depth and triangle ids; the mask is made from the ids on the host.
  std::printf("%-34s %12s %12.3f   (cpu %.3f s; %zu of %zu kernel outputs imported, %d of %d depth maps differ from Run's)\n",
              "trace s, outputs in caller memory", "", best_into, best_into_cpu, imports, size_t(2 * c.poses * c.reps),
              int(into_differ), c.poses);
  std::printf("%-34s %12s %12.3f   (cpu %.3f s)\n", "render s, outputs downloaded", "", render_best[0], render_best_cpu[0]);
  std::printf("%-34s %12s %12.3f   (cpu %.3f s; %zu of %zu depth maps imported, %d of %d views differ from the downloaded)\n",
              "render s, outputs in place", "", render_best[1], render_best_cpu[1], render_imports,
              size_t(c.poses * c.reps), render_differ, c.poses);
  for (size_t k = 2; k < sides; ++k) {
    const Agreement& g = agree[k];
    std::printf("variant %s: trace %.3f s (cpu %.3f s), %.2f Mrays/s, %.3fx Embree (cpu %.3fx), %.3fx the built-in "
                "kernel (cpu %.3fx); %zu rays hit in one and not the other, %zu hits differ by > 1e-4\n",
                c.variants[k - 2].c_str(), best[k], best_cpu[k], mrays / best[k], embree_best / best[k],
                best_cpu[0] / best_cpu[k], vircam_best / best[k], best_cpu[1] / best_cpu[k], g.disagree, g.far);
  }
  std::printf("\ncheck: %zu of %.0f rays hit in one and not the other (%.4f%%), %zu of %zu common hits differ by > 1e-4 "
              "relative\n",
              disagree, total, 100.0 * disagree / total, far, hits);
  std::printf("load average %s at the end\n", LoadAvg().c_str());
  rtcReleaseScene(escene);
  rtcReleaseDevice(dev);
  const bool ok = double(disagree) <= 1e-4 * total && double(far) <= 1e-4 * double(hits) && hits > total / 2 &&
                  render_differ == 0;
  if (!ok) {
    std::printf(render_differ ? "-> FAILED: the renderer's in-place and downloaded outputs differ\n"
                              : "-> FAILED: vircam and Embree disagree\n");
    return 2;
  }
  std::printf("-> ok\n");
  return 0;
}
