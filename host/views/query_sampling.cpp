#include "host/views/query_sampling.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace vircam {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

uint64_t Fnv1a(std::string_view s) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

std::string Range(double a, double b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "U[%g,%g]", a, b);
  return buf;
}

}  // namespace

double SampleUniform(uint64_t seed, std::string_view key, uint64_t j, uint64_t i) {
  const uint64_t stream = SplitMix64(SplitMix64(seed ^ Fnv1a(key)) + j);
  return double(SplitMix64(stream + 0x632be59bd9b4e019ull * (i + 1)) >> 11) * 0x1.0p-53;
}

void RotationDistribution::Check() const {
  if (!(pitch_min <= pitch_max)) throw std::invalid_argument("pitch range: min must be <= max");
  if (!(roll_min <= roll_max)) throw std::invalid_argument("roll range: min must be <= max");
  if (pitch_min < -90 || pitch_max > 90) throw std::invalid_argument("pitch range must lie within [-90, 90] degrees");
  if (roll_min < -180 || roll_max > 180) throw std::invalid_argument("roll range must lie within [-180, 180] degrees");
}

std::string RotationDistribution::Describe() const {
  if (kind == Kind::SO3) return "uniform on SO(3)";
  return "yaw U[-180,180) pitch " + Range(pitch_min, pitch_max) + " roll " + Range(roll_min, roll_max);
}

Mat3 SampleRotation(uint64_t seed, std::string_view key, uint64_t j, const RotationDistribution& d) {
  auto u = [&](uint64_t i) { return SampleUniform(seed, key, j, i); };
  if (d.kind == RotationDistribution::Kind::SO3) {
    // Shoemake: q = (sqrt(1-u0) sin 2pi u1, sqrt(1-u0) cos 2pi u1, sqrt(u0) sin 2pi u2, sqrt(u0) cos 2pi u2).
    const double a = std::sqrt(1 - u(0)), b = std::sqrt(u(0));
    const double t1 = 2 * std::numbers::pi * u(1), t2 = 2 * std::numbers::pi * u(2);
    const Eigen::Quaterniond q(b * std::cos(t2), a * std::sin(t1), a * std::cos(t1), b * std::sin(t2));  // (w, x, y, z)
    return q.normalized().toRotationMatrix();
  }
  const double yaw = -180 + 360 * u(0);
  const double pitch = d.pitch_min + (d.pitch_max - d.pitch_min) * u(1);
  const double roll = d.roll_min + (d.roll_max - d.roll_min) * u(2);
  return RotationFromYawPitchRoll(yaw, pitch, roll);
}

}  // namespace vircam
