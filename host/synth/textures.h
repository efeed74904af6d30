#pragma once
// Procedural textures for the synthetic scenes of `vircam synth` (host/synth/scenes.h): feature-rich
// on purpose (every texture has structure at several scales, so SIFT finds keypoints on every
// surface), seamless where they repeat (noise lattices wrap at the texture's edge), and a pure
// function of their seed.
//
// Randomness: SplitMix64 (Steele et al. 2014) only — never std:: distributions, whose output
// differs between standard libraries — so a seed gives the same bytes everywhere. Drawing (shapes,
// text) is OpenCV's (imgproc), which is deterministic for given inputs.
//
// All textures are U8 RGB, sRGB-encoded (what scene.h's Texture holds).
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "engine/core/image.h"

namespace vircam::synth {

// A SplitMix64 stream: Next() is the generator, the rest are drawn from it.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next();
  double Uniform();                      // [0, 1), top 53 bits
  double Uniform(double lo, double hi);  // [lo, hi)
  int Int(int n);                        // [0, n), n >= 1
  double Normal();                       // standard normal (Box-Muller on two draws)

 private:
  uint64_t state_;
};

// Mixes a seed with a tag (a texture's role, a bay's index) into a new seed.
uint64_t MixSeed(uint64_t seed, uint64_t tag);

// sRGB-encoded colour (0..1 per channel) for drawing.
using Rgb = Eigen::Vector3f;

// fBm value noise between colours a and b (plaster, concrete, stone): `period` lattice cells across
// at the coarsest octave, `octaves` octaves; seamless.
Image NoiseTexture(uint64_t seed, int size, const Rgb& a, const Rgb& b, int period = 8, int octaves = 5);
// Marble-like veins (columns, pillars): a sine of noise-warped coordinates; seamless.
Image MarbleTexture(uint64_t seed, int size, const Rgb& base, const Rgb& vein);
// Running-bond bricks, `rows` courses and `cols` bricks per course; each brick's colour varies
// around `brick`, with mortar lines and noise; seamless.
Image BrickTexture(uint64_t seed, int size, int rows, int cols, const Rgb& brick, const Rgb& mortar);
// Square floor tiles, `n` x `n`, each of one of the palette colours (chosen per tile), with some
// tiles patterned (cross, diagonal, inset), grout and noise; seamless.
Image TileTexture(uint64_t seed, int size, int n, const Rgb& a, const Rgb& b, const Rgb& grout);
// A poster: a background gradient, random shapes (circles, rectangles, triangles, stripes),
// a headline of random glyphs and lines of small text. Different seeds give different posters.
Image PosterTexture(uint64_t seed, int width, int height);
// A sign: a coloured plate with a border, `text` large, an arrow or pictogram beside it.
Image SignTexture(uint64_t seed, int width, int height, const std::string& text);
// Planks with grain (doors, benches, ceiling panels); seamless.
Image WoodTexture(uint64_t seed, int size, int planks, const Rgb& light, const Rgb& dark);

}  // namespace vircam::synth
