// vircam_bench_pose: vircam's absolute-pose solver (host/localize/pose_solver.h: P3P in RANSAC
// with SPRT, local optimisation, adaptive iterations, refinement) against plain OpenGV RANSAC
// (opengv::sac::Ransac + AbsolutePoseSacProblem(KNEIP), its default settings: at most 1000
// iterations, probability 0.99; the same angular threshold, since its default 1.0 accepts every
// point in front of the camera) on the same synthetic correspondences, one process, one thread.
// A third row, OpenGV RANSAC followed by optimize_nonlinear on its inliers, is what a careful
// OpenGV user would do for accuracy.
//
// Data: per query a random pose, `--count` correspondences (default 1000) of the 360Loc cameras
// `360` (4096x2048) and `pinhole` (alternating), 0.5 px noise, 50% and 80% wrong matches; the
// threshold is 3 px converted to an angle per camera. Timing: wall time and this thread's CPU time
// of each solver call (CPU time is what a loaded, shared machine distorts least); the solvers
// alternate query by query.
//
// Usage: vircam_bench_pose [--quick] [--queries N] [--count N] [--seed S]
//   --quick   10 queries per outlier level (default 100)
// Exit status: 0, 1 for a usage error, 2 if vircam's solver misses the accuracy it states
// (median error over 1 cm or 0.05°, or a query outside (0.25 m, 2°)).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <time.h>

#include "engine/core/camera_file.h"
#include "host/localize/pose_solver.h"
#include "host/localize/synthetic.h"
#include "host/metrics/metrics.h"

namespace {

using namespace vircam;
using Clock = std::chrono::steady_clock;

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

struct Stats {
  std::vector<double> ms, cpu_ms, t_err, r_err;
  std::vector<double> iterations;
  int failed = 0;
  int within = 0;  // (0.25 m, 2°)
  void Add(double time_ms, double cpu, const std::optional<Pose>& est, const Pose& gt, int iters) {
    ms.push_back(time_ms);
    cpu_ms.push_back(cpu);
    iterations.push_back(iters);
    if (!est) {
      ++failed;
      t_err.push_back(INFINITY);
      r_err.push_back(INFINITY);
      return;
    }
    const PoseError e = ComputePoseError(gt, *est);
    t_err.push_back(e.translation_m);
    r_err.push_back(e.rotation_deg);
    within += Loc360Thresholds()[0].Contains(e);
  }
  static double Mean(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / double(v.size());
  }
};

Pose RandomPose(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(-10, 10);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return Pose::FromWorldFromCam(q, Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

}  // namespace

int main(int argc, char** argv) {
  int queries = 100, count = 1000;
  uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", argv[i]);
        std::exit(1);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--quick")) queries = 10;
    else if (!std::strcmp(argv[i], "--queries")) queries = std::atoi(next());
    else if (!std::strcmp(argv[i], "--count")) count = std::atoi(next());
    else if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(next(), nullptr, 10);
    else {
      std::fprintf(stderr, "usage: vircam_bench_pose [--quick] [--queries N] [--count N] [--seed S]\n");
      return 1;
    }
  }
  if (queries < 1 || count < 10) {
    std::fprintf(stderr, "--queries must be >= 1 and --count >= 10\n");
    return 1;
  }
  const Camera cams[] = {*CameraPreset("360"), *CameraPreset("pinhole")};
  std::printf("pose bench: %d queries per level, %d correspondences, cameras 360 (%dx%d) / pinhole, 0.5 px noise, threshold 3 px\n\n",
              queries, count, cams[0].width(), cams[0].height());
  std::printf("| outliers | solver | mean ms/query (wall) | median ms (wall) | mean CPU ms | median iterations | median t (mm) | median R (deg) | within (0.25 m, 2 deg) | failed |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  bool ok = true;
  for (double outliers : {0.5, 0.8}) {
    std::mt19937_64 rng(seed);
    Stats ours, plain, plain_refined;
    for (int q = 0; q < queries; ++q) {
      const Camera& cam = cams[q % 2];
      const Pose gt = RandomPose(rng);
      const auto data = MakeSyntheticCorrespondences(
          cam, gt, {.count = count, .outlier_fraction = outliers, .pixel_noise = 0.5, .seed = rng()});
      const double thr = AngularThresholdDeg(cam, 3.0);
      PoseSolverOptions opt;
      opt.threshold_deg = thr;
      opt.seed = uint64_t(q);
      const double c0 = ThreadCpuMs();
      auto t0 = Clock::now();
      const auto a = SolveAbsolutePose(data.bearings_in_cam, data.points_in_world, opt);
      auto t1 = Clock::now();
      const double c1 = ThreadCpuMs();
      const auto b = OpenGvRansac(data.bearings_in_cam, data.points_in_world, thr, false);
      auto t2 = Clock::now();
      const double c2 = ThreadCpuMs();
      const auto c = OpenGvRansac(data.bearings_in_cam, data.points_in_world, thr, true);
      auto t3 = Clock::now();
      const double c3 = ThreadCpuMs();
      auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
      ours.Add(ms(t1 - t0), c1 - c0, a ? std::optional(a->cam_from_world) : std::nullopt, gt, a ? a->iterations : 0);
      plain.Add(ms(t2 - t1), c2 - c1, b ? std::optional(b->cam_from_world) : std::nullopt, gt, b ? b->iterations : 0);
      plain_refined.Add(ms(t3 - t2), c3 - c2, c ? std::optional(c->cam_from_world) : std::nullopt, gt,
                        c ? c->iterations : 0);
    }
    auto row = [&](const char* name, const Stats& s) {
      std::printf("| %.0f%% | %s | %.3f | %.3f | %.3f | %.0f | %.2f | %.4f | %d/%d | %d |\n", outliers * 100, name,
                  Stats::Mean(s.ms), Median(s.ms), Stats::Mean(s.cpu_ms), Median(s.iterations), 1000 * Median(s.t_err), Median(s.r_err), s.within,
                  int(s.ms.size()), s.failed);
    };
    row("vircam SolveAbsolutePose", ours);
    row("OpenGV Ransac (plain)", plain);
    row("OpenGV Ransac + optimize_nonlinear", plain_refined);
    std::printf("| %.0f%% | **speed-up vs plain OpenGV** | **%.1fx** | %.1fx | **%.1fx** | | | | | |\n", outliers * 100,
                Stats::Mean(plain.ms) / Stats::Mean(ours.ms), Median(plain.ms) / Median(ours.ms),
                Stats::Mean(plain.cpu_ms) / Stats::Mean(ours.cpu_ms));
    if (!(Median(ours.t_err) <= 0.01 && Median(ours.r_err) <= 0.05 && ours.within == queries)) ok = false;
  }
  if (!ok) {
    std::fprintf(stderr, "vircam_bench_pose: vircam's solver missed its stated accuracy\n");
    return 2;
  }
  return 0;
}
