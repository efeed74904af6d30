#pragma once
// Finds a kernel's SPIR-V by name: the copy embedded at build time, or, for iterating on a shader
// without rebuilding, <VIRCAM_SHADER_DIR>/<name>.spv when that environment variable is set and
// the file exists.
#include <cstdint>
#include <span>
#include <string_view>

namespace vircam::gpu {

// The words stay valid for the life of the program. Throws std::runtime_error for an unknown
// name (listing the known ones) or an override file that is not SPIR-V. Thread-safe. An override
// file is read once per path; later edits need a restart.
std::span<const uint32_t> FindShader(std::string_view name);

}  // namespace vircam::gpu
