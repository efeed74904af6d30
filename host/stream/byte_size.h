#pragma once
// The --memory size strings of the streaming subcommands (host/stream/frame_pipeline.h). Apart
// from the pipeline so that the parser builds without Vulkan (tests/fuzz).
#include <cstddef>
#include <string_view>

namespace vircam {

// "512M", "2G", "1.5G", "64k", "1000000" (bytes; K/M/G/T are powers of 1024, case-insensitive, an
// optional trailing B or iB). Throws std::invalid_argument saying what is wrong.
size_t ParseByteSize(std::string_view text);

}  // namespace vircam
