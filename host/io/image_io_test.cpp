#include "host/io/image_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::ListFiles;
using testing::MaxAbsDiff;
using testing::Psnr;
using testing::RunCommand;
using testing::ShellQuote;
using testing::TempDir;
using Files = std::vector<std::filesystem::path>;
using namespace std::string_literals;

// Every bit pattern matters for a lossless round trip, so fill with seeded noise.
Image Noise(int w, int h, int c, PixelType t, uint32_t seed = 1) {
  Image img(w, h, c, t);
  std::mt19937 rng(seed);
  for (size_t i = 0; i < size_t(w) * h * c; ++i) {
    switch (t) {
      case PixelType::U8: img.ptr<uint8_t>()[i] = uint8_t(rng()); break;
      case PixelType::U16: img.ptr<uint16_t>()[i] = uint16_t(rng()); break;
      // Values a half could not hold (1/3, 1e-8, 1e6, negatives) show that EXR stores float.
      case PixelType::F32: img.ptr<float>()[i] = std::ldexp(float(rng()) / 4294967296.f - 0.5f, int(rng() % 60) - 30); break;
    }
  }
  return img;
}

// A smooth colour image (what JPEG is made for), U8.
Image Smooth(int w, int h, int c) {
  Image img(w, h, c, PixelType::U8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k)
        img.at<uint8_t>(x, y, k) = uint8_t(std::lround(127.5 + 100 * std::sin(0.09 * x + 0.6 * k) * std::cos(0.07 * y)));
  return img;
}

bool StartsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// Runs f, expects a std::runtime_error, returns its message.
template <class F> std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a std::runtime_error";
  return {};
}

void ExpectSameImage(const Image& a, const Image& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.channels, b.channels);
  ASSERT_EQ(a.type, b.type);
  EXPECT_TRUE(a.data == b.data) << "max abs diff " << MaxAbsDiff(a, b);
}

void Oiiotool(const std::string& args) {
  const auto r = RunCommand("oiiotool " + args);
  ASSERT_EQ(r.exit_code, 0) << "oiiotool " << args << "\n" << r.out << r.err;
}

// --- Lossless round trips ---------------------------------------------------------------------

struct Lossless {
  const char* ext;
  PixelType type;
  int channels;
};
class LosslessRoundTrip : public ::testing::TestWithParam<Lossless> {};

TEST_P(LosslessRoundTrip, IsExact) {
  const Lossless p = GetParam();
  TempDir dir;
  const Image img = Noise(13, 7, p.channels, p.type);  // odd sizes catch stride mistakes
  const auto path = dir / (std::string("img") + p.ext);
  WriteImage(path, img);
  ExpectSameImage(ReadImage(path), img);
  EXPECT_EQ(ListFiles(dir.path()), Files{path.filename()});
}

std::vector<Lossless> LosslessCases() {
  std::vector<Lossless> v;
  for (int c = 1; c <= 4; ++c) {
    // 2 and 4 channels carry random alpha: OIIO would premultiply it on PNG/TIFF by default.
    v.push_back({".png", PixelType::U8, c});
    v.push_back({".png", PixelType::U16, c});
    v.push_back({".exr", PixelType::F32, c});
    v.push_back({".tif", PixelType::U8, c});
    v.push_back({".tiff", PixelType::U16, c});
    v.push_back({".tif", PixelType::F32, c});
  }
  v.push_back({".ppm", PixelType::U8, 3});
  v.push_back({".pgm", PixelType::U8, 1});
  v.push_back({".PNG", PixelType::U8, 3});  // extensions are case-insensitive
  return v;
}

INSTANTIATE_TEST_SUITE_P(Formats, LosslessRoundTrip, ::testing::ValuesIn(LosslessCases()),
                         [](const auto& info) {
                           std::string ext = info.param.ext + 1;
                           if (ext == "PNG") ext = "PNGupper";
                           return ext + "_" + PixelTypeName(info.param.type) + "_c" + std::to_string(info.param.channels);
                         });

// --- Lossy formats ----------------------------------------------------------------------------

TEST(ImageIo, JpegAtQuality95IsAbove40dB) {
  TempDir dir;
  for (int c : {1, 3}) {
    const Image img = Smooth(64, 48, c);
    const auto path = dir / ("smooth" + std::to_string(c) + ".jpg");
    WriteImage(path, img);
    const Image back = ReadImage(path);
    ASSERT_EQ(back.channels, c);
    ASSERT_EQ(back.type, PixelType::U8);
    EXPECT_GE(Psnr(back, img, 255.0), 40.0) << c << " channels";
  }
}

TEST(ImageIo, JpegQualityOptionIsApplied) {
  TempDir dir;
  const Image img = Smooth(64, 48, 3);
  WriteImage(dir / "q95.jpeg", img);
  WriteImage(dir / "q10.jpeg", img, {.jpeg_quality = 10});
  EXPECT_LT(std::filesystem::file_size(dir / "q10.jpeg"), std::filesystem::file_size(dir / "q95.jpeg"));
  EXPECT_LT(Psnr(ReadImage(dir / "q10.jpeg"), img, 255.0), Psnr(ReadImage(dir / "q95.jpeg"), img, 255.0));
  EXPECT_THROW(WriteImage(dir / "bad.jpg", img, {.jpeg_quality = 0}), std::invalid_argument);
  EXPECT_THROW(WriteImage(dir / "bad.jpg", img, {.jpeg_quality = 101}), std::invalid_argument);
}

// Decoding in place with strides (8-bit RGB into RGBx, rows padded) gives ReadImage's pixels and
// leaves the bytes between them alone; a file that is not what the probe said is an error.
TEST(ImageIo, ReadImageIntoHonoursTheStridesAndTheProbe) {
  TempDir dir;
  Image u16(21, 13, 3, PixelType::U16);
  for (size_t i = 0; i < u16.data.size(); ++i) u16.data[i] = std::byte(uint8_t(i * 29 + 3));
  const struct {
    std::string name;
    Image image;
  } files[] = {{"rgb.jpg", Smooth(37, 23, 3)}, {"rgb.png", Smooth(37, 23, 3)}, {"gray.png", Smooth(37, 23, 1)}, {"rgb16.png", u16}};
  for (const auto& f : files) {
    WriteImage(dir / f.name, f.image);
    const Image want = ReadImage(dir / f.name);
    const ImageInfo info = ProbeImage(dir / f.name);
    const size_t px = size_t(info.channels) * BytesPerChannel(info.type), stride = px + 1 + (info.channels == 3 ? 0 : 2);
    const size_t row = stride * size_t(info.width) + 5;
    std::vector<std::byte> buf(row * size_t(info.height), std::byte{0xAB});
    ReadImageInto(dir / f.name, info, buf.data(), stride, row);
    size_t differ = 0, touched = 0;
    for (int y = 0; y < info.height; ++y)
      for (size_t b = 0; b < row; ++b) {
        const size_t x = b / stride, k = b % stride;
        const std::byte got = buf[size_t(y) * row + b];
        if (x < size_t(info.width) && k < px) {
          differ += got != want.data[size_t(y) * want.row_bytes() + x * px + k];
        } else {
          touched += got != std::byte{0xAB};
        }
      }
    EXPECT_EQ(differ, 0u) << f.name;
    EXPECT_EQ(touched, 0u) << f.name;
  }
  ImageInfo wrong = ProbeImage(dir / "rgb.png");
  wrong.width += 1;
  std::vector<std::byte> buf(size_t(wrong.width) * wrong.height * 4);
  const std::string msg = ErrorOf([&] { ReadImageInto(dir / "rgb.png", wrong, buf.data(), 4, size_t(wrong.width) * 4); });
  EXPECT_TRUE(StartsWith(msg, (dir / "rgb.png").string() + ": cannot read image: is 37x23x3 uint8 now, not the 38x23x3 uint8 it was")) << msg << "\n";
  const ImageInfo right = ProbeImage(dir / "rgb.png");
  EXPECT_THROW(ReadImageInto(dir / "rgb.png", right, buf.data(), 2, 37 * 4), std::invalid_argument);
}

TEST(ImageIo, HdrIsWithinRgbePrecision) {
  TempDir dir;
  Image img(9, 5, 3, PixelType::F32);
  for (size_t i = 0; i < img.data.size() / 4; ++i) img.ptr<float>()[i] = 0.01f + 37.f * float(i % 17) / 16.f;
  WriteImage(dir / "x.hdr", img);
  const Image back = ReadImage(dir / "x.hdr");
  ASSERT_EQ(back.type, PixelType::F32);
  ASSERT_EQ(back.channels, 3);
  // RGBE: one shared exponent, 8-bit mantissas, truncated: error < 2^-7 of the pixel's largest channel.
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float m = std::max({img.get(x, y, 0), img.get(x, y, 1), img.get(x, y, 2)});
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(back.get(x, y, c), img.get(x, y, c), m / 128.f) << x << "," << y;
    }
}

// --- Files made by a third-party tool ---------------------------------------------------------

TEST(ImageIo, ReadsOiiotoolUint16GradientPng) {
  TempDir dir;
  const auto path = dir / "grad.png";
  // oiiotool's vertical fill: row y holds top + (bottom - top) * y / (height - 1).
  Oiiotool("--pattern fill:top=0,0,0:bottom=1,1,1 64x32 3 -d uint16 -o " + ShellQuote(path.string()));
  const Image img = ReadImage(path);
  ASSERT_EQ(img.width, 64);
  ASSERT_EQ(img.height, 32);
  ASSERT_EQ(img.channels, 3);
  ASSERT_EQ(img.type, PixelType::U16);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.get(x, y, c), 65535.0 * y / 31.0, 1.0) << x << "," << y;
}

TEST(ImageIo, ReadsOiiotoolHalfExrAsFloat) {
  TempDir dir;
  const auto path = dir / "grad.exr";
  Oiiotool("--pattern fill:left=0,0:right=2,-4 33x4 2 -d half -o " + ShellQuote(path.string()));
  const Image img = ReadImage(path);
  ASSERT_EQ(img.type, PixelType::F32);
  ASSERT_EQ(img.channels, 2);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 33; ++x) {
      // Half has an 11-bit significand: relative error <= 2^-11.
      EXPECT_NEAR(img.get(x, y, 0), 2.0 * x / 32.0, 2.0 / 2048) << x;
      EXPECT_NEAR(img.get(x, y, 1), -4.0 * x / 32.0, 4.0 / 2048) << x;
    }
}

TEST(ImageIo, RejectsUnsupportedStoredTypesAndChannelCounts) {
  TempDir dir;
  const auto u32 = dir / "ids.tif", five = dir / "five.exr";
  Oiiotool("--pattern constant:color=0.5 4x4 1 -d uint32 -o " + ShellQuote(u32.string()));
  Oiiotool("--pattern constant:color=1,2,3,4,5 4x4 5 -d float -o " + ShellQuote(five.string()));
  std::string msg = ErrorOf([&] { ReadImage(u32); });
  EXPECT_TRUE(StartsWith(msg, u32.string() + ": cannot read image: ")) << msg;
  EXPECT_NE(msg.find("uint"), std::string::npos) << msg;
  msg = ErrorOf([&] { ReadImage(five); });
  EXPECT_NE(msg.find("5 channels"), std::string::npos) << msg;
}

// --- Corrupt and missing input ----------------------------------------------------------------

class JpegDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteImage(dir / "ok.jpg", Smooth(64, 48, 3));
    bytes = testing::ReadTextFile(dir / "ok.jpg");
    ASSERT_EQ(bytes.substr(bytes.size() - 2), "\xFF\xD9");
  }
  void ExpectReadFails(const std::string& name, const std::string& content) {
    const auto path = dir / name;
    testing::WriteTextFile(path, content);
    const std::string msg = ErrorOf([&] { ReadImage(path); });
    EXPECT_TRUE(StartsWith(msg, path.string() + ": cannot read image: ")) << msg;
    // The same when decoding in place (the streaming pipeline's path), into RGBx.
    const ImageInfo info = ProbeImage(path);
    std::vector<std::byte> rgbx(size_t(info.width) * info.height * 4);
    const std::string in_place = ErrorOf([&] { ReadImageInto(path, info, rgbx.data(), 4, size_t(info.width) * 4); });
    EXPECT_TRUE(StartsWith(in_place, path.string() + ": cannot read image: ")) << in_place;
  }
  TempDir dir;
  std::string bytes;
};

TEST_F(JpegDamage, CutInHalfIsAnError) { ExpectReadFails("half.jpg", bytes.substr(0, bytes.size() / 2)); }

TEST_F(JpegDamage, MissingOnlyTheEndMarkerIsAnError) {
  ExpectReadFails("noeoi.jpg", bytes.substr(0, bytes.size() - 2));
}

TEST_F(JpegDamage, EndMarkerInsideAnAppSegmentDoesNotCount) {
  // An APP1 segment holding FF D9 (as an EXIF thumbnail does), then the image cut short.
  const std::string payload = "Exif\0\0\xFF\xD8\xFF\xD9"s;
  std::string app1 = "\xFF\xE1"s + char(0) + char(payload.size() + 2) + payload;
  ExpectReadFails("thumb.jpg", bytes.substr(0, 2) + app1 + bytes.substr(2, bytes.size() / 2));
}

TEST_F(JpegDamage, DataAfterTheEndMarkerIsAccepted) {
  // Phones append a video after EOI ("motion photos"); the image itself is whole.
  testing::WriteTextFile(dir / "trailer.jpg", bytes + "ftypmp42 some trailing video bytes \xFF\xD8 junk");
  ExpectSameImage(ReadImage(dir / "trailer.jpg"), ReadImage(dir / "ok.jpg"));
}

TEST(ImageIo, TruncatedLosslessFilesAreErrors) {
  TempDir dir;
  for (const auto& [ext, type] : {std::pair{".png", PixelType::U8}, {".exr", PixelType::F32}, {".tif", PixelType::U16}}) {
    WriteImage(dir / (std::string("ok") + ext), Noise(32, 32, 3, type));
    const std::string bytes = testing::ReadTextFile(dir / (std::string("ok") + ext));
    const auto cut = dir / (std::string("cut") + ext);
    testing::WriteTextFile(cut, bytes.substr(0, bytes.size() / 2));
    const std::string msg = ErrorOf([&] { ReadImage(cut); });
    EXPECT_TRUE(StartsWith(msg, cut.string() + ": cannot read image: ")) << msg;
  }
}

TEST(ImageIo, MissingEmptyAndNonImageFilesAreClearErrors) {
  TempDir dir;
  testing::WriteTextFile(dir / "empty.png", "");
  testing::WriteTextFile(dir / "text.png", "this is not an image, just some text\n");
  const struct {
    std::filesystem::path path;
    const char* reason;
  } cases[] = {{dir / "missing.png", "no such file"},
               {dir / "empty.png", "empty"},
               {dir / "text.png", ""},
               {dir.path(), "not a regular file"}};
  for (const auto& c : cases) {
    const std::string msg = ErrorOf([&] { ReadImage(c.path); });
    EXPECT_TRUE(StartsWith(msg, c.path.string() + ": cannot read image: ")) << msg;
    EXPECT_NE(msg.find(c.reason), std::string::npos) << msg;
    EXPECT_GT(msg.size(), c.path.string().size() + 22) << "a reason follows: " << msg;
  }
}

// --- Headers that claim more than the limit (engine/core/input_limits.h) -------------------------

// gcc says AddressSanitizer with __SANITIZE_ADDRESS__, clang 14 only through __has_feature.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VIRCAM_CLANG_ASAN 1
#endif
#endif
#ifndef VIRCAM_CLANG_ASAN
#define VIRCAM_CLANG_ASAN 0
#endif

TEST(ImageIo, HugeHeaderIsRefusedBeforeAnyAllocation) {
  TempDir dir;
  const auto huge = dir / "huge.png";
  testing::WriteTextFile(huge, testing::PngClaimingSize(100000, 100000));
  // 256 MiB of address space to spare: the 30 GB the header claims could not be allocated, so the
  // limit's message (not bad_alloc) shows the refusal came first.
  for (const auto& read : {std::function<void()>([&] { ReadImage(huge); }), std::function<void()>([&] { ProbeImage(huge); })}) {
    const std::optional<std::string> msg = testing::ErrorUnderMemoryLimit(size_t(256) << 20, read);
    ASSERT_TRUE(msg.has_value());
    EXPECT_TRUE(StartsWith(*msg, huge.string() + ": cannot read image: the header claims 100000 x 100000 = 10000000000 pixels, over the limit of 268435456 (VIRCAM_MAX_IMAGE_PIXELS raises it)")) << *msg;
  }
  // Raised past the claim, the same read gets as far as allocating, and fails there (the check
  // above is what stopped it, not something else about the file). Not under AddressSanitizer: its
  // operator new aborts on a request it cannot serve instead of throwing std::bad_alloc.
#if !defined(__SANITIZE_ADDRESS__) && !VIRCAM_CLANG_ASAN
  const std::optional<std::string> raised = testing::ErrorUnderMemoryLimit(size_t(256) << 20, [&] {
    ::setenv("VIRCAM_MAX_IMAGE_PIXELS", "10000000000", 1);
    ReadImage(huge);
  });
  ASSERT_TRUE(raised.has_value());
  EXPECT_EQ(raised->find("VIRCAM_MAX_IMAGE_PIXELS"), std::string::npos) << *raised;
#endif
}

TEST(ImageIo, PixelLimitIsInclusiveAndRaisable) {
  TempDir dir;
  WriteImage(dir / "8x4.png", Noise(8, 4, 3, PixelType::U8));
  auto with_limit = [&](const char* limit) {
    return testing::ErrorUnderMemoryLimit(size_t(1) << 30, [&] {
      ::setenv("VIRCAM_MAX_IMAGE_PIXELS", limit, 1);
      ReadImage(dir / "8x4.png");
    });
  };
  EXPECT_EQ(with_limit("32"), std::nullopt);  // 8 x 4 = 32 pixels: at the limit is allowed
  const std::optional<std::string> over = with_limit("31");
  ASSERT_TRUE(over.has_value());
  EXPECT_NE(over->find("claims 8 x 4 = 32 pixels, over the limit of 31"), std::string::npos) << *over;
  const std::optional<std::string> bad = with_limit("lots");
  ASSERT_TRUE(bad.has_value());
  EXPECT_NE(bad->find("VIRCAM_MAX_IMAGE_PIXELS='lots' is not a positive integer"), std::string::npos) << *bad;
}

TEST(ImageIo, SideLimitIsInclusiveAndRaisable) {
  TempDir dir;
  WriteImage(dir / "8x4.png", Noise(8, 4, 3, PixelType::U8));
  auto with_side = [&](const char* limit) {
    return testing::ErrorUnderMemoryLimit(size_t(1) << 30, [&] {
      ::setenv("VIRCAM_MAX_IMAGE_SIDE", limit, 1);
      ReadImage(dir / "8x4.png");
    });
  };
  EXPECT_EQ(with_side("8"), std::nullopt);  // the wider side at the limit is allowed
  const std::optional<std::string> over = with_side("7");
  ASSERT_TRUE(over.has_value());
  EXPECT_NE(over->find("claims 8 x 4 pixels, a side over the limit of 7 (VIRCAM_MAX_IMAGE_SIDE raises it)"), std::string::npos)
      << *over;
}

// --- Write errors lose nothing ----------------------------------------------------------------

TEST(ImageIo, WriteErrorsLeaveNoFile) {
  TempDir dir;
  const auto out = dir / "out";
  const Image u8 = Noise(4, 4, 3, PixelType::U8);
  const struct {
    std::filesystem::path path;
    Image image;
    const char* reason;
  } cases[] = {{out / "x.bmpx", u8, "unknown extension"},
               {out / "noext", u8, "unknown extension"},
               {out / "x.jpg", Noise(4, 4, 3, PixelType::U16), "uint16"},
               {out / "x.jpg", Noise(4, 4, 4, PixelType::U8), "alpha"},
               {out / "x.exr", u8, "uint8"},
               {out / "x.png", Noise(4, 4, 3, PixelType::F32), "float32"},
               {out / "x.ppm", Noise(4, 4, 1, PixelType::U8), "channels"},
               {out / "x.pgm", Noise(4, 4, 1, PixelType::U16), "uint16"}};
  for (const auto& c : cases) {
    const std::string msg = ErrorOf([&] { WriteImage(c.path, c.image); });
    EXPECT_TRUE(StartsWith(msg, c.path.string() + ": cannot write image: ")) << msg;
    EXPECT_NE(msg.find(c.reason), std::string::npos) << msg;
  }
  EXPECT_EQ(ListFiles(dir.path()), Files{});
}

TEST(ImageIo, UnwritableDirectoryIsAnErrorAndLeavesNoFile) {
  TempDir dir;
  testing::WriteTextFile(dir / "file", "x");  // a directory that cannot exist: its parent is a regular file
  const auto path = dir / "file/sub/img.png";
  const std::string msg = ErrorOf([&] { WriteImage(path, Noise(4, 4, 3, PixelType::U8)); });
  EXPECT_TRUE(StartsWith(msg, path.string())) << msg;
  EXPECT_EQ(ListFiles(dir.path()), Files{"file"});

  // A name over NAME_MAX: refused for root too (CI runs as root, which ignores permissions).
  const auto overlong = dir / testing::OverlongFileName(dir.path(), ".png");
  const std::string msg2 = ErrorOf([&] { WriteImage(overlong, Noise(4, 4, 3, PixelType::U8)); });
  EXPECT_TRUE(StartsWith(msg2, overlong.string() + ": ")) << msg2;
  EXPECT_NE(msg2.find("File name too long"), std::string::npos) << msg2;
  EXPECT_EQ(ListFiles(dir.path()), Files{"file"});
}

// The encoder's writes fail part way (RLIMIT_FSIZE in a child process: EFBIG, as on a full disk,
// for root too): a clear error naming the file, the old image kept, no temp file left.
// Images are encoded in memory and written by WriteFileAtomic, so every format fails the same way
// (before, libjpeg's handler for a failed write called exit() and left the temp file). Not EXR
// here: OpenEXR's thread pool, started by earlier tests, does not survive fork, so the child
// would hang in the encoder before it writes anything (the write path is the same for EXR).
TEST(ImageIo, FailedWriteKeepsTheOldFileAndLeavesNoTemp) {
  TempDir dir;
  for (const char* name : {"img.png", "img.tif", "img.jpg"}) {
    const auto path = dir / name;
    WriteImage(path, Noise(8, 8, 3, PixelType::U8, 1));
    const std::string before = testing::ReadTextFile(path);
    const Image big = Noise(512, 512, 3, PixelType::U8, 2);  // noise: over 200 KiB in each format, over the 16 KiB limit
    const std::optional<std::string> msg = testing::ErrorUnderFileSizeLimit(16 * 1024, [&] { WriteImage(path, big); });
    ASSERT_TRUE(msg.has_value()) << name << ": a write past RLIMIT_FSIZE was reported as a success";
    EXPECT_TRUE(StartsWith(*msg, path.string() + ": cannot write image: ")) << *msg;
    EXPECT_EQ(testing::ReadTextFile(path), before) << name;
  }
  EXPECT_EQ(ListFiles(dir.path()), (Files{"img.jpg", "img.png", "img.tif"}));
}

// OIIO stamps EXR and TIFF files with the time of writing unless told otherwise: the same pixels
// written a second apart must give the same bytes (resumed runs are byte-identical).
TEST(ImageIo, SamePixelsGiveTheSameBytesAtAnotherTime) {
  TempDir dir;
  const Image u16 = Noise(16, 8, 3, PixelType::U16, 3), f32 = Noise(16, 8, 3, PixelType::F32, 4);
  for (const char* name : {"a.tif", "a.exr", "a.png", "a.jpg"}) {
    const Image& img = std::string(name) == "a.exr" ? f32 : std::string(name) == "a.jpg" ? Noise(16, 8, 3, PixelType::U8, 5) : u16;
    WriteImage(dir / "first" / name, img);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // the stamps have 1 s resolution
  for (const char* name : {"a.tif", "a.exr", "a.png", "a.jpg"}) {
    const Image& img = std::string(name) == "a.exr" ? f32 : std::string(name) == "a.jpg" ? Noise(16, 8, 3, PixelType::U8, 5) : u16;
    WriteImage(dir / "second" / name, img);
    EXPECT_EQ(testing::ReadTextFile(dir / "first" / name), testing::ReadTextFile(dir / "second" / name)) << name;
  }
}

TEST(ImageIo, OverwriteReplacesTheFileWhole) {
  TempDir dir;
  const auto path = dir / "img.png";
  WriteImage(path, Noise(40, 30, 4, PixelType::U16, 1));
  const Image small = Noise(5, 3, 1, PixelType::U8, 2);
  WriteImage(path, small);
  ExpectSameImage(ReadImage(path), small);
  EXPECT_EQ(ListFiles(dir.path()), Files{"img.png"});
}

TEST(ImageIo, FailedOverwriteKeepsTheOldFile) {
  TempDir dir;
  const auto path = dir / "img.jpg";
  WriteImage(path, Smooth(16, 16, 3));
  const std::string before = testing::ReadTextFile(path);
  EXPECT_THROW(WriteImage(path, Noise(16, 16, 3, PixelType::F32)), std::runtime_error);
  EXPECT_EQ(testing::ReadTextFile(path), before);
  EXPECT_EQ(ListFiles(dir.path()), Files{"img.jpg"});
}

// --- Conversions ------------------------------------------------------------------------------

TEST(ConvertPixelType, U8AndU16ScaleBy257) {
  Image u8(256, 1, 1, PixelType::U8);
  for (int v = 0; v < 256; ++v) u8.at<uint8_t>(v, 0, 0) = uint8_t(v);
  const Image u16 = ConvertPixelType(u8, PixelType::U16);
  for (int v = 0; v < 256; ++v) EXPECT_EQ(u16.at<uint16_t>(v, 0, 0), v * 257);
  ExpectSameImage(ConvertPixelType(u16, PixelType::U8), u8);

  Image all(65536, 1, 1, PixelType::U16);
  for (int v = 0; v < 65536; ++v) all.at<uint16_t>(v, 0, 0) = uint16_t(v);
  const Image down = ConvertPixelType(all, PixelType::U8);
  for (int v = 0; v < 65536; ++v) ASSERT_EQ(down.at<uint8_t>(v, 0, 0), std::lround(v / 257.0)) << v;
}

TEST(ConvertPixelType, FloatIsNormalized) {
  Image u8(3, 1, 1, PixelType::U8);
  u8.at<uint8_t>(0, 0, 0) = 0;
  u8.at<uint8_t>(1, 0, 0) = 51;
  u8.at<uint8_t>(2, 0, 0) = 255;
  const Image f = ConvertPixelType(u8, PixelType::F32);
  EXPECT_FLOAT_EQ(f.get(1, 0, 0), 0.2f);
  EXPECT_FLOAT_EQ(f.get(2, 0, 0), 1.0f);
  ExpectSameImage(ConvertPixelType(f, PixelType::U8), u8);

  const Image u16 = Noise(64, 64, 2, PixelType::U16);
  ExpectSameImage(ConvertPixelType(ConvertPixelType(u16, PixelType::F32), PixelType::U16), u16);
  EXPECT_FLOAT_EQ(ConvertPixelType(u16, PixelType::F32).get(5, 5, 1), u16.get(5, 5, 1) / 65535.f);

  Image odd(5, 1, 1, PixelType::F32);
  const float in[5] = {-1.f, 2.f, std::numeric_limits<float>::quiet_NaN(), 0.5f, 0.25f};
  for (int i = 0; i < 5; ++i) odd.at<float>(i, 0, 0) = in[i];
  const Image q = ConvertPixelType(odd, PixelType::U8);
  const int want[5] = {0, 255, 0, 128, 64};  // clamped; NaN -> 0; 127.5 and 63.75 round to nearest
  for (int i = 0; i < 5; ++i) EXPECT_EQ(q.at<uint8_t>(i, 0, 0), want[i]) << i;
}

TEST(ConvertChannels, FollowsTheMeaningOfTheChannelCount) {
  Image rgba(2, 1, 4, PixelType::U8);
  const uint8_t px[8] = {255, 0, 0, 7, 10, 200, 30, 99};
  for (int i = 0; i < 8; ++i) rgba.ptr<uint8_t>()[i] = px[i];

  const Image rgb = ConvertChannels(rgba, 3);  // alpha dropped
  EXPECT_EQ(std::vector<uint8_t>(rgb.ptr<uint8_t>(), rgb.ptr<uint8_t>() + 6),
            (std::vector<uint8_t>{255, 0, 0, 10, 200, 30}));

  const Image gray = ConvertChannels(rgb, 1);  // Rec.709: 54.21 -> 54; 2.126 + 143.04 + 2.166 = 147.33 -> 147
  EXPECT_EQ(gray.at<uint8_t>(0, 0, 0), 54);
  EXPECT_EQ(gray.at<uint8_t>(1, 0, 0), 147);

  const Image ya = ConvertChannels(rgba, 2);  // luma, alpha kept
  EXPECT_EQ(std::vector<uint8_t>(ya.ptr<uint8_t>(), ya.ptr<uint8_t>() + 4), (std::vector<uint8_t>{54, 7, 147, 99}));

  const Image back = ConvertChannels(gray, 4);  // replicated, opaque alpha
  EXPECT_EQ(std::vector<uint8_t>(back.ptr<uint8_t>(), back.ptr<uint8_t>() + 8),
            (std::vector<uint8_t>{54, 54, 54, 255, 147, 147, 147, 255}));

  Image f(1, 1, 3, PixelType::F32);
  f.at<float>(0, 0, 0) = 1.f, f.at<float>(0, 0, 1) = 0.5f, f.at<float>(0, 0, 2) = -2.f;
  EXPECT_FLOAT_EQ(ConvertChannels(f, 1).get(0, 0, 0), 0.2126f + 0.7152f * 0.5f - 0.0722f * 2.f);
  EXPECT_FLOAT_EQ(ConvertChannels(f, 4).get(0, 0, 3), 1.f);
  EXPECT_EQ(ConvertChannels(Noise(3, 3, 1, PixelType::U16), 2).get(1, 1, 1), 65535.f);

  const Image same = Noise(4, 4, 3, PixelType::U16);
  ExpectSameImage(ConvertChannels(same, 3), same);
  EXPECT_THROW(ConvertChannels(same, 5), std::invalid_argument);
}

// An input of tests/fuzz/regressions/image/ as the file it stands for (its byte 0 is the harness's
// choice of extension).
bool CopyRegression(const std::string& name, const std::filesystem::path& to) {
  std::ifstream in(std::string(VIRCAM_SOURCE_DIR) + "/tests/fuzz/regressions/image/" + name, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(to, std::ios::binary) << bytes.substr(std::min<size_t>(1, bytes.size()));
  return bytes.size() > 33;
}

// The PNG header claiming 100000 x 100000 that tests/fuzz/image_fuzz.cpp found (OIIO would allocate
// 30 GB for it) is refused from the header, like the hand-made one above.
TEST(ImageIo, HugeHeaderFoundByTheFuzzerIsRefused) {
  TempDir dir;
  ASSERT_TRUE(CopyRegression("png_header_100000x100000", dir / "huge.png"));
  const std::optional<std::string> msg = testing::ErrorUnderMemoryLimit(size_t(256) << 20, [&] { ReadImage(dir / "huge.png"); });
  ASSERT_TRUE(msg.has_value());
  EXPECT_NE(msg->find("huge.png: cannot read image: the header claims 100000 x 100000 = 10000000000 pixels"), std::string::npos)
      << *msg;
}

// Found by tests/fuzz/image_fuzz.cpp: an EXR attribute whose size field claims 1.6 GB in a 536-byte
// file (OpenEXR allocated it) is refused from the header walk.
TEST(ImageIo, ExrAttributeLargerThanTheFileIsRefused) {
  TempDir dir;
  ASSERT_TRUE(CopyRegression("exr_attribute_claims_1.6GB", dir / "bad.exr"));
  try {
    ProbeImage(dir / "bad.exr");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.exr: cannot read image: EXR header: attribute Exif:ImageHistory claims 1677721641 bytes"),
              std::string::npos) << e.what();
  }
}

// Found by tests/fuzz/image_fuzz.cpp: OpenEXR reads a chlist by its own layout, to the empty channel
// name, and goes on from there; one that ends before its size field says made it read the rest
// as another attribute whose size claimed 1.6 GB, and allocate it. Where the layout fixes a
// value's length the size field must equal it: the fuzzer's file, and an OIIO-written EXR whose
// channels' or compression's size field is made larger (the bytes are still in the file), are
// refused; the untouched file reads.
TEST(ImageIo, ExrAttributeSizeMustBeItsLayoutsSize) {
  TempDir dir;
  ASSERT_TRUE(CopyRegression("exr_chlist_shorter_than_its_size", dir / "fuzz.exr"));
  EXPECT_NE(ErrorOf([&] { ProbeImage(dir / "fuzz.exr"); })
                .find("fuzz.exr: cannot read image: EXR header: attribute nels (chlist) has a size field of 55 bytes, but its "
                      "value is 19 bytes long"),
            std::string::npos);
  WriteImage(dir / "ok.exr", Noise(8, 4, 3, PixelType::F32));
  const std::string good = testing::ReadTextFile(dir / "ok.exr");
  EXPECT_EQ(ReadImage(dir / "ok.exr").width, 8);
  const auto bump_size = [&](const std::string& attribute, const std::string& file) {
    std::string bytes = good;
    const size_t at = bytes.find(attribute);
    if (at == std::string::npos) return false;
    bytes[at + attribute.size()] = char(uint8_t(bytes[at + attribute.size()]) + 4);  // the size's low byte
    testing::WriteTextFile(dir / file, bytes);
    return true;
  };
  ASSERT_TRUE(bump_size(std::string("channels\0chlist\0", 16), "chlist.exr"));
  ASSERT_TRUE(bump_size(std::string("compression\0compression\0", 24), "compression.exr"));
  EXPECT_NE(ErrorOf([&] { ReadImage(dir / "chlist.exr"); }).find("attribute channels (chlist) has a size field of 59 bytes, but its value is 55 bytes long"),
            std::string::npos)
      << ErrorOf([&] { ReadImage(dir / "chlist.exr"); });
  EXPECT_NE(ErrorOf([&] { ReadImage(dir / "compression.exr"); }).find("attribute compression (compression) has a size field of 5 bytes, but its value is 1 bytes long"),
            std::string::npos)
      << ErrorOf([&] { ReadImage(dir / "compression.exr"); });
}

// Found by tests/fuzz/image_fuzz.cpp: a BMP 4 456 456 pixels wide and 6 high (under the pixel
// limit) made OpenImageIO allocate 3.4 GB for a chunk of 256 of its scanlines. Sides are bounded.
TEST(ImageIo, ImageSideOverTheLimitIsRefused) {
  TempDir dir;
  ASSERT_TRUE(CopyRegression("bmp_4456456_pixels_wide", dir / "wide.bmp"));
  const std::string msg = ErrorOf([&] { ProbeImage(dir / "wide.bmp"); });
  EXPECT_NE(msg.find("wide.bmp: cannot read image: the header claims 4456456 x 6 pixels, a side over the limit of 262144 (VIRCAM_MAX_IMAGE_SIDE raises it)"),
            std::string::npos)
      << msg;
}

// Found by tests/fuzz/image_fuzz.cpp (a libFuzzer timeout): a TIFF whose every strip fails makes
// OIIO log a line per strip, 3 MB of them, and joining them into one line took 30 s. The message
// keeps its first lines and counts the rest.
TEST(ImageIo, DecoderErrorOfManyLinesIsCutToItsFirst) {
  TempDir dir;
  ASSERT_TRUE(CopyRegression("tiff_an_error_line_per_strip", dir / "strips.tif"));
  const std::string msg = ErrorOf([&] { ReadImage(dir / "strips.tif"); });
  EXPECT_EQ(msg.rfind((dir / "strips.tif").string() + ": cannot read image: TIFFReadEncodedStrip failed", 0), 0u) << msg.substr(0, 300);
  EXPECT_LT(msg.size(), 1200u) << msg.substr(0, 300);
  EXPECT_NE(msg.find(" more lines)"), std::string::npos) << msg.substr(0, 1200);
  EXPECT_EQ(msg.find('\n'), std::string::npos);
}

// Found by tests/fuzz/image_fuzz.cpp: a PNG whose second tEXt chunk claims 1 952 776 287 bytes in
// a 296-byte file (libpng allocated them). The chunks are walked before libpng reads them. A whole
// PNG still reads; one cut inside its image data is refused by the same walk.
TEST(ImageIo, PngChunkLongerThanTheFileIsRefused) {
  TempDir dir;
  ASSERT_TRUE(CopyRegression("png_text_chunk_claims_1.95GB", dir / "bad.png"));
  const std::string msg = ErrorOf([&] { ProbeImage(dir / "bad.png"); });
  EXPECT_NE(msg.find("bad.png: cannot read image: PNG chunk tEXt at byte 148 claims 1952776287 bytes, more than the 135 the file "
                     "has after it"),
            std::string::npos)
      << msg;
  WriteImage(dir / "ok.png", Smooth(40, 30, 3));
  EXPECT_EQ(ReadImage(dir / "ok.png").width, 40);
  const std::string whole = testing::ReadTextFile(dir / "ok.png");
  testing::WriteTextFile(dir / "cut.png", whole.substr(0, whole.size() - 40));
  const std::string cut = ErrorOf([&] { ReadImage(dir / "cut.png"); });
  EXPECT_NE(cut.find("cut.png: cannot read image: PNG chunk IDAT at byte "), std::string::npos) << cut;
}

// A BMP of w x 1 pixels, 8 bits per pixel with a 2-colour palette (0: blue-green-red 10 20 30,
// 1: 200 100 50), whose pixel data is `data`, encoded as `compression` says.
std::string Bmp8(int w, uint32_t compression, const std::string& data) {
  std::string b = "BM";
  const auto u16 = [&](unsigned v) { b += char(v & 255), b += char(v >> 8 & 255); };
  const auto u32 = [&](uint32_t v) { u16(v & 0xFFFF), u16(v >> 16); };
  u32(uint32_t(54 + 8 + data.size())), u32(0), u32(54 + 8);                // file size, reserved, pixel offset
  u32(40), u32(uint32_t(w)), u32(1), u16(1), u16(8), u32(compression);     // info header
  u32(uint32_t(data.size())), u32(2835), u32(2835), u32(2), u32(0);        // image size, dpm, colours
  b += std::string("\x0a\x14\x1e\x00\xc8\x64\x32\x00", 8);             // the palette, BGRx
  return b + data;
}

// Found by tests/fuzz/image_fuzz.cpp (tests/fuzz/regressions/image/bmp_rle8_at_24_bits): OIIO
// decoded RLE8 data of a 24-bit BMP and read far outside its buffer. RLE8 is for 8 bits per pixel
// only, RLE4 for 4: other pairs are refused; an RLE8 BMP of 8 bits reads, to its palette's colours.
TEST(ImageIo, BmpRunLengthCodingMustFitItsBitsPerPixel) {
  TempDir dir;
  // 4 pixels: uncompressed 0 1 1 0; RLE8: a run of 3 of colour 1, a run of 1 of colour 0, end of bitmap.
  testing::WriteTextFile(dir / "raw.bmp", Bmp8(4, 0, std::string("\x00\x01\x01\x00", 4)));
  testing::WriteTextFile(dir / "rle8.bmp", Bmp8(4, 1, std::string("\x03\x01\x01\x00\x00\x01", 6)));
  const Image raw = ReadImage(dir / "raw.bmp"), rle = ReadImage(dir / "rle8.bmp");
  ASSERT_EQ(raw.width, 4);
  ASSERT_EQ(rle.width, 4);
  const int want[4] = {0, 1, 1, 0}, want_rle[4] = {1, 1, 1, 0};
  for (int x = 0; x < 4; ++x) {
    EXPECT_EQ(raw.get(x, 0, 0), want[x] ? 50.f : 30.f) << x;  // red
    EXPECT_EQ(rle.get(x, 0, 2), want_rle[x] ? 200.f : 10.f) << x;  // blue
  }
  ASSERT_TRUE(CopyRegression("bmp_rle8_at_24_bits", dir / "fuzz.bmp"));
  EXPECT_NE(ErrorOf([&] { ProbeImage(dir / "fuzz.bmp"); }).find("fuzz.bmp: cannot read image: BMP compression RLE8 needs 8 bits per pixel, not 24"),
            std::string::npos);
  std::string rle4 = Bmp8(4, 2, std::string("\x04\x11\x00\x01", 4));
  testing::WriteTextFile(dir / "rle4.bmp", rle4);
  EXPECT_NE(ErrorOf([&] { ReadImage(dir / "rle4.bmp"); }).find("rle4.bmp: cannot read image: BMP compression RLE4 needs 4 bits per pixel, not 8"),
            std::string::npos);
}

}  // namespace
}  // namespace vircam
