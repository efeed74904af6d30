#pragma once
// The SPIR-V kernels compiled from shaders/ at build time (see shaders/CMakeLists.txt).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace vircam::gpu {

struct EmbeddedShader {
  std::string_view name;
  const uint32_t* words;
  size_t word_count;
};

// All embedded kernels, in the order shaders/CMakeLists.txt lists them.
std::span<const EmbeddedShader> EmbeddedShaders();

}  // namespace vircam::gpu
