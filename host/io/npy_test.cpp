// host/io/npy.h on files laid out by hand from NumPy's format description (the e2e test
// LocalizeCli.ReferenceDepthFromPngMillimetresAndNpy reads one np.save wrote).
#include "host/io/npy.h"

#include <cstring>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

// A version-1.0 .npy: magic, header length (little-endian u16), the dict padded to 64 bytes.
std::string Npy(const std::string& dict, const std::string& data) {
  std::string header = dict;
  while ((10 + header.size() + 1) % 64) header += ' ';
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);  // the literal holds a NUL
  out += char(header.size() & 0xff);
  out += char(header.size() >> 8);
  return out + header + data;
}

std::string Floats(std::initializer_list<float> v) {
  std::string s(v.size() * 4, '\0');
  size_t i = 0;
  for (float f : v) std::memcpy(s.data() + 4 * i++, &f, 4);
  return s;
}

std::string Error(const std::filesystem::path& p) {
  try {
    ReadNpyAsFloatImage(p);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Npy, ReadsFloatAndUint16RowMajor) {
  testing::TempDir dir;
  testing::WriteTextFile(dir / "f.npy", Npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", Floats({1, 2, 3, 4, 5, 6})));
  const Image f = ReadNpyAsFloatImage(dir / "f.npy");
  ASSERT_EQ(f.width, 3);
  ASSERT_EQ(f.height, 2);
  EXPECT_EQ(f.at<float>(2, 0, 0), 3.f);
  EXPECT_EQ(f.at<float>(0, 1, 0), 4.f);
  std::string u16 = {char(0xe8), char(0x03), char(0x10), char(0x27)};  // 1000, 10000
  testing::WriteTextFile(dir / "u.npy", Npy("{'descr': '<u2', 'fortran_order': False, 'shape': (1, 2, 1), }", u16));
  const Image u = ReadNpyAsFloatImage(dir / "u.npy");
  EXPECT_EQ(u.at<float>(0, 0, 0), 1000.f);
  EXPECT_EQ(u.at<float>(1, 0, 0), 10000.f);
}

TEST(Npy, BadFilesNameTheFileAndWhatWasExpected) {
  testing::TempDir dir;
  const std::pair<std::string, std::string> cases[] = {
      {"PNG\x89 not numpy at all", "not a .npy file"},
      {Npy("{'descr': '>f4', 'fortran_order': False, 'shape': (1, 1), }", Floats({1})), "dtype >f4, expected <f4, <f8, <u2, <u4 or <i4"},
      {Npy("{'descr': '<f4', 'fortran_order': True, 'shape': (1, 1), }", Floats({1})), "Fortran-ordered array, expected C order"},
      {Npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 3), }", Floats({1})), "shape (2, 2, 3), expected (height, width)"},
      {Npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }", Floats({1, 2, 3})), "truncated data: expected 16 bytes"},
  };
  for (const auto& [bytes, message] : cases) {
    testing::WriteTextFile(dir / "bad.npy", bytes);
    const std::string e = Error(dir / "bad.npy");
    EXPECT_NE(e.find("bad.npy: " + message), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace vircam
