// The Python module's Vulkan devices (engine/gpu/gpu.h, device_features.h).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <string>

#include "engine/gpu/context.h"
#include "engine/gpu/gpu.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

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

}  // namespace

py::object DefaultGpu() {
  py::module_ self = py::module_::import("vircam");
  py::object gpu = self.attr("_default_gpu");
  if (gpu.is_none()) {
    gpu = self.attr("Gpu")();
    self.attr("_default_gpu") = gpu;
  }
  return gpu;
}

void BindDevice(py::module_& m) {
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
  m.attr("_default_gpu") = py::none();
}

}  // namespace vircam::python
