// vircam localize: a 360Loc scene's queries localized against its 360° references (docs/cli.md).
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "host/dataset/loc360.h"
#include "host/localize/localize.h"
#include "host/dataset/pairs.h"
#include "host/stream/byte_size.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"
#include "tools/vircam/retrieval_cli.h"

namespace vircam::cli {

Runner AddLocalizeCommand(CLI::App& app) {
  struct Options {
    std::string scene, out, hloc_features, hloc_matches, hloc_results, depth_dir, depth_format = "exr", memory;
    int threads = 0;
    bool merge = false;
    double depth_scale = 0;
    std::vector<std::string> cameras;
    std::vector<std::string> pairs;
    int top_k = 5, reference_width = 1228, query_width = 0, max_features = 8000;
    double ratio = 0.8, threshold_px = 3.0, confidence = 0.9999;
    uint64_t seed = 0;
    int verify_candidates = 1, verify_width = 512;
    RetrievalCli retrieval;
    JobCli job;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "localize", "Localize a 360Loc scene's query images against its 360° references (SIFT, depth, OpenGV P3P RANSAC)");
  cmd->add_option("SCENE", o->scene, "the scene folder (mapping/ with image/, depth/, camera_pose.json; query_*/)")->required();
  cmd->add_option("--out", o->out, "results folder: <query_folder>/<sequence>.txt (hloc) and .log")->required();
  cmd->add_option("--pairs", o->pairs,
                  "hloc retrieval pairs file(s): query reference, ranked (repeatable); without it, built-in retrieval "
                  "(the --retrieval-* options) writes OUT/pairs-retrieval-<mode>.txt and uses it");
  AddListOption(cmd, "--cameras", o->cameras, "comma-separated query cameras, e.g. 360,pinhole (default: all)");
  cmd->add_option("--top-k", o->top_k, "references per query, from the pairs (default 5)")->check(CLI::PositiveNumber);
  cmd->add_option("--reference-width", o->reference_width, "references resized to this width for features (default 1228)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--query-width", o->query_width, "queries resized to at most this width (default 0: full size)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-features", o->max_features, "SIFT features per image (default 8000)")->check(CLI::PositiveNumber);
  cmd->add_option("--ratio", o->ratio, "ratio test (default 0.8)")->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--threshold-px", o->threshold_px, "RANSAC inlier threshold in query pixels, converted to an angle per camera (default 3)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--confidence", o->confidence, "RANSAC confidence (default 0.9999)")->check(CLI::Range(0.5, 0.999999));
  cmd->add_option("--seed", o->seed, "RANSAC seed (default 0)");
  cmd->add_option("--verify", o->verify_candidates,
                  "candidate poses per query, the best kept by how well the references warped to each explain the query image "
                  "(for repetitive scenes; default 1: the RANSAC winner, no verification)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--verify-width", o->verify_width, "verification: references sampled at this width (default 512)")
      ->check(CLI::Range(16, 65536));
  auto* features = cmd->add_option("--features", o->hloc_features,
                                   "hloc features file (HDF5: <image>/keypoints, ...) instead of built-in SIFT; needs --matches")
                       ->check(CLI::ExistingFile);
  auto* matches = cmd->add_option("--matches", o->hloc_matches,
                                  "hloc matches file (HDF5: <pair>/matches0) for the pairs; needs --features")
                      ->check(CLI::ExistingFile);
  cmd->add_option("--hloc-results", o->hloc_results,
                  "also write every sequence's poses into this one hloc results file (name qw qx qy qz tx ty tz, cam_from_world; "
                  "names <query_folder>/<sequence>/image/<file>), as hloc's localize_sfm writes");
  cmd->add_option("--depth-dir", o->depth_dir,
                  "the references' depth maps <DIR>/<frame>.<ext>; {seq} is replaced by the mapping sequence (default "
                  "SCENE/mapping/{seq}/depth)");
  cmd->add_option("--depth-format", o->depth_format, "exr (float, default), png (16-bit) or npy")->check(CLI::IsMember({"exr", "png", "npy"}));
  cmd->add_option("--depth-scale", o->depth_scale, "depth values times this are metres (default 1 for exr and npy, 0.001 for png: millimetres)")
      ->check(CLI::PositiveNumber);
  features->needs(matches);
  matches->needs(features);
  o->retrieval.Add(cmd, "retrieval-");
  cmd->add_option("--threads", o->threads, "queries localized at once (default: one per hardware thread; the outputs do not depend on it)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--memory", o->memory,
                  "memory for the references' features and depth kept between queries, least recently used dropped first, "
                  "e.g. 2G or 512M (default: a quarter of RAM, at most 8G)");
  cmd->add_flag("--merge", o->merge,
                "localize nothing: write the sequences whose queries the shards' journals hold (after every --shard I/N has run); "
                "exit 1 naming each sequence that still lacks queries");
  o->job.Add(cmd, "queries");
  return [o]() -> int {
    LocalizeOptions opt;
    Job job("localize", o->job.Make(), "queries");
    job.summary().input = o->scene;
    job.summary().output = o->out;
    opt.job = &job;
    opt.cameras = NonEmpty(o->cameras);
    for (const auto& p : o->pairs) opt.pairs.emplace_back(p);
    opt.top_k = o->top_k;
    opt.hloc_features = o->hloc_features;
    opt.hloc_matches = o->hloc_matches;
    opt.hloc_results = o->hloc_results;
    opt.depth_dir = o->depth_dir;
    opt.depth_format = o->depth_format;
    opt.depth_scale = o->depth_scale;
    opt.reference_features.max_width = o->reference_width;
    opt.reference_features.max_features = o->max_features;
    opt.query_features.max_width = o->query_width;
    opt.query_features.max_features = o->max_features;
    opt.ratio = o->ratio;
    opt.threads = o->threads;
    opt.merge_only = o->merge;
    if (!o->memory.empty()) opt.reference_cache_bytes = AsUsage([&] { return ParseByteSize(o->memory); });
    opt.threshold_px = o->threshold_px;
    opt.solver.confidence = o->confidence;
    opt.solver.seed = o->seed;
    opt.verify.candidates = o->verify_candidates;
    opt.verify.reference_width = o->verify_width;
    opt.on_sequence = [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
    const Loc360Scene scene = OpenLoc360Scene(o->scene);
    // Options that do not fit the scene (an unknown camera) are usage errors.
    const LocalizeSummary sum = AsUsage([&] {
      const std::filesystem::path made = std::filesystem::path(o->out) / ("pairs-retrieval-" + o->retrieval.mode + ".txt");
      if (opt.pairs.empty() && o->merge && std::filesystem::exists(made)) opt.pairs.push_back(made);  // the shards' own
      if (opt.pairs.empty()) {
        const RetrievalPairs pairs = o->retrieval.Run(scene, o->retrieval.Make(opt.cameras, opt.top_k));
        const std::filesystem::path file = std::filesystem::path(o->out) / ("pairs-retrieval-" + o->retrieval.mode + ".txt");
        std::filesystem::create_directories(file.parent_path());
        job.RemoveStaleTempsIn(file.parent_path());
        WritePairs(file, pairs);  // every shard writes the same pairs (atomically)
        std::printf("retrieval (%s): %zu queries, top %d each, in %s\n", o->retrieval.mode.c_str(), pairs.queries.size(), opt.top_k,
                    file.c_str());
        opt.pairs.push_back(file);
      }
      return LocalizeScene(scene, o->out, opt);
    });
    std::printf("%s: %zu sequences, %zu queries, %zu localized, %zu failed (see the .log files in %s); %zu sequences skipped\n",
                o->scene.c_str(), sum.sequences, sum.queries, sum.localized, sum.failed, o->out.c_str(), sum.skipped);
    for (const auto& [camera, c] : sum.cameras)
      if (c.queries)
        std::printf("%s: %zu queries, %zu localized (%.1f %%); ms per query %.1f: features %.1f, references %.1f, matching %.1f, pose %.1f\n",
                    camera.c_str(), c.queries, c.localized, 100.0 * double(c.localized) / double(c.queries), c.ms / double(c.queries),
                    c.timed ? c.features_ms / double(c.timed) : 0.0, c.timed ? c.references_ms / double(c.timed) : 0.0,
                    c.timed ? c.matching_ms / double(c.timed) : 0.0, c.timed ? c.pose_ms / double(c.timed) : 0.0);
    std::printf("reference cache: %zu loads, %zu hits, %zu evicted, peak %.1f MiB of %.1f MiB; %zu threads\n", sum.cache.misses,
                sum.cache.hits, sum.cache.evictions, double(sum.cache.peak_bytes) / (1 << 20), double(sum.cache_budget) / (1 << 20),
                sum.threads);
    job.summary().details = sum.DetailsJson();
    return job.Finish();
  };
}

}  // namespace vircam::cli
