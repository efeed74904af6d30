#pragma once
// A contact sheet: images side by side, each scaled to the same height, on a dark background, so
// a person can see a run's outputs at a glance.
#include <span>
#include <vector>

#include "engine/core/image.h"

namespace vircam {

// Tiles scaled (box filter; never enlarged past their own size) to `tile_height`, left to right
// with `gap` pixels between them. The result has the most channels among the tiles (gray
// replicated to RGB, missing alpha opaque) and is U8; U16 / F32 tiles are scaled to 0..255 from
// their natural range (F32 treated as 0..1).
Image MakeContactSheet(std::span<const Image* const> tiles, int tile_height = 256, int gap = 8);

// Rows of tiles, each row a MakeContactSheet, stacked top to bottom and left-aligned on the same
// background (the widest row sets the width). An empty row is skipped.
Image MakeContactGrid(std::span<const std::vector<const Image*>> rows, int tile_height = 256, int gap = 8);

// A depth map (F32, 1 channel, metres, 0 = no hit) as a picture: near bright, far dark, on a
// log scale between the smallest and largest depth present (so both a near pillar and a far
// wall stay visible); no-hit pixels black. U8, 1 channel.
Image DepthPreview(const Image& depth);

}  // namespace vircam
