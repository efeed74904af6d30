// The Python module's lidar simulator (engine/core/lidar.h, host/lidar/lidar_scan.h, `vircam lidar`).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/lidar.h"
#include "engine/gpu/gpu.h"
#include "host/lidar/lidar_scan.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

template <typename T>
py::array_t<T> Copy(const std::vector<T>& v) {
  py::array_t<T> a(py::ssize_t(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}

py::dict ScanDict(const LidarScan& s) {
  py::array_t<float> points({py::ssize_t(s.size()), py::ssize_t(3)});
  for (size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 3; ++k) points.mutable_at(py::ssize_t(i), k) = s.points[i][k];
  return py::dict("points"_a = points, "time"_a = Copy(s.time), "intensity"_a = Copy(s.intensity), "ring"_a = Copy(s.ring));
}

py::dict ModelDict(const LidarModel& m) {
  return py::dict("name"_a = m.name, "elevations_deg"_a = m.elevations_deg, "columns"_a = m.columns, "rate_hz"_a = m.rate_hz,
                  "min_range_m"_a = m.min_range_m, "max_range_m"_a = m.max_range_m, "range_noise_m"_a = m.range_noise_m,
                  "dropout"_a = m.dropout, "scan_period_s"_a = m.period_s());
}

constexpr const char* kLidarScanDoc = R"doc(Scans of a simulated spinning lidar (docs/ground_truth.md, "Lidar simulator").

scene: a vircam.Scene (its materials give the intensity) or a vircam.Mesh (albedo 1).
sensor_from_world: the lidar's pose at each scan's start, in the lidar's own frame (x forward,
y left, z up): a 4x4, a stack (N, 4, 4), or a list of those; scan k moves from pose k to pose
k + 1 during its period (the last one stands still). preset: "vlp16" or "hdl32"; noise (range
sigma, metres), dropout (0..1) and max_range override the preset's; seed keys the noise (scan k
of a call with scan_index s is keyed by s + k); deskew: points in the sensor frame at the scan's
start instead of at their firing time. gpu: a vircam.Gpu (None: the module's default), or
cpu=True for the CPU caster (the reference).

Returns, per scan, a dict: points (M, 3) float32 metres in the sensor frame, time (M,) float32
seconds since the scan's start, intensity (M,) float32 in 0..1, ring (M,) uint16 (0 = the lowest
beam), in firing order; a list of them, or one dict for one 4x4 pose. A scan that hits nothing
has M = 0. ValueError for a pose that is not finite or not rigid, or bad parameters.)doc";

}  // namespace

void BindLidar(py::module_& m) {
  m.def("lidar_presets", [] {
        py::dict d;
        for (const std::string& n : LidarPresetNames()) d[py::str(n)] = ModelDict(LidarPreset(n));
        return d;
      }, "The lidar presets (engine/core/lidar.h) by name: beams' elevations, columns, rate, ranges, noise.");
  m.def("lidar_from_camera_axes", [] { return Eigen::Matrix3d(LidarFromCameraAxes()); },
        "The fixed rotation from vircam's camera axes (x right, y down, z forward) to a lidar's (x forward, y left, z up).");
  m.def("read_lidar_scan", [](const std::filesystem::path& path) { return ScanDict(ReadLidarPly(path)); }, "path"_a,
        "One scan file of `vircam lidar` (lidar/scans/NNNNN.ply) as lidar_scan returns it. RuntimeError naming the file "
        "for another layout.");
  m.def("lidar_scan", [](const py::object& scene, const py::handle& poses, const std::string& preset,
                         std::optional<double> noise, std::optional<double> dropout, std::optional<double> max_range,
                         uint64_t seed, uint64_t scan_index, bool deskew, py::object gpu, bool cpu) -> py::object {
        LidarModel model;
        try {
          model = LidarPreset(preset);
          if (noise) model.range_noise_m = *noise;
          if (dropout) model.dropout = *dropout;
          if (max_range) model.max_range_m = *max_range;
          model.Check();
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        bool single = false;
        const std::vector<Eigen::Isometry3d> sensor_from_world = PosesArg(poses, &single);
        std::vector<Eigen::Isometry3d> start, end;
        for (const Eigen::Isometry3d& p : sensor_from_world) start.push_back(p.inverse());
        for (size_t k = 0; k < start.size(); ++k) end.push_back(start[std::min(k + 1, start.size() - 1)]);
        const Mesh* mesh = nullptr;
        std::vector<float> albedo;
        if (py::isinstance<PyScene>(scene)) {
          const PyScene& s = scene.cast<const PyScene&>();
          mesh = &s.scene.mesh;
          albedo = TriangleAlbedo(s.scene);
        } else if (py::isinstance<PyMesh>(scene)) {
          mesh = &scene.cast<const PyMesh&>().mesh;
        } else {
          throw py::type_error("scene must be a vircam.Scene or a vircam.Mesh");
        }
        gpu::Context* context = nullptr;
        if (!cpu) {
          if (gpu.is_none()) gpu = DefaultGpu();
          if (!py::isinstance<Gpu>(gpu)) throw py::type_error("gpu must be a vircam.Gpu");
          context = &gpu.cast<Gpu*>()->context();
        }
        std::vector<LidarScan> scans;
        {
          py::gil_scoped_release release;
          const LidarScanner scanner(*mesh, std::move(albedo), context);
          scans = scanner.Scan(model, start, end, {.seed = seed, .scan_index = scan_index, .deskew = deskew});
        }
        if (single) return ScanDict(scans[0]);
        py::list out;
        for (const LidarScan& s : scans) out.append(ScanDict(s));
        return out;
      }, "scene"_a, "sensor_from_world"_a, py::kw_only(), "preset"_a = "vlp16", "noise"_a = py::none(),
      "dropout"_a = py::none(), "max_range"_a = py::none(), "seed"_a = 0, "scan_index"_a = 0, "deskew"_a = false,
      "gpu"_a = py::none(), "cpu"_a = false, kLidarScanDoc);
}

}  // namespace vircam::python
