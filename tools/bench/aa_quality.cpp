// vircam_quality_aa: how well each remap filter renders a minified virtual camera, against a
// ground truth that needs no filter choice (engine/ops/remap_quality.h): PSNR of nearest,
// bilinear, bicubic, Lanczos-3 and aa crops of an analytic pattern's panorama, at 0.5x-8x
// minification, for a pinhole and the 360Loc fisheye3, at the equator, 60 degrees up and at the
// pole; the temporal stability (crops 0.05 degrees apart); and, with --figures DIR, the crops
// side by side with their error maps (docs/images/aa_*.png were made so).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_quality.h"
#include "host/io/contact_sheet.h"
#include "host/io/image_io.h"

namespace {

using namespace vircam;

struct Rot {
  const char* name;
  double yaw, pitch, roll;
};

int Usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--width W] [--quick] [--figures DIR]\n"
               "  --width W      the pattern panorama's width (default 2048; height W/2)\n"
               "  --quick        width 512, fewer cases (a smoke test)\n"
               "  --figures DIR  write aa_comparison.png and aa_error.png there\n"
               "  --figure-camera pinhole|fisheye3, --figure-m M, --figure-view equator|'60 up'|pole\n"
               "                 the figures' case (default pinhole, 4, '60 up')\n",
               argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int width = 2048;
  bool quick = false;
  std::string figures, fig_camera = "pinhole", fig_view = "60 up";
  double fig_m = 4;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--width" && i + 1 < argc) width = std::atoi(argv[++i]);
    else if (a == "--quick") quick = true;
    else if (a == "--figures" && i + 1 < argc) figures = argv[++i];
    else if (a == "--figure-camera" && i + 1 < argc) fig_camera = argv[++i];
    else if (a == "--figure-m" && i + 1 < argc) fig_m = std::atof(argv[++i]);
    else if (a == "--figure-view" && i + 1 < argc) fig_view = argv[++i];
    else return Usage(argv[0]);
  }
  if (quick) width = 512;
  if (width < 64 || width % 64 != 0) {
    std::fprintf(stderr, "--width must be a multiple of 64\n");
    return 2;
  }
  try {
    gpu::Context ctx;
    Remapper remapper(ctx);
    const Image pano = quality::RenderPatternPanorama(width, 4);
    const Camera pano_cam = Camera::Equirect(width, width / 2);
    Remapper::ResidentImage resident = remapper.Upload(pano);
    const std::vector<Remapper::Input> inputs = {{nullptr, pano_cam, &resident}};
    const Interp interps[] = {Interp::Nearest, Interp::Bilinear, Interp::Bicubic, Interp::Lanczos3, Interp::Aa};
    const Rot rots[] = {{"equator", 30, 0, 0}, {"60 up", -100, 60, 0}, {"pole", 10, 90, 0}};
    std::vector<double> ms = quick ? std::vector<double>{1, 4} : std::vector<double>{0.5, 1, 2, 4, 8};

    std::printf("vircam_quality_aa: PSNR (dB, peak 1) against the pattern integrated by 16x16 rays per output pixel\n");
    std::printf("input: %dx%d equirect of the analytic pattern (4x4 samples per pixel), F32; device: %s\n", width,
                width / 2, ctx.info().name.c_str());
    std::printf("m: minification at the crop centre (output pixel / input pixel at the equator)\n\n");
    std::printf("%-9s %4s %-8s %9s | %8s %8s %8s %8s %8s | %9s\n", "camera", "m", "view", "size", "nearest", "bilinear",
                "bicubic", "lanczos3", "aa", "aa-bilin");
    double worst_aa_4 = 1e9, worst_gain_4 = 1e9, worst_loss_1 = -1e9;
    for (const char* cam_name : {"pinhole", "fisheye3"})
      for (double m : ms) {
        if (std::string(cam_name) == "fisheye3" && m < 1) continue;  // 2800 px wide: slow truth, nothing new
        const Camera cam = *quality::EvaluationCamera(cam_name, m, width);
        for (const Rot& r : rots) {
          const Mat3 rot = RotationFromYawPitchRoll(r.yaw, r.pitch, r.roll);
          const quality::Truth truth = quality::RenderPatternTruth(cam, rot, width, 16);
          std::vector<Remapper::Job> jobs;
          for (Interp i : interps) jobs.push_back({0, {cam, rot, i}});
          auto results = remapper.Run(inputs, jobs);
          double psnr[5];
          for (int k = 0; k < 5; ++k) psnr[k] = quality::Psnr(results[k].image, results[k].mask, truth);
          std::printf("%-9s %4.1f %-8s %4dx%-4d | %8.2f %8.2f %8.2f %8.2f %8.2f | %+9.2f\n", cam_name, m, r.name,
                      cam.width(), cam.height(), psnr[0], psnr[1], psnr[2], psnr[3], psnr[4], psnr[4] - psnr[1]);
          if (m == 4) worst_aa_4 = std::min(worst_aa_4, psnr[4]), worst_gain_4 = std::min(worst_gain_4, psnr[4] - psnr[1]);
          if (m <= 1) worst_loss_1 = std::max(worst_loss_1, psnr[1] - psnr[4]);
        }
      }
    std::printf("\ngoals: at 4x, aa >= 35 dB: worst %.2f dB -> %s; aa >= bilinear + 6 dB: worst %+.2f dB -> %s\n",
                worst_aa_4, worst_aa_4 >= 35 ? "met" : "NOT met", worst_gain_4, worst_gain_4 >= 6 ? "met" : "NOT met");
    std::printf("       at m <= 1, aa loses <= 0.5 dB to bilinear: worst loss %.2f dB -> %s\n", worst_loss_1,
                worst_loss_1 <= 0.5 ? "met" : "NOT met");

    // Temporal stability: 6 crops, 0.05 degrees of yaw apart; RMS difference between neighbours.
    std::printf("\ntemporal stability: RMS difference between crops 0.05 deg of yaw apart (mean of 5 pairs)\n");
    std::printf("%-9s %4s %-8s | %8s %8s %8s %8s\n", "camera", "m", "view", "truth", "bilinear", "aa", "bilin/aa");
    for (const char* cam_name : {"pinhole", "fisheye3"})
      for (const Rot& r : {rots[0], rots[2]}) {
        const double m = 4;
        const Camera cam = *quality::EvaluationCamera(cam_name, m, width);
        std::vector<Remapper::Job> jobs;
        std::vector<quality::Truth> truths;
        for (int k = 0; k < 6; ++k) {
          const Mat3 rot = RotationFromYawPitchRoll(r.yaw + 0.05 * k, r.pitch, r.roll);
          jobs.push_back({0, {cam, rot, Interp::Bilinear}});
          jobs.push_back({0, {cam, rot, Interp::Aa}});
          truths.push_back(quality::RenderPatternTruth(cam, rot, width, quick ? 8 : 16));
        }
        auto res = remapper.Run(inputs, jobs);
        double t = 0, b = 0, a = 0;
        for (int k = 0; k < 5; ++k) {
          t += quality::RmsDifference(truths[k].image, truths[k].mask, truths[k + 1].image, truths[k + 1].mask) / 5;
          b += quality::RmsDifference(res[2 * k].image, res[2 * k].mask, res[2 * k + 2].image, res[2 * k + 2].mask) / 5;
          a += quality::RmsDifference(res[2 * k + 1].image, res[2 * k + 1].mask, res[2 * k + 3].image, res[2 * k + 3].mask) / 5;
        }
        std::printf("%-9s %4.1f %-8s | %8.4f %8.4f %8.4f %7.1fx\n", cam_name, m, r.name, t, b, a, b / a);
      }

    if (!figures.empty()) {
      // truth | nearest | bilinear | bicubic | aa, and each one's error |x - truth| x 4.
      std::filesystem::create_directories(figures);
      auto fig_cam = quality::EvaluationCamera(fig_camera, fig_m, width);
      const Rot* fig_rot = nullptr;
      for (const Rot& r : rots)
        if (fig_view == r.name) fig_rot = &r;
      if (!fig_cam || !fig_rot) return Usage(argv[0]);
      const Camera cam = *fig_cam;
      const Mat3 rot = RotationFromYawPitchRoll(fig_rot->yaw, fig_rot->pitch, fig_rot->roll);
      const quality::Truth truth = quality::RenderPatternTruth(cam, rot, width, 16);
      std::vector<Remapper::Job> jobs;
      for (Interp i : {Interp::Nearest, Interp::Bilinear, Interp::Bicubic, Interp::Aa}) jobs.push_back({0, {cam, rot, i}});
      auto res = remapper.Run(inputs, jobs);
      std::vector<Image> errors;
      for (const RemapResult& r : res) {
        Image e(cam.width(), cam.height(), 1, PixelType::F32);
        for (int y = 0; y < cam.height(); ++y)
          for (int x = 0; x < cam.width(); ++x)
            e.at<float>(x, y, 0) = std::min(1.0f, 4 * std::abs(r.image.at<float>(x, y, 0) - truth.image.at<float>(x, y, 0)));
        errors.push_back(std::move(e));
      }
      const Image* crops[] = {&truth.image, &res[0].image, &res[1].image, &res[2].image, &res[3].image};
      const Image* errs[] = {&errors[0], &errors[1], &errors[2], &errors[3]};
      WriteImage(std::filesystem::path(figures) / "aa_comparison.png", MakeContactSheet(crops, 256, 8));
      WriteImage(std::filesystem::path(figures) / "aa_error.png", MakeContactSheet(errs, 256, 8));
      std::printf("\nwrote %s/aa_comparison.png (truth, nearest, bilinear, bicubic, aa) and aa_error.png (|error| x 4)\n",
                  figures.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vircam_quality_aa: %s\n", e.what());
    return 1;
  }
  return 0;
}
