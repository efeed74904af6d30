// The streaming pipeline against the plain remap: every view equals Remapper's single-image result
// (exact bytes, PNG), whatever the thread counts, batch size and memory budget; the budget holds;
// a bad frame fails alone inside a batch; an unwritable view fails alone.
#include "host/stream/frame_pipeline.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "engine/core/rotation.h"
#include "engine/ops/remap_test_util.h"
#include "host/io/image_io.h"
#include "tests/support/gpu_fixture.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

const Camera kPinhole(24, 18, PinholeModel{15, 15, 12, 9});
const Camera kFisheye(20, 20, DoubleSphereModel{6, 6, 10, 10, -0.2, 0.6});

class FramePipeline : public testing::GpuTest {
 protected:
  // `n` frames (64x32 RGB PNG, each a different rotation of the analytic pattern), 3 views each
  // (pinhole, fisheye with its mask, pinhole), into `out`.
  std::vector<FrameTask> MakeTasks(int n, const fs::path& out) {
    std::vector<FrameTask> tasks;
    for (int f = 0; f < n; ++f) {
      const fs::path in = dir_ / "in" / ("frame" + std::to_string(f) + ".png");
      if (!fs::exists(in)) {
        Image pano = testing::RenderAnalytic(Camera::Equirect(64, 32), 3, PixelType::U8);
        for (size_t i = 0; i < pano.data.size(); ++i) pano.data[i] = std::byte(uint8_t(pano.data[i]) ^ uint8_t(f * 37 + i % 7));
        WriteImage(in, pano);
      }
      FrameTask t{in, std::nullopt, {}};
      const std::string s = std::to_string(f);
      t.views.push_back({{kPinhole, RotationFromYawPitchRoll(20.0 * f, 10, 0), Interp::Bilinear}, out / (s + "_a.png"), {}, size_t(f)});
      t.views.push_back({{kFisheye, RotationFromYawPitchRoll(-30, 80, 5.0 * f), Interp::Bicubic},
                         out / (s + "_b.png"), out / (s + "_b_mask.png"), size_t(f)});
      t.views.push_back({{kPinhole, RotationFromYawPitchRoll(170, -40, 0), Interp::Nearest}, out / (s + "_c.png"), {}, size_t(f)});
      tasks.push_back(std::move(t));
    }
    return tasks;
  }

  // The reference: each view by Remapper::Run on its frame alone.
  void ExpectEqualsPlainRemap(const std::vector<FrameTask>& tasks) {
    Remapper remapper(ctx());
    for (const FrameTask& t : tasks) {
      const Image in = ReadImage(t.input);
      for (const ViewTask& v : t.views) {
        const RemapResult r = remapper.Run(in, Camera::Equirect(in.width, in.height), v.output);
        EXPECT_EQ(ReadImage(v.image).data, r.image.data) << v.image;
        if (v.mask) {
          EXPECT_EQ(ReadImage(*v.mask).data, r.mask.data) << *v.mask;
        }
      }
    }
  }

  testing::TempDir dir_;
};

TEST_F(FramePipeline, ViewsEqualThePlainRemapForAnyThreadsBatchBudgetAndFramesInFlight) {
  struct Setting {
    int decode, encode;
    size_t batch, budget, in_flight;
  };
  const Setting settings[] = {{1, 1, 1, 0, 0}, {3, 2, 4, 0, 0}, {2, 3, 8, 25000, 0}, {3, 1, 4, 0, 2}};
  std::vector<std::string> first;
  for (size_t k = 0; k < std::size(settings); ++k) {
    const fs::path out = dir_ / ("out" + std::to_string(k));
    const auto tasks = MakeTasks(7, out);
    StreamOptions o;
    o.decode_threads = settings[k].decode;
    o.encode_threads = settings[k].encode;
    o.max_frames_per_submit = settings[k].batch;
    o.memory_budget = settings[k].budget;
    o.max_frames_in_flight = settings[k].in_flight;
    size_t written = 0, last_done = 0;
    o.on_written = [&](const ViewTask&) { written++; };
    o.on_progress = [&](const StreamProgress& p) {
      EXPECT_EQ(p.frames_done, last_done + 1);
      EXPECT_EQ(p.frames_total, 7u);
      last_done = p.frames_done;
    };
    o.on_failure = [](const StreamFailure& f) { ADD_FAILURE() << f.message(); };
    const StreamStats s = RunFramePipeline(tasks, o, ctx());
    EXPECT_EQ(written, 21u);
    EXPECT_EQ(s.views_written, 21u);
    EXPECT_EQ(s.views_failed, 0u);
    EXPECT_EQ(last_done, 7u);
    if (settings[k].batch == 1) {
      EXPECT_EQ(s.submissions, 7u);
    }
    if (settings[k].budget) {
      EXPECT_LE(s.peak_reserved_bytes, settings[k].budget);
    }
    EXPECT_GE(s.peak_frames_in_flight, 1u);
    EXPECT_LE(s.peak_frames_in_flight, settings[k].in_flight ? settings[k].in_flight : 4 * settings[k].batch) << "setting " << k;
    std::vector<std::string> bytes;
    for (const fs::path& p : testing::ListFiles(out)) bytes.push_back(testing::ReadTextFile(out / p));
    EXPECT_EQ(bytes.size(), 28u);  // 21 views + 7 masks
    if (k == 0) {
      ExpectEqualsPlainRemap(tasks);
      first = bytes;
    } else {
      EXPECT_EQ(bytes, first) << "setting " << k;
    }
  }
}

TEST_F(FramePipeline, AFrameLargerThanTheBudgetRunsAlone) {
  const auto tasks = MakeTasks(3, dir_ / "out");
  StreamOptions o;
  o.memory_budget = 1;  // less than any frame
  const StreamStats s = RunFramePipeline(tasks, o, ctx());
  EXPECT_EQ(s.views_written, 9u);
  // One frame at a time: its input (64x32 RGB8, RGBx on the device: 4 bytes a pixel) and its
  // views (two 24x18x3, one 20x20x3 + mask).
  EXPECT_EQ(s.peak_reserved_bytes, size_t(64 * 32 * 4 + 2 * 24 * 18 * 3 + 20 * 20 * 4));
  EXPECT_EQ(s.submissions, 3u);
  ExpectEqualsPlainRemap(tasks);
}

TEST_F(FramePipeline, ABadFrameFailsAloneInsideABatchAndAnUnwritableViewFailsAlone) {
  auto tasks = MakeTasks(4, dir_ / "out");
  // Frame 1: corrupt. Frame 2: an input camera that does not match the image (the remap throws).
  fs::resize_file(tasks[1].input, fs::file_size(tasks[1].input) / 2);
  tasks[2].input_camera = Camera::Equirect(100, 50);
  // Frame 3, view 0: its folder is a file.
  testing::WriteTextFile(dir_ / "blocker", "x");
  tasks[3].views[0].image = dir_ / "blocker" / "v.png";
  StreamOptions o;
  o.max_frames_per_submit = 8;
  o.decode_threads = 4;  // all frames decoded before the first submission is likely
  std::vector<StreamFailure> failures;
  o.on_failure = [&](const StreamFailure& f) { failures.push_back(f); };
  const StreamStats s = RunFramePipeline(tasks, o, ctx());
  EXPECT_EQ(s.views_written, 5u);  // frame 0's three, frame 3's other two
  EXPECT_EQ(s.views_failed, 7u);
  EXPECT_EQ(s.frames_failed, 2u);
  std::map<std::string, StreamFailure> by_file;
  for (const auto& f : failures) by_file[f.file.string()] = f;
  ASSERT_EQ(by_file.size(), 3u);
  EXPECT_EQ(by_file.at(tasks[1].input.string()).tags, (std::vector<size_t>{1, 1, 1}));
  EXPECT_NE(by_file.at(tasks[1].input.string()).reason.find("cannot read image"), std::string::npos);
  EXPECT_EQ(by_file.at(tasks[2].input.string()).tags, (std::vector<size_t>{2, 2, 2}));
  EXPECT_NE(by_file.at(tasks[2].input.string()).reason.find("remap failed"), std::string::npos);
  EXPECT_EQ(by_file.at((dir_ / "blocker" / "v.png").string()).tags, (std::vector<size_t>{3}));
  for (const auto& v : tasks[0].views) EXPECT_TRUE(fs::exists(v.image));
  EXPECT_TRUE(fs::exists(tasks[3].views[1].image));
  EXPECT_FALSE(fs::exists(tasks[1].views[0].image));
  // No temp file anywhere.
  for (const fs::path& p : testing::ListFiles(dir_ / "out")) EXPECT_EQ(p.string().find(".tmp."), std::string::npos) << p;
}

TEST(StreamOptions, ChecksAndByteSizes) {
  StreamOptions o;
  o.max_frames_per_submit = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  EXPECT_EQ(ParseByteSize("512M"), size_t(512) << 20);
  EXPECT_EQ(ParseByteSize("2g"), size_t(2) << 30);
  EXPECT_EQ(ParseByteSize("1.5GiB"), size_t(3) << 29);
  EXPECT_EQ(ParseByteSize("64kB"), size_t(64) << 10);
  EXPECT_EQ(ParseByteSize("1000"), 1000u);
  for (const char* bad : {"", "G", "-1G", "0", "2X", "1e30T", "abc"}) EXPECT_THROW(ParseByteSize(bad), std::invalid_argument) << bad;
  EXPECT_GE(DefaultMemoryBudget(), size_t(256) << 20);
  EXPECT_LE(DefaultMemoryBudget(), size_t(8) << 30);
}

}  // namespace
}  // namespace vircam
