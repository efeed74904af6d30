// Meshes through assimp (engine/core/mesh_io.h, engine/core/scene_io.h): the first byte picks the
// extension, the rest is the file.
#include <cstdint>
#include <stdexcept>

#include "engine/core/mesh_io.h"
#include "engine/core/scene_io.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  if (size == 0) return 0;
  static const char* const kExt[] = {".ply", ".obj", ".stl", ".off"};
  const auto path = fuzz::WriteInput(data + 1, size - 1, kExt[data[0] % 4]);
  fuzz::Try([&] { ReadMesh(path); });
  fuzz::Try([&] { ReadScene(path); });
  return 0;
}
