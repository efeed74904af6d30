#pragma once
// Random virtual-camera rotations for query generation (`vircam crop --sample N`, docs/cli.md).
//
// Each rotation is a pure function of (seed, key, j): key names the crop's frame and camera (e.g.
// "fisheye2/daytime_360_1/00042"), j counts the crops of that frame and camera. No state is carried
// from one crop to the next, so the rotations do not depend on thread counts, shards, the order of
// the work or which outputs already exist (docs/conventions.md, randomness).
//
// The generator: 64-bit FNV-1a of the key, mixed with the seed and j by SplitMix64 (Steele et al.
// 2014), one SplitMix64 stream per rotation; a double in [0, 1) is the top 53 bits / 2^53.
// Distributions of frame_from_crop = c_from_v (docs/conventions.md yaw, pitch, roll: Ry(yaw) Rx(pitch) Rz(roll)):
//   YawPitchRoll  yaw uniform in [-180, 180), pitch uniform in [pitch_min, pitch_max], roll uniform
//                 in [roll_min, roll_max] (degrees). Default pitch [-30, 30], roll [-10, 10]: a
//                 hand-held device's range, more varied than 360Loc's own near-level crops.
//   SO3           uniform on SO(3) (Shoemake's uniform unit quaternion, 1992).
#include <cstdint>
#include <string>
#include <string_view>

#include "engine/core/rotation.h"

namespace vircam {

struct RotationDistribution {
  enum class Kind { YawPitchRoll, SO3 } kind = Kind::YawPitchRoll;
  double pitch_min = -30, pitch_max = 30;  // degrees
  double roll_min = -10, roll_max = 10;    // degrees
  void Check() const;                       // throws std::invalid_argument: min > max, |pitch| > 90
  std::string Describe() const;             // "yaw U[-180,180) pitch U[-30,30] roll U[-10,10]" or "uniform on SO(3)"
};

// The j-th rotation (frame_from_crop) for `key` under `seed`.
Mat3 SampleRotation(uint64_t seed, std::string_view key, uint64_t j, const RotationDistribution& d);

// The generator itself (exposed for tests): the i-th double in [0, 1) of the stream of (seed, key, j).
double SampleUniform(uint64_t seed, std::string_view key, uint64_t j, uint64_t i);

}  // namespace vircam
