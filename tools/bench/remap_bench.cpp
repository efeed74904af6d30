// vircam_bench_remap: vircam's remap (engine/ops/remap.h, on the Vulkan device) against OpenCV's
// cv::remap, in one process, on one machine, and the ratio of the two.
//
// Input: a 4096x2048 8-bit RGB equirect. Outputs: the camera presets `pinhole` (1920x1200) and
// `fisheye3` (Double Sphere 1280x1024, fov 195; docs/cameras.md). Bilinear everywhere.
//   (a) a new rotation every frame: OpenCV rebuilds its map every frame (vircam's camera math on the
//       CPU, 2 threads through cv::parallel_for_) and then runs cv::remap; vircam runs Remapper::Run.
//   (b) a fixed rotation: OpenCV's map is built once, untimed, and used as CV_16SC2 fixed point
//       (OpenCV's fastest path) and as CV_32FC2; vircam runs the same Run every frame, without and
//       with a remap plan (Remapper::MakePlan, made once, untimed, as OpenCV's map is).
// vircam's time is the whole Run call: upload of the input, compute, download of the output into a
// new Image (OpenCV writes into a cv::Mat it reuses). The API has no resident-input path yet, so
// "input already on the device" is not timed; --profile estimates it as Run - upload.
// OpenCV samples with BORDER_CONSTANT: its BORDER_WRAP would wrap rows across the poles
// (row -1 -> row H-1), which is wrong for an equirect; so OpenCV's output is black-blended in the
// last half pixel at the seam and at the poles, where vircam wraps. The correctness check excludes
// those pixels.
// Timing: median wall time per frame after warm-up, the variants of a case interleaved frame by
// frame; beside it this process's CPU time and the share of the machine other processes took.
//
// Usage: vircam_bench_remap [--quick] [--frames N] [--warmup N] [--input PATH] [--device NAME]
//                           [--map-precision f32|f64] [--profile] [--aa]
//   --quick          3 frames after 1 warm-up (default: 20 after 2)
//   --input          an equirect image (default: assets/panoramas/apollo17_equirect.png), made
//                    8-bit RGB with cv::cvtColor and 4096x2048 with cv::resize (INTER_CUBIC);
//                    `procedural` for a smooth synthetic RGB texture (also used if there is no
//                    default panorama)
//   --map-precision  the float type of OpenCV's map builder (default f32, the faster)
//   --profile        vircam only: Run's phases (upload, compute, download) and its variants
//   --aa             instead: what --interp aa costs next to bilinear and next to pre-blurring the
//                    panorama with OpenCV, and the PSNR each reaches (with --quick: 1024 wide)
// Exit status: 0, or 1 for a usage or runtime error, 2 if vircam's output disagrees with OpenCV's
// (PSNR below 35 dB away from the seam and the poles).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/core/camera.h"
#include "engine/core/camera_file.h"
#include "engine/core/image.h"
#include "engine/core/rotation.h"
#include "engine/core/shared_math.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_quality.h"
#include "host/io/image_io.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kInputWidth = 4096;
constexpr int kInputHeight = 2048;
constexpr double kMinPsnrDb = 35.0;

struct Options {
  int frames = 20;
  int warmup = 2;
  std::string input;   // "" -> the default panorama if there is one, else a procedural texture
  std::string device;  // ContextOptions::device
  bool map_double = false;
  bool profile = false;  // vircam only: Run's phases and variants, instead of the comparison
  bool aa = false;       // the antialiasing cost and quality section, instead of the comparison
  bool quick = false;
};

[[noreturn]] void Usage(const std::string& error) {
  std::fprintf(stderr,
               "%s%susage: vircam_bench_remap [--quick] [--frames N] [--warmup N] [--input PATH]\n"
               "                          [--device NAME] [--map-precision f32|f64] [--profile] [--aa]\n",
               error.c_str(), error.empty() ? "" : "\n");
  std::exit(error.empty() ? 0 : 1);
}

Options ParseOptions(int argc, char** argv) {
  Options o;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) Usage(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  auto count = [&](int& i, int min) {
    std::string flag = argv[i], v = value(i);
    char* end = nullptr;
    long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || n < min || n > 100000)
      Usage(flag + " must be an integer >= " + std::to_string(min) + " (got '" + v + "')");
    return int(n);
  };
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--quick") o.frames = 3, o.warmup = 1, o.quick = true;
    else if (a == "--aa") o.aa = true;
    else if (a == "--frames") o.frames = count(i, 1);
    else if (a == "--warmup") o.warmup = count(i, 0);
    else if (a == "--input") o.input = value(i);
    else if (a == "--profile") o.profile = true;
    else if (a == "--device") o.device = value(i);
    else if (a == "--map-precision") {
      std::string p = value(i);
      if (p != "f32" && p != "f64") Usage("--map-precision must be f32 or f64 (got '" + p + "')");
      o.map_double = p == "f64";
    } else if (a == "--help" || a == "-h") Usage("");
    else Usage("unknown argument '" + a + "'");
  }
  return o;
}

// ---- the input panorama ----

// A smooth, deterministic RGB texture over (lon, lat), periodic in longitude: sinusoids with
// wavelengths of about 40 to 400 pixels, a different mix per channel.
cv::Mat ProceduralEquirect() {
  cv::Mat m(kInputHeight, kInputWidth, CV_8UC3);
  cv::parallel_for_(cv::Range(0, kInputHeight), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const double lat = (0.5 - (y + 0.5) / kInputHeight) * M_PI;
      auto* row = m.ptr<cv::Vec3b>(y);
      for (int x = 0; x < kInputWidth; ++x) {
        const double lon = ((x + 0.5) / kInputWidth - 0.5) * 2 * M_PI;
        for (int c = 0; c < 3; ++c) {
          const double v = 128 + 55 * std::sin((11 + 7 * c) * lon + 3 * std::sin((5 + c) * lat)) +
                           45 * std::cos((17 + 5 * c) * lat + std::cos((3 + 2 * c) * lon)) +
                           20 * std::sin(97 * lon + 61 * lat + c);
          row[x][c] = cv::saturate_cast<uchar>(v);
        }
      }
    }
  });
  return m;
}

std::optional<fs::path> DefaultPanorama() {
  for (fs::path p : {fs::path(VIRCAM_SOURCE_DIR) / "assets/panoramas/apollo17_equirect.png"})
    if (fs::exists(p)) return fs::weakly_canonical(p);
  return std::nullopt;
}

// The input as a 4096x2048 8-bit RGB equirect, and a line saying where it came from.
std::pair<cv::Mat, std::string> LoadInput(const Options& o) {
  if (o.input == "procedural") return {ProceduralEquirect(), "procedural RGB texture (--input procedural)"};
  std::optional<fs::path> path = o.input.empty() ? DefaultPanorama() : std::optional<fs::path>(o.input);
  if (!path) return {ProceduralEquirect(), "procedural RGB texture (no panorama found)"};
  Image img = ReadImage(*path);
  if (img.type != PixelType::U8) img = ConvertPixelType(img, PixelType::U8);
  const int type = CV_MAKETYPE(CV_8U, img.channels);
  cv::Mat file(img.height, img.width, type, img.data.data());
  cv::Mat rgb;
  switch (img.channels) {
    case 1: cv::cvtColor(file, rgb, cv::COLOR_GRAY2RGB); break;
    case 2: {  // gray + alpha: keep the gray
      cv::Mat gray;
      cv::extractChannel(file, gray, 0);
      cv::cvtColor(gray, rgb, cv::COLOR_GRAY2RGB);
      break;
    }
    case 3: rgb = file.clone(); break;
    default: cv::cvtColor(file, rgb, cv::COLOR_RGBA2RGB); break;
  }
  cv::Mat out;
  if (rgb.cols == kInputWidth && rgb.rows == kInputHeight) out = rgb;
  else cv::resize(rgb, out, cv::Size(kInputWidth, kInputHeight), 0, 0, cv::INTER_CUBIC);
  return {out, path->string() + " (" + std::to_string(img.width) + "x" + std::to_string(img.height) + "x" +
                   std::to_string(img.channels) + ", converted to RGB and resized with cv::resize INTER_CUBIC)"};
}

Image ToImage(const cv::Mat& m) {
  Image img(m.cols, m.rows, m.channels(), PixelType::U8);
  CV_Assert(m.isContinuous() && m.depth() == CV_8U);
  std::memcpy(img.data.data(), m.data, img.byte_size());
  return img;
}

cv::Mat AsMat(const Image& img) {  // a view, no copy
  return cv::Mat(img.height, img.width, CV_MAKETYPE(CV_8U, img.channels), const_cast<std::byte*>(img.data.data()));
}

// ---- OpenCV's map, built with vircam's camera math ----

// map(y, x) = the input pixel that output pixel (x, y) samples, in OpenCV's convention (pixel
// centres at integers: vircam's coordinate minus 0.5); (-1000, -1000), which samples only the
// constant border, where the output camera or the input camera does not see the ray.
// P is shared::f32::CameraParams or shared::f64::CameraParams; the model functions are found by
// argument-dependent lookup in P's namespace. The output model is chosen once per image by the
// caller, so the loop is straight-line code for one model pair.
template <class P, class Unproject>
void BuildMapRows(const P& dst, const P& src, const Mat3& input_from_output, cv::Mat& map, Unproject unproject) {
  using T = decltype(P::fx);
  using V2 = shared::Vec2<T>;
  using V3 = shared::Vec3<T>;
  T r[9];
  for (int i = 0; i < 9; ++i) r[i] = T(input_from_output(i / 3, i % 3));
  cv::parallel_for_(cv::Range(0, dst.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      auto* m = map.ptr<cv::Vec2f>(y);
      for (int x = 0; x < dst.width; ++x) {
        V3 ray;
        V2 px;
        bool ok = unproject(dst, V2(T(x) + T(0.5), T(y) + T(0.5)), ray);
        const V3 q(r[0] * ray.x + r[1] * ray.y + r[2] * ray.z, r[3] * ray.x + r[4] * ray.y + r[5] * ray.z,
                   r[6] * ray.x + r[7] * ray.y + r[8] * ray.z);
        ok = equirect_project(src, q, px) && ok;
        m[x] = ok ? cv::Vec2f(float(px.x - T(0.5)), float(px.y - T(0.5))) : cv::Vec2f(-1000.f, -1000.f);
      }
    }
  });
}

template <class P>
void BuildMapWith(const P& dst, const P& src, const Mat3& input_from_output, cv::Mat& map) {
  switch (dst.model) {
    case CAM_PINHOLE:
      return BuildMapRows(dst, src, input_from_output, map,
                          [](const P& c, auto px, auto& ray) { return pinhole_unproject(c, px, ray); });
    case CAM_DOUBLE_SPHERE:
      return BuildMapRows(dst, src, input_from_output, map,
                          [](const P& c, auto px, auto& ray) { return ds_unproject(c, px, ray); });
  }
  throw std::invalid_argument("the benchmark's map builder knows pinhole and double_sphere outputs only");
}

void BuildMap(const Camera& in_cam, const RemapOutput& out, bool map_double, cv::Mat& map) {
  if (!in_cam.is_equirect()) throw std::invalid_argument("the benchmark's input must be an equirect");
  map.create(out.camera.height(), out.camera.width(), CV_32FC2);
  if (map_double) BuildMapWith(out.camera.params(), in_cam.params(), out.input_from_output, map);
  else BuildMapWith(out.camera.gpu_params(), in_cam.gpu_params(), out.input_from_output, map);
}

// ---- timing ----
// Wall time is what a user waits for. The process's CPU time (all threads, lavapipe's included) is
// printed beside it: on a machine that others share it moves much less than wall time does.
// The variants of one case run interleaved, frame by frame, so that a change in the machine's
// load hits all of them alike.

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double CpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Timing {
  double wall_ms = 0;  // median per call
  double cpu_ms = 0;   // median per call
};

// The machine's CPU time (all CPUs, from /proc/stat) and this process's, to tell how much of the
// machine other processes took while something was timed.
struct MachineSample {
  double busy_ms = 0, total_ms = 0, own_ms = 0;
};

MachineSample SampleMachine() {
  MachineSample m;
  m.own_ms = CpuMs();
  std::FILE* f = std::fopen("/proc/stat", "r");
  if (!f) return m;
  unsigned long long v[8] = {};  // user nice system idle iowait irq softirq steal
  const int n = std::fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                            &v[6], &v[7]);
  std::fclose(f);
  if (n != 8) return m;
  const double tick_ms = 1e3 / double(sysconf(_SC_CLK_TCK));
  m.busy_ms = double(v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) * tick_ms;
  m.total_ms = m.busy_ms + double(v[3] + v[4]) * tick_ms;
  return m;
}

// Percent of the machine's CPU time that other processes used between two samples.
double OthersPercent(const MachineSample& a, const MachineSample& b) {
  const double total = b.total_ms - a.total_ms;
  if (total <= 0) return 0;
  return std::max(0.0, (b.busy_ms - a.busy_ms) - (b.own_ms - a.own_ms)) / total * 100;
}

// Each f(frame) called `warmup` times untimed, then `frames` times timed, interleaved with the
// others; medians per function. `others_percent`, if given, receives OthersPercent over the timed
// calls.
std::vector<Timing> TimeInterleaved(const Options& o, const std::vector<std::function<void(int)>>& fs,
                                    double* others_percent = nullptr) {
  for (int i = 0; i < o.warmup; ++i)
    for (const auto& f : fs) f(i);
  std::vector<std::vector<double>> wall(fs.size()), cpu(fs.size());
  const MachineSample m0 = SampleMachine();
  for (int i = 0; i < o.frames; ++i)
    for (size_t k = 0; k < fs.size(); ++k) {
      const double c0 = CpuMs();
      const auto t0 = Clock::now();
      fs[k](o.warmup + i);
      wall[k].push_back(Ms(Clock::now() - t0));
      cpu[k].push_back(CpuMs() - c0);
    }
  if (others_percent) *others_percent = OthersPercent(m0, SampleMachine());
  std::vector<Timing> r;
  for (size_t k = 0; k < fs.size(); ++k) r.push_back({Median(wall[k]), Median(cpu[k])});
  return r;
}

std::string LoadAverage() {
  std::FILE* f = std::fopen("/proc/loadavg", "r");
  if (!f) return "unknown";
  char buf[128] = {};
  const bool ok = std::fgets(buf, sizeof buf, f) != nullptr;
  std::fclose(f);
  std::string s = ok ? buf : "unknown";
  return s.substr(0, s.find(' ', s.find(' ', s.find(' ') + 1) + 1));  // the 1, 5 and 15 minute loads
}

// A different, deterministic orientation for every frame, over the whole sphere of yaws and a wide
// range of pitches (so that outputs cross the seam and look at the poles).
Mat3 RotationForFrame(int frame) {
  return RotationFromYawPitchRoll(std::fmod(37.3 * frame, 360.0) - 180.0, 70.0 * std::sin(0.7 * frame + 0.3),
                                  20.0 * std::sin(1.3 * frame));
}

// ---- correctness: vircam vs OpenCV on one frame ----

struct Agreement {
  double psnr_interior = 0;  // where vircam's mask is set and OpenCV's taps are all inside
  double psnr_all = 0;       // where vircam's mask is set (includes the seam and the poles)
  int max_abs_interior = 0;
  double interior_fraction = 0;   // of vircam's valid pixels
  long mask_disagreements = 0;    // vircam's mask vs the map's validity
};

double Psnr(double sq_sum, long n) {
  if (n == 0) return 0;
  const double mse = sq_sum / double(n);
  return mse == 0 ? 99.0 : 10 * std::log10(255.0 * 255.0 / mse);
}

Agreement Compare(const cv::Mat& vircam_rgb, const cv::Mat& vircam_mask, const cv::Mat& opencv_rgb,
                  const cv::Mat& map) {
  Agreement a;
  double sq_in = 0, sq_all = 0;
  long n_in = 0, n_all = 0;
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) {
      const cv::Vec2f m = map.at<cv::Vec2f>(y, x);
      const bool map_valid = m[0] > -999.f;
      const bool valid = vircam_mask.at<uchar>(y, x) != 0;
      if (valid != map_valid) ++a.mask_disagreements;
      if (!valid || !map_valid) continue;
      const bool interior = m[0] >= 0 && m[1] >= 0 && m[0] <= kInputWidth - 1 && m[1] <= kInputHeight - 1;
      const cv::Vec3b p = vircam_rgb.at<cv::Vec3b>(y, x), q = opencv_rgb.at<cv::Vec3b>(y, x);
      double s = 0;
      int mx = 0;
      for (int c = 0; c < 3; ++c) {
        const int d = int(p[c]) - int(q[c]);
        s += d * d;
        mx = std::max(mx, std::abs(d));
      }
      sq_all += s, n_all += 3;
      if (interior) sq_in += s, n_in += 3, a.max_abs_interior = std::max(a.max_abs_interior, mx);
    }
  a.psnr_interior = Psnr(sq_in, n_in);
  a.psnr_all = Psnr(sq_all, n_all);
  a.interior_fraction = n_all ? double(n_in) / double(n_all) : 0;
  return a;
}

// ---- the cases ----

struct OutputCase {
  std::string name;
  Camera camera;
};

// A camera preset (engine/core/camera_file.h, docs/cameras.md), named with its size.
OutputCase Preset(std::string_view name) {
  std::optional<Camera> c = CameraPreset(name);
  if (!c) throw std::runtime_error("no camera preset named " + std::string(name));
  return {std::string(name) + " " + std::to_string(c->width()) + "x" + std::to_string(c->height()), *c};
}

struct Row {
  std::string name;
  Timing opencv, vircam;
  long pixels = 0;
  double others_percent = 0;
};

void PrintTable(const std::vector<Row>& rows) {
  std::printf("\n%-46s %9s %8s %9s %8s %8s | %8s %8s %7s\n", "case (bilinear; 4096x2048 RGB8 equirect in)", "OpenCV",
              "OpenCV", "vircam", "vircam", "vircam/", "OpenCV", "vircam", "others");
  std::printf("%-46s %9s %8s %9s %8s %8s | %8s %8s %7s\n", "", "ms/frame", "Mpix/s", "ms/frame", "Mpix/s", "OpenCV",
              "cpu ms", "cpu ms", "%cpu");
  for (const Row& r : rows) {
    const double mp = double(r.pixels) / 1e6;
    std::printf("%-46s %9.2f %8.1f %9.2f %8.1f %7.2fx | %8.1f %8.1f %7.0f\n", r.name.c_str(), r.opencv.wall_ms,
                mp / (r.opencv.wall_ms / 1e3), r.vircam.wall_ms, mp / (r.vircam.wall_ms / 1e3),
                r.opencv.wall_ms / r.vircam.wall_ms, r.opencv.cpu_ms, r.vircam.cpu_ms, r.others_percent);
  }
  std::printf("vircam/OpenCV: speed ratio, wall time (> 1: vircam is faster). cpu ms: this process's CPU time per\n"
              "frame, all threads. others %%cpu: share of the machine's CPU time that other processes used while\n"
              "the case was timed (0 on a quiet machine; the numbers of a case with a high share are not reliable).\n");
}

Mat3 Fixed() { return RotationForFrame(0); }

// --profile: where vircam's time goes, measured from outside Remapper::Run. The transfer phases
// repeat the calls that Run makes for them (a device-local buffer created, then written or read
// through gpu::UploadToBuffer / gpu::DownloadFromBuffer); compute is what is left of Run.
void Profile(const Options& o, gpu::Context& context, Remapper& remapper, const Image& input, const Camera& in_cam,
             const std::vector<OutputCase>& outputs) {
  Remapper::Input vin{&input, in_cam};
  auto run = [&](const RemapOutput& out, bool want_mask) {
    Remapper::Job job{0, out, want_mask};
    remapper.Run(std::span(&vin, 1), std::span(&job, 1));
  };
  auto transfer = [&](size_t bytes, bool upload) {
    gpu::Buffer b(context, {.size = (bytes + 3) / 4 * 4, .usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                            .memory = gpu::MemoryUsage::DeviceLocal, .name = "profile"});
    if (upload) {
      gpu::UploadToBuffer(context, b, std::span(input.data).first(bytes));
    } else {
      std::vector<std::byte> out(b.size());
      gpu::DownloadFromBuffer(context, b, out);
    }
  };
  std::printf("\nvircam phases, fixed rotation (median wall ms; cpu ms in brackets); compute = Run - upload - download\n");
  std::printf("%-22s %15s %8s %8s %8s %8s | %15s %15s %15s %7s\n", "output", "Run", "upload", "download",
              "compute", "Mpix/s", "nearest", "bicubic", "with mask", "others");
  for (const OutputCase& oc : outputs) {
    const long pixels = long(oc.camera.width()) * oc.camera.height();
    const RemapOutput bilinear{oc.camera, Fixed(), Interp::Bilinear};
    const RemapOutput nearest{oc.camera, Fixed(), Interp::Nearest};
    const RemapOutput bicubic{oc.camera, Fixed(), Interp::Bicubic};
    double others = 0;
    const std::vector<Timing> t = TimeInterleaved(o, {
        [&](int) { run(bilinear, false); },
        [&](int) { transfer(input.byte_size(), true); },
        [&](int) { transfer(size_t(pixels) * input.pixel_bytes(), false); },
        [&](int) { run(nearest, false); },
        [&](int) { run(bicubic, false); },
        [&](int) { run(bilinear, true); },
    }, &others);
    const double compute = t[0].wall_ms - t[1].wall_ms - t[2].wall_ms;
    auto both = [](const Timing& x) {
      char b[32];
      std::snprintf(b, sizeof b, "%.2f (%.1f)", x.wall_ms, x.cpu_ms);
      return std::string(b);
    };
    std::printf("%-22s %15s %8.2f %8.2f %8.2f %8.1f | %15s %15s %15s %6.0f%%\n", oc.name.c_str(),
                both(t[0]).c_str(), t[1].wall_ms, t[2].wall_ms, compute, pixels / 1e3 / compute, both(t[3]).c_str(),
                both(t[4]).c_str(), both(t[5]).c_str(), others);
  }
}


// ---- --aa: what antialiasing costs, and what it buys ----
// On a panorama of the analytic pattern of engine/ops/remap_quality.h (4096x2048, 8-bit RGB, the
// pattern in every channel), at a fixed rotation: vircam bilinear and aa (input resident; the
// pyramid is built by the first aa Run, timed apart), and a user's cheapest alternative with
// OpenCV: pre-blur the panorama (cv::GaussianBlur, once per panorama) then cv::remap bilinear
// with a prebuilt CV_16SC2 map. Each one's PSNR against the pattern integrated over each output
// pixel (16x16 rays). OpenCV's blur gets its best sigma from a few (by PSNR), to give it its best.
int AaSection(const Options& o, gpu::Context& context, Remapper& remapper) {
  const int width = o.quick ? 1024 : kInputWidth;
  const Camera in_cam = Camera::Equirect(width, width / 2);
  const Image pattern = quality::RenderPatternPanorama(width, o.quick ? 2 : 4);
  Image input(width, width / 2, 3, PixelType::U8);
  for (size_t i = 0; i < size_t(width) * (width / 2); ++i)
    for (int c = 0; c < 3; ++c)
      input.ptr<uint8_t>()[3 * i + c] = uint8_t(std::lround(std::clamp(pattern.ptr<float>()[i] * 255.0f, 0.0f, 255.0f)));
  const cv::Mat input_mat = AsMat(input);
  std::printf("vircam_bench_remap --aa: median of %d frame(s) per case, after %d warm-up; variants interleaved\n",
              o.frames, o.warmup);
  std::printf("input:   %dx%d RGB8 equirect of the analytic pattern (engine/ops/remap_quality.h)\n", width, width / 2);
  std::printf("vulkan:  %s (%s; %s)\n", context.info().name.c_str(), context.info().type_name.c_str(),
              context.info().driver.c_str());
  std::printf("opencv:  %s, cv::getNumThreads()=%d\ncpu:     load average %s at start\n\n", CV_VERSION,
              cv::getNumThreads(), LoadAverage().c_str());

  std::vector<std::pair<std::string, Camera>> cases;
  if (!o.quick) {
    const Camera preset = *CameraPreset("fisheye3");
    cases.push_back({"fisheye3 1280x1024 (preset)", preset});
  }
  for (const char* name : {"fisheye3", "pinhole"}) {
    const Camera c = *quality::EvaluationCamera(name, 4, width);
    cases.push_back({std::string(name) + " " + std::to_string(c.width()) + "x" + std::to_string(c.height()) + " at 4x", c});
  }
  const Mat3 rot = RotationFromYawPitchRoll(30, 40, 0);
  Remapper::ResidentImage resident = remapper.Upload(input);
  const Remapper::Input vin{nullptr, in_cam, &resident};
  auto run = [&](const Camera& cam, Interp interp) {
    Remapper::Job job{0, {cam, rot, interp}, true};
    return std::move(remapper.Run(std::span(&vin, 1), std::span(&job, 1)).front());
  };
  auto psnr = [](const cv::Mat& rgb, const Image& mask, const quality::Truth& truth) {
    Image gray(rgb.cols, rgb.rows, 1, PixelType::U8);
    for (int y = 0; y < rgb.rows; ++y)
      for (int x = 0; x < rgb.cols; ++x) gray.at<uint8_t>(x, y, 0) = rgb.at<cv::Vec3b>(y, x)[0];
    return quality::Psnr(gray, mask, truth);
  };

  // The pyramid: built once per resident input, by the first aa job that reads it.
  const auto t0 = Clock::now();
  run(cases.front().second, Interp::Aa);
  const double first_aa_ms = Ms(Clock::now() - t0);

  std::printf("%-30s | %9s %9s %7s | %9s %9s %9s | %7s %7s %7s %7s %5s %6s\n", "case (fixed rotation 30,40,0)",
              "bilinear", "aa", "aa/bil", "cv remap", "cv blur", "blur+map", "bil dB", "aa dB", "cv dB", "blur dB",
              "sigma", "others");
  std::printf("%-30s | %9s %9s %7s | %9s %9s %9s |\n", "", "ms", "ms", "", "ms", "ms", "ms");
  for (const auto& [name, cam] : cases) {
    const double m_centre = 2 * 3.14159265358979323846 / width;  // radians per input pixel at the equator
    const Vec3 r0 = *cam.unproject({cam.width() / 2.0, cam.height() / 2.0});
    const Vec3 r1 = *cam.unproject({cam.width() / 2.0 + 1, cam.height() / 2.0});
    const double m = std::acos(std::clamp(r0.dot(r1), -1.0, 1.0)) / m_centre;
    const quality::Truth truth = quality::RenderPatternTruth(cam, rot, width, 16);
    cv::Mat map, map16, map16_frac, dst(cam.height(), cam.width(), CV_8UC3), blurred;
    BuildMap(in_cam, {cam, rot, Interp::Bilinear}, false, map);
    cv::convertMaps(map, cv::noArray(), map16, map16_frac, CV_16SC2);
    const RemapResult bil = run(cam, Interp::Bilinear), aa = run(cam, Interp::Aa);
    const double bil_db = quality::Psnr(ConvertChannels(bil.image, 1), bil.mask, truth);
    const double aa_db = quality::Psnr(ConvertChannels(aa.image, 1), aa.mask, truth);
    cv::remap(input_mat, dst, map16, map16_frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    const double cv_db = psnr(dst, bil.mask, truth);
    double best_db = -1, best_sigma = 0;
    for (double k : {0.1, 0.2, 0.3, 0.45, 0.6}) {
      cv::GaussianBlur(input_mat, blurred, cv::Size(0, 0), k * m);
      cv::remap(blurred, dst, map16, map16_frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      const double db = psnr(dst, bil.mask, truth);
      if (db > best_db) best_db = db, best_sigma = k * m;
    }
    double others = 0;
    const std::vector<Timing> t = TimeInterleaved(o, {
        [&](int) { run(cam, Interp::Bilinear); },
        [&](int) { run(cam, Interp::Aa); },
        [&](int) { cv::remap(input_mat, dst, map16, map16_frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT); },
        [&](int) { cv::GaussianBlur(input_mat, blurred, cv::Size(0, 0), best_sigma); },
    }, &others);
    std::printf("%-30s | %9.2f %9.2f %6.2fx | %9.2f %9.2f %9.2f | %7.2f %7.2f %7.2f %7.2f %5.2f %5.0f%%\n", name.c_str(),
                t[0].wall_ms, t[1].wall_ms, t[1].wall_ms / t[0].wall_ms, t[2].wall_ms, t[3].wall_ms,
                t[2].wall_ms + t[3].wall_ms, bil_db, aa_db, cv_db, best_db, best_sigma, others);
    std::printf("%-30s   (m = %.2f at the centre; cpu ms: bilinear %.1f, aa %.1f, cv remap %.1f, cv blur %.1f)\n", "",
                m, t[0].cpu_ms, t[1].cpu_ms, t[2].cpu_ms, t[3].cpu_ms);
  }
  std::printf("\nfirst aa Run on the resident input (creates the mip and aa pipelines, builds the pyramid once, crops): %.2f ms\n", first_aa_ms);
  std::printf("bilinear, aa: vircam, input resident, with the mask. cv remap: cv::remap INTER_LINEAR, prebuilt\n"
              "CV_16SC2 map, the panorama as is. cv blur: cv::GaussianBlur of the whole panorama at the sigma (input\n"
              "pixels) that gave OpenCV its best PSNR, paid once per panorama; blur+map: both, a new panorama per crop.\n"
              "dB: PSNR against the pattern integrated over each output pixel (16x16 rays), valid pixels.\n");
  std::printf("load average %s at the end\n", LoadAverage().c_str());
  return 0;
}

int Run(const Options& o) {
  cv::setNumThreads(2);
  auto [input_mat, input_source] = LoadInput(o);
  const Image input = ToImage(input_mat);
  const Camera in_cam = Camera::Equirect(kInputWidth, kInputHeight);

  gpu::ContextOptions context_options;
  context_options.device = o.device;
  gpu::Context context(context_options);
  // Without automatic plans: the rows "without plans" time the direct kernel even where a variant
  // repeats a view; the plan rows use explicit plans (Remapper::MakePlan).
  RemapperOptions direct_only;
  direct_only.plan_cache_bytes = 0;
  Remapper remapper(context, direct_only);
  const char* lp = std::getenv("LP_NUM_THREADS");
  const char* shader_dir = std::getenv("VIRCAM_SHADER_DIR");
  std::printf("vircam_bench_remap: median of %d frame(s) per case, after %d warm-up; variants interleaved\n", o.frames,
              o.warmup);
  std::printf("input:   %s\n", input_source.c_str());
  std::printf("vulkan:  %s (%s; %s); LP_NUM_THREADS=%s%s%s\n", context.info().name.c_str(),
              context.info().type_name.c_str(), context.info().driver.c_str(), lp ? lp : "(unset)",
              shader_dir ? "; VIRCAM_SHADER_DIR=" : "", shader_dir ? shader_dir : "");
  std::printf("opencv:  %s, cv::getNumThreads()=%d, IPP %s; its maps are built with vircam's %s camera math\n",
              CV_VERSION, cv::getNumThreads(), cv::ipp::useIPP() ? "on" : "off", o.map_double ? "double" : "float");
  std::printf("cpu:     %u hardware threads; load average %s at start\n", std::thread::hardware_concurrency(),
              LoadAverage().c_str());

  const std::vector<OutputCase> outputs = {Preset("pinhole"), Preset("fisheye3")};
  if (o.aa) return AaSection(o, context, remapper);
  if (o.profile) {
    Profile(o, context, remapper, input, in_cam, outputs);
    std::printf("load average %s at the end\n", LoadAverage().c_str());
    return 0;
  }

  Remapper::Input vin{&input, in_cam};
  // The same panorama kept on the device (Remapper::Upload): no upload in the timed calls.
  const Remapper::ResidentImage resident = remapper.Upload(input);
  const Remapper::Input vin_resident{nullptr, in_cam, &resident};
  auto vircam_run = [&](const RemapOutput& out, bool want_mask, bool use_resident = false) {
    Remapper::Job job{0, out, want_mask};
    std::vector<RemapResult> r = remapper.Run(std::span(use_resident ? &vin_resident : &vin, 1), std::span(&job, 1));
    return std::move(r.front());
  };

  std::vector<Row> rows;
  std::vector<std::string> notes;
  bool agree = true;
  for (const OutputCase& oc : outputs) {
    const long pixels = long(oc.camera.width()) * oc.camera.height();
    cv::Mat dst(oc.camera.height(), oc.camera.width(), CV_8UC3), map, map16, map16_frac;
    auto output_for = [&](int frame) { return RemapOutput{oc.camera, RotationForFrame(frame), Interp::Bilinear}; };
    char line[512];

    // Correctness, on one frame.
    {
      const RemapOutput out = output_for(0);
      BuildMap(in_cam, out, o.map_double, map);
      cv::remap(input_mat, dst, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      const RemapResult r = vircam_run(out, true);
      const Agreement a = Compare(AsMat(r.image), AsMat(r.mask), dst, map);
      const bool ok = a.psnr_interior >= kMinPsnrDb;
      agree = agree && ok;
      std::snprintf(line, sizeof line,
                    "check %s: vircam vs OpenCV (float map), frame 0: PSNR %.1f dB away from seam and poles "
                    "(%.1f%% of the valid pixels; max |diff| %d), %.1f dB over all valid pixels; "
                    "%ld pixels where the masks disagree -> %s",
                    oc.name.c_str(), a.psnr_interior, 100 * a.interior_fraction, a.max_abs_interior, a.psnr_all,
                    a.mask_disagreements, ok ? "ok" : "LOW");
      notes.push_back(line);
    }

    // (a) a new rotation every frame. vircam also with its mask, and 8 rotations in one Run.
    constexpr int kBatch = 8;
    std::vector<double> map_t, remap_t;
    double others_a = 0, others_b = 0;
    const std::vector<Timing> ta = TimeInterleaved(o, {
        [&](int f) {
          const auto t0 = Clock::now();
          BuildMap(in_cam, output_for(f), o.map_double, map);
          const auto t1 = Clock::now();
          cv::remap(input_mat, dst, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
          map_t.push_back(Ms(t1 - t0));
          remap_t.push_back(Ms(Clock::now() - t1));
        },
        [&](int f) { vircam_run(output_for(f), false); },
        [&](int f) { vircam_run(output_for(f), true); },
        [&](int f) {
          std::vector<Remapper::Job> jobs;
          for (int k = 0; k < kBatch; ++k) jobs.push_back({0, output_for(f * kBatch + k), false});
          remapper.Run(std::span(&vin, 1), jobs);
        },
        [&](int f) { vircam_run(output_for(f), false, true); },
    }, &others_a);
    rows.push_back({"(a) " + oc.name + ", new rotation/frame", ta[0], ta[1], pixels, others_a});
    std::snprintf(line, sizeof line,
                  "(a) %s: OpenCV's frame = map build %.2f ms + cv::remap %.2f ms; vircam %.2f ms/frame with the "
                  "mask, %.2f ms/frame with %d rotations in one Run, %.2f ms/frame with the input resident "
                  "(%.2fx OpenCV)",
                  oc.name.c_str(), Median(map_t), Median(remap_t), ta[2].wall_ms, ta[3].wall_ms / kBatch, kBatch,
                  ta[4].wall_ms, ta[0].wall_ms / ta[4].wall_ms);
    notes.push_back(line);

    // (b) a fixed rotation: OpenCV's map is built once, untimed.
    const RemapOutput fixed = output_for(0);
    BuildMap(in_cam, fixed, o.map_double, map);
    cv::convertMaps(map, cv::noArray(), map16, map16_frac, CV_16SC2);
    // vircam's plan of the view (engine/ops/remap.h), made once, untimed, as OpenCV's map is.
    const Remapper::Plan plan = remapper.MakePlan(in_cam, {&fixed, 1});
    {
      const RemapResult direct = vircam_run(fixed, true);
      const RemapResult planned = std::move(remapper.Run(plan, {&vin, 1}).front());
      const bool same = direct.image.data == planned.image.data && direct.mask.data == planned.mask.data;
      agree = agree && same;
      std::snprintf(line, sizeof line, "(b) %s: plan %.1f MB; its image and mask vs the direct kernel's: %s", oc.name.c_str(),
                    double(plan.bytes()) / 1e6, same ? "the same bytes" : "DIFFERENT");
      notes.push_back(line);
    }
    // Into one output buffer reused across calls, as OpenCV's dst is: where the device can import
    // it, the kernel writes it in place (RemapperOptions::import_host_memory).
    std::vector<std::byte> into(size_t(fixed.camera.width()) * fixed.camera.height() * size_t(input.channels) * BytesPerChannel(input.type));
    Remapper::Job into_job{0, fixed, false};
    into_job.image_into = into;
    into_job.plan = &plan;
    const std::vector<Timing> tb = TimeInterleaved(o, {
        [&](int) { cv::remap(input_mat, dst, map16, map16_frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT); },
        [&](int) { cv::remap(input_mat, dst, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT); },
        [&](int) { vircam_run(fixed, false); },
        [&](int) { vircam_run(fixed, false, true); },
        [&](int) { remapper.Run(plan, {&vin, 1}, false); },
        [&](int) { remapper.Run(plan, {&vin_resident, 1}, false); },
        [&](int) { remapper.Run({&vin_resident, 1}, {&into_job, 1}); },
    }, &others_b);
    rows.push_back({"(b) " + oc.name + ", fixed, OpenCV CV_16SC2", tb[0], tb[2], pixels, others_b});
    rows.push_back({"(b) " + oc.name + ", fixed, OpenCV CV_32FC2", tb[1], tb[2], pixels, others_b});
    rows.push_back({"(b) " + oc.name + ", fixed, resident input", tb[0], tb[3], pixels, others_b});
    rows.push_back({"(b) " + oc.name + ", fixed, plan, CV_16SC2", tb[0], tb[4], pixels, others_b});
    rows.push_back({"(b) " + oc.name + ", fixed, plan+resident, 16SC2", tb[0], tb[5], pixels, others_b});
    rows.push_back({"(b) " + oc.name + ", plan+resident+into, 16SC2", tb[0], tb[6], pixels, others_b});
  }

  PrintTable(rows);
  std::printf("\n");
  for (const std::string& n : notes) std::printf("%s\n", n.c_str());
  std::printf("load average %s at the end\n", LoadAverage().c_str());
  if (!agree) {
    std::fprintf(stderr, "error: vircam's output disagrees with OpenCV's (PSNR below %.0f dB), or a plan's with the direct kernel's\n", kMinPsnrDb);
    return 2;
  }
  return 0;
}

}  // namespace
}  // namespace vircam

int main(int argc, char** argv) {
  const vircam::Options options = vircam::ParseOptions(argc, argv);
  try {
    return vircam::Run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
