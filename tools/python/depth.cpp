// The Python module's depth from meshes (engine/core/mesh.h, bvh.h; engine/ops/raycast.h,
// `vircam depth`).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/bvh.h"
#include "engine/core/camera.h"
#include "engine/core/mesh.h"
#include "engine/core/mesh_io.h"
#include "engine/gpu/gpu.h"
#include "engine/ops/raycast.h"
#include "host/dataset/pose.h"
#include "tools/python/array.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

struct PyBvh {
  Bvh bvh;
  size_t mesh_triangles = 0;
};

// A BVH on a Gpu, uploaded once; one depth() call at a time (Raycaster is not thread-safe and
// calls run without the GIL).
struct PyRaycastScene {
  py::object gpu_owner;  // the vircam.Gpu, kept alive while the device copy exists
  Raycaster raycaster;
  Raycaster::Scene scene;
  size_t triangles = 0;
  std::mutex mutex;
  explicit PyRaycastScene(py::object owner)
      : gpu_owner(std::move(owner)), raycaster(gpu_owner.cast<Gpu*>()->context()) {}
};

PyMesh MeshFromArrays(const py::handle& positions, const py::handle& triangles, const py::object& normals,
                      const py::object& uvs, const py::object& colors) {
  PyMesh m;
  auto p = Rows<float>(positions, 3, "positions");
  for (py::ssize_t i = 0; i < p.shape(0); ++i) m.mesh.positions.emplace_back(p.at(i, 0), p.at(i, 1), p.at(i, 2));
  auto t = Rows<int64_t>(triangles, 3, "triangles");
  for (py::ssize_t i = 0; i < t.shape(0); ++i) {
    std::array<uint32_t, 3> tri;
    for (int k = 0; k < 3; ++k) {
      const int64_t v = t.at(i, k);
      if (v < 0 || v > int64_t(UINT32_MAX))
        throw py::value_error("triangles: triangle " + std::to_string(i) + " has index " + std::to_string(v) +
                              " (indices are 0 .. vertices - 1)");
      tri[size_t(k)] = uint32_t(v);
    }
    m.mesh.triangles.push_back(tri);
  }
  auto per_vertex = [&](const py::object& obj, py::ssize_t dim, const char* what, auto& out) {
    if (obj.is_none()) return;
    auto a = Rows<float>(obj, dim, what);
    if (size_t(a.shape(0)) != m.mesh.positions.size())
      throw py::value_error(std::string(what) + " must have one row per position (" +
                            std::to_string(m.mesh.positions.size()) + "), got " + ShapeText(a));
    using V = typename std::decay_t<decltype(out)>::value_type;
    for (py::ssize_t i = 0; i < a.shape(0); ++i) out.push_back(Eigen::Map<const V>(a.data(i, 0)));
  };
  per_vertex(normals, 3, "normals", m.mesh.normals);
  per_vertex(uvs, 2, "uvs", m.mesh.uvs);
  per_vertex(colors, 4, "colors", m.mesh.colors);
  try {
    static_cast<MeshStats&>(m.stats) = ValidateMesh(m.mesh, "Mesh");
  } catch (const std::runtime_error& e) {
    throw py::value_error(e.what());  // a bad array is a bad argument, not a bad file
  }
  if (m.mesh.triangles.empty()) throw py::value_error("Mesh: no triangles");
  return m;
}

}  // namespace

std::vector<Eigen::Isometry3d> PosesArg(const py::handle& obj, bool* single) {
  auto matrix = [](const double* p, size_t k) {
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = p[i];
    const std::string what = "pose " + std::to_string(k);
    if (!m.allFinite()) throw py::value_error(what + ": not finite");
    const Eigen::Isometry3d iso = IsometryArg(m, what.c_str());
    const Mat3 r = iso.linear();
    const double err = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
    if (!(err <= 1e-4) || r.determinant() <= 0)
      throw py::value_error(what + ": the upper 3x3 is not a rotation (max |R^T R - I| = " + Number(err) + ")");
    return iso;
  };
  auto one = [&](const py::handle& item, size_t k) -> Eigen::Isometry3d {
    if (py::isinstance<Pose>(item)) return item.cast<const Pose&>().cam_from_world();
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(item);
    if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
      throw py::value_error("pose " + std::to_string(k) + " must be a vircam.Pose or a 4x4 cam_from_world matrix" +
                            (a ? ", got shape " + ShapeText(a) : std::string()));
    return matrix(a.data(), k);
  };
  std::vector<Eigen::Isometry3d> out;
  *single = false;
  if (py::isinstance<Pose>(obj)) {
    *single = true;
    out.push_back(obj.cast<const Pose&>().cam_from_world());
  } else if (py::isinstance<py::dict>(obj)) {
    size_t k = 0;
    for (auto [name, pose] : obj.cast<py::dict>()) out.push_back(one(pose, k++));
  } else if (py::isinstance<py::array>(obj)) {
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
    if (!a) throw py::type_error("poses must be an array of numbers");
    const bool ok = (a.ndim() == 2 && a.shape(0) == 4 && a.shape(1) == 4) ||
                    (a.ndim() == 3 && a.shape(1) == 4 && a.shape(2) == 4);
    if (!ok)
      throw py::value_error("poses must be a 4x4 cam_from_world matrix or a stack (N, 4, 4), got shape " + ShapeText(a));
    *single = a.ndim() == 2;
    for (py::ssize_t k = 0; k < a.size() / 16; ++k) out.push_back(matrix(a.data() + 16 * k, size_t(k)));
  } else if (py::isinstance<py::sequence>(obj) && !py::isinstance<py::str>(obj)) {
    size_t k = 0;
    for (auto item : obj.cast<py::sequence>()) out.push_back(one(item, k++));
  } else {
    throw py::type_error("poses must be a vircam.Pose, a 4x4 cam_from_world matrix, a stack (N, 4, 4), a list of "
                         "those or a dict name -> Pose, got " + py::str(obj.get_type().attr("__name__")).cast<std::string>());
  }
  if (out.empty()) throw py::value_error("poses: none given");
  return out;
}

namespace {

RaycastOptions RaycastOptionsArg(const std::string& kind, bool normals, bool barycentrics, double t_min, double t_max) {
  const auto k = DepthKindFromName(kind);
  if (!k) throw py::value_error("kind '" + kind + "': use range or z");
  RaycastOptions o{.kind = *k, .want_barycentrics = barycentrics, .want_normals = normals,
                   .t_min = float(t_min), .t_max = float(t_max)};
  o.Check();
  return o;
}

// The depth outputs of N poses as NumPy arrays: (N,) H, W [, C], the N axis dropped for one pose.
struct DepthArrays {
  // Those not asked for are nullopt (a default py::array is an empty array, not "none").
  std::optional<py::array> depth, mask, ids, normals, barycentrics;
  size_t px = 0;
  DepthArrays(size_t n, bool single, const Camera& cam, const RaycastOptions& o, bool want_ids)
      : px(size_t(cam.width()) * cam.height()) {
    auto shape = [&](py::ssize_t c) {
      std::vector<py::ssize_t> s;
      if (!single) s.push_back(py::ssize_t(n));
      s.push_back(cam.height());
      s.push_back(cam.width());
      if (c > 0) s.push_back(c);
      return s;
    };
    depth = py::array(py::dtype::of<float>(), shape(0));
    mask = py::array(py::dtype::of<uint8_t>(), shape(0));
    if (want_ids) ids = py::array(py::dtype::of<uint32_t>(), shape(0));
    if (o.want_normals) normals = py::array(py::dtype::of<float>(), shape(3));
    if (o.want_barycentrics) barycentrics = py::array(py::dtype::of<float>(), shape(2));
  }
  // Pose j's slice of one output, `bytes` long.
  static std::span<std::byte> Slice(std::optional<py::array>& a, size_t j, size_t bytes) {
    if (!a) return {};
    return {static_cast<std::byte*>(a->mutable_data()) + j * bytes, bytes};
  }
  RaycastInto Into(size_t j) {
    return {Slice(depth, j, px * 4), Slice(mask, j, px), Slice(ids, j, px * 4), Slice(barycentrics, j, px * 8),
            Slice(normals, j, px * 12)};
  }
  py::dict Dict() const {
    py::dict d;
    d["depth"] = *depth;
    d["mask"] = *mask;
    if (ids) d["ids"] = *ids;
    if (normals) d["normals"] = *normals;
    if (barycentrics) d["barycentrics"] = *barycentrics;
    return d;
  }
};

py::dict RunDepth(PyRaycastScene& self, const py::handle& camera_obj, const py::handle& poses_obj,
                  const std::string& kind, bool ids, bool normals, bool barycentrics, double t_min, double t_max,
                  int batch) {
  // Everything is checked before the GPU is touched.
  const Camera camera = CameraArg(camera_obj, "camera", {2048, 1024});
  bool single = false;
  const std::vector<Eigen::Isometry3d> poses = PosesArg(poses_obj, &single);
  const RaycastOptions o = RaycastOptionsArg(kind, normals, barycentrics, t_min, t_max);
  if (batch < 1) throw py::value_error("batch must be >= 1");
  DepthArrays out(poses.size(), single, camera, o, ids);
  std::vector<RaycastJob> jobs;
  for (size_t j = 0; j < poses.size(); ++j) jobs.push_back({camera, poses[j], out.Into(j)});
  {
    py::gil_scoped_release release;
    std::lock_guard lock(self.mutex);
    for (size_t b = 0; b < jobs.size(); b += size_t(batch)) {
      const size_t e = std::min(jobs.size(), b + size_t(batch));
      self.raycaster.Run(self.scene, std::span(jobs).subspan(b, e - b), o);
    }
  }
  return out.Dict();
}

// The CPU reference's outputs, in the same form. One pose: the result's own arrays, handed to
// NumPy with a capsule owning them (no copy); several: copied into stacked arrays.
py::dict RunDepthCpu(const PyBvh& bvh, const py::handle& camera_obj, const py::handle& poses_obj,
                     const std::string& kind, bool ids, bool normals, bool barycentrics, double t_min, double t_max) {
  const Camera camera = CameraArg(camera_obj, "camera", {2048, 1024});
  bool single = false;
  const std::vector<Eigen::Isometry3d> poses = PosesArg(poses_obj, &single);
  const RaycastOptions o = RaycastOptionsArg(kind, normals, barycentrics, t_min, t_max);
  if (single) {
    auto* r = new RaycastResult;
    py::capsule owner(r, [](void* p) { delete static_cast<RaycastResult*>(p); });
    {
      py::gil_scoped_release release;
      *r = RaycastCpu(bvh.bvh, {camera, poses[0]}, o);
    }
    auto view = [&](py::dtype dt, const void* data, py::ssize_t c) {
      std::vector<py::ssize_t> s{camera.height(), camera.width()};
      if (c > 0) s.push_back(c);
      return py::array(dt, s, data, owner);
    };
    py::dict d;
    d["depth"] = view(py::dtype::of<float>(), r->depth.data.data(), 0);
    d["mask"] = view(py::dtype::of<uint8_t>(), r->mask.data.data(), 0);
    if (ids) d["ids"] = view(py::dtype::of<uint32_t>(), r->triangle.data(), 0);
    if (normals) d["normals"] = view(py::dtype::of<float>(), r->normals.data.data(), 3);
    if (barycentrics) d["barycentrics"] = view(py::dtype::of<float>(), r->barycentrics.data.data(), 2);
    return d;
  }
  DepthArrays out(poses.size(), false, camera, o, ids);
  std::vector<RaycastInto> into;
  for (size_t j = 0; j < poses.size(); ++j) into.push_back(out.Into(j));
  {
    py::gil_scoped_release release;
    for (size_t j = 0; j < poses.size(); ++j) {
      const RaycastResult r = RaycastCpu(bvh.bvh, {camera, poses[j]}, o);
      auto copy = [](std::span<std::byte> dst, const void* src) {
        if (!dst.empty()) std::memcpy(dst.data(), src, dst.size());
      };
      copy(into[j].depth, r.depth.data.data());
      copy(into[j].mask, r.mask.data.data());
      copy(into[j].triangle, r.triangle.data());
      copy(into[j].normals, r.normals.data.data());
      copy(into[j].barycentrics, r.barycentrics.data.data());
    }
  }
  return out.Dict();
}

}  // namespace

void BindDepth(py::module_& m) {
  // ---- depth (engine/ops/raycast.h, `vircam depth`) ----
  py::class_<PyMesh>(m, "Mesh", R"doc(A triangle mesh in the world frame (engine/core/mesh.h).

Mesh(positions (V, 3), triangles (T, 3), normals=None (V, 3), uvs=None (V, 2), colors=None (V, 4)):
positions are float32, triangles index them (0 .. V-1). Checked as every mesh file is: a NaN or
infinite position or an index past the last vertex is a ValueError naming the vertex or triangle;
degenerate triangles (a repeated index, zero area) are removed and counted (degenerate_removed).
vircam.read_mesh(path) reads a file. The array properties are read-only views (no copy).)doc")
      .def(py::init(&MeshFromArrays), "positions"_a, "triangles"_a, "normals"_a = py::none(), "uvs"_a = py::none(),
           "colors"_a = py::none())
      .def_property_readonly("positions", [](py::object self) { return RowsView(self.cast<const PyMesh&>().mesh.positions, self); })
      .def_property_readonly("triangles", [](py::object self) {
        const auto& t = self.cast<const PyMesh&>().mesh.triangles;
        py::array a(py::dtype::of<uint32_t>(), std::vector<py::ssize_t>{py::ssize_t(t.size()), 3}, t.empty() ? nullptr : t.data(), self);
        a.attr("flags").attr("writeable") = false;
        return a;
      })
      .def_property_readonly("normals", [](py::object self) { return RowsView(self.cast<const PyMesh&>().mesh.normals, self); },
                             "(V, 3) or (0, 3) when the mesh has none")
      .def_property_readonly("uvs", [](py::object self) { return RowsView(self.cast<const PyMesh&>().mesh.uvs, self); })
      .def_property_readonly("colors", [](py::object self) { return RowsView(self.cast<const PyMesh&>().mesh.colors, self); })
      .def_property_readonly("vertex_count", [](const PyMesh& m) { return m.mesh.vertex_count(); })
      .def_property_readonly("triangle_count", [](const PyMesh& m) { return m.mesh.triangle_count(); })
      .def_property_readonly("degenerate_removed", [](const PyMesh& m) { return m.stats.degenerate_removed; })
      .def_property_readonly("skipped_primitives", [](const PyMesh& m) { return m.stats.skipped_primitives; },
                             "glTF point / line primitives skipped by read_mesh")
      .def_property_readonly("bounds", [](const PyMesh& m) {
        return py::make_tuple(Eigen::Vector3f(m.stats.bounds_min), Eigen::Vector3f(m.stats.bounds_max));
      }, "(min, max) corners of the positions")
      .def("__repr__", [](const PyMesh& m) {
        return "<vircam.Mesh " + std::to_string(m.mesh.vertex_count()) + " vertices, " +
               std::to_string(m.mesh.triangle_count()) + " triangles>";
      });
  m.def("read_mesh", [](const std::filesystem::path& path) {
        PyMesh m;
        py::gil_scoped_release release;
        m.mesh = ReadMesh(path, &m.stats);
        return m;
      }, "path"_a,
      "Read a mesh file as `vircam depth --mesh` does: .gltf / .glb (glTF 2.0: the default scene, node\n"
      "transforms applied), .ply (ASCII or binary), .obj, .stl, .off. RuntimeError \"<path>: <reason>\" for a\n"
      "missing or unreadable file, a parse error, an unknown extension, a NaN vertex, an index out of range\n"
      "or no triangles; degenerate triangles are removed and counted (Mesh.degenerate_removed).");

  py::class_<PyBvh>(m, "Bvh", R"doc(The bounding volume hierarchy of a mesh (engine/core/bvh.h), for raycast_cpu and RaycastScene.

Bvh(mesh, max_leaf_size=4, bins=16, threads=2): binned SAH; the same mesh and options give the same
BVH on any thread count, so a Bvh, `vircam depth` and RaycastScene(mesh) cast against the same tree.)doc")
      .def(py::init([](const PyMesh& mesh, int max_leaf_size, int bins, int threads) {
             BvhBuildOptions o{.max_leaf_size = max_leaf_size, .bins = bins, .threads = threads};
             o.Check();
             py::gil_scoped_release release;
             return PyBvh{BuildBvh(mesh.mesh, o), mesh.mesh.triangle_count()};
           }),
           "mesh"_a, py::kw_only(), "max_leaf_size"_a = 4, "bins"_a = 16, "threads"_a = 2)
      .def_property_readonly("node_count", [](const PyBvh& b) { return b.bvh.nodes.size(); })
      .def_property_readonly("triangle_count", [](const PyBvh& b) { return b.bvh.triangles.size(); })
      .def_property_readonly("depth", [](const PyBvh& b) { return b.bvh.depth; }, "nodes on the longest root-to-leaf path")
      .def_property_readonly("build_seconds", [](const PyBvh& b) { return b.bvh.build_seconds; })
      .def("__repr__", [](const PyBvh& b) {
        return "<vircam.Bvh " + std::to_string(b.bvh.nodes.size()) + " nodes, depth " + std::to_string(b.bvh.depth) + ">";
      });

  static const std::string kDepthDoc = R"doc(Depth maps of the scene's mesh for `camera` at `poses`: `vircam depth` (docs/cli.md, docs/depth.md) on arrays.

  camera   a vircam.Camera or the CLI's --camera specs: a preset, a camera file, "equirect:WxH" or
           "equirect" (2048x1024).
  poses    cam_from_world: a vircam.Pose or a 4x4 matrix (one pose: outputs H, W), or a stack
           (N, 4, 4), a list of Poses / matrices, or the dict of vircam.read_poses (its values in
           order): outputs N, H, W.
  kind     "range" (default: distance along the unit ray) or "z" (camera-frame z, negative behind the
           camera) (--kind).
  ids      also "ids": uint32 mesh triangle per pixel, 0xffffffff where nothing is hit (--ids).
  normals  also "normals" (..., 3) float32: world-frame normals facing the camera (--normals).
  barycentrics  also "barycentrics" (..., 2) float32: (u, v) of the triangle's vertices 1 and 2.
  t_min, t_max  hits at range <= t_min or >= t_max are ignored (metres).
  batch    poses per GPU submission (--batch); the results do not depend on it.

Returns a dict of arrays: "depth" float32 metres, 0 where nothing is hit; "mask" uint8, 255 where a
ray hit; and those asked for. The arrays are allocated once and the GPU results downloaded straight
into them (no copies); the GIL is released while the GPU works. Equal, bit for bit, to the EXR (and
_normal.exr, _ids.npy) that `vircam depth` writes for the same mesh, camera and poses.

Errors before anything runs: ValueError for a pose that is not a 4x4 rigid transform (with its
shape), an unknown kind, t_max <= t_min; RuntimeError for an unknown camera preset or a bad camera
file, or an output larger than the device can bind.)doc";
  constexpr const char* kCpuDoc =
      "The CPU reference (engine RaycastCpu: one pixel at a time, in float, the very tests the GPU kernel\n"
      "runs) on a vircam.Bvh, with RaycastScene.depth's arguments and outputs. One pose: the result's own\n"
      "arrays are handed to NumPy (no copy). GPU and CPU agree on every hit, depth to 1e-5 relative,\n"
      "normals and barycentrics to 1e-4 (engine/ops/raycast_gpu_test.cpp).";

  py::class_<PyRaycastScene>(m, "RaycastScene", R"doc(A mesh's BVH on the GPU, uploaded once for many depth() calls (engine/ops/raycast.h Raycaster).

RaycastScene(mesh, gpu=None): mesh is a vircam.Mesh (its Bvh is built here), a vircam.Bvh or a mesh
file's path (read_mesh); gpu None uses the module's default vircam.Gpu(). Large BVHs are split
across bindings as the device's limits require.)doc")
      .def(py::init([](const py::object& mesh, py::object gpu) {
             if (gpu.is_none()) gpu = DefaultGpu();
             if (!py::isinstance<Gpu>(gpu)) throw py::type_error("gpu must be a vircam.Gpu");
             auto s = std::make_unique<PyRaycastScene>(gpu);
             std::optional<PyMesh> read;
             const PyMesh* pm = nullptr;
             const PyBvh* pb = nullptr;
             if (py::isinstance<PyBvh>(mesh)) pb = &mesh.cast<const PyBvh&>();
             else if (py::isinstance<PyMesh>(mesh)) pm = &mesh.cast<const PyMesh&>();
             else if (py::isinstance<py::str>(mesh) || py::hasattr(mesh, "__fspath__")) {
               const auto path = mesh.cast<std::filesystem::path>();
               py::gil_scoped_release release;
               read.emplace();
               read->mesh = ReadMesh(path, &read->stats);
               pm = &*read;
             } else {
               throw py::type_error("mesh must be a vircam.Mesh, a vircam.Bvh or a mesh file path");
             }
             py::gil_scoped_release release;
             if (pb) {
               s->scene = s->raycaster.Upload(pb->bvh);
               s->triangles = pb->bvh.triangles.size();
             } else {
               const Bvh bvh = BuildBvh(pm->mesh);
               s->scene = s->raycaster.Upload(bvh);
               s->triangles = bvh.triangles.size();
             }
             return s;
           }),
           "mesh"_a, "gpu"_a = py::none())
      .def_property_readonly("gpu", [](const PyRaycastScene& s) { return s.gpu_owner; })
      .def_property_readonly("triangle_count", [](const PyRaycastScene& s) { return s.triangles; })
      .def_property_readonly("device_bytes", [](const PyRaycastScene& s) { return s.scene.device_bytes(); })
      .def("depth", &RunDepth, "camera"_a, "poses"_a, py::kw_only(), "kind"_a = "range", "ids"_a = false,
           "normals"_a = false, "barycentrics"_a = false, "t_min"_a = 0.0, "t_max"_a = INFINITY, "batch"_a = 4,
           kDepthDoc.c_str())
      .def("__repr__", [](const PyRaycastScene& s) {
        return "<vircam.RaycastScene " + std::to_string(s.triangles) + " triangles>";
      });

  m.def("depth", [](const py::object& mesh, const py::handle& camera, const py::handle& poses, const std::string& kind,
                    bool ids, bool normals, bool barycentrics, double t_min, double t_max, int batch) {
        py::object scene = py::isinstance<PyRaycastScene>(mesh)
                               ? mesh
                               : py::module_::import("vircam").attr("RaycastScene")(mesh);
        return RunDepth(scene.cast<PyRaycastScene&>(), camera, poses, kind, ids, normals, barycentrics, t_min, t_max, batch);
      }, "mesh"_a, "camera"_a, "poses"_a, py::kw_only(), "kind"_a = "range", "ids"_a = false, "normals"_a = false,
      "barycentrics"_a = false, "t_min"_a = 0.0, "t_max"_a = INFINITY, "batch"_a = 4,
      ("RaycastScene(mesh).depth(camera, poses, ...): mesh is a RaycastScene (reused), a Mesh, a Bvh or a\n"
       "mesh file path (uploaded for this call only; make a RaycastScene to cast many times).\n\n" + kDepthDoc).c_str());
  m.def("raycast_cpu", &RunDepthCpu, "bvh"_a, "camera"_a, "poses"_a, py::kw_only(), "kind"_a = "range",
        "ids"_a = false, "normals"_a = false, "barycentrics"_a = false, "t_min"_a = 0.0, "t_max"_a = INFINITY, kCpuDoc);
}

}  // namespace vircam::python
