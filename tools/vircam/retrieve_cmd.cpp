// vircam retrieve: built-in image retrieval (VLAD over RootSIFT) of a 360Loc scene's queries
// against its references, written as an hloc pairs file (docs/cli.md).
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "host/dataset/loc360.h"
#include "host/dataset/pairs.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"
#include "tools/vircam/retrieval_cli.h"

namespace vircam::cli {

Runner AddRetrieveCommand(CLI::App& app) {
  struct Options {
    std::string scene, out;
    std::vector<std::string> cameras;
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
  return [o]() -> int {
    const Loc360Scene scene = OpenLoc360Scene(o->scene);
    const RetrievalPairs pairs =
        AsUsage([&] { return o->retrieval.Run(scene, o->retrieval.Make(NonEmpty(o->cameras), o->top_k)); });
    WritePairs(o->out, pairs);
    std::printf("%s: %zu queries, top %d of the references each, in %s\n", o->scene.c_str(), pairs.queries.size(), o->top_k, o->out.c_str());
    return kExitOk;
  };
}

}  // namespace vircam::cli
