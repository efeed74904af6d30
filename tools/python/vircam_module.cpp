// The Python module `vircam` (docs/api.md): camera models, remap on NumPy arrays, image files, pose
// files and the 360Loc layout, depth and rendering from meshes, query sampling and crops,
// localization and metrics, over the same C++ API the command line uses.
//
// NumPy in, NumPy out, without copies on the hot path: an input array in C order is read in place
// (uploaded straight from its memory; other layouts are made contiguous first), and outputs are
// allocated as NumPy arrays that the GPU results are downloaded into. The GIL is released while
// pixels are uploaded, remapped and downloaded. C++ exceptions become Python exceptions with the
// same message the command line prints: std::invalid_argument -> ValueError, other errors ->
// RuntimeError; a wrong argument type or dtype is a TypeError.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/core/camera.h"
#include "engine/core/camera_file.h"
#include "engine/core/bvh.h"
#include "engine/core/image.h"
#include "engine/core/mesh.h"
#include "engine/core/mesh_io.h"
#include "engine/core/scene.h"
#include "engine/core/scene_io.h"
#include "engine/core/rotation.h"
#include "engine/gpu/context.h"
#include "engine/gpu/gpu.h"
#include "engine/ops/raycast.h"
#include "engine/ops/remap.h"
#include "engine/ops/render.h"
#include "host/views/crop.h"
#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "host/dataset/pairs.h"
#include "host/io/image_io.h"
#include "host/localize/features.h"
#include "host/localize/pose_solver.h"
#include "host/metrics/metrics.h"
#include "host/metrics/report.h"
#include "host/views/query_sampling.h"
#include "host/stream/shard.h"

namespace py = pybind11;
using namespace pybind11::literals;

namespace vircam::python {
namespace {

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// ---- cameras ---------------------------------------------------------------------------------

py::dict CameraParams(const Camera& camera) {
  py::dict d;
  std::visit(
      [&](const auto& m) {
        using M = std::decay_t<decltype(m)>;
        if constexpr (!std::is_same_v<M, EquirectModel> && !std::is_same_v<M, CubeModel>) {
          d["fx"] = m.fx, d["fy"] = m.fy, d["cx"] = m.cx, d["cy"] = m.cy;
        }
        if constexpr (std::is_same_v<M, DoubleSphereModel>) d["xi"] = m.xi, d["alpha"] = m.alpha;
        if constexpr (std::is_same_v<M, KannalaBrandtModel>)
          d["k1"] = m.k[0], d["k2"] = m.k[1], d["k3"] = m.k[2], d["k4"] = m.k[3];
        if constexpr (std::is_same_v<M, UnifiedModel>) d["alpha"] = m.alpha;
        if constexpr (std::is_same_v<M, ExtUnifiedModel>) d["alpha"] = m.alpha, d["beta"] = m.beta;
        if constexpr (std::is_same_v<M, RadTanModel>)
          d["k1"] = m.k1, d["k2"] = m.k2, d["p1"] = m.p1, d["p2"] = m.p2, d["k3"] = m.k3;
        if constexpr (std::is_same_v<M, FovModel>) d["w"] = m.w;
      },
      camera.model());
  return d;
}

// Through the camera-file reader, so the checks and their messages are those of a camera file.
Camera CameraFromParams(const std::string& model, int width, int height, const py::dict& params,
                        std::optional<double> fov) {
  std::string yaml = "model: " + model + "\nimgw: " + std::to_string(width) + "\nimgh: " + std::to_string(height) + "\n";
  for (auto [key, value] : params) yaml += py::str(key).cast<std::string>() + ": " + Number(value.cast<double>()) + "\n";
  if (fov) yaml += "fov: " + Number(*fov) + "\n";
  try {
    return CameraFromYaml(yaml, "Camera.from_params");
  } catch (const std::runtime_error& e) {
    throw py::value_error(e.what());  // an impossible parameter is a bad argument here, not a bad file
  }
}

// (..., D) float64 points; the leading shape is kept for the results.
py::array_t<double, py::array::c_style> Points(const py::handle& obj, py::ssize_t dim, const char* what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be an array of numbers");
  if (a.ndim() < 1 || a.shape(a.ndim() - 1) != dim)
    throw py::value_error(std::string(what) + " must have shape (..., " + std::to_string(dim) + "), got " + ShapeText(a));
  return a;
}

std::vector<py::ssize_t> LeadingShape(const py::array& a, py::ssize_t last) {
  std::vector<py::ssize_t> s(a.shape(), a.shape() + a.ndim() - 1);
  if (last > 0) s.push_back(last);
  return s;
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

// A camera argument: a Camera, or what the command line's --to / --from take (a preset name, a
// camera file, `equirect`, `equirect:WxH`), with `equirect` sized `default_size`.
Camera CameraArg(const py::handle& obj, const char* what, std::pair<int, int> default_size) {
  if (py::isinstance<Camera>(obj)) return obj.cast<Camera>();
  if (py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__"))
    return ResolveCamera(py::str(py::module_::import("os").attr("fsdecode")(obj)).cast<std::string>(), default_size);
  throw py::type_error(std::string(what) + " must be a vircam.Camera or a camera spec string, got " +
                       py::str(obj.get_type().attr("__name__")).cast<std::string>());
}

// ---- images ----------------------------------------------------------------------------------

std::optional<PixelType> PixelTypeOf(const py::array& a) {
  if (py::isinstance<py::array_t<uint8_t>>(a)) return PixelType::U8;
  if (py::isinstance<py::array_t<uint16_t>>(a)) return PixelType::U16;
  if (py::isinstance<py::array_t<float>>(a)) return PixelType::F32;
  return std::nullopt;
}

py::dtype DtypeOf(PixelType t) {
  switch (t) {
    case PixelType::U8: return py::dtype::of<uint8_t>();
    case PixelType::U16: return py::dtype::of<uint16_t>();
    case PixelType::F32: return py::dtype::of<float>();
  }
  return py::dtype::of<uint8_t>();
}

// Images as the remap reads them: HxW (one channel), HxWxC or a batch NxHxWxC, C in 1..4,
// uint8 / uint16 / float32, viewed in place when in C order.
struct ImageArg {
  py::array array;  // C-contiguous: the caller's own, or a contiguous copy of it
  bool batch = false, has_channels = false;
  int n = 1, height = 0, width = 0, channels = 1;
  PixelType type = PixelType::U8;
  ImageView view(int i) const {
    const size_t bytes = size_t(width) * height * channels * BytesPerChannel(type);
    return ImageView(width, height, channels, type, static_cast<const std::byte*>(array.data()) + i * bytes);
  }
};

ImageArg ParseImages(const py::handle& obj, const char* what) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(std::string(what) + " must be a NumPy array (HxW, HxWxC or NxHxWxC), got " +
                         py::str(obj.get_type().attr("__name__")).cast<std::string>());
  ImageArg a;
  a.array = py::reinterpret_borrow<py::array>(obj);
  const auto type = PixelTypeOf(a.array);
  if (!type)
    throw py::type_error(std::string(what) + " has dtype " + py::str(a.array.dtype()).cast<std::string>() +
                         ": use uint8, uint16 or float32");
  a.type = *type;
  const py::ssize_t nd = a.array.ndim();
  if (nd < 2 || nd > 4)
    throw py::value_error(std::string(what) + " has shape " + ShapeText(a.array) +
                          ": expected HxW, HxWxC or a batch NxHxWxC");
  a.batch = nd == 4;
  a.has_channels = nd >= 3;
  const py::ssize_t o = a.batch ? 1 : 0;
  a.n = a.batch ? int(a.array.shape(0)) : 1;
  a.height = int(a.array.shape(o));
  a.width = int(a.array.shape(o + 1));
  a.channels = a.has_channels ? int(a.array.shape(o + 2)) : 1;
  if (a.channels < 1 || a.channels > 4 || a.height < 1 || a.width < 1 || a.n < 1)
    throw py::value_error(std::string(what) + " has shape " + ShapeText(a.array) +
                          ": need a positive size and 1 to 4 channels (the last axis)");
  if (!(a.array.flags() & py::array::c_style)) a.array = py::array::ensure(a.array, py::array::c_style);
  return a;
}

// Keeps an Image's pixels alive as a NumPy array's memory (no copy).
py::array ArrayFromImage(Image&& image, bool keep_channel_axis) {
  auto* owned = new Image(std::move(image));
  py::capsule base(owned, [](void* p) { delete static_cast<Image*>(p); });
  std::vector<py::ssize_t> shape{owned->height, owned->width};
  if (keep_channel_axis) shape.push_back(owned->channels);
  return py::array(DtypeOf(owned->type), shape, owned->data.data(), base);
}

Image ImageFromArray(const py::handle& obj) {
  ImageArg a = ParseImages(obj, "image");
  if (a.batch) throw py::value_error("image has shape " + ShapeText(a.array) + ": expected one image, HxW or HxWxC");
  Image im(a.width, a.height, a.channels, a.type);
  std::memcpy(im.data.data(), a.array.data(), im.byte_size());
  return im;
}

// ---- rotations -------------------------------------------------------------------------------

// Rotations from exactly one of `rotation` (3x3 or Kx3x3), `rotate` (yaw, pitch, roll degrees, or
// Kx3) and `quat` (w, x, y, z or Kx4). `stacked` says whether a K axis was given.
std::vector<Mat3> ParseRotations(const py::object& rotation, const py::object& rotate, const py::object& quat,
                                 bool* stacked) {
  const int given = int(!rotation.is_none()) + int(!rotate.is_none()) + int(!quat.is_none());
  if (given > 1) throw py::value_error("give at most one of rotation, rotate and quat");
  *stacked = false;
  if (given == 0) return {Mat3::Identity()};
  std::vector<Mat3> out;
  if (!rotation.is_none()) {
    auto a = Points(rotation, 3, "rotation");
    if (!((a.ndim() == 2 && a.shape(0) == 3) || (a.ndim() == 3 && a.shape(1) == 3)))
      throw py::value_error("rotation must be a 3x3 matrix or a stack Kx3x3, got shape " + ShapeText(a));
    *stacked = a.ndim() == 3;
    const double* p = a.data();
    for (py::ssize_t k = 0; k < a.size() / 9; ++k) {
      Mat3 r;
      for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = p[9 * k + i];
      const double err = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
      if (!(err <= 1e-4) || r.determinant() <= 0)
        throw py::value_error("rotation " + std::to_string(k) + " is not a rotation matrix (max |R^T R - I| = " +
                              Number(err) + ", det = " + Number(r.determinant()) + ")");
      out.push_back(r);
    }
    return out;
  }
  const bool ypr = !rotate.is_none();
  const py::ssize_t dim = ypr ? 3 : 4;
  auto a = Points(ypr ? rotate : quat, dim, ypr ? "rotate" : "quat");
  if (a.ndim() > 2)
    throw py::value_error(std::string(ypr ? "rotate" : "quat") + " must have shape (" + std::to_string(dim) + ",) or (K, " +
                          std::to_string(dim) + "), got " + ShapeText(a));
  *stacked = a.ndim() == 2;
  const double* p = a.data();
  for (py::ssize_t k = 0; k < a.size() / dim; ++k) {
    const double* v = p + dim * k;
    out.push_back(ypr ? RotationFromYawPitchRoll(v[0], v[1], v[2]) : RotationFromQuaternion(v[0], v[1], v[2], v[3]));
  }
  return out;
}

// ---- remap -----------------------------------------------------------------------------------

// A Remapper on a Gpu, for Python: one call at a time (Remapper is not thread-safe, and calls run
// without the GIL).
struct PyRemapper {
  py::object gpu_owner;  // the vircam.Gpu, kept alive
  Gpu* gpu;
  Remapper remapper;
  std::mutex mutex;
  explicit PyRemapper(py::object owner)
      : gpu_owner(std::move(owner)), gpu(gpu_owner.cast<Gpu*>()), remapper(gpu->context()) {}
};

struct PyResident {
  py::object remapper_owner;  // the vircam.Remapper (and so its Gpu) outlives the device copy
  Remapper::ResidentImage image;
  bool has_channels = true;
};

Interp InterpArg(const std::string& name) {
  auto i = InterpFromName(name);
  if (!i) throw py::value_error("interp '" + name + "': use nearest, bilinear, bicubic, aa or lanczos3");
  return *i;
}

// A new array, or the caller's `given` one (to reuse memory across calls: a large new array is
// fresh pages from the kernel every call) if it has exactly this dtype and shape, C order, writable.
py::array OutputArray(const py::object& given, const char* what, const py::dtype& dtype,
                      const std::vector<py::ssize_t>& shape) {
  if (given.is_none()) return py::array(dtype, shape);
  if (!py::isinstance<py::array>(given)) throw py::type_error(std::string(what) + " must be a NumPy array");
  py::array a = py::reinterpret_borrow<py::array>(given);
  std::string want = "(";
  for (size_t i = 0; i < shape.size(); ++i) want += (i ? ", " : "") + std::to_string(shape[i]);
  want += ")";
  const bool same_shape = a.ndim() == py::ssize_t(shape.size()) && std::equal(shape.begin(), shape.end(), a.shape());
  if (!a.dtype().equal(dtype))
    throw py::type_error(std::string(what) + " has dtype " + py::str(a.dtype()).cast<std::string>() + ", the output is " +
                         py::str(py::object(dtype)).cast<std::string>());
  if (!same_shape) throw py::value_error(std::string(what) + " has shape " + ShapeText(a) + ", the output is " + want);
  if (!(a.flags() & py::array::c_style) || !a.writeable())
    throw py::value_error(std::string(what) + " must be C-contiguous and writable");
  return a;
}

py::tuple RunRemap(PyRemapper& self, const py::object& self_obj, const py::handle& image, const py::handle& to,
                   const py::object& from, const py::object& rotation, const py::object& rotate,
                   const py::object& quat, bool invert_rotation, const std::string& interp_name, bool want_mask,
                   const py::object& out_arg, const py::object& mask_out_arg) {
  // Everything is checked before the GPU is touched, as the command line does.
  const Interp interp = InterpArg(interp_name);
  std::optional<ImageArg> arg;
  const PyResident* resident = nullptr;
  int width, height, channels, n;
  PixelType type;
  bool has_channels, batch;
  if (py::isinstance<PyResident>(image)) {
    resident = &image.cast<const PyResident&>();
    if (!resident->remapper_owner.is(self_obj))
      throw py::value_error("image was uploaded by another vircam.Remapper");
    width = resident->image.width(), height = resident->image.height(), channels = resident->image.channels();
    type = resident->image.type(), has_channels = resident->has_channels, batch = false, n = 1;
  } else {
    arg = ParseImages(image, "image");
    width = arg->width, height = arg->height, channels = arg->channels, type = arg->type;
    has_channels = arg->has_channels, batch = arg->batch, n = arg->n;
  }
  const Camera src = from.is_none() ? Camera::Equirect(width, height) : CameraArg(from, "from_", {width, height});
  if (src.width() != width || src.height() != height)
    throw py::value_error("image is " + std::to_string(width) + "x" + std::to_string(height) + " but camera from_ is " +
                          src.Describe());
  const Camera dst = CameraArg(to, "to", {src.width(), src.height()});
  bool stacked = false;
  std::vector<Mat3> rotations = ParseRotations(rotation, rotate, quat, &stacked);
  if (invert_rotation)
    for (Mat3& r : rotations) r.transposeInPlace();
  const int k = int(rotations.size());

  std::vector<py::ssize_t> shape;
  if (batch) shape.push_back(n);
  if (stacked) shape.push_back(k);
  shape.push_back(dst.height());
  shape.push_back(dst.width());
  std::vector<py::ssize_t> mask_shape = shape;
  if (has_channels) shape.push_back(channels);
  py::array out = OutputArray(out_arg, "out", DtypeOf(type), shape);
  py::object mask = py::none();
  const size_t out_bytes = size_t(dst.width()) * dst.height() * channels * BytesPerChannel(type);
  const size_t mask_bytes = size_t(dst.width()) * dst.height();
  std::byte* out_data = static_cast<std::byte*>(out.mutable_data());
  std::byte* mask_data = nullptr;
  if (!want_mask && !mask_out_arg.is_none()) throw py::value_error("mask_out given with mask=False");
  if (want_mask) {
    py::array m = OutputArray(mask_out_arg, "mask_out", py::dtype::of<uint8_t>(), mask_shape);
    mask_data = static_cast<std::byte*>(m.mutable_data());
    mask = m;
  }

  {
    py::gil_scoped_release release;
    std::lock_guard lock(self.mutex);
    std::vector<Remapper::ResidentImage> uploaded;
    std::vector<Remapper::Input> inputs;
    uploaded.reserve(size_t(n));
    for (int i = 0; i < n; ++i) {
      if (resident == nullptr) uploaded.push_back(self.remapper.Upload(arg->view(i)));
      inputs.push_back({nullptr, src, resident ? &resident->image : &uploaded.back()});
    }
    std::vector<Remapper::Job> jobs;
    for (int i = 0; i < n; ++i) {
      for (int r = 0; r < k; ++r) {
        const size_t j = size_t(i) * k + r;
        jobs.push_back({size_t(i), {dst, rotations[r], interp}, want_mask, {out_data + j * out_bytes, out_bytes},
                        want_mask ? std::span<std::byte>(mask_data + j * mask_bytes, mask_bytes) : std::span<std::byte>()});
      }
    }
    self.remapper.Run(inputs, jobs);
  }
  return py::make_tuple(out, mask);
}

// ---- poses -----------------------------------------------------------------------------------

py::array_t<double> QuatArray(const Eigen::Quaterniond& q) {
  py::array_t<double> a(4);
  double* p = a.mutable_data();
  p[0] = q.w(), p[1] = q.x(), p[2] = q.y(), p[3] = q.z();
  return a;
}

Eigen::Isometry3d IsometryArg(const Eigen::Matrix4d& m, const char* what) {
  const double err = (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (!(err <= 1e-6)) throw py::value_error(std::string(what) + ": the last row must be 0 0 0 1");
  Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
  iso.matrix() = m;
  return iso;
}

PoseList PoseListArg(const py::handle& poses) {
  PoseList list;
  if (py::isinstance<py::dict>(poses)) {
    for (auto [name, pose] : poses.cast<py::dict>()) list.push_back({py::str(name).cast<std::string>(), pose.cast<Pose>()});
  } else {
    for (auto item : poses) {
      auto t = item.cast<py::tuple>();
      if (t.size() != 2) throw py::value_error("poses: expected a dict name -> Pose or (name, Pose) pairs");
      list.push_back({t[0].cast<std::string>(), t[1].cast<Pose>()});
    }
  }
  return list;
}

py::dict PoseDict(const PoseList& list) {
  py::dict d;
  for (const NamedPose& p : list) d[py::str(p.name)] = p.pose;
  return d;
}

std::string_view KindName(Loc360Kind k) {
  switch (k) {
    case Loc360Kind::Mapping: return "mapping";
    case Loc360Kind::Query360: return "query_360";
    case Loc360Kind::QueryCamera: return "query_camera";
  }
  return "";
}

Loc360Kind KindArg(const std::string& name) {
  if (name == "mapping") return Loc360Kind::Mapping;
  if (name == "query_360") return Loc360Kind::Query360;
  if (name == "query_camera") return Loc360Kind::QueryCamera;
  throw py::value_error("kind '" + name + "': use mapping, query_360 or query_camera");
}

constexpr const char* kRemapDoc = R"doc(Render camera `to` from `image`, an image of camera `from_` (a virtual camera, or painting one back).

The command line's `vircam remap` (docs/cli.md), on NumPy arrays, without files:

  image      HxW, HxWxC (C = 1..4) or a batch NxHxWxC; dtype uint8, uint16 or float32 (any other
             dtype is a TypeError: nothing is converted silently). Read in place when C-contiguous.
             Or a vircam.ResidentImage (Remapper.upload), already on the device.
  to         output camera: a vircam.Camera, a preset name (vircam.camera_presets()), a camera
             file (yaml / json, docs/cameras.md), "equirect" (the from_ camera's size) or
             "equirect:WxH".
  from_      input camera, the same forms (default: an equirect of the image's size); its size
             must be the image's.
  rotation   the output camera's orientation in the input camera's frame (input_from_output,
             docs/conventions.md), as a 3x3 rotation matrix; or
  rotate     the same as yaw, pitch, roll in degrees (the CLI's --rotate YAW,PITCH,ROLL); or
  quat       the same as a unit quaternion w, x, y, z (--quat W,X,Y,Z).
             Default identity. Each may be a stack (Kx3x3, Kx3, Kx4): K views per image.
  invert_rotation  use the inverse rotation: paints back (from_=CAM, to="equirect:WxH") a crop
             made with the same rotation (--invert-rotation).
  interp     "nearest", "bilinear" (default), "bicubic", "aa" (antialiased, docs/cli.md) or "lanczos3".
  mask       also return the validity mask: uint8, 255 where the input camera sees the output
             pixel's ray, else 0 (--mask).

  out, mask_out  arrays to write the image and the mask into (exactly the output's dtype and
             shape, C order), reused across calls instead of new ones each time.

Returns (image, mask): the output keeps the input's channels and dtype; its shape is
[N,] [K,] H', W' [, C] (N for a batch input, K for a rotation stack, C if the input had a channel
axis); the mask has the same shape without C, or is None when mask=False. All N x K views are one
GPU submission; the GIL is released meanwhile.

Errors (nothing is returned), with the command line's messages: RuntimeError for an unknown
preset, a camera file that cannot be read or has an impossible parameter (negative focal length,
Double Sphere alpha outside [0, 1] or xi outside [-1, 1], ...) or a missing key, and an image
larger than the device can bind (the message gives the size and the device's
maxTexelBufferElements: 512 MiB of pixels on lavapipe); ValueError for an image whose size
differs from from_'s, a wrong shape, a matrix that is not a rotation, a zero quaternion, an
unknown interp; TypeError for a wrong dtype or argument type.)doc";

// (N, 3) float64 rows as Eigen vectors (one copy: the solver takes spans of Vector3d).
// Features from NumPy: keypoints (N, 2) and descriptors (N, D) float32.
Features FeaturesArg(const py::handle& keypoints_obj, const py::handle& descriptors_obj) {
  auto kp = Points(keypoints_obj, 2, "keypoints");
  auto d = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(descriptors_obj);
  if (!d || d.ndim() != 2) throw py::value_error("descriptors must have shape (N, D)");
  if (kp.ndim() != 2 || kp.shape(0) != d.shape(0))
    throw py::value_error("keypoints must have shape (N, 2) with N the descriptors' rows, got " + ShapeText(kp) +
                          " and " + ShapeText(d));
  Features f;
  f.dim = int(d.shape(1));
  for (py::ssize_t i = 0; i < kp.shape(0); ++i) f.keypoints.emplace_back(kp.data()[2 * i], kp.data()[2 * i + 1]);
  f.descriptors.assign(d.data(), d.data() + d.size());
  return f;
}

std::vector<Eigen::Vector3d> Vectors3(const py::handle& obj, const char* what) {
  auto a = Points(obj, 3, what);
  if (a.ndim() != 2) throw py::value_error(std::string(what) + " must have shape (N, 3), got " + ShapeText(a));
  std::vector<Eigen::Vector3d> v(size_t(a.shape(0)));
  for (size_t i = 0; i < v.size(); ++i) v[i] = Eigen::Vector3d(a.data()[3 * i], a.data()[3 * i + 1], a.data()[3 * i + 2]);
  return v;
}


// ---- depth (engine/core/mesh, bvh; engine/ops/raycast) ----------------------------------------

// A mesh and what its reader counted.
struct PyMesh {
  Mesh mesh;
  MeshFileStats stats;
};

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

// A (N, 3) array of `T`, copied (meshes are set up once, not on the hot path).
template <typename T>
py::array_t<T, py::array::c_style> Rows(const py::handle& obj, py::ssize_t dim, const char* what) {
  auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be an array of numbers");
  if (a.ndim() != 2 || a.shape(1) != dim)
    throw py::value_error(std::string(what) + " must have shape (N, " + std::to_string(dim) + "), got " + ShapeText(a));
  return a;
}

// A read-only (N, dim) view of a vector of fixed-size Eigen vectors inside `owner` (no copy).
template <typename V>
py::array RowsView(const std::vector<V>& v, const py::handle& owner) {
  using S = typename V::Scalar;
  py::array a(py::dtype::of<S>(), std::vector<py::ssize_t>{py::ssize_t(v.size()), V::RowsAtCompileTime},
              std::vector<py::ssize_t>{py::ssize_t(sizeof(V)), py::ssize_t(sizeof(S))}, v.empty() ? nullptr : v.data(),
              owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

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

// Poses for depth: a vircam.Pose or a 4x4 cam_from_world (one pose), or a stack (N, 4, 4), a list
// of those, or a dict name -> Pose (read_poses; its values in order). `single` says whether one
// pose was given without a batch axis.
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

// ---- query sampling, crops (host/views/query_sampling.h, host/views/crop.h) -------------------------------

RotationDistribution DistributionArg(bool so3, std::pair<double, double> pitch, std::pair<double, double> roll) {
  RotationDistribution d;
  if (so3) d.kind = RotationDistribution::Kind::SO3;
  d.pitch_min = pitch.first, d.pitch_max = pitch.second;
  d.roll_min = roll.first, d.roll_max = roll.second;
  d.Check();
  return d;
}

// The key `vircam crop --sample` draws the rotations of a frame's crops under (host/views/crop.cpp).
std::string QueryKey(const std::string& camera, const std::string& sequence, const std::string& frame) {
  return camera + "/" + sequence + "/" + frame;
}

// ---- 2D-3D (host/localize/features.h) --------------------------------------------------------

Image DepthArg(const py::handle& obj) {
  Image im = ImageFromArray(obj);
  if (im.channels != 1 || im.type != PixelType::F32)
    throw py::value_error("depth must be one float32 channel (HxW or HxWx1), got " + std::to_string(im.channels) +
                          " channel(s) of " + py::str(py::object(DtypeOf(im.type))).cast<std::string>());
  return im;
}

std::vector<Eigen::Vector2d> Vectors2(const py::handle& obj, const char* what) {
  auto a = Points(obj, 2, what);
  if (a.ndim() != 2) throw py::value_error(std::string(what) + " must have shape (N, 2), got " + ShapeText(a));
  std::vector<Eigen::Vector2d> v(size_t(a.shape(0)));
  for (size_t i = 0; i < v.size(); ++i) v[i] = Eigen::Vector2d(a.data()[2 * i], a.data()[2 * i + 1]);
  return v;
}

std::vector<Match> MatchesArg(const py::handle& obj, size_t queries, size_t references) {
  auto a = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error("matches must have shape (M, 2): rows (query index, reference index)" +
                          (a ? ", got " + ShapeText(a) : std::string()));
  std::vector<Match> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    const int64_t q = a.at(i, 0), r = a.at(i, 1);
    if (q < 0 || size_t(q) >= queries || r < 0 || size_t(r) >= references)
      throw py::value_error("matches: row " + std::to_string(i) + " (" + std::to_string(q) + ", " + std::to_string(r) +
                            ") is out of range for " + std::to_string(queries) + " query and " +
                            std::to_string(references) + " reference keypoints");
    out.push_back({int(q), int(r)});
  }
  return out;
}

py::array_t<double> Rows3(const std::vector<Eigen::Vector3d>& v) {
  py::array_t<double> a(std::vector<py::ssize_t>{py::ssize_t(v.size()), 3});
  for (size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) a.mutable_data()[3 * i + k] = v[i][k];
  return a;
}

// ---- device features (engine/gpu/device_features.h) ------------------------------------------

constexpr std::pair<const char*, bool gpu::DeviceFeatures::*> kFeatureFields[] = {
    {"shader_int16", &gpu::DeviceFeatures::shader_int16},
    {"shader_int64", &gpu::DeviceFeatures::shader_int64},
    {"shader_float64", &gpu::DeviceFeatures::shader_float64},
    {"shader_int8", &gpu::DeviceFeatures::shader_int8},
    {"shader_float16", &gpu::DeviceFeatures::shader_float16},
    {"storage_buffer_8bit", &gpu::DeviceFeatures::storage_buffer_8bit},
    {"storage_buffer_16bit", &gpu::DeviceFeatures::storage_buffer_16bit},
    {"scalar_block_layout", &gpu::DeviceFeatures::scalar_block_layout},
    {"timeline_semaphore", &gpu::DeviceFeatures::timeline_semaphore},
};

// None, an iterable of feature names (enabled), or a dict name -> bool.
gpu::DeviceFeatures FeaturesArg(const py::object& obj) {
  gpu::DeviceFeatures f;
  if (obj.is_none()) return f;
  auto set = [&](const std::string& name, bool on) {
    for (const auto& [n, field] : kFeatureFields)
      if (name == n) {
        f.*field = on;
        return;
      }
    std::string names;
    for (const auto& [n, field] : kFeatureFields) names += (names.empty() ? "" : ", ") + std::string(n);
    throw py::value_error("unknown feature '" + name + "' (features: " + names + ")");
  };
  if (py::isinstance<py::dict>(obj)) {
    for (auto [k, v] : obj.cast<py::dict>()) set(py::str(k).cast<std::string>(), v.cast<bool>());
  } else if (py::isinstance<py::str>(obj)) {
    throw py::type_error("features must be a list of feature names or a dict name -> bool, not one string");
  } else {
    for (auto item : obj) set(py::str(item).cast<std::string>(), true);
  }
  return f;
}

py::dict FeaturesDict(const gpu::DeviceFeatures& f) {
  py::dict d;
  for (const auto& [n, field] : kFeatureFields) d[n] = f.*field;
  return d;
}


// ---- render (engine/core/scene.h, engine/ops/render.h) ----------------------------------------

// A renderable scene and its BVH (built once, when the scene is read).
struct PyScene {
  Scene scene;
  Bvh bvh;
  SceneFileStats stats;
};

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
      const std::string kind = value.cast<std::string>();
      if (kind == "directional") l.kind = Light::Kind::Directional;
      else if (kind == "point") l.kind = Light::Kind::Point;
      else if (kind == "spot") l.kind = Light::Kind::Spot;
      else if (kind == "area") l.kind = Light::Kind::Area;
      else throw py::value_error("light kind '" + kind + "': use directional, point, spot or area");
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
  const char* kinds[] = {"directional", "point", "spot", "area"};
  d["kind"] = kinds[int(l.kind)];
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

py::object DefaultGpu() {
  py::module_ self = py::module_::import("vircam");
  py::object gpu = self.attr("_default_gpu");
  if (gpu.is_none()) {
    gpu = self.attr("Gpu")();
    self.attr("_default_gpu") = gpu;
  }
  return gpu;
}

}  // namespace
}  // namespace vircam::python

PYBIND11_MODULE(vircam, m) {
  using namespace vircam;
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

  py::class_<Camera>(m, "Camera", R"doc(A camera model: an image size, one model's parameters and an optional fov limit.

Camera frame x right, y down, z forward; pixel (0, 0) is the top-left corner of the image, pixel
(i, j) is centred at (i + 0.5, j + 0.5). Models: equirect, pinhole, double_sphere,
kannala_brandt, unified, extended_unified, pinhole_radtan, fov (docs/cameras.md).

Camera(spec) takes what the command line's --to / --from take: a preset name ("360", "pinhole",
"fisheye1", "fisheye2", "fisheye3"), a camera file (yaml / json), or "equirect:WxH".
A spec or file that cannot be read or has an impossible parameter raises RuntimeError naming the
file and the reason; Camera.from_params raises ValueError.)doc")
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

  py::class_<Gpu>(m, "Gpu", R"doc(A Vulkan device for vircam's GPU operations.

Gpu(device="", validation=False): device "" takes the VIRCAM_DEVICE environment variable, else the
first discrete GPU, integrated, virtual, then CPU device (lavapipe); "1" an index of
vircam.devices(); other text the first device whose name contains it. validation turns on the
Khronos validation layer (validation_messages()).)doc")
      .def(py::init([](const std::string& device, bool validation) {
             py::gil_scoped_release release;
             return Gpu(GpuOptions{.device = device, .validation = validation});
           }),
           "device"_a = "", "validation"_a = false)
      .def_static("adopt", [](uintptr_t instance, uintptr_t physical_device, uintptr_t device, uint32_t queue_family,
                              uintptr_t queue, const py::object& features) {
            return Gpu::Adopt({reinterpret_cast<void*>(instance), reinterpret_cast<void*>(physical_device),
                               reinterpret_cast<void*>(device), queue_family, reinterpret_cast<void*>(queue),
                               FeaturesArg(features)});
          }, "instance"_a, "physical_device"_a, "device"_a, "queue_family"_a, "queue"_a, py::kw_only(),
          "features"_a = py::none(),
          "Use a Vulkan device the caller owns (handles as integers); it must outlive this Gpu and every\n"
          "Remapper / RaycastScene on it, and is never destroyed by vircam. The queue family must support\n"
          "compute. features: the optional features the host enabled on the device (a list of names, or a\n"
          "dict name -> bool; names as in Gpu.features), which vircam's kernels may then use; default none.\n"
          "ValueError for an unknown name, a feature the physical device does not have, a null handle or a\n"
          "queue family without compute.")
      .def_property_readonly("features", [](const Gpu& g) { return FeaturesDict(g.features()); },
                             "The optional device features enabled, name -> bool: those vircam enabled on its own\n"
                             "device (all the device has), or those given to adopt.")
      .def_property_readonly("name", &Gpu::device_name)
      .def_property_readonly("driver", &Gpu::driver)
      .def_property_readonly("adopted", &Gpu::adopted)
      .def("validation_messages", &Gpu::validation_messages)
      .def("__repr__", [](const Gpu& g) { return "<vircam.Gpu " + g.device_name() + ">"; });

  m.def("devices", [] {
    py::list out;
    for (const gpu::DeviceInfo& d : gpu::ListDevices())
      out.append(py::dict("index"_a = d.index, "name"_a = d.name, "type"_a = d.type_name,
                          "api_version"_a = gpu::ApiVersionString(d.api_version), "driver"_a = d.driver,
                          "max_image_bytes"_a = 4 * d.max_texel_buffer_elements));
    return out;
  }, "The Vulkan devices (what `vircam devices` lists): index, name, type, api_version, driver,\n"
     "max_image_bytes (the largest image a kernel can bind).");

  py::class_<PyResident>(m, "ResidentImage", "An image kept on the device by Remapper.upload, for many remaps.")
      .def_property_readonly("width", [](const PyResident& r) { return r.image.width(); })
      .def_property_readonly("height", [](const PyResident& r) { return r.image.height(); })
      .def_property_readonly("channels", [](const PyResident& r) { return r.image.channels(); });

  py::class_<PyRemapper>(m, "Remapper", R"doc(The GPU remap on one Gpu, with its pipelines cached across calls.

Remapper(gpu=None): gpu None makes a vircam.Gpu() of its own. vircam.remap uses one shared
Remapper on the default Gpu; make your own to choose the device or to upload inputs once.)doc")
      .def(py::init([](py::object gpu) {
             if (gpu.is_none()) gpu = py::module_::import("vircam").attr("Gpu")();
             if (!py::isinstance<Gpu>(gpu)) throw py::type_error("gpu must be a vircam.Gpu");
             return std::make_unique<PyRemapper>(gpu);
           }),
           "gpu"_a = py::none())
      .def_property_readonly("gpu", [](const PyRemapper& r) { return r.gpu_owner; })
      .def("upload", [](py::object self_obj, const py::handle& image) {
            PyRemapper& self = self_obj.cast<PyRemapper&>();
            ImageArg a = ParseImages(image, "image");
            if (a.batch) throw py::value_error("upload takes one image (HxW or HxWxC), got shape " + ShapeText(a.array));
            PyResident r{self_obj, {}, a.has_channels};
            {
              py::gil_scoped_release release;
              std::lock_guard lock(self.mutex);
              r.image = self.remapper.Upload(a.view(0));
            }
            return r;
          }, "image"_a,
          "Upload one image (HxW or HxWxC, uint8 / uint16 / float32) to the device once, for many run() calls.")
      .def("run", [](py::object self_obj, const py::handle& image, const py::handle& to, const py::object& from_,
                     const py::object& rotation, const py::object& rotate, const py::object& quat,
                     bool invert_rotation, const std::string& interp, bool mask, const py::object& out,
                     const py::object& mask_out) {
            return RunRemap(self_obj.cast<PyRemapper&>(), self_obj, image, to, from_, rotation, rotate, quat,
                            invert_rotation, interp, mask, out, mask_out);
          }, "image"_a, "to"_a, py::kw_only(), "from_"_a = py::none(), "rotation"_a = py::none(),
          "rotate"_a = py::none(), "quat"_a = py::none(), "invert_rotation"_a = false, "interp"_a = "bilinear",
          "mask"_a = true, "out"_a = py::none(), "mask_out"_a = py::none(), kRemapDoc);

  m.def("remap", [](const py::handle& image, const py::handle& to, const py::object& from_, const py::object& rotation,
                    const py::object& rotate, const py::object& quat, bool invert_rotation, const std::string& interp,
                    bool mask, const py::object& out, const py::object& mask_out) {
        py::module_ self = py::module_::import("vircam");
        py::object remapper = self.attr("_default_remapper");
        if (remapper.is_none()) {
          remapper = self.attr("Remapper")();
          self.attr("_default_remapper") = remapper;
        }
        return RunRemap(remapper.cast<PyRemapper&>(), remapper, image, to, from_, rotation, rotate, quat,
                        invert_rotation, interp, mask, out, mask_out);
      }, "image"_a, "to"_a, py::kw_only(), "from_"_a = py::none(), "rotation"_a = py::none(), "rotate"_a = py::none(),
      "quat"_a = py::none(), "invert_rotation"_a = false, "interp"_a = "bilinear", "mask"_a = true,
      "out"_a = py::none(), "mask_out"_a = py::none(), kRemapDoc);
  m.attr("_default_remapper") = py::none();

  m.def("read_image", [](const std::filesystem::path& path) {
        Image im;
        {
          py::gil_scoped_release release;
          im = ReadImage(path);
        }
        return ArrayFromImage(std::move(im), true);
      }, "path"_a,
      "Read an image file as HxWxC (uint8, uint16 or float32, as stored; no colour management).\n"
      "RuntimeError naming the file for a missing, corrupt or truncated one.");
  m.def("write_image", [](const std::filesystem::path& path, const py::handle& image, int jpeg_quality) {
        WriteOptions o{.jpeg_quality = jpeg_quality};
        o.Check();
        Image im = ImageFromArray(image);
        py::gil_scoped_release release;
        WriteImage(path, im, o);
      }, "path"_a, "image"_a, "jpeg_quality"_a = 95,
      "Write HxW or HxWxC (uint8 / uint16 / float32) to a file, format from the extension (png, jpg,\n"
      "exr, tif, ...), atomically; a type the format cannot hold is an error, never converted.");

  py::class_<Pose>(m, "Pose", R"doc(A camera pose, cam_from_world: p_in_cam = R p_in_world + t (COLMAP's / hloc's form).

Pose(rotation=(w, x, y, z), translation=(tx, ty, tz)); Pose.from_world_from_cam(4x4) for 360Loc's
camera-to-world matrices.)doc")
      .def(py::init([](const Eigen::Vector4d& q, const Eigen::Vector3d& t) {
             if (!(q.norm() > 0) || !std::isfinite(q.norm())) throw py::value_error("rotation: not a quaternion");
             Pose p;
             p.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
             p.translation = t;
             return p;
           }),
           "rotation"_a = Eigen::Vector4d(1, 0, 0, 0), "translation"_a = Eigen::Vector3d::Zero())
      .def_static("from_cam_from_world", [](const Eigen::Matrix4d& m) { return Pose::FromCamFromWorld(IsometryArg(m, "cam_from_world")); })
      .def_static("from_world_from_cam", [](const Eigen::Matrix4d& m) { return Pose::FromWorldFromCam(IsometryArg(m, "world_from_cam")); })
      .def_property_readonly("rotation", [](const Pose& p) { return QuatArray(p.rotation); }, "cam_from_world rotation, (w, x, y, z).")
      .def_property_readonly("rotation_matrix", [](const Pose& p) { return Mat3(p.rotation.toRotationMatrix()); })
      .def_property_readonly("translation", [](const Pose& p) { return Eigen::Vector3d(p.translation); })
      .def("cam_from_world", [](const Pose& p) { return Eigen::Matrix4d(p.cam_from_world().matrix()); }, "4x4")
      .def("world_from_cam", [](const Pose& p) { return Eigen::Matrix4d(p.world_from_cam().matrix()); }, "4x4")
      .def_property_readonly("center_in_world", &Pose::center_in_world)
      .def("__repr__", [](const Pose& p) {
        std::ostringstream s;
        s << "<vircam.Pose q=(" << p.rotation.w() << ", " << p.rotation.x() << ", " << p.rotation.y() << ", "
          << p.rotation.z() << ") t=(" << p.translation.x() << ", " << p.translation.y() << ", " << p.translation.z() << ")>";
        return s.str();
      });

  constexpr const char* kFormats = "format: \"360loc-json\" (camera_pose.json), \"360loc-txt\" (pose/*.txt) or \"hloc\" (docs/formats.md).";
  m.def("read_poses", [](const std::filesystem::path& path, const std::string& format) {
        return PoseDict(ReadPoses(path, PoseFormatFromName(format)));
      }, "path"_a, "format"_a,
      (std::string("Read a pose file as a dict name -> Pose, in file order; RuntimeError with the file, line and reason.\n") + kFormats).c_str());
  m.def("poses_from_text", [](const std::string& text, const std::string& format, const std::string& origin) {
        return PoseDict(PosesFromText(text, PoseFormatFromName(format), origin));
      }, "text"_a, "format"_a, "origin"_a = "<text>");
  m.def("write_poses", [](const std::filesystem::path& path, const py::handle& poses, const std::string& format) {
        WritePoses(path, PoseListArg(poses), PoseFormatFromName(format));
      }, "path"_a, "poses"_a, "format"_a,
      (std::string("Write a dict name -> Pose (or (name, Pose) pairs) atomically. ") + kFormats).c_str());

  py::class_<Loc360Sequence>(m, "Loc360Sequence", "One sequence folder of a 360Loc scene.")
      .def_property_readonly("kind", [](const Loc360Sequence& s) { return std::string(KindName(s.kind)); })
      .def_readonly("group", &Loc360Sequence::group)
      .def_readonly("name", &Loc360Sequence::name)
      .def_readonly("camera", &Loc360Sequence::camera)
      .def_property_readonly("time", [](const Loc360Sequence& s) { return std::string(TimeOfDayName(s.time)); })
      .def_readonly("index", &Loc360Sequence::index)
      .def_readonly("dir", &Loc360Sequence::dir)
      .def_readonly("camera_pose_json", &Loc360Sequence::camera_pose_json)
      .def_readonly("image_dir", &Loc360Sequence::image_dir)
      .def_readonly("images", &Loc360Sequence::images)
      .def("__repr__", [](const Loc360Sequence& s) { return "<vircam.Loc360Sequence " + s.group + "/" + s.name + ">"; });
  py::class_<Loc360Scene>(m, "Loc360Scene", "A 360Loc scene folder (docs/formats.md).")
      .def_readonly("root", &Loc360Scene::root)
      .def_readonly("cameras", &Loc360Scene::cameras)
      .def_readonly("pose_files", &Loc360Scene::pose_files)
      .def_readonly("sequences", &Loc360Scene::sequences)
      .def("find", [](const Loc360Scene& s, const std::string& kind, const std::string& camera) {
            std::vector<Loc360Sequence> out;
            for (const Loc360Sequence* q : s.Find(KindArg(kind), camera)) out.push_back(*q);
            return out;
          }, "kind"_a, "camera"_a = "", "The sequences of a kind (mapping, query_360, query_camera), optionally of one camera.");
  m.def("open_loc360_scene", &OpenLoc360Scene, "root"_a,
        "List a 360Loc scene: camera_config/*.yaml, pose/*.txt, mapping/, query_360/, query_<camera>/ sequences.");

  // ---- localization (host/localize) ----
  py::class_<PoseSolution>(m, "PoseSolution", "An absolute pose found by solve_absolute_pose.")
      .def_readonly("cam_from_world", &PoseSolution::cam_from_world)
      .def_readonly("inliers", &PoseSolution::inliers, "Indices of the inlier correspondences, increasing.")
      .def_readonly("iterations", &PoseSolution::iterations)
      .def_readonly("local_optimizations", &PoseSolution::local_optimizations);
  m.def("solve_absolute_pose", [](const py::handle& bearings_obj, const py::handle& points_obj, double threshold_deg,
                                  double confidence, int max_iterations, int min_inliers, bool local_optimization,
                                  bool refine, uint64_t seed, std::optional<double> threshold_px,
                                  std::optional<Camera> camera) {
        const auto bearings = Vectors3(bearings_obj, "bearings");
        const auto points = Vectors3(points_obj, "points");
        if (threshold_px) {  // `vircam localize --threshold-px`: the angle of that many pixels at the centre
          if (!camera) throw py::value_error("threshold_px needs camera (the query's) to become an angle");
          if (!(*threshold_px > 0)) throw py::value_error("threshold_px must be > 0");
          threshold_deg = AngularThresholdDeg(*camera, *threshold_px);
        }
        PoseSolverOptions o{.threshold_deg = threshold_deg, .confidence = confidence, .max_iterations = max_iterations,
                            .min_inliers = min_inliers, .local_optimization = local_optimization, .refine = refine,
                            .seed = seed};
        o.Check();
        py::gil_scoped_release release;
        return SolveAbsolutePose(bearings, points, o);
      }, "bearings"_a, "points"_a, py::kw_only(), "threshold_deg"_a = 1.0, "confidence"_a = 0.9999,
      "max_iterations"_a = 10000, "min_inliers"_a = 6, "local_optimization"_a = true, "refine"_a = true, "seed"_a = 0,
      "threshold_px"_a = py::none(), "camera"_a = py::none(),
      "Absolute pose of a central camera: bearings (N, 3) in the camera frame (Camera.unproject of any\n"
      "model, so they may cover the whole sphere) seeing points (N, 3) in the world -> a PoseSolution\n"
      "(cam_from_world, inliers) or None when no pose has min_inliers inliers. OpenGV's P3P in RANSAC\n"
      "with an angular inlier test (threshold_deg), SPRT, local optimisation and a final non-linear\n"
      "refinement (host/localize/pose_solver.h). The same seed and data give the same pose.\n"
      "threshold_px with camera instead of threshold_deg: a threshold in pixels of that camera, as\n"
      "`vircam localize --threshold-px` gives it (angular_threshold_deg(camera, threshold_px)).");
  m.def("angular_inliers", [](const Pose& pose, const py::handle& bearings, const py::handle& points, double threshold_deg) {
        return AngularInliers(pose, Vectors3(bearings, "bearings"), Vectors3(points, "points"), threshold_deg);
      }, "cam_from_world"_a, "bearings"_a, "points"_a, "threshold_deg"_a,
      "Indices where the angle between the bearing and R p + t is at most threshold_deg.");
  m.def("angular_threshold_deg", &AngularThresholdDeg, "camera"_a, "pixels"_a,
        "The angle between the rays of the image centre and a pixel `pixels` to its right: a pixel threshold as an angle.");

  m.def("extract_features", [](const py::handle& image, int max_width, int max_features, bool root_sift) {
        FeatureOptions o{.max_width = max_width, .max_features = max_features, .root_sift = root_sift};
        o.Check();
        Image im = ImageFromArray(image);
        Features f;
        {
          py::gil_scoped_release release;
          f = ExtractFeatures(im, o);
        }
        py::array_t<double> kp(std::vector<py::ssize_t>{py::ssize_t(f.size()), 2});
        for (size_t i = 0; i < f.size(); ++i) kp.mutable_data()[2 * i] = f.keypoints[i].x(), kp.mutable_data()[2 * i + 1] = f.keypoints[i].y();
        py::array_t<float> desc(std::vector<py::ssize_t>{py::ssize_t(f.size()), f.dim});
        std::copy(f.descriptors.begin(), f.descriptors.end(), desc.mutable_data());
        return py::make_tuple(kp, desc);
      }, "image"_a, py::kw_only(), "max_width"_a = 1228, "max_features"_a = 8000, "root_sift"_a = true,
      "SIFT (RootSIFT by default) on an image (HxW or HxWxC, any dtype vircam reads; made 8-bit grey),\n"
      "resized to at most max_width first -> (keypoints (N, 2) float64 in vircam's pixel convention at\n"
      "the full image's scale, descriptors (N, 128) float32) (host/localize/features.h).");
  m.def("match_features", [](const py::handle& query_kp, const py::handle& query_desc, const py::handle& ref_kp,
                             const py::handle& ref_desc, double ratio) {
        const Features q = FeaturesArg(query_kp, query_desc), r = FeaturesArg(ref_kp, ref_desc);
        if (q.dim != r.dim) throw py::value_error("query and reference descriptors differ in length");
        std::vector<Match> matches;
        {
          py::gil_scoped_release release;
          matches = MatchFeatures(q, r, ratio);
        }
        py::array_t<int> out(std::vector<py::ssize_t>{py::ssize_t(matches.size()), 2});
        for (size_t i = 0; i < matches.size(); ++i)
          out.mutable_data()[2 * i] = matches[i].query, out.mutable_data()[2 * i + 1] = matches[i].reference;
        return out;
      }, "query_keypoints"_a, "query_descriptors"_a, "reference_keypoints"_a, "reference_descriptors"_a, "ratio"_a = 0.8,
      "Mutual nearest neighbours passing Lowe's ratio test both ways -> (M, 2) int rows (query index,\n"
      "reference index), ordered by query index.");

  // ---- metrics (host/metrics, `vircam eval`) ----
  py::class_<PoseError>(m, "PoseError", "translation_m: |c_gt - c| in metres; rotation_deg: the relative rotation's angle.")
      .def_readonly("translation_m", &PoseError::translation_m)
      .def_readonly("rotation_deg", &PoseError::rotation_deg)
      .def("__repr__", [](const PoseError& e) {
        return "<vircam.PoseError " + Number(e.translation_m) + " m, " + Number(e.rotation_deg) + " deg>";
      });
  m.def("pose_error", &ComputePoseError, "gt"_a, "estimate"_a,
        "The 360Loc errors of an estimated pose: camera-centre distance (m) and rotation angle (degrees).");
  m.def("loc360_thresholds", [] {
    std::vector<std::pair<double, double>> v;
    for (const auto& t : Loc360Thresholds()) v.emplace_back(t.translation_m, t.rotation_deg);
    return v;
  }, "The accuracy levels (metres, degrees): (0.25, 2), (0.5, 5), (5, 10).");
  m.def("read_pairs", [](const std::filesystem::path& path) {
        RetrievalPairs pairs = ReadPairs(path);
        py::dict d;
        for (const std::string& q : pairs.queries) d[py::str(q)] = pairs.references.at(q);
        return d;
      }, "path"_a, "Read hloc retrieval pairs: a dict query -> its references, ranked, in file order.");

  py::class_<RetrievalMetrics>(m, "RetrievalMetrics")
      .def_readonly("queries", &RetrievalMetrics::queries)
      .def_readonly("ks", &RetrievalMetrics::ks)
      .def_readonly("recall", &RetrievalMetrics::recall)
      .def_readonly("precision", &RetrievalMetrics::precision);
  py::class_<GroupMetrics>(m, "GroupMetrics", "The metrics of one query camera at one time of day (day, night, all).")
      .def_readonly("camera", &GroupMetrics::camera)
      .def_readonly("time", &GroupMetrics::time)
      .def_readonly("queries", &GroupMetrics::queries)
      .def_readonly("localized", &GroupMetrics::localized)
      .def_readonly("accuracy", &GroupMetrics::accuracy, "Fraction within each threshold, in [0, 1].")
      .def_readonly("median_translation_m", &GroupMetrics::median_translation_m, "inf when at least half failed")
      .def_readonly("median_rotation_deg", &GroupMetrics::median_rotation_deg)
      .def_readonly("retrieval", &GroupMetrics::retrieval)
      .def("__repr__", [](const GroupMetrics& g) { return "<vircam.GroupMetrics " + g.camera + " " + g.time + ">"; });
  py::class_<EvalReport>(m, "EvalReport", "What `vircam eval` computes for a scene.")
      .def_readonly("scene", &EvalReport::scene)
      .def_property_readonly("thresholds", [](const EvalReport& r) {
        std::vector<std::pair<double, double>> v;
        for (const auto& t : r.thresholds) v.emplace_back(t.translation_m, t.rotation_deg);
        return v;
      })
      .def_readonly("retrieval_distance_m", &EvalReport::retrieval_distance_m)
      .def_readonly("groups", &EvalReport::groups)
      .def_readonly("results_files", &EvalReport::results_files)
      .def_readonly("missing_results_files", &EvalReport::missing_results_files)
      .def_property_readonly("query_errors", [](const EvalReport& r) {
        py::dict d;  // "group/sequence/name" -> PoseError or None (failed)
        for (const QueryOutcome& q : r.outcomes)
          d[py::str(q.group + "/" + q.sequence + "/" + q.name)] = q.error ? py::cast(*q.error) : py::none();
        return d;
      }, "Each query's errors, by group/sequence/name; None for a query without an estimate.")
      .def("metrics_json", &MetricsJson, "metrics.json's text (docs/formats.md).")
      .def("table_markdown", &MetricsTableMarkdown, "The paper's table, as `vircam eval` prints it.")
      .def("write", [](const EvalReport& r, const std::filesystem::path& out) { WriteEvalReport(r, out); }, "out_dir"_a,
           "Write the report's files (metrics.json, table.md, CSVs, plots) into out_dir, atomically.");
  m.def("evaluate_scene", [](const py::object& scene_arg, const std::filesystem::path& results,
                             const std::vector<std::filesystem::path>& pairs, std::optional<double> retrieval_distance_m,
                             const std::vector<int>& ks, std::optional<std::vector<std::pair<double, double>>> thresholds) {
        EvalOptions o;
        o.pairs = pairs;
        o.retrieval_distance_m = retrieval_distance_m;
        o.ks = ks;
        if (thresholds) {
          o.thresholds.clear();
          for (auto [t, r] : *thresholds) o.thresholds.push_back({t, r});
        }
        o.Check();
        const Loc360Scene scene = py::isinstance<Loc360Scene>(scene_arg)
                                      ? scene_arg.cast<Loc360Scene>()
                                      : OpenLoc360Scene(scene_arg.cast<std::filesystem::path>());
        py::gil_scoped_release release;
        return EvaluateScene(scene, results, o);
      }, "scene"_a, "results"_a, py::kw_only(), "pairs"_a = std::vector<std::filesystem::path>{},
      "retrieval_distance_m"_a = py::none(), "ks"_a = std::vector<int>{1, 5, 10}, "thresholds"_a = py::none(),
      "`vircam eval SCENE --results DIR` (docs/cli.md) without writing files: ground truth from each query\n"
      "sequence's camera_pose.json, estimates from results/<query_folder>/<sequence>.txt (hloc), optional\n"
      "retrieval pairs for Recall@k / Precision@k. scene is a path or a vircam.Loc360Scene.");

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
             if (gpu.is_none()) {
               py::module_ self = py::module_::import("vircam");
               gpu = self.attr("_default_gpu");
               if (gpu.is_none()) {
                 gpu = self.attr("Gpu")();
                 self.attr("_default_gpu") = gpu;
               }
             }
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
  m.attr("_default_gpu") = py::none();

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

  // ---- query sampling (host/views/query_sampling.h, `vircam crop --sample`) ----
  m.def("sample_uniform", &SampleUniform, "seed"_a, "key"_a, "j"_a, "i"_a,
        "The generator of `vircam crop --sample` (host/views/query_sampling.h): the i-th double in [0, 1) of the\n"
        "stream of (seed, key, j): 64-bit FNV-1a of key, mixed with seed and j by SplitMix64; the top 53\n"
        "bits / 2^53. A pure function: no state is carried between calls.");
  m.def("sample_rotation", [](uint64_t seed, const std::string& key, uint64_t j, bool so3,
                              std::pair<double, double> pitch, std::pair<double, double> roll) {
        return SampleRotation(seed, key, j, DistributionArg(so3, pitch, roll));
      }, "seed"_a, "key"_a, "j"_a, py::kw_only(), "so3"_a = false, "pitch"_a = std::make_pair(-30.0, 30.0),
      "roll"_a = std::make_pair(-10.0, 10.0),
      "The j-th rotation frame_from_crop (3x3, = c_from_v) for `key` under `seed`: yaw uniform in\n"
      "[-180, 180), pitch uniform in pitch = (min, max), roll uniform in roll = (min, max) degrees\n"
      "(Ry(yaw) Rx(pitch) Rz(roll), docs/conventions.md), or with so3=True uniform on SO(3) (Shoemake).\n"
      "ValueError for min > max, |pitch| > 90 or |roll| > 180 (the CLI's --pitch / --roll checks).");
  m.def("query_sampling_key", &QueryKey, "camera"_a, "sequence"_a, "frame"_a,
        "The key `vircam crop --sample` draws a frame's crops under: \"<camera>/<query_360 sequence>/<frame stem>\",\n"
        "e.g. \"fisheye2/daytime_360_1/00042\".");
  m.def("sample_query_rotations", [](uint64_t seed, const std::string& camera, const std::string& sequence,
                                     const std::string& frame, int count, bool so3, std::pair<double, double> pitch,
                                     std::pair<double, double> roll) {
        if (count < 0) throw py::value_error("count must be >= 0");
        const RotationDistribution d = DistributionArg(so3, pitch, roll);
        const std::string key = QueryKey(camera, sequence, frame);
        py::array_t<double> out(std::vector<py::ssize_t>{count, 3, 3});
        for (int j = 0; j < count; ++j) {
          const Mat3 r = SampleRotation(seed, key, uint64_t(j), d);
          for (int i = 0; i < 9; ++i) out.mutable_data()[9 * j + i] = r(i / 3, i % 3);
        }
        return out;
      }, "seed"_a, "camera"_a, "sequence"_a, "frame"_a, "count"_a, py::kw_only(), "so3"_a = false,
      "pitch"_a = std::make_pair(-30.0, 30.0), "roll"_a = std::make_pair(-10.0, 10.0),
      "The rotations frame_from_crop (count, 3, 3) of the crops <frame>_0 .. <frame>_<count-1> that\n"
      "`vircam crop --sample count --seed seed [--pitch ..] [--roll ..] [--so3]` renders for camera `camera`\n"
      "from frame `frame` (its image name without extension) of query_360 sequence `sequence`. Each crop's\n"
      "pose is crop_from_world = frame_from_crop^T frame_from_world, at the frame's centre.");

  m.def("crop", [](const py::object& scene_arg, const std::vector<std::string>& cameras, const std::string& interp,
                   int quality, const std::string& ext, bool force, int sample, const std::optional<std::filesystem::path>& out,
                   uint64_t seed, std::pair<double, double> pitch, std::pair<double, double> roll, bool so3,
                   const std::optional<std::filesystem::path>& images, const std::optional<std::filesystem::path>& poses,
                   const std::string& format, const std::string& sequence, const std::string& shard, int64_t memory,
                   int threads, int batch, py::object gpu) {
        // The command line's checks, with its messages (ValueError where it exits 2).
        CropOptions o;
        o.cameras = cameras;
        o.interp = InterpArg(interp);
        if (quality < 1 || quality > 100) throw py::value_error("quality must be in 1..100");
        o.jpeg_quality = quality;
        o.extension = ext;
        o.force = force;
        if (sample < 0) throw py::value_error("sample must be >= 0");
        if (sample == 0 && (out || so3 || images)) throw py::value_error("out, so3 and images go with sample=N");
        if (scene_arg.is_none() == !images.has_value()) throw py::value_error("give either scene or images (with sample)");
        if (images) {
          if (!poses) throw py::value_error("images needs poses=FILE");
          if (cameras.empty()) throw py::value_error("images needs cameras (presets, e.g. ['pinhole', 'fisheye2'])");
          o.sample.plain = PlainFrames{*images, *poses, PoseFormatFromName(format), sequence};
        }
        o.sample.count = sample;
        if (out) o.sample.out = *out;
        o.sample.seed = seed;
        o.sample.distribution = DistributionArg(so3, pitch, roll);
        o.shard = Shard::Parse(shard);
        if (memory < 0) throw py::value_error("memory must be >= 0 bytes");
        o.stream.memory_budget = size_t(memory);
        if (threads < 0 || batch < 1) throw py::value_error("threads must be >= 0 and batch >= 1");
        o.stream.decode_threads = o.stream.encode_threads = threads;
        o.stream.max_frames_per_submit = size_t(batch);
        Loc360Scene scene;
        std::string scene_name;
        if (images) {
          scene.root = *images;
          scene_name = images->string();
        } else if (py::isinstance<Loc360Scene>(scene_arg)) {
          scene = scene_arg.cast<Loc360Scene>();
          scene_name = scene.root.string();
        } else {
          scene_name = scene_arg.cast<std::filesystem::path>().string();
          scene = OpenLoc360Scene(scene_name);
        }
        if (gpu.is_none()) {
          py::module_ self = py::module_::import("vircam");
          gpu = self.attr("_default_gpu");
          if (gpu.is_none()) {
            gpu = self.attr("Gpu")();
            self.attr("_default_gpu") = gpu;
          }
        }
        if (!py::isinstance<Gpu>(gpu)) throw py::type_error("gpu must be a vircam.Gpu");
        Gpu& g = gpu.cast<Gpu&>();
        std::string json;
        {
          py::gil_scoped_release release;
          const CropSummary s = RenderQueryCrops(scene, o, g.context());
          json = CropSummaryJson(s, scene_name, o.shard, g.device_name());
        }
        return py::module_::import("json").attr("loads")(json);
      }, "scene"_a = py::none(), py::kw_only(), "cameras"_a = std::vector<std::string>{}, "interp"_a = "bilinear",
      "quality"_a = 95, "ext"_a = "jpg", "force"_a = false, "sample"_a = 0, "out"_a = py::none(), "seed"_a = 0,
      "pitch"_a = std::make_pair(-30.0, 30.0), "roll"_a = std::make_pair(-10.0, 10.0), "so3"_a = false,
      "images"_a = py::none(), "poses"_a = py::none(), "format"_a = "hloc", "sequence"_a = "daytime_360_0",
      "shard"_a = "0/1", "memory"_a = 0, "threads"_a = 0, "batch"_a = 8, "gpu"_a = py::none(),
      R"doc(`vircam crop` (docs/cli.md) in-process: a 360Loc scene's crop queries rendered from its 360° query frames.

  scene     a scene folder or a vircam.Loc360Scene: renders each query_<cam>/<seq>/camera_pose.json
            entry from its query_360 frame into query_<cam>/<seq>/image/ (360Loc's process.py).
  cameras   the cameras (default all found); interp, quality (JPEG), ext ("jpg", "png", "tif"),
            force (re-render existing outputs; default: skip them, so a rerun resumes).
  sample=N, out=DIR  instead: N random crops per 360° frame per camera, written as a scene of its own
            (DIR/query_<cam>/<seq>/image/<frame>_<j>.<ext>, camera_pose.json, camera_pose_hloc.txt,
            DIR/camera_config/<cam>.yaml); seed, pitch=(min, max), roll=(min, max) degrees or so3=True
            choose the rotations (sample_query_rotations gives them without rendering).
  images=DIR, poses=FILE, format, sequence  with sample: the plain form, a folder of equirect images and
            one pose file instead of a scene (cameras then name presets).
  shard="I/N", memory (bytes in flight, 0: a quarter of RAM, at most 8G), threads, batch: as the CLI's.
  gpu       a vircam.Gpu (default: the module's default Gpu).

Returns the run's summary, the --summary JSON as a dict: "ok", "crops" (written / skipped / failed),
"sequences", "failures" (file, reason, crops), ... Bad input never stops the run: each failure is in
the summary, nothing partial is written. ValueError for what the CLI calls a usage error (unknown
camera, bad shard, out without sample, ...); RuntimeError for an unreadable scene.)doc");

  // ---- 2D-3D (host/localize/features.h) ----
  m.def("lift_reference_points", [](const Camera& camera, const Pose& cam_from_world, const py::handle& depth_obj,
                                    const py::handle& pixels_obj, double max_relative_step) {
        DepthLiftOptions o{.max_relative_step = max_relative_step};
        o.Check();
        const Image depth = DepthArg(depth_obj);
        auto pixels = Points(pixels_obj, 2, "pixels");
        py::array_t<double> points(LeadingShape(pixels, 3));
        py::array_t<bool> valid(LeadingShape(pixels, 0));
        const double* px = pixels.data();
        double* p = points.mutable_data();
        bool* ok = valid.mutable_data();
        const py::ssize_t n = pixels.size() / 2;
        {
          py::gil_scoped_release release;
          for (py::ssize_t i = 0; i < n; ++i) {
            const auto w = LiftReferencePoint(camera, cam_from_world, depth, {px[2 * i], px[2 * i + 1]}, o);
            ok[i] = w.has_value();
            for (int k = 0; k < 3; ++k) p[3 * i + k] = w ? (*w)[k] : NAN;
          }
        }
        return py::make_tuple(points, valid);
      }, "camera"_a, "cam_from_world"_a, "depth"_a, "pixels"_a, py::kw_only(), "max_relative_step"_a = 0.05,
      "Reference pixels (..., 2) (vircam's convention, in a `camera`-sized image) -> (world points (..., 3),\n"
      "valid (...)) through the reference's depth map (HxW float32 range along the unit ray, 0 = no hit, as\n"
      "vircam.depth / `vircam depth` write it; it may be smaller or larger than the image: the pixel is\n"
      "scaled to it, nearest sample) and pose: p = world_from_cam (ray * depth). Invalid (NaN) where the\n"
      "pixel has no ray, no depth, or its 3x3 neighbourhood's (max - min) / min exceeds max_relative_step\n"
      "(a depth discontinuity: rejected rather than blended; an equirect wraps across its seam).");
  m.def("correspondences_2d3d", [](const Camera& query_camera, const py::handle& query_kp, const Camera& reference_camera,
                                   const Pose& reference_cam_from_world, const py::handle& reference_kp,
                                   const py::handle& reference_depth, const py::handle& matches_obj,
                                   double max_relative_step) {
        DepthLiftOptions o{.max_relative_step = max_relative_step};
        o.Check();
        Features q, r;
        q.keypoints = Vectors2(query_kp, "query_keypoints");
        r.keypoints = Vectors2(reference_kp, "reference_keypoints");
        const std::vector<Match> matches = MatchesArg(matches_obj, q.size(), r.size());
        const Image depth = DepthArg(reference_depth);
        Correspondences2D3D c;
        {
          py::gil_scoped_release release;
          AddCorrespondences(query_camera, q, reference_camera, reference_cam_from_world, r, depth, matches, c, o);
        }
        py::array_t<double> qpx(std::vector<py::ssize_t>{py::ssize_t(c.query_pixels.size()), 2});
        for (size_t i = 0; i < c.query_pixels.size(); ++i)
          qpx.mutable_data()[2 * i] = c.query_pixels[i].x(), qpx.mutable_data()[2 * i + 1] = c.query_pixels[i].y();
        return py::make_tuple(Rows3(c.bearings_in_cam), Rows3(c.points_in_world), qpx);
      }, "query_camera"_a, "query_keypoints"_a, "reference_camera"_a, "reference_cam_from_world"_a,
      "reference_keypoints"_a, "reference_depth"_a, "matches"_a, py::kw_only(), "max_relative_step"_a = 0.05,
      "The 2D-3D correspondences of one reference, as `vircam localize` pools them: for each match (M, 2)\n"
      "(query index, reference index; match_features' output), the query keypoint's unit bearing through\n"
      "query_camera and the reference keypoint lifted to the world (lift_reference_points). Matches whose\n"
      "query pixel has no ray or whose reference point cannot be lifted are dropped. -> (bearings (K, 3),\n"
      "points (K, 3), query_pixels (K, 2)), ready for solve_absolute_pose.");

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

RenderScene(scene, gpu=None): gpu None uses the module's default vircam.Gpu(). RuntimeError while
the GPU renderer is not implemented in this build (render_cpu renders on the CPU).)doc")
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
