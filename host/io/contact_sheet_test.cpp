#include "host/io/contact_sheet.h"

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

TEST(ContactSheet, GridStacksRowsLeftAligned) {
  Image a(16, 16, 1, PixelType::U8), b(16, 16, 3, PixelType::U8);
  std::fill(a.data.begin(), a.data.end(), std::byte{100});
  std::fill(b.data.begin(), b.data.end(), std::byte{250});
  std::vector<const Image*> rows[] = {{&a, &a}, {}, {&b}};
  Image g = MakeContactGrid(rows, 16, 2);
  // Row 0: 2 + 16 + 2 + 16 + 2 = 38 wide, 20 high; row 1 (b) shares the 2-pixel gap: 2 + 16 + 2 + 16 + 2 = 38.
  EXPECT_EQ(g.width, 38);
  EXPECT_EQ(g.height, 38);
  EXPECT_EQ(g.channels, 3);
  EXPECT_EQ(g.at<uint8_t>(2 + 3, 2 + 3, 2), 100);        // a, gray to RGB
  EXPECT_EQ(g.at<uint8_t>(20 + 3, 2 + 3, 0), 100);       // second a
  EXPECT_EQ(g.at<uint8_t>(2 + 3, 20 + 3, 0), 250);       // b, first in row 2
  EXPECT_EQ(g.at<uint8_t>(20 + 3, 20 + 3, 0), 24);       // nothing right of b
  std::vector<const Image*> none[] = {{}};
  EXPECT_THROW(MakeContactGrid(none), std::invalid_argument);
}

TEST(ContactSheet, DepthPreviewIsLogScaledNearBright) {
  Image d(4, 1, 1, PixelType::F32);
  d.at<float>(0, 0, 0) = 1.f;   // nearest -> 255
  d.at<float>(1, 0, 0) = 10.f;  // log-midway between 1 and 100 -> 255 - 215 / 2
  d.at<float>(2, 0, 0) = 100.f; // farthest -> 40
  d.at<float>(3, 0, 0) = 0.f;   // no hit -> 0
  Image p = DepthPreview(d);
  EXPECT_EQ(p.at<uint8_t>(0, 0, 0), 255);
  EXPECT_NEAR(p.at<uint8_t>(1, 0, 0), 147.5, 0.5);  // 255 - 215 / 2, rounded either way
  EXPECT_EQ(p.at<uint8_t>(2, 0, 0), 40);
  EXPECT_EQ(p.at<uint8_t>(3, 0, 0), 0);
  EXPECT_THROW(DepthPreview(Image(2, 2, 3, PixelType::F32)), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
