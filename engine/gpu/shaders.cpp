#include "engine/gpu/shaders.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/gpu/embedded_shaders.h"

namespace vircam::gpu {
namespace {

constexpr uint32_t kSpirvMagic = 0x07230203;

std::vector<uint32_t> ReadSpirv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("cannot open shader " + path.string());
  const std::streamoff bytes = in.tellg();
  if (bytes < 20 || bytes % 4 != 0) {
    throw std::runtime_error("shader " + path.string() + " is not SPIR-V (" +
                             std::to_string(bytes) + " bytes, not a multiple of 4)");
  }
  std::vector<uint32_t> words(static_cast<size_t>(bytes) / 4);
  in.seekg(0);
  in.read(reinterpret_cast<char*>(words.data()), bytes);
  if (!in) throw std::runtime_error("cannot read shader " + path.string());
  if (words[0] != kSpirvMagic) {
    throw std::runtime_error("shader " + path.string() + " is not SPIR-V (bad magic number)");
  }
  return words;
}

}  // namespace

std::span<const uint32_t> FindShader(std::string_view name) {
  if (const char* dir = std::getenv("VIRCAM_SHADER_DIR"); dir != nullptr && *dir != '\0') {
    const std::filesystem::path path = std::filesystem::path(dir) / (std::string(name) + ".spv");
    std::error_code error;
    if (std::filesystem::is_regular_file(path, error)) {
      // Map nodes never move and are never erased, so spans into them stay valid.
      static std::mutex mutex;
      static std::map<std::string, std::vector<uint32_t>> loaded;
      std::lock_guard lock(mutex);
      auto it = loaded.find(path.string());
      if (it == loaded.end()) it = loaded.emplace(path.string(), ReadSpirv(path)).first;
      return it->second;
    }
  }
  std::string known;
  for (const EmbeddedShader& shader : EmbeddedShaders()) {
    if (shader.name == name) return {shader.words, shader.word_count};
    known += (known.empty() ? "" : ", ") + std::string(shader.name);
  }
  throw std::runtime_error("no shader named \"" + std::string(name) + "\"; known shaders: " +
                           (known.empty() ? "(none)" : known));
}

}  // namespace vircam::gpu
