#pragma once
// Cube maps as six files: the faces of a cube-map image (engine/core/camera.h, CubeModel) and
// back. Face order r l u d f b; a path pattern's "{face}" is replaced by the face's letter.
#include <array>
#include <filesystem>
#include <string>

#include "engine/core/camera.h"
#include "engine/core/image.h"

namespace vircam {

// The six s x s faces of `image`, a cube map of camera `cube`. Throws std::invalid_argument if
// the camera is not a cube map or the image is not its size.
std::array<Image, 6> SplitCubeFaces(const Image& image, const Camera& cube);
// One cube-map image in `layout` from six s x s faces of one pixel type and channel count (the
// dice's empty tiles are 0). Throws std::invalid_argument naming the face that does not match.
Image JoinCubeFaces(const std::array<Image, 6>& faces, CubeLayout layout);

// True if `pattern` holds "{face}"; the pattern with it replaced by face f's letter.
bool IsCubeFacePattern(const std::string& pattern);
std::filesystem::path CubeFacePath(const std::string& pattern, int face);

}  // namespace vircam
