#include "tools/vircam/options.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "engine/ops/remap.h"

namespace vircam::cli {

namespace fs = std::filesystem;

std::string JoinNames(const std::vector<std::string>& names, const std::string& separator) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : separator) + n;
  return s;
}

void JobCli::Add(CLI::App* cmd, const std::string& what) {
  cmd->add_flag("--force", force, "rewrite outputs that exist (default: skip them, so a rerun resumes)");
  cmd->add_option("--shard", shard, "I/N: only the " + what + " whose index is I modulo N (0 <= I < N), for job arrays");
  cmd->add_option("--summary", summary, "write a JSON summary of the run to this file (- for stdout; docs/cli.md, Summary)");
}

JobOptions JobCli::Make() const {
  JobOptions o;
  o.force = force;
  try {
    o.shard = Shard::Parse(shard);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--shard: ") + e.what());
  }
  o.summary = summary;
  o.log = stderr;
  return o;
}

void StreamCli::Add(CLI::App* cmd, const std::string& what) {
  cmd->add_option("--memory", memory, "memory for images in flight, e.g. 2G or 512M (default: a quarter of RAM, at most 8G)");
  cmd->add_option("--threads", threads, "decode and encode threads each (default: one per hardware thread)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--batch", batch, what + " per GPU submission (default 8)")->check(CLI::PositiveNumber);
  cmd->add_option("--plan-cache", plan_cache,
                  "device memory for remap plans of views that repeat, e.g. 256M (default), 0 for none");
}

void StreamCli::Apply(StreamOptions& s) const {
  if (!memory.empty()) s.memory_budget = AsUsage([&] { return ParseByteSize(memory); });
  s.decode_threads = s.encode_threads = threads;
  s.max_frames_per_submit = size_t(batch);
  if (!plan_cache.empty()) s.plan_cache_bytes = plan_cache == "0" ? 0 : AsUsage([&] { return ParseByteSize(plan_cache); });
}

std::vector<std::string> PoseFormatChoices() {
  std::vector<std::string> names = {"360loc"};
  for (const std::string& n : EnumNames<PoseFormat>(PoseFormatName, PoseFormatFromName)) names.push_back(n);
  return names;
}

void PoseFileCli::Add(CLI::App* cmd, const std::string& poses_help, const std::string& default_format, bool required) {
  format = default_format;
  CLI::Option* p = cmd->add_option("--poses", poses, poses_help);
  if (required) p->required();
  cmd->add_option("--format", format,
                  "the pose file's format: 360loc (360loc-json or 360loc-txt by the extension), 360loc-json, 360loc-txt, hloc "
                  "(default " + default_format + ")")
      ->check(CLI::IsMember(PoseFormatChoices()));
}

PoseFormat PoseFileCli::Format() const { return PoseFormatFor(format, poses); }

PoseFormat PoseFormatFor(const std::string& name, const fs::path& poses) {
  if (name == "360loc") return poses.extension() == ".json" ? PoseFormat::Loc360Json : PoseFormat::Loc360Txt;
  return AsUsage([&] { return PoseFormatFromName(name); });
}

void AddDeviceOption(CLI::App* cmd, std::string& device) {
  cmd->add_option("--device", device, "Vulkan device: index or name (default: env VIRCAM_DEVICE, else the first GPU)");
}

namespace {
std::atomic<size_t> g_validation_messages{0};
}  // namespace

gpu::ContextOptions CommandContextOptions(const std::string& device) {
  gpu::ContextOptions options{.device = device};
  const char* env = std::getenv("VIRCAM_VALIDATION");
  if (env != nullptr && *env != '\0' && std::string_view(env) != "0") {
    options.validation = true;
    // From whichever thread made the failing call; one fprintf per message keeps lines whole.
    options.on_validation_message = [](const std::string& m) {
      ++g_validation_messages;
      std::fprintf(stderr, "vircam: Vulkan validation: %s\n", m.c_str());
    };
  }
  return options;
}

size_t ValidationMessageCount() { return g_validation_messages.load(); }

void AddImageExtOption(CLI::App* cmd, std::string& ext, const std::string& help) {
  cmd->add_option("--ext", ext, help)->check(CLI::IsMember({"jpg", "jpeg", "png", "tif", "tiff"}));
}

void AddInterpOption(CLI::App* cmd, std::string& interp, const std::string& help) {
  std::vector<std::string> names;
  for (std::string_view n : InterpNames()) names.emplace_back(n);
  cmd->add_option("--interp", interp, JoinNames(names) + ": " + help)->check(CLI::IsMember(names));
}

CLI::Option* AddListOption(CLI::App* cmd, const std::string& name, std::vector<std::string>& values, const std::string& help) {
  return cmd->add_option(name, values, help)->delimiter(',');
}

std::vector<std::string> NonEmpty(const std::vector<std::string>& values) {
  std::vector<std::string> out;
  for (const std::string& v : values)
    if (!v.empty()) out.push_back(v);
  return out;
}

}  // namespace vircam::cli
