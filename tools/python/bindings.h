#pragma once
// The areas of the Python module `vircam` (docs/api.md), one file each, and the few argument
// conversions that more than one area takes. module.cpp calls the Bind functions in the order
// below: a type is registered before the functions whose signatures name it, so that their
// docstrings say `vircam.Camera`, not the C++ type.
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <string>
#include <utility>
#include <vector>

#include "engine/core/bvh.h"
#include "engine/core/camera.h"
#include "engine/core/mesh.h"
#include "engine/core/mesh_io.h"
#include "engine/core/scene.h"
#include "engine/core/scene_io.h"
#include "engine/ops/remap.h"

namespace vircam::python {

namespace py = pybind11;

void BindCamera(py::module_& m);    // camera.cpp: Camera, camera_presets, camera_models, rotation_from_*
void BindDevice(py::module_& m);    // device.cpp: Gpu, devices
void BindRemap(py::module_& m);     // remap.cpp: ResidentImage, Remapper, remap
void BindDataset(py::module_& m);   // dataset.cpp: image files, Pose and pose files, the 360Loc layout
void BindLocalize(py::module_& m);  // localize.cpp: features, matches, 2D-3D, absolute pose
void BindMetrics(py::module_& m);   // metrics.cpp: pose errors, retrieval pairs, evaluate_scene
void BindDepth(py::module_& m);     // depth.cpp: Mesh, Bvh, RaycastScene, depth, raycast_cpu
void BindSampling(py::module_& m);  // sampling.cpp: query sampling, crop
void BindRender(py::module_& m);    // render.cpp: Scene, RenderScene, render, render_cpu
void BindLidar(py::module_& m);     // lidar.cpp: lidar_scan, read_lidar_scan, lidar_presets

// camera.cpp: a camera argument: a Camera, or what the command line's --to / --from take (a preset
// name, a camera file, `equirect`, `equirect:WxH`), with `equirect` sized `default_size`.
Camera CameraArg(const py::handle& obj, const char* what, std::pair<int, int> default_size);

// device.cpp: the module's default vircam.Gpu, made on first use.
py::object DefaultGpu();

// remap.cpp: an interpolation name, ValueError listing the names.
Interp InterpArg(const std::string& name);

// dataset.cpp: a 4x4 rigid transform, ValueError unless its last row is 0 0 0 1.
Eigen::Isometry3d IsometryArg(const Eigen::Matrix4d& m, const char* what);

// depth.cpp: poses for depth and render: a vircam.Pose or a 4x4 cam_from_world (one pose), or a
// stack (N, 4, 4), a list of those, or a dict name -> Pose (read_poses; its values in order).
// `single` says whether one pose was given without a batch axis.
std::vector<Eigen::Isometry3d> PosesArg(const py::handle& obj, bool* single);

// depth.cpp binds it (vircam.Mesh); render.cpp's Scene.from_mesh takes one. A mesh and what its
// reader counted.
struct PyMesh {
  Mesh mesh;
  MeshFileStats stats;
};

// render.cpp binds it (vircam.Scene); lidar.cpp's lidar_scan takes one. A renderable scene and
// its BVH (built once, when the scene is read).
struct PyScene {
  Scene scene;
  Bvh bvh;
  SceneFileStats stats;
};

}  // namespace vircam::python
