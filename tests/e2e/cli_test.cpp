// The vircam command line end to end: what a user types, what they get, and what a bad input
// does (a message naming the file and the reason, a nonzero exit code, no output file).
#include <fstream>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/camera.h"
#include "engine/core/rotation.h"
#include "engine/ops/remap.h"
#include "engine/ops/remap_test_util.h"
#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::ListFiles;
using testing::RunCommand;
using testing::ShellQuote;

std::string Vircam(const std::string& args) { return testing::VircamCommand(args); }

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    pano_ = dir_ / "in" / "pano.png";
    std::filesystem::create_directories(pano_.parent_path());
    WriteImage(pano_, testing::RenderAnalytic(Camera(256, 128, EquirectModel{}), 3, PixelType::U8));
    std::filesystem::create_directories(dir_ / "out");
  }
  testing::TempDir dir_;
  std::filesystem::path pano_;
};

TEST_F(Cli, RemapWritesTheCropAndItsMask) {
  testing::WriteTextFile(dir_ / "in" / "small.yaml", "model: pinhole\nimgw: 64\nimgh: 48\nfx: 40\nfy: 40\ncx: 32\ncy: 24\n");
  auto r = RunCommand(Vircam("remap " + ShellQuote(pano_) + " --to " + ShellQuote(dir_ / "in" / "small.yaml") +
                             " --rotate 90,10,0 --interp bicubic --out " + ShellQuote(dir_ / "out" / "crop.png") +
                             " --mask " + ShellQuote(dir_ / "out" / "mask.png")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Image crop = ReadImage(dir_ / "out" / "crop.png");
  Image mask = ReadImage(dir_ / "out" / "mask.png");
  EXPECT_EQ(crop.width, 64);
  EXPECT_EQ(crop.height, 48);
  EXPECT_EQ(mask.channels, 1);
  // The same remap in the library's CPU reference (independent of the CLI's parsing and IO).
  RemapResult ref = RemapCpu(ReadImage(pano_), Camera(256, 128, EquirectModel{}),
                             {Camera(64, 48, PinholeModel{40, 40, 32, 24}), RotationFromYawPitchRoll(90, 10, 0),
                              Interp::Bicubic});
  EXPECT_LE(testing::MaxAbsDiff(crop, ref.image), 1.0);
  EXPECT_EQ(mask.data, ref.mask.data);
  EXPECT_EQ(ListFiles(dir_ / "out"), (std::vector<std::filesystem::path>{"crop.png", "mask.png"}));
}

// Every CLI run of the e2e tests has validation on (testing::VircamCommand); that it really catches
// a message: the layer's best-practices checks (switched on through the layer's own environment
// setting) report on vircam's ordinary use, and the run prints them and exits 3 although the remap
// itself worked. Without VIRCAM_VALIDATION the same run is silent and exits 0.
TEST_F(Cli, ValidationMessagesArePrintedAndExitThree) {
  const std::string remap = "remap " + ShellQuote(pano_) + " --to pinhole --out " + ShellQuote(dir_ / "out" / "p.png");
  const std::string best_practices = "VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_BEST_PRACTICES_EXT ";
  auto r = RunCommand(best_practices + Vircam(remap), /*validation_messages_expected=*/true);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("vircam: Vulkan validation: [warning] "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("BestPractices"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("vircam remap: error: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" Vulkan validation message(s) above (VIRCAM_VALIDATION=1)"), std::string::npos) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir_ / "out" / "p.png"));
  r = RunCommand(best_practices + testing::ShellQuote(testing::VircamBinary().string()) + " " + remap);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("Vulkan validation"), std::string::npos) << r.err;
}

// Under tools/sanitize.sh a sanitizer report ends the CLI with exit 1, the same code as a refused
// input, so testing::RunCommand fails the test on the report itself (a report in a real run is
// what this guards against; here the shell prints the sanitizers' report lines instead).
TEST(CliSanitizers, AReportInTheOutputFailsTheTest) {
  EXPECT_NONFATAL_FAILURE(RunCommand("echo '==1==ERROR: AddressSanitizer: heap-buffer-overflow' >&2; exit 1"),
                          "a sanitizer report (ERROR: AddressSanitizer)");
  EXPECT_NONFATAL_FAILURE(RunCommand("echo '==1==ERROR: LeakSanitizer: detected memory leaks' >&2; exit 1"),
                          "a sanitizer report (ERROR: LeakSanitizer)");
  EXPECT_NONFATAL_FAILURE(RunCommand("echo 'a.cpp:3:7: runtime error: signed integer overflow'; exit 1"),
                          "a sanitizer report (: runtime error: )");
  EXPECT_EQ(RunCommand("echo 'error: the file has an error'; exit 1").exit_code, 1);
}

TEST_F(Cli, InverseRemapPaintsAFisheyeBackOntoThePanorama) {
  auto fish = dir_ / "out" / "fish.png";
  ASSERT_EQ(RunCommand(Vircam("remap " + ShellQuote(pano_) + " --to fisheye3 --rotate 40,10,0 --out " + ShellQuote(fish)))
                .exit_code,
            0);
  auto r = RunCommand(Vircam("remap " + ShellQuote(fish) + " --from fisheye3 --to equirect:256x128 --rotate 40,10,0 " +
                             "--invert-rotation --out " + ShellQuote(dir_ / "out" / "back.png") + " --mask " +
                             ShellQuote(dir_ / "out" / "m.png")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Image back = ReadImage(dir_ / "out" / "back.png"), m = ReadImage(dir_ / "out" / "m.png"), orig = ReadImage(pano_);
  // The fisheye looked at lon 40, lat 10 (u = 156.4, v = 56.9): painted back there, not behind.
  EXPECT_EQ(m.at<uint8_t>(156, 57, 0), 255);
  EXPECT_EQ(m.at<uint8_t>(28, 57, 0), 0);
  // Where painted back, it is the original panorama (two resamplings of a smooth image).
  double worst = 0;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 256; ++x)
      if (m.at<uint8_t>(x, y, 0) && std::abs(x - 156) < 50 && std::abs(y - 57) < 35)
        for (int c = 0; c < 3; ++c) worst = std::max(worst, double(std::abs(back.get(x, y, c) - orig.get(x, y, c))));
  EXPECT_LE(worst, 3.0);
}

TEST_F(Cli, TruncatedJpegIsReportedAndNothingIsWritten) {
  auto jpg = dir_ / "in" / "pano.jpg";
  WriteImage(jpg, ReadImage(pano_));
  std::filesystem::resize_file(jpg, std::filesystem::file_size(jpg) / 2);
  auto r = RunCommand(Vircam("remap " + ShellQuote(jpg) + " --to pinhole --out " + ShellQuote(dir_ / "out" / "x.png")));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(jpg.string()), std::string::npos) << r.err;
  EXPECT_TRUE(ListFiles(dir_ / "out").empty());
}

TEST_F(Cli, ImpossibleCameraFilesAreReportedAndNothingIsWritten) {
  const std::pair<std::string, std::string> cases[] = {
      {"model: double_sphere\nimgw: 64\nimgh: 64\nfx: 20\nfy: 20\ncx: 32\ncy: 32\nxi: 0.1\nalpha: 1.5\n",
       "alpha must be in [0, 1]"},
      {"imgw: 64\nimgh: 48\nfx: -40\nfy: 40\ncx: 32\ncy: 24\n", "focal length must be positive"},
  };
  for (const auto& [text, reason] : cases) {
    auto yaml = dir_ / "in" / "bad.yaml";
    testing::WriteTextFile(yaml, text);
    auto r = RunCommand(Vircam("remap " + ShellQuote(pano_) + " --to " + ShellQuote(yaml) + " --out " +
                               ShellQuote(dir_ / "out" / "x.png")));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find(yaml.string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(reason), std::string::npos) << r.err;
    EXPECT_TRUE(ListFiles(dir_ / "out").empty());
  }
}

TEST_F(Cli, UnknownPresetIsReported) {
  auto r = RunCommand(Vircam("remap " + ShellQuote(pano_) + " --to fisheye9 --out " + ShellQuote(dir_ / "out" / "x.png")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("fisheye9"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("fisheye3"), std::string::npos) << "should list the presets: " << r.err;
  EXPECT_TRUE(ListFiles(dir_ / "out").empty());
}

// The start of a 16384 x 8192 RGBA 16-bit PNG (1 GiB of pixels, above the 512 MiB that lavapipe
// can bind: 4 bytes x maxTexelBufferElements): signature and header chunk, then the data cut
// short. vircam must refuse it from the header, before decoding anything.
void WriteLargePngHeader(const std::filesystem::path& path) {
  auto crc32 = [](const std::vector<uint8_t>& d) {
    uint32_t c = 0xffffffffu;
    for (uint8_t b : d) {
      c ^= b;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return ~c;
  };
  auto be32 = [](std::vector<uint8_t>& v, uint32_t x) {
    for (int s = 24; s >= 0; s -= 8) v.push_back(uint8_t(x >> s));
  };
  std::vector<uint8_t> file = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> ihdr = {'I', 'H', 'D', 'R'};
  be32(ihdr, 16384), be32(ihdr, 8192);
  ihdr.insert(ihdr.end(), {16, 6, 0, 0, 0});  // 16-bit, RGBA, deflate, no filter, no interlace
  be32(file, 13);
  file.insert(file.end(), ihdr.begin(), ihdr.end());
  be32(file, crc32(ihdr));
  std::vector<uint8_t> idat = {'I', 'D', 'A', 'T', 0x78, 0x9c};
  be32(file, 1000);
  file.insert(file.end(), idat.begin(), idat.end());
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(file.data()), std::streamsize(file.size()));
}

TEST_F(Cli, InputTooLargeForTheDeviceIsReported) {
  auto big = dir_ / "in" / "big.png";
  WriteLargePngHeader(big);
  auto r = RunCommand(Vircam("remap " + ShellQuote(big) + " --to pinhole --out " + ShellQuote(dir_ / "out" / "x.exr")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(big.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("maxTexelBufferElements"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("16384x8192"), std::string::npos) << r.err;
  EXPECT_TRUE(ListFiles(dir_ / "out").empty());
}

TEST_F(Cli, BadCommandLinesExitWithUsageOrFailure) {
  EXPECT_EQ(RunCommand(Vircam("remap " + ShellQuote(pano_))).exit_code, 2);  // --to, --out missing
  EXPECT_EQ(RunCommand(Vircam("remap " + ShellQuote(pano_) + " --to pinhole --out x.png --interp cubic")).exit_code, 2);
  auto r = RunCommand(Vircam("remap " + ShellQuote(pano_) + " --to pinhole --rotate 1,2 --out " +
                             ShellQuote(dir_ / "out" / "x.png")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--rotate"), std::string::npos) << r.err;
  EXPECT_TRUE(ListFiles(dir_ / "out").empty());
}

TEST_F(Cli, CamerasListsThePresetsAndPrintsOne) {
  auto r = RunCommand(Vircam("cameras"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* n : {"360", "pinhole", "fisheye1", "fisheye2", "fisheye3"})
    EXPECT_NE(r.out.find(n), std::string::npos) << r.out;
  r = RunCommand(Vircam("cameras fisheye3"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("xi:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("imgw: 1280"), std::string::npos) << r.out;
}

TEST_F(Cli, DevicesListsTheVulkanDevices) {
  auto json = RunCommand(Vircam("devices --json"));
  ASSERT_EQ(json.exit_code, 0) << json.err;
  auto devices = nlohmann::json::parse(json.out);
  ASSERT_GE(devices.size(), 1u);
  auto table = RunCommand(Vircam("devices"));
  ASSERT_EQ(table.exit_code, 0) << table.err;
  for (const auto& d : devices) {
    EXPECT_GT(d["max_storage_buffer_range"].get<uint64_t>(), 0u);
    EXPECT_NE(table.out.find(d["name"].get<std::string>()), std::string::npos) << table.out;
  }
}

}  // namespace
}  // namespace vircam
