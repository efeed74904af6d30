// The Python module's metrics (host/metrics, `vircam eval`).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <optional>
#include <string>
#include <vector>

#include "host/dataset/loc360.h"
#include "host/dataset/pairs.h"
#include "host/metrics/metrics.h"
#include "host/metrics/report.h"
#include "tools/python/array.h"
#include "tools/python/bindings.h"

namespace vircam::python {

using namespace pybind11::literals;

void BindMetrics(py::module_& m) {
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
}

}  // namespace vircam::python
