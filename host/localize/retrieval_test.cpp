#include "host/localize/retrieval.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "tests/support/textured_corridor.h"

namespace vircam {
namespace {

Features MakeFeatures(int dim, const std::vector<std::vector<float>>& rows) {
  Features f;
  f.dim = dim;
  for (const auto& r : rows) {
    f.keypoints.emplace_back(0, 0);
    f.descriptors.insert(f.descriptors.end(), r.begin(), r.end());
  }
  return f;
}

// Points around `count` well separated centres (10 apart on the axes), sigma 0.1.
Features Blobs(int dim, int count, int per_centre, uint64_t seed, std::vector<std::vector<float>>* centres) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.f, 0.1f);
  std::vector<std::vector<float>> rows;
  centres->clear();
  for (int k = 0; k < count; ++k) {
    std::vector<float> c(size_t(dim), 0.f);
    c[size_t(k % dim)] = 10.f * float(1 + k / dim);
    centres->push_back(c);
  }
  for (int i = 0; i < per_centre; ++i)
    for (int k = 0; k < count; ++k) {
      std::vector<float> r = (*centres)[size_t(k)];
      for (float& v : r) v += noise(rng);
      rows.push_back(r);
    }
  return MakeFeatures(dim, rows);
}

TEST(Vlad, MatchesAHandComputedVector) {
  VladCodebook cb{.clusters = 2, .dim = 2, .centres = {0, 0, 10, 10}};
  const Features f = MakeFeatures(2, {{1, 0}, {0, 4}, {10, 11}});
  // Residual sums (1, 4) and (0, 1); signed square roots (1, 2), (0, 1); blocks to unit length
  // (1, 2)/√5 and (0, 1); then the whole to unit length: / √2.
  const std::vector<float> v = VladDescriptor(f, cb);
  const std::vector<double> expect = {1 / std::sqrt(10.0), 2 / std::sqrt(10.0), 0, 1 / std::sqrt(2.0)};
  ASSERT_EQ(v.size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_NEAR(v[i], expect[i], 1e-6) << i;
  EXPECT_NEAR(VladSimilarity(v, v), 1.0, 1e-6);
  // Signs survive the square root: a residual of -9 gives -3 before normalisation.
  const std::vector<float> neg = VladDescriptor(MakeFeatures(2, {{-9, 0}}), cb);
  EXPECT_NEAR(neg[0], -1.0, 1e-6);
  EXPECT_EQ(neg[1], 0.f);
  // No descriptors: the zero vector.
  for (float x : VladDescriptor(MakeFeatures(2, {}), cb)) EXPECT_EQ(x, 0.f);
}

TEST(Vlad, AssignmentIsTheBruteForceNearestCentre) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  VladCodebook cb{.clusters = 7, .dim = 16, .centres = {}};
  for (int i = 0; i < 7 * 16; ++i) cb.centres.push_back(u(rng));
  std::vector<std::vector<float>> rows(500, std::vector<float>(16));
  for (auto& r : rows)
    for (float& x : r) x = u(rng);
  const Features f = MakeFeatures(16, rows);
  const std::vector<int> a = AssignToCentres(f, cb);
  for (size_t i = 0; i < rows.size(); ++i) {
    int best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 7; ++k) {
      double d = 0;
      for (int j = 0; j < 16; ++j) d += std::pow(double(rows[i][size_t(j)]) - cb.centre(k)[j], 2);
      if (d < bd) bd = d, best = k;
    }
    // Ties within float rounding may go either way; they do not occur with these draws.
    EXPECT_EQ(a[i], best) << i;
  }
}

TEST(KMeans, RecoversSeparatedCentresAndIsDeterministic) {
  std::vector<std::vector<float>> truth;
  const Features f = Blobs(8, 5, 200, 11, &truth);
  const Features* ptr[] = {&f};
  for (size_t max_samples : {size_t(100000), size_t(400)}) {
    SCOPED_TRACE(max_samples);
    KMeansOptions o{.clusters = 5, .iterations = 30, .max_samples = max_samples, .seed = 7};
    const VladCodebook cb = TrainVladCodebook(ptr, o);
    ASSERT_EQ(cb.centres.size(), 5u * 8u);
    // Each true centre has one learnt centre within 0.06 (a mean of >= 80 points of sigma 0.1 in
    // 8 dimensions is off by about 0.03).
    for (const auto& t : truth) {
      double best = 1e9;
      for (int k = 0; k < 5; ++k) {
        double d = 0;
        for (int j = 0; j < 8; ++j) d += std::pow(double(t[size_t(j)]) - cb.centre(k)[j], 2);
        best = std::min(best, std::sqrt(d));
      }
      EXPECT_LT(best, 0.06);
    }
    const VladCodebook again = TrainVladCodebook(ptr, o);
    EXPECT_EQ(std::memcmp(cb.centres.data(), again.centres.data(), cb.centres.size() * sizeof(float)), 0);
  }
}

TEST(KMeans, RejectsTooFewDescriptorsAndBadOptions) {
  const Features f = MakeFeatures(2, {{0, 0}, {1, 1}});
  const Features* ptr[] = {&f};
  EXPECT_THROW(TrainVladCodebook(ptr, {.clusters = 3}), std::invalid_argument);
  EXPECT_THROW(TrainVladCodebook(ptr, {.clusters = 0}), std::invalid_argument);
  // Two identical descriptors and two clusters: both centres sit on them, no division by zero.
  const Features same = MakeFeatures(2, {{1, 1}, {1, 1}});
  const Features* same_ptr[] = {&same};
  const VladCodebook cb = TrainVladCodebook(same_ptr, {.clusters = 2});
  for (float c : cb.centres) EXPECT_EQ(c, 1.f);
}

TEST(Features, AMaskKeepsKeypointsInsideIt) {
  const Image img = testing::TexturedCorridor().Render(Camera::Equirect(480, 240), testing::PoseAt(0, {0, 0, 0}));
  Image mask(480, 240, 1, PixelType::U8);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 240; ++x) mask.at<uint8_t>(x, y, 0) = 255;
  // max_width 240: detection at half size, so the mask is resized too.
  const FeatureOptions o{.max_width = 240, .max_features = 0, .root_sift = true};
  const Features masked = ExtractFeatures(img, o, mask);
  const Features all = ExtractFeatures(img, o);
  ASSERT_GT(masked.size(), 10u);
  size_t right = 0;
  for (const auto& k : all.keypoints) right += k.x() > 244;
  EXPECT_GT(right, 10u);
  for (const auto& k : masked.keypoints) EXPECT_LT(k.x(), 241.0);  // left half, to a detection pixel (2 px)
  EXPECT_THROW(ExtractFeatures(img, o, Image(10, 10, 1, PixelType::U8)), std::invalid_argument);
}

TEST(Retrieval, ModeNamesRoundTripAndOptionsAreChecked) {
  for (RetrievalMode m : {RetrievalMode::Plain, RetrievalMode::Vc1, RetrievalMode::Vc2})
    EXPECT_EQ(RetrievalModeFromName(RetrievalModeName(m)), m);
  EXPECT_FALSE(RetrievalModeFromName("vc3"));
  RetrievalOptions o;
  EXPECT_NO_THROW(o.Check());
  o.vc2_cube_faces = 4;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.top_k = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
