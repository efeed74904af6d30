#pragma once
// Image-quality evaluation of the remap filters (docs/performance.md, "Antialiasing"): a ground
// truth that needs no filter choice.
//
// The scene is an analytic pattern on the unit sphere, PatternValue: four plane waves
// sin(k d . u + phase) restricted to the sphere, with wave numbers tied to the panorama's width
// W (one input pixel at the equator spans theta = 2 pi / W radians): wavelengths of 48 and 24
// input pixels (resolved by every crop up to 8x minification) and of 5 and 3 input pixels (held
// by the panorama, but finer than a 2x-4x minified output can show: what must be filtered away,
// and what aliases when it is not). A wave's local frequency on the sphere varies between 0 and
// its maximum, so every crop sees a spread of frequencies. Values are in [0, 1].
//
//   - the input is the panorama of the pattern: each pixel the mean of s x s samples over its
//     area (RenderPatternPanorama), as a camera's pixel integrates light;
//   - the ground truth of an output camera is, per pixel, the mean of n x n rays (n >= 16) of the
//     *function* over the pixel's area (RenderPatternTruth): no image, no interpolation;
//   - a filter is scored by the PSNR of its remap of the panorama against the truth.
#include <optional>
#include <string_view>

#include "engine/core/camera.h"
#include "engine/core/image.h"
#include "engine/core/rotation.h"

namespace vircam::quality {

// The pattern for a panorama `width` pixels wide, at unit ray d.
double PatternValue(const Vec3& d, int width);

// A width x (width / 2) equirect of the pattern, one float channel, each pixel the mean of
// supersample^2 samples. On up to `threads` threads.
Image RenderPatternPanorama(int width, int supersample = 4, int threads = 2);

struct Truth {
  Image image;  // F32, one channel: the mean of the pattern over each pixel (0 where unseen)
  Image mask;   // U8: 255 where the pixel centre's ray is valid
};
// The truth seen by `camera` at orientation input_from_output in the panorama's frame, for a
// pattern of a `pano_width` panorama: n x n rays per pixel (those the camera sees).
Truth RenderPatternTruth(const Camera& camera, const Mat3& input_from_output, int pano_width, int n = 16,
                         int threads = 2);

// PSNR (peak 1) of `image` (one channel; U8 is divided by 255) against the truth, over the pixels
// where both masks are set. +inf for identical images.
double Psnr(const Image& image, const Image& mask, const Truth& truth);
// Root-mean-square difference of two images (one channel, U8 divided by 255) over the pixels
// where both masks are set.
double RmsDifference(const Image& a, const Image& a_mask, const Image& b, const Image& b_mask);

// The cameras the evaluation uses, for a panorama `pano_width` wide, at minification m (the
// output's pixel at the image centre spans m input pixels at the equator):
//   "pinhole": square, 60 degree field of view (so smaller as m grows);
//   "fisheye3": the 360Loc fisheye3 preset (Double Sphere, 195 degrees) scaled to that pixel size.
// nullopt for another name.
std::optional<Camera> EvaluationCamera(std::string_view name, double m, int pano_width);

}  // namespace vircam::quality
