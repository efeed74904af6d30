// glTF through tinygltf with vircam's extras (engine/core/mesh_io.h, engine/core/scene_io.h,
// host/synth/scene_gltf.h): the mesh, the scene (materials, textures, lights, vircam_area_light)
// and the vircam_synth walk block. The first byte picks .gltf (JSON) or .glb (binary).
#include <cstdint>
#include <stdexcept>

#include "engine/core/mesh_io.h"
#include "engine/core/scene_io.h"
#include "host/synth/scene_gltf.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  if (size == 0) return 0;
  const auto path = fuzz::WriteInput(data + 1, size - 1, data[0] % 2 ? ".glb" : ".gltf");
  fuzz::Try([&] { ReadMesh(path); });
  fuzz::Try([&] { ReadScene(path); });
  fuzz::Try([&] { synth::ReadSceneWalk(path); });
  return 0;
}
