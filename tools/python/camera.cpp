// The Python module's cameras (engine/core/camera.h, camera_file.h) and rotations (rotation.h).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>
#include <pybind11/operators.h>

#include <cmath>
#include <map>
#include <optional>
#include <string>

#include "engine/core/camera.h"
#include "engine/core/camera_file.h"
#include "engine/core/names.h"
#include "engine/core/rotation.h"
#include "tools/python/array.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

// The model's keys and values in file order (the registry's, engine/core/camera.h).
py::dict CameraParams(const Camera& camera) {
  py::dict d;
  for (const auto& [key, value] : CameraModelValues(camera.model())) d[py::str(std::string(key))] = value;
  return d;
}

// CameraFromKeys: the checks and messages of a camera file, and a key the model lacks is an error.
Camera CameraFromParams(const std::string& model, int width, int height, const py::dict& params,
                        std::optional<double> fov) {
  std::map<std::string, double, std::less<>> keys;
  for (auto [key, value] : params) keys[py::str(key).cast<std::string>()] = value.cast<double>();
  try {
    return CameraFromKeys(model, width, height, keys, fov);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());  // an impossible parameter is a bad argument here
  }
}

py::tuple Project(const Camera& camera, const py::handle& points_obj) {
  auto points = Points(points_obj, 3, "points");
  const size_t n = size_t(points.size() / 3);
  py::array_t<double> pixels(LeadingShape(points, 2));
  py::array_t<bool> valid(LeadingShape(points, 0));
  const double* p = points.data();
  double* px = pixels.mutable_data();
  bool* ok = valid.mutable_data();
  {
    py::gil_scoped_release release;
    for (size_t i = 0; i < n; ++i) {
      const auto r = camera.project(Vec3(p[3 * i], p[3 * i + 1], p[3 * i + 2]));
      ok[i] = r.has_value();
      px[2 * i] = r ? r->x() : NAN;
      px[2 * i + 1] = r ? r->y() : NAN;
    }
  }
  return py::make_tuple(pixels, valid);
}

py::tuple Unproject(const Camera& camera, const py::handle& pixels_obj) {
  auto pixels = Points(pixels_obj, 2, "pixels");
  const size_t n = size_t(pixels.size() / 2);
  py::array_t<double> rays(LeadingShape(pixels, 3));
  py::array_t<bool> valid(LeadingShape(pixels, 0));
  const double* px = pixels.data();
  double* r = rays.mutable_data();
  bool* ok = valid.mutable_data();
  {
    py::gil_scoped_release release;
    for (size_t i = 0; i < n; ++i) {
      const auto ray = camera.unproject(Vec2(px[2 * i], px[2 * i + 1]));
      ok[i] = ray.has_value();
      for (int k = 0; k < 3; ++k) r[3 * i + k] = ray ? (*ray)[k] : NAN;
    }
  }
  return py::make_tuple(rays, valid);
}

}  // namespace

Camera CameraArg(const py::handle& obj, const char* what, std::pair<int, int> default_size) {
  if (py::isinstance<Camera>(obj)) return obj.cast<Camera>();
  if (py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__"))
    return ResolveCamera(py::str(py::module_::import("os").attr("fsdecode")(obj)).cast<std::string>(), default_size);
  throw py::type_error(std::string(what) + " must be a vircam.Camera or a camera spec string, got " +
                       py::str(obj.get_type().attr("__name__")).cast<std::string>());
}

void BindCamera(py::module_& m) {
  // The model list comes from the registry (shaders/shared/camera_models.h), so it cannot drift.
  static const std::string camera_doc = R"doc(A camera model: an image size, one model's parameters and an optional fov limit.

Camera frame x right, y down, z forward; pixel (0, 0) is the top-left corner of the image, pixel
(i, j) is centred at (i + 0.5, j + 0.5). Models: )doc" + ChoiceList(CameraModelNames()) + R"doc( (docs/cameras.md).

Camera(spec) takes what the command line's --to / --from take: a preset name ("360", "pinhole",
"fisheye1", "fisheye2", "fisheye3"), a camera file (yaml / json), or "equirect:WxH".
A spec or file that cannot be read or has an impossible parameter raises RuntimeError naming the
file and the reason; Camera.from_params raises ValueError.)doc";
  py::class_<Camera>(m, "Camera", camera_doc.c_str())
      .def(py::init([](const std::string& spec) { return ResolveCamera(spec); }), "spec"_a)
      .def_static("preset", [](const std::string& name) {
            auto c = CameraPreset(name);
            if (!c) {
              std::string names;
              for (const auto& n : CameraPresetNames()) names += (names.empty() ? "" : ", ") + n;
              throw py::value_error("unknown camera preset '" + name + "' (presets: " + names + ")");
            }
            return *c;
          }, "name"_a, "A preset of the paper's Table 2: 360, pinhole, fisheye1, fisheye2, fisheye3.")
      .def_static("equirect", &Camera::Equirect, "width"_a, "height"_a, "A 360-degree equirectangular camera.")
      .def_static("from_params", &CameraFromParams, "model"_a, "width"_a, "height"_a, "params"_a = py::dict(),
                  "fov"_a = py::none(),
                  "A camera from a model name and its parameters, with a camera file's keys\n"
                  "(fx fy cx cy, xi alpha, k1..k4, beta, p1 p2, w; docs/cameras.md) and an optional fov limit in degrees.")
      .def_static("from_file", &ReadCameraFile, "path"_a, "Read a .yaml / .yml / .json camera file (360Loc's keys).")
      .def_static("from_yaml", [](const std::string& text) { return CameraFromYaml(text, "yaml"); }, "text"_a)
      .def("to_yaml", &CameraToYaml, "The camera file's text (what `vircam cameras NAME` prints).")
      .def("save", [](const Camera& c, const std::filesystem::path& p) { WriteCameraFile(p, c); }, "path"_a,
           "Write a .yaml / .yml / .json camera file, atomically.")
      .def_property_readonly("width", &Camera::width)
      .def_property_readonly("height", &Camera::height)
      .def_property_readonly("model", [](const Camera& c) { return std::string(c.model_name()); })
      .def_property_readonly("params", &CameraParams, "The model's parameters as a dict (a copy).")
      .def_property_readonly("fov_limit_deg", &Camera::fov_limit_deg,
                             "The fov limit in degrees (rays farther than fov/2 from +z are invalid), or None.")
      .def("field_of_view_deg", &Camera::field_of_view_deg,
           "Twice the largest angle from +z over the image's valid pixels, in degrees; 360 for an equirect.")
      .def("project", &Project, "points"_a,
           "Rays (..., 3) in the camera frame (any length) -> (pixels (..., 2), valid (...) bool).\n"
           "valid is False outside the model's (and fov limit's) domain, and those pixels are NaN;\n"
           "a valid pixel may still lie outside the image (in_image).")
      .def("unproject", &Unproject, "pixels"_a,
           "Pixels (..., 2) -> (unit rays (..., 3), valid (...) bool); rays are NaN where the pixel sees nothing.")
      .def("in_image", [](const Camera& c, const py::handle& px_obj) {
            auto px = Points(px_obj, 2, "pixels");
            py::array_t<bool> ok(LeadingShape(px, 0));
            for (py::ssize_t i = 0; i < px.size() / 2; ++i) ok.mutable_data()[i] = c.in_image(Vec2(px.data()[2 * i], px.data()[2 * i + 1]));
            return ok;
          }, "pixels"_a, "Whether pixels (..., 2) lie inside the image.")
      .def("describe", &Camera::Describe)
      .def("__repr__", [](const Camera& c) { return "<vircam.Camera " + c.Describe() + ">"; })
      .def(py::self == py::self)
      .def(py::pickle([](const Camera& c) { return CameraToYaml(c); },
                      [](const std::string& text) { return CameraFromYaml(text, "pickle"); }));

  m.def("camera_presets", &CameraPresetNames, "The preset names: 360, pinhole, fisheye1, fisheye2, fisheye3.");
  m.def("camera_models", [] {
    std::vector<std::string> v;
    for (auto n : CameraModelNames()) v.emplace_back(n);
    return v;
  }, "The camera model names.");

  m.def("rotation_from_yaw_pitch_roll", &RotationFromYawPitchRoll, "yaw"_a, "pitch"_a, "roll"_a,
        "c_from_v = Ry(yaw) Rx(pitch) Rz(roll) (degrees): the orientation of a camera v in frame c.\n"
        "Positive yaw turns right, pitch up, roll clockwise on the image (docs/conventions.md).");
  m.def("rotation_from_quaternion", &RotationFromQuaternion, "w"_a, "x"_a, "y"_a, "z"_a,
        "The rotation matrix of a quaternion (w, x, y, z), normalized first; ValueError for zero.");
}

}  // namespace vircam::python
