// The Python module's remap (engine/ops/remap.h, `vircam remap`).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/core/camera.h"
#include "engine/core/names.h"
#include "engine/core/rotation.h"
#include "engine/gpu/gpu.h"
#include "engine/ops/remap.h"
#include "tools/python/array.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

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
    for (py::ssize_t k = 0; k < a.size() / 9; ++k) {
      try {
        out.push_back(RotationFromValues(RotationForm::Matrix, std::span(a.data() + 9 * k, 9)));
      } catch (const std::invalid_argument& e) {
        throw py::value_error("rotation " + std::to_string(k) + " is " + e.what());  // which of a stack
      }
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
  const RotationForm form = ypr ? RotationForm::YawPitchRoll : RotationForm::Quaternion;
  for (py::ssize_t k = 0; k < a.size() / dim; ++k) out.push_back(RotationFromValues(form, std::span(p + dim * k, size_t(dim))));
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
  PyRemapper(py::object owner, const RemapperOptions& options)
      : gpu_owner(std::move(owner)), gpu(gpu_owner.cast<Gpu*>()), remapper(gpu->context(), options) {}
};

// A remap plan (Remapper.make_plan): one output camera and a stack of K rotations.
struct PyPlan {
  py::object remapper_owner;  // the vircam.Remapper (and so its Gpu) outlives the plan
  Remapper::Plan plan;
  bool stacked = false;  // the rotations were given as a stack: outputs have a K axis
};

struct PyResident {
  py::object remapper_owner;  // the vircam.Remapper (and so its Gpu) outlives the device copy
  Remapper::ResidentImage image;
  bool has_channels = true;
};

}  // namespace

Interp InterpArg(const std::string& name) {
  auto i = InterpFromName(name);
  if (!i) throw py::value_error("interp '" + name + "': use " + ChoiceList(InterpNames()));
  return *i;
}

namespace {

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

// The `image` argument of run(): arrays (one image or a batch) or a ResidentImage of this Remapper.
struct InputArg {
  std::optional<ImageArg> arg;
  std::vector<const PyResident*> residents;  // one, or a list as a batch
  int width = 0, height = 0, channels = 0, n = 1;
  PixelType type = PixelType::U8;
  bool has_channels = true, batch = false;
};

std::string Desc(const Remapper::ResidentImage& r) {
  return std::to_string(r.width()) + "x" + std::to_string(r.height()) + "x" + std::to_string(r.channels()) + " " +
         std::string(PixelTypeName(r.type()));
}

InputArg ParseInput(const py::handle& image, const py::object& self_obj) {
  InputArg in;
  // A list whose first item is a ResidentImage; any other list is for ParseImages to refuse.
  const bool list = (py::isinstance<py::list>(image) || py::isinstance<py::tuple>(image)) && py::len(image) > 0 &&
                    py::isinstance<PyResident>(image[py::int_(0)]);
  if (py::isinstance<PyResident>(image) || list) {
    // A list of ResidentImages is a batch, as an NxHxWxC array is: uploaded once, remapped often
    // (the pyramids of "aa" are built once too).
    if (list) {
      for (const py::handle& item : image) {
        if (!py::isinstance<PyResident>(item))
          throw py::type_error("image: a list must hold vircam.ResidentImage (Remapper.upload), got " +
                               std::string(py::str(py::type::of(item).attr("__name__"))));
        in.residents.push_back(&item.cast<const PyResident&>());
      }
      in.batch = true;
      in.n = int(in.residents.size());
    } else {
      in.residents.push_back(&image.cast<const PyResident&>());
    }
    const Remapper::ResidentImage& r = in.residents[0]->image;
    in.width = r.width(), in.height = r.height(), in.channels = r.channels(), in.type = r.type();
    in.has_channels = in.residents[0]->has_channels;
    for (const PyResident* p : in.residents) {
      if (!p->remapper_owner.is(self_obj)) throw py::value_error("image was uploaded by another vircam.Remapper");
      if (p->image.width() != in.width || p->image.height() != in.height || p->image.channels() != in.channels ||
          p->image.type() != in.type || p->has_channels != in.has_channels)
        throw py::value_error("image: the ResidentImages of a batch must have one size and format (" + Desc(r) + " and " +
                              Desc(p->image) + ")");
    }
  } else {
    in.arg = ParseImages(image, "image");
    in.width = in.arg->width, in.height = in.arg->height, in.channels = in.arg->channels, in.type = in.arg->type;
    in.has_channels = in.arg->has_channels, in.batch = in.arg->batch, in.n = in.arg->n;
  }
  return in;
}

// Every input image through k views of camera `dst` in one submission, into new (or the
// caller's) arrays shaped [N,] [K,] H, W [, C]; `job(r)` makes the job of view r (its output or
// plan; the rest is filled here).
py::tuple RunViews(PyRemapper& self, const InputArg& in, const Camera& src, const Camera& dst, int k, bool stacked,
                   bool want_mask, const py::object& out_arg, const py::object& mask_out_arg,
                   const std::function<Remapper::Job(int)>& job) {
  std::vector<py::ssize_t> shape;
  if (in.batch) shape.push_back(in.n);
  if (stacked) shape.push_back(k);
  shape.push_back(dst.height());
  shape.push_back(dst.width());
  std::vector<py::ssize_t> mask_shape = shape;
  if (in.has_channels) shape.push_back(in.channels);
  py::array out = OutputArray(out_arg, "out", DtypeOf(in.type), shape);
  py::object mask = py::none();
  const size_t out_bytes = size_t(dst.width()) * dst.height() * in.channels * BytesPerChannel(in.type);
  const size_t mask_bytes = size_t(dst.width()) * dst.height();
  std::byte* out_data = static_cast<std::byte*>(out.mutable_data());
  std::byte* mask_data = nullptr;
  if (!want_mask && !mask_out_arg.is_none()) throw py::value_error("mask_out given with mask=False");
  if (want_mask) {
    py::array m = OutputArray(mask_out_arg, "mask_out", py::dtype::of<uint8_t>(), mask_shape);
    mask_data = static_cast<std::byte*>(m.mutable_data());
    mask = m;
  }
  std::vector<Remapper::Job> jobs;
  for (int i = 0; i < in.n; ++i)
    for (int r = 0; r < k; ++r) {
      const size_t j = size_t(i) * k + r;
      Remapper::Job jb = job(r);
      jb.input = size_t(i);
      jb.want_mask = want_mask;
      jb.image_into = {out_data + j * out_bytes, out_bytes};
      jb.mask_into = want_mask ? std::span<std::byte>(mask_data + j * mask_bytes, mask_bytes) : std::span<std::byte>();
      jobs.push_back(jb);
    }
  {
    py::gil_scoped_release release;
    std::lock_guard lock(self.mutex);
    std::vector<Remapper::ResidentImage> uploaded;
    std::vector<Remapper::Input> inputs;
    uploaded.reserve(size_t(in.n));
    for (int i = 0; i < in.n; ++i) {
      if (in.residents.empty()) uploaded.push_back(self.remapper.Upload(in.arg->view(i)));
      inputs.push_back({nullptr, src, in.residents.empty() ? &uploaded.back() : &in.residents[size_t(i)]->image});
    }
    self.remapper.Run(inputs, jobs);
  }
  return py::make_tuple(out, mask);
}

py::tuple RunRemap(PyRemapper& self, const py::object& self_obj, const py::handle& image, const py::handle& to,
                   const py::object& from, const py::object& rotation, const py::object& rotate,
                   const py::object& quat, bool invert_rotation, const std::string& interp_name, bool want_mask,
                   const py::object& out_arg, const py::object& mask_out_arg) {
  // Everything is checked before the GPU is touched, as the command line does.
  const Interp interp = InterpArg(interp_name);
  const InputArg in = ParseInput(image, self_obj);
  const Camera src = from.is_none() ? Camera::Equirect(in.width, in.height) : CameraArg(from, "from_", {in.width, in.height});
  if (src.width() != in.width || src.height() != in.height)
    throw py::value_error("image is " + std::to_string(in.width) + "x" + std::to_string(in.height) + " but camera from_ is " +
                          src.Describe());
  const Camera dst = CameraArg(to, "to", {src.width(), src.height()});
  bool stacked = false;
  std::vector<Mat3> rotations = ParseRotations(rotation, rotate, quat, &stacked);
  if (invert_rotation)
    for (Mat3& r : rotations) r.transposeInPlace();
  return RunViews(self, in, src, dst, int(rotations.size()), stacked, want_mask, out_arg, mask_out_arg,
                  [&](int r) { return Remapper::Job{0, {dst, rotations[size_t(r)], interp}}; });
}

PyPlan MakePlan(PyRemapper& self, const py::object& self_obj, const py::handle& to, const py::object& from,
                const py::object& rotation, const py::object& rotate, const py::object& quat, bool invert_rotation,
                const std::string& interp_name) {
  const Interp interp = InterpArg(interp_name);
  if (interp == Interp::Aa) throw py::value_error("make_plan: plans do not cover interp 'aa' (run it without a plan)");
  if (from.is_none()) throw py::value_error("make_plan needs from_ (the input camera, e.g. \"equirect:4096x2048\")");
  const Camera src = CameraArg(from, "from_", {0, 0});
  const Camera dst = CameraArg(to, "to", {src.width(), src.height()});
  PyPlan p{self_obj, {}, false};
  std::vector<Mat3> rotations = ParseRotations(rotation, rotate, quat, &p.stacked);
  if (invert_rotation)
    for (Mat3& r : rotations) r.transposeInPlace();
  std::vector<RemapOutput> views;
  for (const Mat3& r : rotations) views.push_back({dst, r, interp});
  py::gil_scoped_release release;
  std::lock_guard lock(self.mutex);
  p.plan = self.remapper.MakePlan(src, views);
  return p;
}

py::tuple RunPlan(PyRemapper& self, const py::object& self_obj, const PyPlan& plan, const py::handle& image,
                  bool want_mask, const py::object& out_arg, const py::object& mask_out_arg) {
  if (!plan.remapper_owner.is(self_obj)) throw py::value_error("plan was made by another vircam.Remapper");
  const InputArg in = ParseInput(image, self_obj);
  const Camera& src = plan.plan.input_camera();
  if (src.width() != in.width || src.height() != in.height)
    throw py::value_error("image is " + std::to_string(in.width) + "x" + std::to_string(in.height) +
                          " but the plan's input camera is " + src.Describe());
  return RunViews(self, in, src, plan.plan.view(0).camera, int(plan.plan.views()), plan.stacked, want_mask, out_arg,
                  mask_out_arg, [&](int r) {
                    Remapper::Job job{0, plan.plan.view(size_t(r))};
                    job.plan = &plan.plan;
                    job.plan_view = size_t(r);
                    return job;
                  });
}

constexpr const char* kRemapDoc = R"doc(Render camera `to` from `image`, an image of camera `from_` (a virtual camera, or painting one back).

The command line's `vircam remap` (docs/cli.md), on NumPy arrays, without files:

  image      HxW, HxWxC (C = 1..4) or a batch NxHxWxC; dtype uint8, uint16 or float32 (any other
             dtype is a TypeError: nothing is converted silently). Read in place when C-contiguous.
             Or a vircam.ResidentImage (Remapper.upload), already on the device, or a list of
             them of one size and format (a batch).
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

}  // namespace

void BindRemap(py::module_& m) {
  py::class_<PyResident>(m, "ResidentImage", "An image kept on the device by Remapper.upload, for many remaps.")
      .def_property_readonly("width", [](const PyResident& r) { return r.image.width(); })
      .def_property_readonly("height", [](const PyResident& r) { return r.image.height(); })
      .def_property_readonly("channels", [](const PyResident& r) { return r.image.channels(); });

  py::class_<PyPlan>(m, "RemapPlan", "Per-pixel input positions of a rig of views (Remapper.make_plan), for run(plan, image).")
      .def_property_readonly("views", [](const PyPlan& p) { return p.plan.views(); })
      .def_property_readonly("bytes", [](const PyPlan& p) { return p.plan.bytes(); });

  py::class_<PyRemapper>(m, "Remapper", R"doc(The GPU remap on one Gpu, with its pipelines cached across calls.

Remapper(gpu=None, *, plan_cache_mb=256, import_host_memory=True): gpu None makes a vircam.Gpu()
of its own. With import_host_memory the kernel writes the output arrays itself where the device
can import their memory (VK_EXT_external_memory_host; NumPy's large arrays qualify), instead of a
copy after the remap; False always copies (the bytes are the same). vircam.remap
uses one shared Remapper on the default Gpu; make your own to choose the device or to upload
inputs once. A view (cameras and rotation) that a Remapper sees again gets a remap plan of its
own (make_plan): at its second sighting once the Remapper has compiled the plan kernels for that
pair of camera models, else once 32 Mpixel of the view were seen; kept while plan_cache_mb allows
(least recently used dropped; 0: never).)doc")
      .def(py::init([](py::object gpu, double plan_cache_mb, bool import_host_memory) {
             if (gpu.is_none()) gpu = py::module_::import("vircam").attr("Gpu")();
             if (!py::isinstance<Gpu>(gpu)) throw py::type_error("gpu must be a vircam.Gpu");
             if (!(plan_cache_mb >= 0)) throw py::value_error("plan_cache_mb must be >= 0");
             RemapperOptions options;
             options.plan_cache_bytes = size_t(plan_cache_mb * double(1 << 20));
             options.import_host_memory = import_host_memory;
             return std::make_unique<PyRemapper>(gpu, options);
           }),
           "gpu"_a = py::none(), py::kw_only(), "plan_cache_mb"_a = 256.0, "import_host_memory"_a = true)
      .def_property_readonly("outputs_written_in_place", [](const PyRemapper& r) { return r.remapper.outputs_written_in_place(); },
                             "Output images and masks the kernel wrote straight into their arrays so far (import_host_memory).")
      .def_property_readonly("cached_plans", [](const PyRemapper& r) { return r.remapper.cached_plans(); },
                             "Automatic plans held now (views seen twice; at most plan_cache_mb of them).")
      .def_property_readonly("cached_plan_bytes", [](const PyRemapper& r) { return r.remapper.cached_plan_bytes(); })
      .def("make_plan", [](py::object self_obj, const py::handle& to, const py::object& from_,
                           const py::object& rotation, const py::object& rotate, const py::object& quat,
                           bool invert_rotation, const std::string& interp) {
            return MakePlan(self_obj.cast<PyRemapper&>(), self_obj, to, from_, rotation, rotate, quat, invert_rotation, interp);
          }, "to"_a, py::kw_only(), "from_"_a = py::none(), "rotation"_a = py::none(), "rotate"_a = py::none(),
          "quat"_a = py::none(), "invert_rotation"_a = false, "interp"_a = "bilinear", R"doc(A remap plan: the per-pixel input positions of camera `to` seen from camera `from_` (required:
the input camera, e.g. "equirect:4096x2048") at each rotation, computed once on the device (8
bytes per output pixel) and read by run(plan, image) instead of the camera math. The arguments
are run()'s; interp "aa" has no plan. run(plan, image) gives the same bytes as run(image, to, ...)
with the same arguments.)doc")
      .def("run", [](py::object self_obj, const PyPlan& plan, const py::handle& image, bool mask,
                     const py::object& out, const py::object& mask_out) {
            return RunPlan(self_obj.cast<PyRemapper&>(), self_obj, plan, image, mask, out, mask_out);
          }, "plan"_a, "image"_a, py::kw_only(), "mask"_a = true, "out"_a = py::none(), "mask_out"_a = py::none(),
          "run(plan, image, *, mask=True, out=None, mask_out=None): every view of a RemapPlan of `image` (an array, a "
          "batch or a ResidentImage of the plan's input camera), shaped as run(image, to, ...) would.")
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
}

}  // namespace vircam::python
