// The Python module's files and datasets: image files (host/io/image_io.h), poses and pose files
// (host/dataset/pose.h) and the 360Loc layout (host/dataset/loc360.h).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <sstream>
#include <string>

#include "host/dataset/loc360.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "tools/python/array.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

py::array_t<double> QuatArray(const Eigen::Quaterniond& q) {
  py::array_t<double> a(4);
  double* p = a.mutable_data();
  p[0] = q.w(), p[1] = q.x(), p[2] = q.y(), p[3] = q.z();
  return a;
}

}  // namespace

Eigen::Isometry3d IsometryArg(const Eigen::Matrix4d& m, const char* what) {
  const double err = (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (!(err <= 1e-6)) throw py::value_error(std::string(what) + ": the last row must be 0 0 0 1");
  Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
  iso.matrix() = m;
  return iso;
}

namespace {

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


}  // namespace

void BindDataset(py::module_& m) {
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
      .def_property_readonly("kind", [](const Loc360Sequence& s) { return std::string(Loc360KindName(s.kind)); })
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
            for (const Loc360Sequence* q : s.Find(Loc360KindFromName(kind), camera)) out.push_back(*q);
            return out;
          }, "kind"_a, "camera"_a = "", "The sequences of a kind (mapping, query_360, query_camera), optionally of one camera.");
  m.def("open_loc360_scene", &OpenLoc360Scene, "root"_a,
        "List a 360Loc scene: camera_config/*.yaml, pose/*.txt, mapping/, query_360/, query_<camera>/ sequences.");
}

}  // namespace vircam::python
