#include "host/jobs/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace vircam {
namespace {

TEST(Progress, FormatsDurations) {
  EXPECT_EQ(FormatDuration(0), "0s");
  EXPECT_EQ(FormatDuration(59.4), "59s");
  EXPECT_EQ(FormatDuration(173), "2m53s");
  EXPECT_EQ(FormatDuration(3720), "1h02m");
  EXPECT_EQ(FormatDuration(-1), "?");
  EXPECT_EQ(FormatDuration(1.0 / 0.0), "?");
}

std::string Printed(bool tty, const std::vector<ProgressState>& updates) {
  char* buf = nullptr;
  size_t size = 0;
  std::FILE* f = open_memstream(&buf, &size);
  ProgressPrinter p(f, "job", "frames", tty ? 1 : 0, 30);
  for (const auto& u : updates) p.Update(u);
  p.Finish();
  std::fclose(f);
  std::string s(buf, size);
  std::free(buf);
  return s;
}

TEST(Progress, LogLinesEveryTenthAndTheLast) {
  std::vector<ProgressState> u;
  for (size_t i = 1; i <= 20; ++i) u.push_back({i, 20, double(i)});  // 1 frame/s
  const std::string s = Printed(false, u);
  // The first frame, then deciles 1..10 of 20 frames (every other frame); 1 frame/s, so the ETA is
  // the number of frames left in seconds.
  EXPECT_EQ(s.rfind("job: 1/20 frames (5%), 1.00 frames/s, ETA 19s\n", 0), 0u) << s;
  EXPECT_NE(s.find("job: 2/20 frames (10%), 1.00 frames/s, ETA 18s\n"), std::string::npos) << s;
  EXPECT_NE(s.find("job: 20/20 frames (100%), 1.00 frames/s, ETA 0s\n"), std::string::npos) << s;
  EXPECT_EQ(s.find("job: 3/20"), std::string::npos) << s;
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 11);
}

TEST(Progress, BarRedrawsInPlaceAndEndsItsLine) {
  const std::string s = Printed(true, {{5, 10, 2.0}, {10, 10, 4.0}});
  EXPECT_NE(s.find("\rjob [############............] 5/10 frames  2.50 frames/s  ETA 2s"), std::string::npos) << s;
  EXPECT_NE(s.find("10/10 frames"), std::string::npos) << s;
  EXPECT_EQ(s.back(), '\n');
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 1);
}

}  // namespace
}  // namespace vircam
