#pragma once
// The evaluation report's files (docs/formats.md, "Evaluation report"), written atomically:
//   metrics.json           per group (query camera × day/night/all): counts, accuracy per threshold,
//                          medians, Recall@k / Precision@k; the schema is in docs/formats.md
//   table.md               the paper's table: per camera, "a / b / c" percent at the three levels
//                          by day and by night, medians, recall
//   metrics.csv            one row per group (the numbers of metrics.json)
//   queries.csv            one row per query: its errors, or empty fields when it failed
//   cumulative_errors.png  the fraction of queries within a translation / rotation error, per camera
//   accuracy_levels.png    a bar chart of the accuracy levels per camera, day and night
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "host/metrics/metrics.h"

namespace vircam {

std::string MetricsJson(const EvalReport& report);
std::string MetricsTableMarkdown(const EvalReport& report);
std::string MetricsCsv(const EvalReport& report);
std::string QueriesCsv(const EvalReport& report);

// Reads metrics.json back: the groups (without the per-query error lists) and the thresholds.
// Throws std::runtime_error naming `origin` for a malformed file. Infinite medians are stored as
// null and read back as +infinity.
struct MetricsJsonContents {
  std::string scene;
  double retrieval_distance_m = 0;
  std::vector<AccuracyThreshold> thresholds;
  std::vector<GroupMetrics> groups;
};
MetricsJsonContents ParseMetricsJson(std::string_view text, std::string_view origin);

// The six report files, in the order they are written: metrics.json, table.md, metrics.csv,
// queries.csv, cumulative_errors.png, accuracy_levels.png (`vircam eval`'s job items).
const std::vector<std::string>& EvalReportFiles();
// Writes one of them into out_dir (created if needed), atomically.
void WriteEvalReportFile(const EvalReport& report, const std::filesystem::path& out_dir, const std::string& file);
// Writes all six files into out_dir (created if needed).
void WriteEvalReport(const EvalReport& report, const std::filesystem::path& out_dir);

}  // namespace vircam
