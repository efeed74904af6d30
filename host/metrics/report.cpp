#include "host/metrics/report.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <initializer_list>
#include <span>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "host/io/atomic_file.h"
#include "host/io/image_io.h"

namespace vircam {
namespace {

using nlohmann::json;

// Concatenation without `"literal" + std::string&&`, on which GCC 12 warns falsely (-Wrestrict).
std::string Cat(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (std::string_view p : parts) out.append(p);
  return out;
}

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string Shortest(double v) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, ec == std::errc() ? end : buf);
}

std::string Fixed(double v, int digits) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return "inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string ThresholdLabel(const AccuracyThreshold& t) {
  return Cat({"(", Shortest(t.translation_m), " m, ", Shortest(t.rotation_deg), " deg)"});
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  WriteFileAtomic(path, std::as_bytes(std::span(text.data(), text.size())));
}

const GroupMetrics* FindGroup(const EvalReport& r, const std::string& camera, const std::string& time) {
  for (const auto& g : r.groups)
    if (g.camera == camera && g.time == time) return &g;
  return nullptr;
}

std::vector<std::string> Cameras(const EvalReport& r) {
  std::vector<std::string> out;
  for (const auto& g : r.groups)
    if (std::find(out.begin(), out.end(), g.camera) == out.end()) out.push_back(g.camera);
  return out;
}

// --- plots (OpenCV drawing; written through image_io so the write is atomic) ---

const cv::Scalar kColors[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
                              {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
cv::Scalar Color(size_t i) { return kColors[i % std::size(kColors)]; }

void Text(cv::Mat& m, const std::string& s, cv::Point p, double scale = 0.45, cv::Scalar c = {0, 0, 0}) {
  cv::putText(m, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
}

void WritePng(const std::filesystem::path& path, const cv::Mat& bgr) {
  Image img(bgr.cols, bgr.rows, 3, PixelType::U8);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b v = bgr.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) img.at<uint8_t>(x, y, c) = v[2 - c];
    }
  WriteImage(path, img);
}

// One panel: fraction of the group's queries with error <= x, for x in [0, x_max].
void CumulativePanel(cv::Mat& m, cv::Rect area, const EvalReport& r, bool rotation, double x_max,
                     const std::string& title) {
  const int left = area.x + 50, right = area.x + area.width - 15, top = area.y + 30, bottom = area.y + area.height - 40;
  cv::rectangle(m, {left, top}, {right, bottom}, {0, 0, 0}, 1);
  Text(m, title, {left, top - 10}, 0.5);
  for (int i = 0; i <= 5; ++i) {
    const int y = bottom - (bottom - top) * i / 5, x = left + (right - left) * i / 5;
    cv::line(m, {left, y}, {right, y}, {225, 225, 225}, 1);
    Text(m, Fixed(i * 0.2, 1), {area.x + 15, y + 4}, 0.4);
    Text(m, Fixed(x_max * i / 5, x_max < 2 ? 1 : 0), {x - 10, bottom + 16}, 0.4);
  }
  Text(m, rotation ? "rotation error (deg)" : "translation error (m)", {left + (right - left) / 2 - 70, bottom + 34}, 0.45);
  const auto cameras = Cameras(r);
  for (size_t ci = 0; ci < cameras.size(); ++ci) {
    const GroupMetrics* g = FindGroup(r, cameras[ci], "all");
    if (!g || g->queries == 0) continue;
    const auto& e = rotation ? g->rotation_errors_deg : g->translation_errors_m;
    std::vector<cv::Point> pts;
    const int n = right - left;
    for (int i = 0; i <= n; ++i) {
      const double x = x_max * i / n;
      const double frac = double(std::upper_bound(e.begin(), e.end(), x) - e.begin()) / double(g->queries);
      pts.emplace_back(left + i, bottom - int(std::lround(frac * (bottom - top))));
    }
    cv::polylines(m, pts, false, Color(ci), 2, cv::LINE_AA);
    const int ly = top + 18 + int(ci) * 18;
    cv::line(m, {right - 110, ly - 4}, {right - 90, ly - 4}, Color(ci), 2);
    Text(m, cameras[ci], {right - 85, ly}, 0.45);
  }
}

void WriteCumulativePlot(const EvalReport& r, const std::filesystem::path& path) {
  cv::Mat m(420, 1000, CV_8UC3, cv::Scalar(255, 255, 255));
  double t_max = 1.0, r_max = 10.0;
  if (!r.thresholds.empty()) {
    t_max = std::max_element(r.thresholds.begin(), r.thresholds.end(), [](auto& a, auto& b) { return a.translation_m < b.translation_m; })->translation_m;
    r_max = std::max_element(r.thresholds.begin(), r.thresholds.end(), [](auto& a, auto& b) { return a.rotation_deg < b.rotation_deg; })->rotation_deg;
    t_max = std::min(t_max, 1.0);  // the fine levels are what tells methods apart
  }
  CumulativePanel(m, {0, 0, 500, 420}, r, false, t_max, r.scene + ": fraction of queries within translation error");
  CumulativePanel(m, {500, 0, 500, 420}, r, true, r_max, "fraction within rotation error");
  WritePng(path, m);
}

void WriteBarPlot(const EvalReport& r, const std::filesystem::path& path) {
  std::vector<const GroupMetrics*> groups;
  for (const auto& g : r.groups)
    if (g.time != "all") groups.push_back(&g);
  const int per_group = 24 * int(r.thresholds.size()) + 30;
  const int width = std::max(620, 80 + per_group * int(groups.size()) + 20);
  cv::Mat m(380, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 60, top = 50, bottom = 320, right = width - 20;
  Text(m, r.scene + ": localization accuracy (% of queries)", {left, 20}, 0.5);
  for (int i = 0; i <= 5; ++i) {
    const int y = bottom - (bottom - top) * i / 5;
    cv::line(m, {left, y}, {right, y}, {225, 225, 225}, 1);
    Text(m, std::to_string(i * 20), {20, y + 4}, 0.4);
  }
  for (size_t li = 0; li < r.thresholds.size(); ++li) {
    const int x = left + 10 + int(li) * 175;
    cv::rectangle(m, {x, 28}, {x + 14, 40}, Color(li), cv::FILLED);
    Text(m, ThresholdLabel(r.thresholds[li]), {x + 18, 39}, 0.4);
  }
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    const int x0 = left + 15 + int(gi) * per_group;
    for (size_t li = 0; li < groups[gi]->accuracy.size(); ++li) {
      const int h = int(std::lround(groups[gi]->accuracy[li] * (bottom - top)));
      const int x = x0 + int(li) * 24;
      cv::rectangle(m, {x, bottom - h}, {x + 20, bottom}, Color(li), cv::FILLED);
    }
    Text(m, groups[gi]->camera, {x0, bottom + 18}, 0.4);
    Text(m, groups[gi]->time, {x0, bottom + 34}, 0.4);
  }
  cv::line(m, {left, bottom}, {right, bottom}, {0, 0, 0}, 1);
  WritePng(path, m);
}

}  // namespace

std::string MetricsJson(const EvalReport& r) {
  json j;
  j["format"] = "vircam-metrics-1";
  j["scene"] = r.scene;
  j["retrieval_distance_m"] = r.retrieval_distance_m;
  j["thresholds"] = json::array();
  for (const auto& t : r.thresholds) j["thresholds"].push_back({{"translation_m", t.translation_m}, {"rotation_deg", t.rotation_deg}});
  j["results_files"] = r.results_files;
  j["missing_results_files"] = r.missing_results_files;
  j["unknown_results"] = r.unknown_results;
  j["unknown_references"] = r.unknown_references;
  j["groups"] = json::array();
  for (const auto& g : r.groups) {
    json gj = {{"camera", g.camera},
               {"time", g.time},
               {"queries", g.queries},
               {"localized", g.localized},
               {"accuracy", g.accuracy},
               {"median_translation_m", Number(g.median_translation_m)},
               {"median_rotation_deg", Number(g.median_rotation_deg)}};
    if (g.retrieval)
      gj["retrieval"] = {{"queries", g.retrieval->queries},
                         {"k", g.retrieval->ks},
                         {"recall", g.retrieval->recall},
                         {"precision", g.retrieval->precision}};
    j["groups"].push_back(std::move(gj));
  }
  return j.dump(2) + "\n";
}

MetricsJsonContents ParseMetricsJson(std::string_view text, std::string_view origin) {
  const std::string where(origin);
  MetricsJsonContents out;
  try {
    const json j = json::parse(text);
    if (j.value("format", "") != "vircam-metrics-1") throw std::runtime_error("not a vircam-metrics-1 file");
    auto num = [](const json& v) { return v.is_null() ? std::numeric_limits<double>::infinity() : v.get<double>(); };
    out.scene = j.at("scene").get<std::string>();
    out.retrieval_distance_m = j.at("retrieval_distance_m").get<double>();
    for (const auto& t : j.at("thresholds")) out.thresholds.push_back({t.at("translation_m").get<double>(), t.at("rotation_deg").get<double>()});
    for (const auto& gj : j.at("groups")) {
      GroupMetrics g;
      g.camera = gj.at("camera").get<std::string>();
      g.time = gj.at("time").get<std::string>();
      g.queries = gj.at("queries").get<size_t>();
      g.localized = gj.at("localized").get<size_t>();
      g.accuracy = gj.at("accuracy").get<std::vector<double>>();
      g.median_translation_m = num(gj.at("median_translation_m"));
      g.median_rotation_deg = num(gj.at("median_rotation_deg"));
      if (gj.contains("retrieval")) {
        const json& rj = gj["retrieval"];
        RetrievalMetrics rm;
        rm.queries = rj.at("queries").get<size_t>();
        rm.ks = rj.at("k").get<std::vector<int>>();
        rm.recall = rj.at("recall").get<std::vector<double>>();
        rm.precision = rj.at("precision").get<std::vector<double>>();
        g.retrieval = std::move(rm);
      }
      out.groups.push_back(std::move(g));
    }
  } catch (const json::exception& e) {
    throw std::runtime_error(where + ": malformed metrics json: " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  return out;
}

std::string MetricsTableMarkdown(const EvalReport& r) {
  std::string levels;
  for (size_t i = 0; i < r.thresholds.size(); ++i) levels += (i ? " / " : "") + ThresholdLabel(r.thresholds[i]);
  std::vector<int> ks;
  for (const auto& g : r.groups)
    if (g.retrieval) ks = g.retrieval->ks;
  std::string s = "# " + r.scene + "\n\nLocalization accuracy (% of queries) at " + levels +
                  "; medians over all queries (a failed query counts as infinite)";
  if (!ks.empty()) s += "; retrieval Recall@k at " + Shortest(r.retrieval_distance_m) + " m";
  s += ".\n\n| camera | day | night | all | queries (localized) | median t (m) / R (deg) |";
  std::string rule = "|---|---|---|---|---|---|";
  for (int k : ks) {
    s += " R@" + std::to_string(k) + " |";
    rule += "---|";
  }
  s += "\n" + rule + "\n";
  auto cell = [](const GroupMetrics* g) {
    if (!g) return std::string("-");
    std::string c;
    for (size_t i = 0; i < g->accuracy.size(); ++i) c += (i ? " / " : "") + Fixed(100.0 * g->accuracy[i], 1);
    return c;
  };
  for (const std::string& cam : Cameras(r)) {
    const GroupMetrics* all = FindGroup(r, cam, "all");
    s += "| " + cam + " | " + cell(FindGroup(r, cam, "day")) + " | " + cell(FindGroup(r, cam, "night")) + " | " +
         cell(all) + " | " + std::to_string(all->queries) + " (" + std::to_string(all->localized) + ") | " +
         Fixed(all->median_translation_m, 3) + " / " + Fixed(all->median_rotation_deg, 2) + " |";
    for (size_t i = 0; i < ks.size(); ++i)
      s += Cat({" ", all->retrieval && i < all->retrieval->recall.size() ? Fixed(100.0 * all->retrieval->recall[i], 1) : "-", " |"});
    s += "\n";
  }
  return s;
}

std::string MetricsCsv(const EvalReport& r) {
  std::vector<int> ks;
  for (const auto& g : r.groups)
    if (g.retrieval) ks = g.retrieval->ks;
  std::string s = "camera,time,queries,localized";
  for (const auto& t : r.thresholds) s += Cat({",acc_", Shortest(t.translation_m), "m_", Shortest(t.rotation_deg), "deg"});
  s += ",median_translation_m,median_rotation_deg";
  for (int k : ks) s += Cat({",recall_at_", std::to_string(k)});
  for (int k : ks) s += Cat({",precision_at_", std::to_string(k)});
  s += "\n";
  for (const auto& g : r.groups) {
    s += g.camera + "," + g.time + "," + std::to_string(g.queries) + "," + std::to_string(g.localized);
    for (double a : g.accuracy) s += Cat({",", Shortest(a)});
    s += Cat({",", std::isinf(g.median_translation_m) ? std::string("inf") : Shortest(g.median_translation_m)});
    s += Cat({",", std::isinf(g.median_rotation_deg) ? std::string("inf") : Shortest(g.median_rotation_deg)});
    for (size_t i = 0; i < ks.size(); ++i) s += Cat({",", g.retrieval ? Shortest(g.retrieval->recall[i]) : ""});
    for (size_t i = 0; i < ks.size(); ++i) s += Cat({",", g.retrieval ? Shortest(g.retrieval->precision[i]) : ""});
    s += "\n";
  }
  return s;
}

std::string QueriesCsv(const EvalReport& r) {
  std::string s = "group,sequence,name,camera,time,localized,translation_error_m,rotation_error_deg\n";
  for (const auto& o : r.outcomes) {
    s += o.group + "," + o.sequence + "," + o.name + "," + o.camera + "," + std::string(TimeOfDayName(o.time)) + ",";
    s += o.error ? "1," + Shortest(o.error->translation_m) + "," + Shortest(o.error->rotation_deg) : "0,,";
    s += "\n";
  }
  return s;
}

const std::vector<std::string>& EvalReportFiles() {
  static const std::vector<std::string> files = {"metrics.json", "table.md", "metrics.csv", "queries.csv",
                                                 "cumulative_errors.png", "accuracy_levels.png"};
  return files;
}

void WriteEvalReportFile(const EvalReport& report, const std::filesystem::path& out_dir, const std::string& file) {
  std::filesystem::create_directories(out_dir);
  const std::filesystem::path path = out_dir / file;
  if (file == "metrics.json") WriteText(path, MetricsJson(report));
  else if (file == "table.md") WriteText(path, MetricsTableMarkdown(report));
  else if (file == "metrics.csv") WriteText(path, MetricsCsv(report));
  else if (file == "queries.csv") WriteText(path, QueriesCsv(report));
  else if (file == "cumulative_errors.png") WriteCumulativePlot(report, path);
  else if (file == "accuracy_levels.png") WriteBarPlot(report, path);
  else throw std::invalid_argument("no eval report file '" + file + "'");
}

void WriteEvalReport(const EvalReport& report, const std::filesystem::path& out_dir) {
  for (const std::string& f : EvalReportFiles()) WriteEvalReportFile(report, out_dir, f);
}

}  // namespace vircam
