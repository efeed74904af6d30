#pragma once
// The retrieval options that `vircam retrieve` and `vircam localize` (without --pairs) share.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "host/localize/retrieval.h"
#include "tools/vircam/options.h"

namespace vircam::cli {

struct RetrievalCli {
  std::string mode = "plain", device;
  int width = 1024, max_features = 3000, clusters = 64, sphere_width = 1024, vc2_faces = 6, vc2_yaws = 4;
  uint64_t seed = 0;

  // `prefix` is "" for vircam retrieve and "retrieval-" inside vircam localize.
  void Add(CLI::App* cmd, const std::string& prefix) {
    cmd->add_option("--" + prefix + "mode", mode, "retrieval: plain, vc1 (queries onto the sphere) or vc2 (max over each reference's virtual views); default plain")
        ->check(CLI::IsMember(EnumNames<RetrievalMode>(RetrievalModeName, RetrievalModeFromName)));
    cmd->add_option("--" + prefix + "width", width, "retrieval: images resized to at most this width for features (default 1024)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--" + prefix + "max-features", max_features, "retrieval: RootSIFT features per image (default 3000)")->check(CLI::PositiveNumber);
    cmd->add_option("--" + prefix + "clusters", clusters, "retrieval: VLAD codebook size, k-means on the references (default 64)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--" + prefix + "sphere-width", sphere_width, "retrieval: vc1's equirect width, vc2's cube faces are a quarter (default 1024)")
        ->check(CLI::Range(8, 65536));
    cmd->add_option("--" + prefix + "vc2-faces", vc2_faces, "retrieval: vc2 cube faces, 6 or 5 without the bottom (default 6)")
        ->check(CLI::IsMember({5, 6}));
    cmd->add_option("--" + prefix + "vc2-yaws", vc2_yaws, "retrieval: vc2 views per query camera and reference (default 4)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--" + prefix + "seed", seed, "retrieval: k-means seed (default 0)");
    AddDeviceOption(cmd, device);
  }

  RetrievalOptions Make(const std::vector<std::string>& cameras, int top_k) const {
    RetrievalOptions o;
    o.mode = *RetrievalModeFromName(mode);
    o.cameras = cameras;
    o.top_k = top_k;
    o.features.max_width = width;
    o.features.max_features = max_features;
    o.kmeans.clusters = clusters;
    o.kmeans.seed = seed;
    o.sphere_width = sphere_width + sphere_width % 2;
    o.vc2_cube_faces = vc2_faces;
    o.vc2_yaws = vc2_yaws;
    o.on_progress = [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
    return o;
  }

  // Runs on a Vulkan device only in the vc modes (plain needs none).
  RetrievalPairs Run(const Loc360Scene& scene, const RetrievalOptions& o) const {
    if (o.mode == RetrievalMode::Plain) return RetrieveScene(scene, o, nullptr);
    gpu::Context ctx(CommandContextOptions(device));
    Remapper remapper(ctx);
    return RetrieveScene(scene, o, &remapper);
  }
};

}  // namespace vircam::cli
