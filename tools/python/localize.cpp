// The Python module's localization (host/localize): features, matches, 2D-3D correspondences and
// the absolute pose solver.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/camera.h"
#include "engine/core/image.h"
#include "host/dataset/pose.h"
#include "host/localize/features.h"
#include "host/localize/pose_solver.h"
#include "tools/python/array.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

namespace {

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

Image DepthArg(const py::handle& obj) {
  Image im = ImageFromArray(obj);
  if (im.channels != 1 || im.type != PixelType::F32)
    throw py::value_error("depth must be one float32 channel (HxW or HxWx1), got " + std::to_string(im.channels) +
                          " channel(s) of " + py::str(py::object(DtypeOf(im.type))).cast<std::string>());
  return im;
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

}  // namespace

void BindLocalize(py::module_& m) {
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
}

}  // namespace vircam::python
