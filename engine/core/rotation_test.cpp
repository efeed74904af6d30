// The typed forms of a rotation (engine/core/rotation.h): the command line's --rotate / --quat
// and Python's rotate= / quat= / rotation= go through ParseRotation and RotationFromValues.
#include "engine/core/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace vircam {
namespace {

std::string Text(const std::vector<double>& v) {
  std::string s;
  char buf[32];
  for (double x : v) std::snprintf(buf, sizeof buf, "%.17g", x), s += (s.empty() ? "" : ",") + std::string(buf);
  return s;
}

std::string Error(RotationForm form, const std::string& text, const char* what) {
  try {
    ParseRotation(form, text, what);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

// Each form, as text, gives the matrix its own constructor gives (the reference: Eigen's
// AngleAxis / Quaternion through RotationFromYawPitchRoll / RotationFromQuaternion, and the
// matrix itself), to the last bit: the text carries 17 digits.
TEST(RotationForms, TextRoundTripsEveryForm) {
  const Mat3 ypr = RotationFromYawPitchRoll(30, -12.5, 4);
  EXPECT_EQ(ParseRotation(RotationForm::YawPitchRoll, "30,-12.5,4", "--rotate"), ypr);
  // A quaternion is normalized: (w, x, y, z) = (2, 2, 0, 0) is 90 degrees about x.
  const Mat3 q = ParseRotation(RotationForm::Quaternion, "2,2,0,0", "--quat");
  EXPECT_LT((q - Mat3(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))).cwiseAbs().maxCoeff(), 1e-15);
  std::vector<double> rows;
  for (int i = 0; i < 9; ++i) rows.push_back(ypr(i / 3, i % 3));
  EXPECT_EQ(ParseRotation(RotationForm::Matrix, Text(rows), "rotation"), ypr);
  EXPECT_EQ(RotationFromValues(RotationForm::Matrix, rows), ypr);
  EXPECT_EQ(RotationFormSize(RotationForm::YawPitchRoll), 3u);
  EXPECT_EQ(RotationFormSize(RotationForm::Quaternion), 4u);
  EXPECT_EQ(RotationFormSize(RotationForm::Matrix), 9u);
}

TEST(RotationForms, BadTextSaysWhatIsWrong) {
  EXPECT_EQ(Error(RotationForm::YawPitchRoll, "10,x,0", "--rotate"), "--rotate '10,x,0': 'x' is not a number");
  EXPECT_EQ(Error(RotationForm::YawPitchRoll, "10,5deg,0", "--rotate"), "--rotate '10,5deg,0': '5deg' is not a number");
  EXPECT_EQ(Error(RotationForm::Quaternion, "1,0", "--quat"), "--quat '1,0': expected 4 comma-separated numbers");
  EXPECT_EQ(Error(RotationForm::YawPitchRoll, "", "--rotate"), "--rotate '': expected 3 comma-separated numbers");
  EXPECT_EQ(Error(RotationForm::Quaternion, "0,0,0,0", "--quat"), "quaternion must be finite and non-zero");
}

TEST(RotationForms, AMatrixMustBeARotation) {
  // A reflection (det -1) and a scaled rotation (|R^T R - I| = 0.21) are refused; a rotation
  // typed with 5 digits (error ~1e-5) is taken as given.
  EXPECT_EQ(Error(RotationForm::Matrix, "1,0,0,0,1,0,0,0,-1", "rotation"),
            "not a rotation matrix (max |R^T R - I| = 0, det = -1)");
  EXPECT_EQ(Error(RotationForm::Matrix, "1.1,0,0,0,1.1,0,0,0,1.1", "rotation"),
            "not a rotation matrix (max |R^T R - I| = 0.21000000000000019, det = 1.3310000000000004)");
  const Mat3 r = ParseRotation(RotationForm::Matrix, "0.70711,-0.70711,0,0.70711,0.70711,0,0,0,1", "rotation");
  EXPECT_EQ(r(0, 1), -0.70711);
  const std::vector<double> nan(9, NAN);
  EXPECT_THROW(RotationFromValues(RotationForm::Matrix, nan), std::invalid_argument);
  const std::vector<double> two{1, 2};
  EXPECT_THROW(RotationFromValues(RotationForm::YawPitchRoll, two), std::invalid_argument);
}

}  // namespace
}  // namespace vircam
