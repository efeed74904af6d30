// The Python module's rendering (engine/core/scene.h, scene_io.h; engine/ops/render.h, `vircam render`).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include "engine/core/bvh.h"
#include "engine/core/camera.h"
#include "engine/core/scene.h"
#include "engine/core/scene_io.h"
#include "engine/gpu/gpu.h"
#include "engine/ops/render.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

// A scene on a Gpu, uploaded once; one render() call at a time.
struct PyRenderScene {
  py::object gpu_owner;    // the vircam.Gpu
  py::object scene_owner;  // the vircam.Scene
  Renderer renderer;
  Renderer::SceneData data;
  std::mutex mutex;
  PyRenderScene(py::object gpu, py::object scene)
      : gpu_owner(std::move(gpu)), scene_owner(std::move(scene)), renderer(gpu_owner.cast<Gpu*>()->context()) {}
};

Eigen::Vector3f Vec3fArg(const py::handle& obj, const char* what) {
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.size() != 3) throw py::value_error(std::string(what) + " must be 3 numbers");
  return {a.data()[0], a.data()[1], a.data()[2]};
}

// A light from a dict: kind "directional" (direction), "point" (position, range), "spot"
// (position, direction, range, inner_cone, outer_cone) or "area" (position, direction, right,
// width, height, samples), color, intensity, casts_shadows (engine/core/scene.h's Light).
Light LightArg(const py::handle& obj) {
  if (!py::isinstance<py::dict>(obj)) throw py::type_error("lights must be dicts (kind, color, intensity, direction | position, ...)");
  const py::dict d = obj.cast<py::dict>();
  Light l;
  for (auto [key, value] : d) {
    const std::string k = py::str(key).cast<std::string>();
    if (k == "kind") {
      l.kind = LightKindFromName(value.cast<std::string>());
    } else if (k == "color") l.color = Vec3fArg(value, "light color");
    else if (k == "intensity") l.intensity = value.cast<float>();
    else if (k == "direction") l.direction = Vec3fArg(value, "light direction");
    else if (k == "position") l.position = Vec3fArg(value, "light position");
    else if (k == "range") l.range = value.cast<float>();
    else if (k == "casts_shadows") l.casts_shadows = value.cast<bool>();
    else if (k == "inner_cone") l.inner_cone = value.cast<float>();
    else if (k == "outer_cone") l.outer_cone = value.cast<float>();
    else if (k == "right") l.right = Vec3fArg(value, "light right");
    else if (k == "width") l.width = value.cast<float>();
    else if (k == "height") l.height = value.cast<float>();
    else if (k == "samples") l.samples = value.cast<int>();
    else throw py::value_error("light key '" + k + "': use kind, color, intensity, direction, position, range, "
                               "inner_cone, outer_cone, right, width, height, samples, casts_shadows");
  }
  return l;
}

py::dict LightDict(const Light& l) {
  py::dict d;
  d["kind"] = std::string(LightKindName(l.kind));
  d["color"] = Eigen::Vector3f(l.color);
  d["intensity"] = l.intensity;
  if (l.kind != Light::Kind::Point) d["direction"] = Eigen::Vector3f(l.direction);
  if (l.kind != Light::Kind::Directional) d["position"] = Eigen::Vector3f(l.position);
  if (l.kind == Light::Kind::Point || l.kind == Light::Kind::Spot) d["range"] = l.range;
  if (l.kind == Light::Kind::Spot) d["inner_cone"] = l.inner_cone, d["outer_cone"] = l.outer_cone;
  if (l.kind == Light::Kind::Area)
    d["right"] = Eigen::Vector3f(l.right), d["width"] = l.width, d["height"] = l.height, d["samples"] = l.samples;
  d["casts_shadows"] = l.casts_shadows;
  return d;
}

RenderOptions RenderOptionsArg(const py::handle& ambient, bool use_scene_lights, const py::object& lights, bool shadows,
                               float exposure, const std::string& tone, const std::string& depth_kind, bool want_depth,
                               const py::handle& background, bool mipmaps) {
  RenderOptions o;
  if (py::isinstance<py::float_>(ambient) || py::isinstance<py::int_>(ambient))
    o.lighting.ambient = Eigen::Vector3f::Constant(ambient.cast<float>());
  else
    o.lighting.ambient = Vec3fArg(ambient, "ambient");
  o.lighting.use_scene_lights = use_scene_lights;
  if (!lights.is_none())
    for (auto l : lights) o.lighting.extra_lights.push_back(LightArg(l));
  o.lighting.shadows = shadows;
  o.lighting.exposure = exposure;
  const auto t = ToneCurveFromName(tone);
  if (!t) throw py::value_error("tone '" + tone + "': use clamp, reinhard or filmic");
  o.lighting.tone = *t;
  const auto k = DepthKindFromName(depth_kind);
  if (!k) throw py::value_error("depth_kind '" + depth_kind + "': use range or z");
  o.depth_kind = *k;
  o.want_depth = want_depth;
  o.background = Vec3fArg(background, "background");
  o.mipmaps = mipmaps;
  o.Check();
  return o;
}

// Results as arrays: (N,) H, W, 3 rgb, (N,) H, W depth and mask; one pose: the results' own
// memory handed to NumPy (a capsule owns it), several: stacked.
py::dict RenderArrays(std::vector<RenderResult>&& results, bool single, bool want_depth) {
  if (single) {
    auto* r = new RenderResult(std::move(results[0]));
    py::capsule owner(r, [](void* p) { delete static_cast<RenderResult*>(p); });
    const py::ssize_t h = r->rgb.height, w = r->rgb.width;
    py::dict d;
    d["rgb"] = py::array(py::dtype::of<uint8_t>(), std::vector<py::ssize_t>{h, w, 3}, r->rgb.data.data(), owner);
    if (want_depth) d["depth"] = py::array(py::dtype::of<float>(), std::vector<py::ssize_t>{h, w}, r->depth.data.data(), owner);
    d["mask"] = py::array(py::dtype::of<uint8_t>(), std::vector<py::ssize_t>{h, w}, r->mask.data.data(), owner);
    return d;
  }
  const py::ssize_t n = py::ssize_t(results.size()), h = results[0].rgb.height, w = results[0].rgb.width;
  py::array rgb(py::dtype::of<uint8_t>(), std::vector<py::ssize_t>{n, h, w, 3});
  py::array mask(py::dtype::of<uint8_t>(), std::vector<py::ssize_t>{n, h, w});
  py::array depth(py::dtype::of<float>(), std::vector<py::ssize_t>{want_depth ? n : 0, h, w});
  for (py::ssize_t j = 0; j < n; ++j) {
    const RenderResult& r = results[size_t(j)];
    std::memcpy(static_cast<std::byte*>(rgb.mutable_data()) + j * h * w * 3, r.rgb.data.data(), r.rgb.data.size());
    std::memcpy(static_cast<std::byte*>(mask.mutable_data()) + j * h * w, r.mask.data.data(), r.mask.data.size());
    if (want_depth)
      std::memcpy(static_cast<std::byte*>(depth.mutable_data()) + j * h * w * 4, r.depth.data.data(), r.depth.data.size());
  }
  py::dict d;
  d["rgb"] = rgb;
  if (want_depth) d["depth"] = depth;
  d["mask"] = mask;
  return d;
}

#define VIRCAM_RENDER_OPTION_PARAMS                                                                   \
  const py::handle &ambient, bool use_scene_lights, const py::object &lights, bool shadows, float exposure, \
      const std::string &tone, const std::string &depth_kind, bool depth, const py::handle &background, bool mipmaps
#define VIRCAM_RENDER_OPTION_ARGS \
  ambient, use_scene_lights, lights, shadows, exposure, tone, depth_kind, depth, background, mipmaps

py::dict RunRenderCpu(const PyScene& scene, const py::handle& camera_obj, const py::handle& poses_obj,
                      VIRCAM_RENDER_OPTION_PARAMS) {
  const Camera camera = CameraArg(camera_obj, "camera", {2048, 1024});
  bool single = false;
  const std::vector<Eigen::Isometry3d> poses = PosesArg(poses_obj, &single);
  const RenderOptions o = RenderOptionsArg(VIRCAM_RENDER_OPTION_ARGS);
  std::vector<RenderResult> results;
  {
    py::gil_scoped_release release;
    for (const Eigen::Isometry3d& p : poses) results.push_back(RenderCpu(scene.scene, scene.bvh, {camera, p}, o));
  }
  return RenderArrays(std::move(results), single, depth);
}

py::dict RunRender(PyRenderScene& self, const py::handle& camera_obj, const py::handle& poses_obj, int batch,
                   VIRCAM_RENDER_OPTION_PARAMS) {
  const Camera camera = CameraArg(camera_obj, "camera", {2048, 1024});
  bool single = false;
  const std::vector<Eigen::Isometry3d> poses = PosesArg(poses_obj, &single);
  const RenderOptions o = RenderOptionsArg(VIRCAM_RENDER_OPTION_ARGS);
  if (batch < 1) throw py::value_error("batch must be >= 1");
  std::vector<RenderJob> jobs;
  for (const Eigen::Isometry3d& p : poses) jobs.push_back({camera, p});
  std::vector<RenderResult> results;
  {
    py::gil_scoped_release release;
    std::lock_guard lock(self.mutex);
    for (size_t b = 0; b < jobs.size(); b += size_t(batch)) {
      const size_t e = std::min(jobs.size(), b + size_t(batch));
      for (RenderResult& r : self.renderer.Run(self.data, std::span(jobs).subspan(b, e - b), o)) results.push_back(std::move(r));
    }
  }
  return RenderArrays(std::move(results), single, depth);
}

}  // namespace

void BindRender(py::module_& m) {
  // ---- render (engine/ops/render.h) ----
  py::class_<PyScene>(m, "Scene", R"doc(A renderable scene (engine/core/scene.h): a mesh, a material per triangle, textures, lights; its BVH is built once, here.

vircam.read_scene(path) reads glTF (materials, base-colour textures, emissive, KHR_lights_punctual)
or any mesh file (one white material, its vertex colours); Scene.from_mesh(mesh, base_color,
emissive) wraps a vircam.Mesh with one material. Colours are linear RGB in 0..1.)doc")
      .def_static("from_mesh", [](const PyMesh& mesh, const py::handle& base_color, const py::handle& emissive) {
            PyScene s;
            s.scene.mesh = mesh.mesh;
            Material m;
            m.name = "from_mesh";
            m.base_color.head<3>() = Vec3fArg(base_color, "base_color");
            m.emissive = Vec3fArg(emissive, "emissive");
            s.scene.materials.push_back(m);
            s.scene.triangle_material.assign(mesh.mesh.triangle_count(), 0);
            static_cast<MeshFileStats&>(s.stats) = mesh.stats;
            py::gil_scoped_release release;
            s.bvh = BuildBvh(s.scene.mesh);
            return s;
          }, "mesh"_a, "base_color"_a = Eigen::Vector3f(1, 1, 1), "emissive"_a = Eigen::Vector3f(0, 0, 0))
      .def_property_readonly("triangle_count", [](const PyScene& s) { return s.scene.mesh.triangle_count(); })
      .def_property_readonly("vertex_count", [](const PyScene& s) { return s.scene.mesh.vertex_count(); })
      .def_property_readonly("materials", [](const PyScene& s) {
        py::list out;
        for (const Material& m : s.scene.materials)
          out.append(py::dict("name"_a = m.name, "base_color"_a = Eigen::Vector4f(m.base_color),
                              "base_color_texture"_a = m.base_color_texture, "emissive"_a = Eigen::Vector3f(m.emissive)));
        return out;
      }, "One dict per material: name, base_color (linear RGBA), base_color_texture (index or -1), emissive.")
      .def_property_readonly("triangle_material", [](const PyScene& s) {
        return py::array_t<uint32_t>(py::ssize_t(s.scene.triangle_material.size()), s.scene.triangle_material.data());
      })
      .def_property_readonly("texture_names", [](const PyScene& s) {
        std::vector<std::string> v;
        for (const Texture& t : s.scene.textures) v.push_back(t.name);
        return v;
      })
      .def_property_readonly("lights", [](const PyScene& s) {
        py::list out;
        for (const Light& l : s.scene.lights) out.append(LightDict(l));
        return out;
      }, "The scene file's lights, as the dicts render's lights= takes.")
      .def("__repr__", [](const PyScene& s) {
        return "<vircam.Scene " + std::to_string(s.scene.mesh.triangle_count()) + " triangles, " +
               std::to_string(s.scene.materials.size()) + " materials, " + std::to_string(s.scene.textures.size()) +
               " textures, " + std::to_string(s.scene.lights.size()) + " lights>";
      });
  m.def("read_scene", [](const std::filesystem::path& path) {
        PyScene s;
        py::gil_scoped_release release;
        s.scene = ReadScene(path, &s.stats);
        s.bvh = BuildBvh(s.scene.mesh);
        return s;
      }, "path"_a,
      "Read a scene file (engine/core/scene_io.h): .gltf / .glb with materials, textures and lights, or any\n"
      "mesh file read_mesh reads (one white material). RuntimeError \"<path>: <reason>\" for what read_mesh\n"
      "reports, a texture that is missing or does not decode, an index out of range.");

  static const std::string kRenderDoc = R"doc(Shaded RGB and depth of `scene` for `camera` at `poses` (engine/ops/render.h, docs/rendering.md), from the same rays.

  camera, poses  as vircam.depth: a Camera or a camera spec; a Pose or 4x4 cam_from_world (outputs
           H, W) or N of them (outputs N, H, W).
  ambient  linear irradiance added unshadowed: a number or (r, g, b) (default 0.3).
  use_scene_lights  the scene file's lights (default True); lights: more, as dicts
           {"kind": "directional", "direction": (x, y, z), "color": (r, g, b), "intensity": lux} or
           {"kind": "point", "position": ..., "intensity": candela, "range": m}, "casts_shadows".
  shadows  shadow rays for lights that cast them; exposure, tone ("filmic", "reinhard", "clamp"):
           display = sRGB(tone(exposure * radiance)), 8-bit.
  depth_kind "range" or "z"; depth: also return depth; background: the display colour (0..1) of
           pixels that hit nothing; mipmaps: trilinear texture filtering from a ray cone.

Returns a dict: "rgb" (..., H, W, 3) uint8 sRGB, "depth" (..., H, W) float32 metres (0 = no hit;
the depth vircam.depth gives for the same rays), "mask" (..., H, W) uint8 (255 = hit). The GIL is
released while rendering. ValueError for a bad option (tone, depth_kind, light key, negative
exposure, ...) or pose; RuntimeError for an unknown camera.)doc";

  m.def("render_cpu", [](const PyScene& scene, const py::handle& camera, const py::handle& poses, VIRCAM_RENDER_OPTION_PARAMS) {
        return RunRenderCpu(scene, camera, poses, VIRCAM_RENDER_OPTION_ARGS);
      }, "scene"_a, "camera"_a, "poses"_a, py::kw_only(), "ambient"_a = 0.3, "use_scene_lights"_a = true,
      "lights"_a = py::none(), "shadows"_a = true, "exposure"_a = 1.0f, "tone"_a = "filmic", "depth_kind"_a = "range",
      "depth"_a = true, "background"_a = Eigen::Vector3f(0, 0, 0), "mipmaps"_a = true,
      ("The CPU reference renderer (RenderCpu: one pixel at a time, the shading math the GPU kernel shares).\n"
       "One pose: the C++ result's own arrays are handed to NumPy (no copy).\n\n" + kRenderDoc).c_str());

  py::class_<PyRenderScene>(m, "RenderScene", R"doc(A vircam.Scene on the GPU (engine/ops/render.h Renderer), uploaded once for many render() calls.

RenderScene(scene, gpu=None): gpu None uses the module's default vircam.Gpu(). RuntimeError when the
scene does not fit the device. render_cpu is the CPU reference of the same shading.)doc")
      .def(py::init([](py::object scene, py::object gpu) {
             if (!py::isinstance<PyScene>(scene)) throw py::type_error("scene must be a vircam.Scene (vircam.read_scene)");
             if (gpu.is_none()) gpu = DefaultGpu();
             if (!py::isinstance<Gpu>(gpu)) throw py::type_error("gpu must be a vircam.Gpu");
             auto s = std::make_unique<PyRenderScene>(gpu, scene);
             const PyScene& ps = scene.cast<const PyScene&>();
             py::gil_scoped_release release;
             s->data = s->renderer.Upload(ps.scene, ps.bvh);
             return s;
           }),
           "scene"_a, "gpu"_a = py::none())
      .def_property_readonly("device_bytes", [](const PyRenderScene& s) { return s.data.device_bytes(); })
      .def("render", [](PyRenderScene& self, const py::handle& camera, const py::handle& poses, int batch,
                        VIRCAM_RENDER_OPTION_PARAMS) {
            return RunRender(self, camera, poses, batch, VIRCAM_RENDER_OPTION_ARGS);
          }, "camera"_a, "poses"_a, py::kw_only(), "batch"_a = 4, "ambient"_a = 0.3, "use_scene_lights"_a = true,
          "lights"_a = py::none(), "shadows"_a = true, "exposure"_a = 1.0f, "tone"_a = "filmic",
          "depth_kind"_a = "range", "depth"_a = true, "background"_a = Eigen::Vector3f(0, 0, 0), "mipmaps"_a = true,
          ("Render on the GPU, `batch` poses per submission.\n\n" + kRenderDoc).c_str());
  m.def("render", [](const py::object& scene, const py::handle& camera, const py::handle& poses, int batch,
                     VIRCAM_RENDER_OPTION_PARAMS) {
        py::object rs = py::isinstance<PyRenderScene>(scene) ? scene : py::module_::import("vircam").attr("RenderScene")(scene);
        return RunRender(rs.cast<PyRenderScene&>(), camera, poses, batch, VIRCAM_RENDER_OPTION_ARGS);
      }, "scene"_a, "camera"_a, "poses"_a, py::kw_only(), "batch"_a = 4, "ambient"_a = 0.3, "use_scene_lights"_a = true,
      "lights"_a = py::none(), "shadows"_a = true, "exposure"_a = 1.0f, "tone"_a = "filmic", "depth_kind"_a = "range",
      "depth"_a = true, "background"_a = Eigen::Vector3f(0, 0, 0), "mipmaps"_a = true,
      ("RenderScene(scene).render(camera, poses, ...) (scene: a vircam.Scene, or a RenderScene to reuse).\n\n" +
       kRenderDoc).c_str());
}

}  // namespace vircam::python
