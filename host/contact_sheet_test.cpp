#include "host/contact_sheet.h"

#include <gtest/gtest.h>

namespace vircam {
namespace {

TEST(ContactSheet, ScalesAndPlacesTiles) {
  Image a(64, 32, 1, PixelType::U8), b(20, 20, 3, PixelType::U8);
  std::fill(a.data.begin(), a.data.end(), std::byte{200});
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) b.at<uint8_t>(x, y, 0) = 255, b.at<uint8_t>(x, y, 1) = 0, b.at<uint8_t>(x, y, 2) = 0;
  const Image* tiles[] = {&a, &b};
  Image s = MakeContactSheet(tiles, 16, 2);
  // a: 64x32 -> 32x16; b: 20x20 -> 16x16; width = 2 + 32 + 2 + 16 + 2.
  EXPECT_EQ(s.width, 54);
  EXPECT_EQ(s.height, 20);
  EXPECT_EQ(s.channels, 3);
  EXPECT_EQ(s.at<uint8_t>(2 + 5, 2 + 5, 1), 200);   // gray replicated
  EXPECT_EQ(s.at<uint8_t>(36 + 8, 2 + 8, 0), 255);  // red tile
  EXPECT_EQ(s.at<uint8_t>(36 + 8, 2 + 8, 1), 0);
  EXPECT_EQ(s.at<uint8_t>(0, 0, 0), 24);  // background
}

}  // namespace
}  // namespace vircam
