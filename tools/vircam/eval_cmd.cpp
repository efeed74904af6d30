// vircam eval: the 360Loc benchmark's metrics of a results folder (docs/cli.md).
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "host/dataset/loc360.h"
#include "host/metrics/metrics.h"
#include "host/metrics/report.h"
#include "tools/vircam/commands.h"
#include "host/metrics/eval_args.h"
#include "tools/vircam/options.h"

namespace vircam::cli {

Runner AddEvalCommand(CLI::App& app) {
  struct Options {
    std::string scene, results, out, format = "hloc";
    std::vector<std::string> thresholds, ks = {"1", "5", "10"};
    std::vector<std::string> pairs;
    double distance = 0;
    JobCli job;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Score localization results (hloc files per query sequence) against a 360Loc scene's ground truth");
  cmd->add_option("SCENE", o->scene, "the scene folder (mapping/, query_360/, query_<camera>/ with camera_pose.json)")->required();
  cmd->add_option("--results", o->results,
                  "results folder: <query_folder>/<sequence>.txt (hloc or 360loc-txt) or .json (360loc-json); or one results file for "
                  "the scene (hloc's localize_sfm output, names with their folders)")
      ->required();
  cmd->add_option("--format", o->format,
                  "the results' format: hloc (default; vircam localize's DIR), 360loc-txt (its DIR/360loc) or 360loc-json")
      ->check(CLI::IsMember(EnumNames<PoseFormat>(PoseFormatName, PoseFormatFromName)));
  cmd->add_option("--out", o->out, "report folder: metrics.json, table.md, metrics.csv, queries.csv, *.png")->required();
  cmd->add_option("--pairs", o->pairs, "hloc retrieval pairs file(s), for Recall@k / Precision@k (repeatable)");
  cmd->add_option("--retrieval-distance", o->distance,
                  "metres within which a retrieved reference counts (default 5 for concourse, 10 otherwise)")
      ->check(CLI::PositiveNumber);
  AddListOption(cmd, "--k", o->ks, "comma-separated k of Recall@k / Precision@k (default 1,5,10)");
  AddListOption(cmd, "--thresholds", o->thresholds, "accuracy levels as metres:degrees, comma-separated (default 0.25:2,0.5:5,5:10)");
  o->job.Add(cmd, "report files");
  return [o]() -> int {
    EvalOptions opt;
    const JobOptions jo = o->job.Make();
    AsUsage([&] {
      if (!NonEmpty(o->thresholds).empty()) opt.thresholds = ParseThresholds(NonEmpty(o->thresholds));
      opt.ks = ParseKs(NonEmpty(o->ks));
      if (o->distance > 0) opt.retrieval_distance_m = o->distance;
      for (const auto& p : o->pairs) opt.pairs.emplace_back(p);
      opt.results_format = PoseFormatFromName(o->format);
      opt.Check();
    });
    if (!std::filesystem::is_directory(o->results) && !std::filesystem::is_regular_file(o->results))
      throw std::runtime_error(o->results + ": no such results folder or file");
    const Loc360Scene scene = OpenLoc360Scene(o->scene);
    const EvalReport report = EvaluateScene(scene, o->results, opt);
    for (const auto& f : report.missing_results_files)
      std::fprintf(stderr, "vircam eval: warning: no results file %s; its queries count as failed\n",
                   (std::filesystem::path(o->results) / f).c_str());
    if (report.unknown_results)
      std::fprintf(stderr, "vircam eval: warning: %zu result line(s) name no ground-truth query of their sequence\n",
                   report.unknown_results);
    if (report.unknown_references)
      std::fprintf(stderr, "vircam eval: warning: %zu retrieved reference(s) name no mapping image with a pose\n",
                   report.unknown_references);
    if (report.outcomes.empty()) throw std::runtime_error(o->scene + ": no query sequence with camera_pose.json");
    // The report files are the job's items: each is written (atomically) unless it exists.
    Job job("eval", jo, "files");
    job.summary().input = o->results;
    job.summary().output = o->out;
    std::vector<JobItem> items;
    for (const std::string& f : EvalReportFiles()) items.push_back({f, {std::filesystem::path(o->out) / f}});
    for (size_t i : job.Plan(items)) {
      try {
        WriteEvalReportFile(report, o->out, EvalReportFiles()[i]);
        job.Written();
      } catch (const std::exception& e) {
        job.Fail({items[i].outputs[0], e.what()});
      }
    }
    // A result whose pose is no pose fails the run (exit 1) by name; the report, with that query
    // not localized, is still written. No output failed, so it counts no item.
    for (const auto& [file, reason] : report.bad_results) job.Fail({file, reason + " (the query counts as not localized)", 0});
    std::fputs(MetricsTableMarkdown(report).c_str(), stdout);
    std::printf("\nreport written to %s\n", o->out.c_str());
    return job.Finish();
  };
}

}  // namespace vircam::cli
