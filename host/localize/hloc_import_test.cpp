// hloc's HDF5 files, written here with the HDF5 C API the way hloc's h5py code lays them out, read
// back by hloc_import; and the correspondences they give equal the built-in SIFT path's when they
// hold the same keypoints and matches.
#include "host/localize/hloc_import.h"

#include <cstring>

#include <gtest/gtest.h>
#include <hdf5.h>

#include "host/dataset/loc360.h"
#include "host/io/image_io.h"
#include "host/localize/localize.h"
#include "tests/support/test_support.h"
#include "tests/support/textured_corridor.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

// A writer for test files: groups made on the way (as h5py's create_group("a/b/c") does).
class H5Writer {
 public:
  explicit H5Writer(const fs::path& path) : file_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    EXPECT_GE(file_, 0);
    lcpl_ = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl_, 1);
  }
  ~H5Writer() {
    H5Pclose(lcpl_);
    H5Fclose(file_);
  }
  // `file_type` is how it is stored, `mem_type` what `data` holds.
  void Write(const std::string& path, std::vector<hsize_t> dims, hid_t file_type, hid_t mem_type, const void* data) {
    const hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
    const hid_t d = H5Dcreate2(file_, path.c_str(), file_type, space, lcpl_, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(d, 0) << path;
    EXPECT_GE(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0) << path;
    H5Dclose(d);
    H5Sclose(space);
  }
  // hloc's feature group: keypoints N x 2 (hloc's convention: vircam's − 0.5), descriptors D x N.
  void WriteFeatures(const std::string& name, const Features& f, hid_t keypoint_type = H5T_IEEE_F32LE) {
    std::vector<float> kp;
    for (const auto& k : f.keypoints) kp.insert(kp.end(), {float(k.x() - 0.5), float(k.y() - 0.5)});
    Write(name + "/keypoints", {f.size(), 2}, keypoint_type, H5T_NATIVE_FLOAT, kp.data());
    std::vector<float> d(f.descriptors.size());
    for (size_t i = 0; i < f.size(); ++i)
      for (int j = 0; j < f.dim; ++j) d[size_t(j) * f.size() + i] = f.descriptor(i)[j];
    Write(name + "/descriptors", {hsize_t(f.dim), f.size()}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, d.data());
    std::vector<float> scores(f.size(), 1.f);
    Write(name + "/scores", {f.size()}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, scores.data());
  }
  // hloc's match group: matches0 per keypoint of the first image (int16 as hloc stores them).
  void WriteMatches(const std::string& key, const std::vector<int>& matches0) {
    std::vector<int16_t> m(matches0.begin(), matches0.end());
    Write(key + "/matches0", {m.size()}, H5T_STD_I16LE, H5T_NATIVE_INT16, m.data());
    std::vector<float> s(m.size(), 0.5f);
    Write(key + "/matching_scores0", {m.size()}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, s.data());
  }

 private:
  hid_t file_;
  hid_t lcpl_;
};

// IEEE half precision, as h5py stores numpy's float16.
hid_t Float16Type() {
  const hid_t t = H5Tcopy(H5T_IEEE_F32LE);
  H5Tset_fields(t, 15, 10, 5, 0, 10);
  H5Tset_size(t, 2);
  H5Tset_ebias(t, 15);
  return t;
}

Features Small(std::vector<Eigen::Vector2d> kps, int dim) {
  Features f;
  f.keypoints = std::move(kps);
  f.dim = dim;
  for (size_t i = 0; i < f.keypoints.size() * size_t(dim); ++i) f.descriptors.push_back(float(i) * 0.25f);
  return f;
}

TEST(HlocImport, PairKeysAreHlocsNamesToPair) {
  EXPECT_EQ(HlocPairKey("query_360/d_1/image/q.jpg", "mapping/d_0/image/r.jpg"), "query_360-d_1-image-q.jpg/mapping-d_0-image-r.jpg");
  EXPECT_EQ(HlocPairKeyOld("a/b.jpg", "c.jpg"), "a-b.jpg_c.jpg");
}

TEST(HlocImport, ReadsFeaturesInVircamsConventionWithDescriptorsTransposed) {
  testing::TempDir dir;
  const Features a = Small({{10.5, 20.5}, {0.25, 3.75}, {100, 7}}, 4);
  const Features b = Small({{1.5, 2.5}, {8, 9}}, 4);
  {
    H5Writer w(dir / "features.h5");
    w.WriteFeatures("mapping/daytime_360_0/image/r0.png", a);
    const hid_t f16 = Float16Type();
    w.WriteFeatures("q.png", b, f16);  // float16 keypoints (hloc's as_half); these values are exact in half
    H5Tclose(f16);
  }
  const HlocFeatureFile file(dir / "features.h5");
  const auto ra = file.Read("mapping/daytime_360_0/image/r0.png");
  ASSERT_TRUE(ra);
  ASSERT_EQ(ra->size(), 3u);
  EXPECT_EQ(ra->dim, 4);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(ra->keypoints[i].x(), a.keypoints[i].x());  // hloc's + 0.5 = vircam's
    EXPECT_DOUBLE_EQ(ra->keypoints[i].y(), a.keypoints[i].y());
  }
  EXPECT_EQ(ra->descriptors, a.descriptors);
  const auto rb = file.Read("q.png");
  ASSERT_TRUE(rb);
  ASSERT_EQ(rb->size(), 2u);
  EXPECT_DOUBLE_EQ(rb->keypoints[1].x(), 8.0);
  EXPECT_DOUBLE_EQ(rb->keypoints[1].y(), 9.0);
  EXPECT_FALSE(file.Read("mapping/daytime_360_0/image/r9.png"));
  EXPECT_FALSE(file.Read("nothing/at/all.png"));
}

TEST(HlocImport, ReadsMatchesInEveryKeyFormAndOrder) {
  testing::TempDir dir;
  {
    H5Writer w(dir / "matches.h5");
    w.WriteMatches(HlocPairKey("q/a.png", "m/r0.png"), {2, -1, 0});        // new form, (query, reference)
    w.WriteMatches(HlocPairKey("m/r1.png", "q/a.png"), {-1, 1, 0, -1});    // new form, stored (reference, query)
    w.WriteMatches(HlocPairKeyOld("q/a.png", "m/r2.png"), {-1, -1, 1});    // old form
  }
  const HlocMatchFile file(dir / "matches.h5");
  auto m0 = file.Read("q/a.png", "m/r0.png", 3, 3);
  ASSERT_TRUE(m0);
  ASSERT_EQ(m0->size(), 2u);
  EXPECT_EQ((*m0)[0].query, 0);
  EXPECT_EQ((*m0)[0].reference, 2);
  EXPECT_EQ((*m0)[1].query, 2);
  EXPECT_EQ((*m0)[1].reference, 0);
  auto m1 = file.Read("q/a.png", "m/r1.png", 3, 4);  // reference keypoint 1 -> query 1, 2 -> 0
  ASSERT_TRUE(m1);
  ASSERT_EQ(m1->size(), 2u);
  EXPECT_EQ((*m1)[0].query, 0);
  EXPECT_EQ((*m1)[0].reference, 2);
  EXPECT_EQ((*m1)[1].query, 1);
  EXPECT_EQ((*m1)[1].reference, 1);
  auto m2 = file.Read("q/a.png", "m/r2.png", 3, 2);
  ASSERT_TRUE(m2);
  ASSERT_EQ(m2->size(), 1u);
  EXPECT_EQ((*m2)[0].query, 2);
  EXPECT_EQ((*m2)[0].reference, 1);
  EXPECT_FALSE(file.Read("q/a.png", "m/r3.png", 3, 3));
  // Counts that do not fit the file: errors that name the file and the dataset.
  try {
    file.Read("q/a.png", "m/r0.png", 4, 3);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("matches.h5: q-a.png/m-r0.png/matches0: shape 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(file.Read("q/a.png", "m/r0.png", 3, 2), std::runtime_error);  // index 2 of 2 keypoints
}

TEST(HlocImport, BadFilesAreErrorsNamingThem) {
  testing::TempDir dir;
  try {
    HlocFeatureFile f(dir / "missing.h5");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5: no such file"), std::string::npos) << e.what();
  }
  testing::WriteTextFile(dir / "text.h5", "not hdf5\n");
  EXPECT_THROW(HlocMatchFile(dir / "text.h5"), std::runtime_error);
  {
    H5Writer w(dir / "bad.h5");
    const float kp[6] = {1, 2, 3, 4, 5, 6};
    w.Write("img.png/keypoints", {2, 3}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, kp);
  }
  try {
    HlocFeatureFile(dir / "bad.h5").Read("img.png");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.h5: img.png/keypoints: shape 2x3, expected N x 2"), std::string::npos) << e.what();
  }
}

// Found by tests/fuzz/hloc_h5_fuzz.cpp: a chunked dataset never written costs a few bytes for any
// shape; the shape is refused before it is allocated.
TEST(HlocImport, HugeDeclaredShapeIsRefused) {
  testing::TempDir dir;
  {
    const hid_t file = H5Fcreate((dir / "huge.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t dims[2] = {100000000, 2}, chunk[2] = {16, 2};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    H5Pset_chunk(dcpl, 2, chunk);
    const hid_t d = H5Dcreate2(file, "q.jpg/keypoints", H5T_IEEE_F32LE, space, lcpl, dcpl, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Pclose(lcpl);
    H5Sclose(space);
    H5Fclose(file);
  }
  EXPECT_LT(std::filesystem::file_size(dir / "huge.h5"), 100000u);
  try {
    HlocFeatureFile(dir / "huge.h5").Read("q.jpg");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("huge.h5: q.jpg/keypoints: shape 100000000x2 is more than vircam reads from one dataset (256 MiB)"),
              std::string::npos) << e.what();
  }
}

// The same keypoints and matches through hloc's files give the built-in path's correspondences.
TEST(HlocImport, CorrespondencesEqualTheBuiltInPath) {
  const testing::TexturedCorridor corridor;
  const Camera pano = Camera::Equirect(512, 256);
  const Pose ref_pose = testing::PoseAt(0, {0, 0, -3});
  const Pose q_pose = testing::PoseAt(30, {0.3, 0.1, -2.6});
  Image range;
  const Image ref_img = corridor.Render(pano, ref_pose, &range);
  const Image q_img = corridor.Render(pano, q_pose);
  const FeatureOptions o{.max_width = 0, .max_features = 1500, .root_sift = true};
  const Features fr = ExtractFeatures(ref_img, o), fq = ExtractFeatures(q_img, o);
  const std::vector<Match> m = MatchFeatures(fq, fr);
  ASSERT_GT(m.size(), 50u);
  Correspondences2D3D built_in;
  AddCorrespondences(pano, fq, pano, ref_pose, fr, range, m, built_in);

  testing::TempDir dir;
  const std::string qn = "query_360/daytime_360_1/image/q0.png", rn = "mapping/daytime_360_0/image/r0.png";
  {
    H5Writer fw(dir / "feats.h5");
    fw.WriteFeatures(qn, fq);
    fw.WriteFeatures(rn, fr);
    H5Writer mw(dir / "matches.h5");
    std::vector<int> matches0(fq.size(), -1);
    for (const Match& x : m) matches0[size_t(x.query)] = x.reference;
    mw.WriteMatches(HlocPairKey(qn, rn), matches0);
  }
  const HlocFeatureFile ff(dir / "feats.h5");
  const HlocMatchFile mf(dir / "matches.h5");
  const Features hq = *ff.Read(qn), hr = *ff.Read(rn);
  const std::vector<Match> hm = *mf.Read(qn, rn, hq.size(), hr.size());
  Correspondences2D3D imported;
  AddCorrespondences(pano, hq, pano, ref_pose, hr, range, hm, imported);
  ASSERT_EQ(imported.points_in_world.size(), built_in.points_in_world.size());
  ASSERT_GT(imported.points_in_world.size(), 50u);
  for (size_t i = 0; i < imported.points_in_world.size(); ++i) {
    // Keypoints went through float32 (exact here: full-size detection, x_cv + 0.5) and back.
    EXPECT_LT((imported.query_pixels[i] - built_in.query_pixels[i]).norm(), 1e-9);
    EXPECT_LT((imported.bearings_in_cam[i] - built_in.bearings_in_cam[i]).norm(), 1e-12);
    EXPECT_LT((imported.points_in_world[i] - built_in.points_in_world[i]).norm(), 1e-9);
  }
}

// LocalizeScene with hloc files holding what the built-in path computes: the same poses, bit for
// bit (the same correspondences in the same order, the same RANSAC seed).
TEST(HlocImport, LocalizeSceneWithHlocFilesGivesTheBuiltInPoses) {
  testing::TempDir dir;
  const fs::path s = dir / "scene";
  const testing::TexturedCorridor corridor;
  const Camera pano = Camera::Equirect(512, 256);
  const Pose ref_pose = testing::PoseAt(0, {0, 0, -3});
  Image range;
  const Image ref_img = corridor.Render(pano, ref_pose, &range);
  WriteImage(s / "mapping/daytime_360_0/image/r0.png", ref_img);
  WriteImage(s / "mapping/daytime_360_0/depth/r0.exr", range);
  WritePoses(s / "mapping/daytime_360_0/camera_pose.json", {{"r0.png", ref_pose}}, PoseFormat::Loc360Json);
  const Pose q_pose = testing::PoseAt(30, {0.3, 0.1, -2.6});
  const Image q_img = corridor.Render(pano, q_pose);
  WriteImage(s / "query_360/daytime_360_1/image/q0.png", q_img);
  WritePoses(s / "query_360/daytime_360_1/camera_pose.json", {{"q0.png", q_pose}}, PoseFormat::Loc360Json);
  const std::string qn = "query_360/daytime_360_1/image/q0.png", rn = "mapping/daytime_360_0/image/r0.png";
  testing::WriteTextFile(dir / "pairs.txt", qn + " " + rn + "\n");

  LocalizeOptions opt;
  opt.pairs = {dir / "pairs.txt"};
  opt.reference_features.max_features = opt.query_features.max_features = 1500;
  const Loc360Scene scene = OpenLoc360Scene(s);
  ASSERT_EQ(LocalizeScene(scene, dir / "built_in", opt).localized, 1u);

  const Features fq = ExtractFeatures(q_img, opt.query_features), fr = ExtractFeatures(ref_img, opt.reference_features);
  {
    H5Writer fw(dir / "feats.h5");
    fw.WriteFeatures(qn, fq);
    fw.WriteFeatures(rn, fr);
    H5Writer mw(dir / "matches.h5");
    std::vector<int> matches0(fq.size(), -1);
    for (const Match& x : MatchFeatures(fq, fr, opt.ratio)) matches0[size_t(x.query)] = x.reference;
    mw.WriteMatches(HlocPairKey(qn, rn), matches0);
  }
  opt.hloc_features = dir / "feats.h5";
  opt.hloc_matches = dir / "matches.h5";
  ASSERT_EQ(LocalizeScene(scene, dir / "hloc", opt).localized, 1u);
  const std::string a = testing::ReadTextFile(dir / "built_in/query_360/daytime_360_1.txt");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(testing::ReadTextFile(dir / "hloc/query_360/daytime_360_1.txt"), a);
  const PoseList est = ReadPoses(dir / "hloc/query_360/daytime_360_1.txt", PoseFormat::Hloc);
  EXPECT_LT((est.at(0).pose.center_in_world() - q_pose.center_in_world()).norm(), 0.05);

  // A pair the matches file lacks fails the query, naming the file and the pair.
  testing::WriteTextFile(dir / "pairs2.txt", qn + " " + rn + "\n");
  {
    H5Writer mw(dir / "matches.h5");  // truncated: no pairs
    mw.WriteMatches("other/pair", {-1});
  }
  const LocalizeSummary sum = LocalizeScene(scene, dir / "hloc2", opt);
  EXPECT_EQ(sum.failed, 1u);
  const std::string log = testing::ReadTextFile(dir / "hloc2/query_360/daytime_360_1.log");
  EXPECT_NE(log.find("matches.h5: no matches of query_360-daytime_360_1-image-q0.png/mapping-daytime_360_0-image-r0.png"), std::string::npos) << log;
  opt.hloc_matches.clear();
  EXPECT_THROW(LocalizeScene(scene, dir / "hloc3", opt), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
