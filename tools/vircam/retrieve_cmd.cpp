// vircam retrieve: image retrieval of a 360Loc scene's queries against its references — built in
// (VLAD over RootSIFT) or from hloc's global descriptors — written as an hloc pairs file (docs/cli.md).
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "host/dataset/loc360.h"
#include "host/dataset/pairs.h"
#include "host/localize/global_retrieval.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"
#include "tools/vircam/retrieval_cli.h"

namespace vircam::cli {

Runner AddRetrieveCommand(CLI::App& app) {
  struct Options {
    std::string scene, out, vc2_index;
    std::vector<std::string> cameras, global_descriptors;
    int top_k = 10;
    RetrievalCli retrieval;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "retrieve", "Rank a 360Loc scene's references for each query image (VLAD over RootSIFT; plain, VC1 or VC2) into an hloc pairs file");
  cmd->add_option("SCENE", o->scene, "the scene folder (mapping/<seq>/image/, query_*/<seq>/image/)")->required();
  cmd->add_option("--out", o->out, "the pairs file to write: query reference, best first")->required();
  AddListOption(cmd, "--cameras", o->cameras, "comma-separated query cameras, e.g. 360,pinhole (default: all)");
  cmd->add_option("--top-k", o->top_k, "references per query (default 10: what eval's Recall@10 needs)")->check(CLI::PositiveNumber);
  o->retrieval.Add(cmd, "");
  cmd->add_option("--global-descriptors", o->global_descriptors,
                  "hloc global-descriptor files (HDF5: <image>/global_descriptor; NetVLAD, OpenIBL, EigenPlaces, ...) instead of "
                  "the built-in VLAD (repeatable)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--vc2-index", o->vc2_index, "with --global-descriptors and --mode vc2: vircam vc2's DIR/vc2_index.json")
      ->check(CLI::ExistingFile);
  return [o]() -> int {
    const Loc360Scene scene = OpenLoc360Scene(o->scene);
    RetrievalPairs pairs;
    if (!o->global_descriptors.empty()) {
      GlobalRetrievalOptions g;
      g.cameras = NonEmpty(o->cameras);
      g.top_k = o->top_k;
      for (const auto& f : o->global_descriptors) g.descriptors.emplace_back(f);
      g.vc2_index = o->vc2_index;
      g.mode = *RetrievalModeFromName(o->retrieval.mode);
      // Options that do not fit (an unknown camera) are usage errors (2); a file that does not fit the scene is a data error (1).
      pairs = AsUsage([&] { return RetrieveWithGlobalDescriptors(scene, g); });
    } else {
      if (!o->vc2_index.empty()) throw UsageError("--vc2-index needs --global-descriptors");
      pairs = AsUsage([&] { return o->retrieval.Run(scene, o->retrieval.Make(NonEmpty(o->cameras), o->top_k)); });
    }
    WritePairs(o->out, pairs);
    std::printf("%s: %zu queries, top %d of the references each, in %s\n", o->scene.c_str(), pairs.queries.size(), o->top_k, o->out.c_str());
    return kExitOk;
  };
}

}  // namespace vircam::cli
