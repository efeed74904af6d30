#include "host/views/cube_faces.h"

#include <cstring>
#include <stdexcept>

namespace vircam {

std::array<Image, 6> SplitCubeFaces(const Image& image, const Camera& cube) {
  const auto* model = std::get_if<CubeModel>(&cube.model());
  if (!model) throw std::invalid_argument("SplitCubeFaces: camera " + cube.Describe() + " is not a cube map");
  if (image.width != cube.width() || image.height != cube.height())
    throw std::invalid_argument("SplitCubeFaces: image is " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " but the cube map is " + cube.Describe());
  const int s = model->layout == CubeLayout::Dice ? cube.height() / 3 : cube.height();
  std::array<Image, 6> faces;
  for (int f = 0; f < 6; ++f) {
    const auto [col, row] = CubeFaceTile(model->layout, f);
    faces[f] = Image(s, s, image.channels, image.type);
    for (int y = 0; y < s; ++y)
      std::memcpy(faces[f].data.data() + size_t(y) * faces[f].row_bytes(),
                  image.data.data() + size_t(row * s + y) * image.row_bytes() + size_t(col * s) * image.pixel_bytes(),
                  faces[f].row_bytes());
  }
  return faces;
}

Image JoinCubeFaces(const std::array<Image, 6>& faces, CubeLayout layout) {
  const Image& f0 = faces[0];
  for (int f = 0; f < 6; ++f)
    if (faces[f].width != f0.width || faces[f].height != f0.width || faces[f].channels != f0.channels ||
        faces[f].type != f0.type)
      throw std::invalid_argument("cube face " + std::string(CubeFaceName(f)) + " is " + std::to_string(faces[f].width) +
                                  "x" + std::to_string(faces[f].height) + "x" + std::to_string(faces[f].channels) +
                                  " " + PixelTypeName(faces[f].type) + "; every face must be square and like face r (" +
                                  std::to_string(f0.width) + "x" + std::to_string(f0.height) + "x" +
                                  std::to_string(f0.channels) + " " + PixelTypeName(f0.type) + ")");
  const int s = f0.width;
  Image out(layout == CubeLayout::Dice ? 4 * s : 6 * s, layout == CubeLayout::Dice ? 3 * s : s, f0.channels, f0.type);
  for (int f = 0; f < 6; ++f) {
    const auto [col, row] = CubeFaceTile(layout, f);
    for (int y = 0; y < s; ++y)
      std::memcpy(out.data.data() + size_t(row * s + y) * out.row_bytes() + size_t(col * s) * out.pixel_bytes(),
                  faces[f].data.data() + size_t(y) * faces[f].row_bytes(), faces[f].row_bytes());
  }
  return out;
}

bool IsCubeFacePattern(const std::string& pattern) { return pattern.find("{face}") != std::string::npos; }

std::filesystem::path CubeFacePath(const std::string& pattern, int face) {
  std::string p = pattern;
  for (size_t i = p.find("{face}"); i != std::string::npos; i = p.find("{face}", i)) p.replace(i, 6, CubeFaceName(face));
  return p;
}

}  // namespace vircam
