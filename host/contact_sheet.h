#pragma once
// A contact sheet: images side by side, each scaled to the same height, on a dark background, so
// a person can see a run's outputs at a glance.
#include <span>

#include "engine/core/image.h"

namespace vircam {

// Tiles scaled (box filter; never enlarged past their own size) to `tile_height`, left to right
// with `gap` pixels between them. The result has the most channels among the tiles (gray
// replicated to RGB, missing alpha opaque) and is U8; U16 / F32 tiles are scaled to 0..255 from
// their natural range (F32 treated as 0..1).
Image MakeContactSheet(std::span<const Image* const> tiles, int tile_height = 256, int gap = 8);

}  // namespace vircam
