// assimp with none of vircam's checks in front: does a file make assimp itself hang, crash or
// leak? The reductions of bugs 21, 22 and 24 (docs/reliability.md) were made with it. Not built by
// CMake; build and run it by hand (tests/fuzz/README.md):
//   g++ -O1 -g -fsanitize=address tests/fuzz/assimp_alone.cpp -o /tmp/assimp_alone -lassimp
//   timeout 5 /tmp/assimp_alone FILE.ply   # exit 124: a hang; an ASan / LeakSanitizer report: a bug
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s MESH_FILE\n", argv[0]);
    return 2;
  }
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(argv[1], 0);
  std::printf("%s: %s\n", argv[1], scene ? "read" : importer.GetErrorString());
  return scene ? 0 : 1;
}
