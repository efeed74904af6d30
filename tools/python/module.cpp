// The Python module `vircam` (docs/api.md): camera models, remap on NumPy arrays, image files, pose
// files and the 360Loc layout, depth and rendering from meshes, query sampling and crops,
// localization and metrics, over the same C++ API the command line uses. Each area is bound in its
// own file (bindings.h); NumPy conversions they share are in array.h.
//
// NumPy in, NumPy out, without copies on the hot path: an input array in C order is read in place
// (uploaded straight from its memory; other layouts are made contiguous first), and outputs are
// allocated as NumPy arrays that the GPU results are downloaded into. The GIL is released while
// pixels are uploaded, remapped and downloaded. C++ exceptions become Python exceptions with the
// same message the command line prints: std::invalid_argument -> ValueError, other errors ->
// RuntimeError; a wrong argument type or dtype is a TypeError.
#include <pybind11/pybind11.h>

#include "tools/python/bindings.h"

PYBIND11_MODULE(vircam, m) {
  using namespace vircam::python;
  m.doc() =
      "vircam: virtual cameras for omnidirectional visual localization (Vulkan compute).\n\n"
      "Camera models (Camera), remap of NumPy images (remap, Remapper), image files (read_image,\n"
      "write_image), rotations, pose files (read_poses, write_poses) and the 360Loc layout\n"
      "(open_loc360_scene); depth from meshes (read_mesh, RaycastScene, depth, raycast_cpu) and shaded\n"
      "rendering (read_scene, render_cpu, RenderScene); query sampling and crops (sample_query_rotations,\n"
      "crop); localization (extract_features, match_features, lift_reference_points,\n"
      "correspondences_2d3d, solve_absolute_pose) and metrics (evaluate_scene, pose_error).\n"
      "Conventions: docs/conventions.md; the API: docs/api.md.";
  m.attr("__version__") = "0.1.0";
  BindCamera(m);
  BindDevice(m);
  BindRemap(m);
  BindDataset(m);
  BindLocalize(m);
  BindMetrics(m);
  BindDepth(m);
  BindSampling(m);
  BindRender(m);
  BindLidar(m);
}
