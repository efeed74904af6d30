// vircam demo: what README's first command runs. The whole chain on a scene vircam makes itself:
// synthesise a small 360Loc-layout dataset (procedural scene, shaded references + depth, day and
// night 360° queries, crops for the four virtual cameras), a contact sheet, built-in retrieval
// (VLAD over RootSIFT), localization (OpenGV) and the paper's metrics table.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "engine/gpu/context.h"
#include "engine/ops/remap.h"
#include "host/dataset/loc360.h"
#include "host/dataset/pairs.h"
#include "host/io/image_io.h"
#include "host/localize/localize.h"
#include "host/localize/retrieval.h"
#include "host/metrics/metrics.h"
#include "host/metrics/report.h"
#include "host/synth/synth.h"
#include "tools/vircam/commands.h"
#include "tools/vircam/options.h"

namespace vircam::cli {

Runner AddDemoCommand(CLI::App& app) {
  struct Options {
    std::string out = "demo_out";
    std::string scene = "atrium";
    std::string device;
    std::string retrieval = "plain";
    int frames = 16, width = 1024;
    uint64_t seed = 0;
    bool no_localize = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Synthesise a small 360Loc-style dataset, show it on a contact sheet, localize its queries and print the metrics");
  cmd->add_option("--out", o->out, "output folder: dataset/, contact_sheet.jpg, pairs.txt, results/, report/")->capture_default_str();
  cmd->add_option("--scene", o->scene, "atrium, concourse, hall or a glTF file")->capture_default_str();
  cmd->add_option("--frames", o->frames, "reference frames")->capture_default_str()->check(CLI::Range(2, 10000));
  cmd->add_option("--width", o->width, "equirect width (even)")->capture_default_str()->check(CLI::Range(64, 16384));
  cmd->add_option("--seed", o->seed, "random seed")->capture_default_str();
  cmd->add_option("--retrieval", o->retrieval, "retrieval mode: plain, vc1, vc2")
      ->capture_default_str()
      ->check(CLI::IsMember(EnumNames<RetrievalMode>(RetrievalModeName, RetrievalModeFromName)));
  cmd->add_flag("--no-localize", o->no_localize, "stop after the dataset and the contact sheet");
  AddDeviceOption(cmd, o->device);
  return [o]() -> int {
    namespace fs = std::filesystem;
    using Clock = std::chrono::steady_clock;
    auto say = [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
    const fs::path out = o->out;
    gpu::Context ctx(CommandContextOptions(o->device));
    say("device: " + ctx.info().name);

    // 1. The dataset, and its contact sheet.
    synth::SynthOptions so;
    so.scene = o->scene;
    so.out = out / "dataset";
    so.seed = o->seed;
    so.frames = o->frames;
    so.width = o->width + o->width % 2;
    so.contact_sheet = out / "contact_sheet.jpg";
    auto t0 = Clock::now();
    const synth::SynthSummary ss = synth::Synthesize(so, ctx, say);
    std::printf("[1/3] synth %s: %zu references, %zu + %zu 360° queries (day + night), %zu crops, rendered on the %s, %.1f s\n",
                ss.scene.c_str(), ss.mapping, ss.day, ss.night, ss.crops, ss.renderer.c_str(), ss.seconds);
    std::printf("      dataset: %s\n      contact sheet: %s\n", so.out.c_str(), so.contact_sheet.c_str());
    if (ss.failures > 0) {
      std::fprintf(stderr, "vircam demo: %zu crops failed (see above)\n", ss.failures);
      return kExitFailure;
    }
    if (o->no_localize) return kExitOk;

    // 2. Retrieval and localization.
    const Loc360Scene scene = OpenLoc360Scene(so.out);
    t0 = Clock::now();
    RetrievalOptions ro;
    ro.mode = *RetrievalModeFromName(o->retrieval);
    ro.top_k = 5;
    ro.on_progress = say;
    Remapper remapper(ctx);
    const RetrievalPairs pairs = RetrieveScene(scene, ro, &remapper);
    const fs::path pairs_file = out / ("pairs-retrieval-" + o->retrieval + ".txt");
    WritePairs(pairs_file, pairs);
    LocalizeOptions lo;
    lo.pairs = {pairs_file};
    lo.top_k = ro.top_k;
    lo.on_sequence = say;
    const LocalizeSummary ls = LocalizeScene(scene, out / "results", lo);
    std::printf("[2/3] retrieval (%s) + localization: %zu queries, %zu localized, %zu unreadable, %.1f s\n", o->retrieval.c_str(),
                ls.queries, ls.localized, ls.failed, std::chrono::duration<double>(Clock::now() - t0).count());

    // 3. The paper's metrics.
    EvalOptions eo;
    eo.pairs = {pairs_file};
    const EvalReport report = EvaluateScene(scene, out / "results", eo);
    WriteEvalReport(report, out / "report");
    std::printf("[3/3] metrics: %s (table.md, metrics.json, plots)\n\n%s\n", (out / "report").c_str(),
                MetricsTableMarkdown(report).c_str());
    return ls.ok() ? kExitOk : kExitFailure;
  };
}

}  // namespace vircam::cli
