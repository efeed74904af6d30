// The job layer (host/jobs/job.h, docs/cli.md "Jobs") end to end, once for every subcommand that
// writes many outputs, on tiny inputs: a run killed with SIGKILL at ten seeded random moments, each
// run resuming the one before, never leaves a partial file under an output name, and resumed to the
// end leaves exactly the bytes of a plain run and no temp files; `--shard 0/2` and `--shard 1/2`
// together write exactly a plain run's files; `--summary` follows the schema docs/cli.md writes
// down (its "Summary" table, read here).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "host/io/image_io.h"
#include "tests/support/test_support.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuote;

// The inputs every case reads: a tiny synthetic dataset (its glTF scene, references with depth,
// day and night queries, pinhole crops) and localization results of it, made once.
class JobInputs {
 public:
  static JobInputs& Get() {
    static JobInputs inputs;
    return inputs;
  }
  fs::path root() const { return dir_.path(); }
  fs::path ds() const { return dir_ / "ds"; }
  bool ok = false;
  std::string error;

 private:
  JobInputs() {
    auto r = RunCommand(testing::VircamCommand("synth --scene hall --frames 4 --width 64 --cameras pinhole --gltf --out " +
                                               ShellQuote((dir_ / "ds").string())));
    if (r.exit_code != 0) {
      error = r.out + r.err;
      return;
    }
    r = RunCommand(testing::VircamCommand("localize " + ShellQuote((dir_ / "ds").string()) + " --reference-width 64 --retrieval-clusters 4 --out " +
                                          ShellQuote((dir_ / "loc").string())));
    if (r.exit_code != 0) {
      error = r.out + r.err;
      return;
    }
    ok = true;
  }
  testing::TempDir dir_;
};

struct JobCase {
  std::string name;  // the subcommand
  std::string args;  // its arguments; {DS}, {LOC} and {OUT} are replaced
};

std::ostream& operator<<(std::ostream& os, const JobCase& c) { return os << c.name; }

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

std::map<fs::path, std::string> Tree(const fs::path& dir) { return testing::FilesWithoutTimes(dir); }

std::vector<fs::path> Temps(const fs::path& dir) {
  std::vector<fs::path> t;
  for (const fs::path& f : testing::ListFiles(dir))
    if (f.filename().string().find(".tmp.") != std::string::npos) t.push_back(f);
  return t;
}

// docs/cli.md's "Summary" table: | `key` | type | meaning |, the keys every summary has.
std::map<std::string, std::string> DocumentedSummaryKeys() {
  const std::string doc = testing::ReadTextFile(testing::SourceDir() / "docs/cli.md");
  const size_t start = doc.find("### Summary");
  EXPECT_NE(start, std::string::npos) << "docs/cli.md has no ### Summary section";
  const size_t end = doc.find("\n#", start + 1);
  const std::string section = doc.substr(start, end == std::string::npos ? std::string::npos : end - start);
  std::map<std::string, std::string> keys;
  const std::regex row(R"(\|\s*`([a-z_]+)`\s*\|\s*(string|number|integer|boolean|array|object)\s*\|)");
  for (std::sregex_iterator it(section.begin(), section.end(), row), e; it != e; ++it) keys[(*it)[1]] = (*it)[2];
  return keys;
}

bool HasType(const nlohmann::json& v, const std::string& type) {
  if (type == "string") return v.is_string();
  if (type == "number") return v.is_number();
  if (type == "integer") return v.is_number_unsigned() || v.is_number_integer();
  if (type == "boolean") return v.is_boolean();
  if (type == "array") return v.is_array();
  return v.is_object();
}

class JobsCli : public ::testing::TestWithParam<JobCase> {
 protected:
  void SetUp() override {
    ASSERT_TRUE(JobInputs::Get().ok) << JobInputs::Get().error;
  }
  std::string Command(const fs::path& out, const std::string& extra = "") const {
    std::string a = GetParam().args;
    a = Replace(a, "{DS}", ShellQuote(JobInputs::Get().ds().string()));
    a = Replace(a, "{LOC}", ShellQuote((JobInputs::Get().root() / "loc").string()));
    a = Replace(a, "{OUT}", ShellQuote(out.string()));
    return testing::VircamCommand(GetParam().name + " " + a + extra);
  }
  testing::TempDir dir_;
};

TEST_P(JobsCli, KilledTenTimesThenResumedEqualsAPlainRunAndShardsAddUp) {
  // A plain run, with its summary.
  const fs::path plain = dir_ / "plain", summary = dir_ / "summary.json";
  const auto t0 = std::chrono::steady_clock::now();
  auto r = RunCommand(Command(plain, " --summary " + ShellQuote(summary.string())));
  const double plain_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto expected = Tree(plain);
  ASSERT_GE(expected.size(), 3u);

  // The summary: every key docs/cli.md lists, with its type; the counts add up.
  const auto keys = DocumentedSummaryKeys();
  ASSERT_GE(keys.size(), 10u) << "docs/cli.md's Summary table";
  const auto j = nlohmann::json::parse(testing::ReadTextFile(summary));
  for (const auto& [key, type] : keys) {
    ASSERT_TRUE(j.contains(key)) << key << " in " << j.dump();
    EXPECT_TRUE(HasType(j[key], type)) << key << " should be a " << type << ": " << j.dump();
  }
  for (const auto& [key, value] : j.items()) EXPECT_TRUE(keys.count(key)) << "undocumented summary key " << key;
  EXPECT_EQ(j["schema"], "vircam.job.v1");
  EXPECT_EQ(j["command"], GetParam().name);
  EXPECT_EQ(j["ok"], true);
  EXPECT_EQ(j["shard"], "0/1");
  EXPECT_EQ(j["items"].get<size_t>(), j["written"].get<size_t>() + j["skipped"].get<size_t>() + j["failed"].get<size_t>());
  EXPECT_GT(j["written"].get<size_t>(), 0u);
  EXPECT_EQ(j["skipped"], 0);
  EXPECT_EQ(j["failures"].size(), 0u);

  // Killed with SIGKILL at 10 moments drawn from a generator seeded by the subcommand's name
  // (uniform over the plain run's wall time), each run resuming the one before; after each kill
  // every file under an output name is complete (the plain run's bytes) and the only others are
  // temp files and localize's journals. Then run to the end: exactly the plain run's files, no temp file left.
  const fs::path resumed = dir_ / "resumed";
  std::seed_seq seed(GetParam().name.begin(), GetParam().name.end());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> when(0.02, 0.95);
  int mid_run = 0;
  for (int k = 0; k < 10; ++k) {
    mid_run += testing::RunAndKillAfter(Command(resumed), when(rng) * plain_s);
    if (!fs::exists(resumed)) continue;  // killed before it made the folder
    for (const auto& [file, bytes] : Tree(resumed)) {
      if (file.filename().string().find(".tmp.") != std::string::npos) continue;
      // localize's resume state: the queries done so far (docs/cli.md, localize); the final run
      // must leave none (the tree comparison below).
      if (file.extension() == ".journal") continue;
      auto it = expected.find(file);
      if (it == expected.end()) {
        ADD_FAILURE() << "unexpected " << file << " after kill " << k;
        continue;
      }
      EXPECT_TRUE(it->second == bytes) << "partial or different " << file << " after kill " << k;
    }
  }
  // A kill after the end is still a try, but a run that is never cut tests nothing.
  std::cout << "[ kills    ] " << GetParam().name << ": 10 kills, " << mid_run << " landed mid-run (plain run " << plain_s << " s)\n";
  RecordProperty("kills_mid_run", mid_run);
  EXPECT_GE(mid_run, 1) << "no kill landed while the run was going";
  r = RunCommand(Command(resumed));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(Temps(resumed), std::vector<fs::path>{});
  const auto got = Tree(resumed);
  EXPECT_EQ(got.size(), expected.size());
  for (const auto& [file, bytes] : expected) {
    auto it = got.find(file);
    if (it == got.end()) {
      ADD_FAILURE() << file << " missing after the resumed runs";
      continue;
    }
    EXPECT_TRUE(it->second == bytes) << file << " differs from the plain run's";
  }
  // A rerun of the finished job skips everything.
  r = RunCommand(Command(resumed, " --summary " + ShellQuote((dir_ / "again.json").string())));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto again = nlohmann::json::parse(testing::ReadTextFile(dir_ / "again.json"));
  EXPECT_EQ(again["written"], 0) << again.dump();
  EXPECT_EQ(again["skipped"], again["items"]) << again.dump();

  // The two shards of 2, into one folder, are the plain run.
  const fs::path sharded = dir_ / "sharded";
  size_t shard_items = 0;
  for (const char* shard : {"0/2", "1/2"}) {
    const fs::path s = dir_ / (std::string("shard") + shard[0] + ".json");
    r = RunCommand(Command(sharded, std::string(" --shard ") + shard + " --summary " + ShellQuote(s.string())));
    ASSERT_EQ(r.exit_code, 0) << shard << "\n" << r.out << r.err;
    const auto js = nlohmann::json::parse(testing::ReadTextFile(s));
    EXPECT_EQ(js["shard"], shard);
    EXPECT_EQ(js["skipped"], 0) << "the shards share no item";
    shard_items += js["items"].get<size_t>();
  }
  EXPECT_EQ(shard_items, j["items"].get<size_t>());
  EXPECT_TRUE(Tree(sharded) == expected) << "the union of the shards differs from the plain run";
}

// What differs between two trees, for a failure message ("" if nothing).
std::string TreeDiff(const std::map<fs::path, std::string>& want, const std::map<fs::path, std::string>& got) {
  std::string d;
  for (const auto& [file, bytes] : want) {
    auto it = got.find(file);
    if (it == got.end()) d += "  missing " + file.string() + "\n";
    else if (it->second != bytes) d += "  differs " + file.string() + "\n";
  }
  for (const auto& [file, bytes] : got)
    if (!want.count(file)) d += "  extra " + file.string() + "\n";
  return d;
}

// The file-size limit hit mid-write (RLIMIT_FSIZE at 512 bytes, SIGXFSZ ignored) on a `--force`
// rerun over a complete run: exit 1, files past the limit named (an item stops at its first
// failed output, so a second one of the same item, e.g. depth's PNG beside its EXR, may go
// unnamed), every error about a file below the output folder, every older file kept whole, no
// temp or partial file.
TEST_P(JobsCli, FileSizeLimitMidWriteKeepsTheOldFilesAndLeavesNoTemp) {
  const fs::path out = dir_ / "out";
  auto r = RunCommand(Command(out));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto before = Tree(out);
  r = testing::RunCommandUnderFileSizeLimit(Command(out, " --force"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  size_t over = 0, named = 0;
  for (const auto& [file, bytes] : before)
    if (bytes.size() > 512) {
      ++over;
      named += r.err.find((out / file).string() + ": ") != std::string::npos;
    }
  EXPECT_GE(over, 1u) << "the test needs a file past the limit";
  EXPECT_GE(named, 1u) << r.err;
  std::stringstream lines(r.err);
  for (std::string line; std::getline(lines, line);)
    if (line.find(": error: ") != std::string::npos) {
      EXPECT_NE(line.find(out.string() + "/"), std::string::npos) << "an error that names no output: " << line;
    }
  EXPECT_EQ(TreeDiff(before, Tree(out)), "") << "the older complete files are kept, nothing partial or temp\n" << r.err;
  std::cout << "[ fsize    ] " << GetParam().name << ": " << over << " files past the limit, " << named << " named\n";
}

// A read-only output folder (testing::ReadOnlyFolder: immutable for root) on a `--force` rerun:
// exit 1, the folder named, the older files kept, nothing added.
TEST_P(JobsCli, ReadOnlyOutputFolderIsAClearErrorAndKeepsTheOldFiles) {
  const fs::path out = dir_ / "out";
  auto r = RunCommand(Command(out));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto before = Tree(out);
  testing::ReadOnlyFolder read_only(out);
  if (!read_only.ok()) GTEST_SKIP() << read_only.why();
  r = RunCommand(Command(out, " --force"));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find(out.string() + "/"), std::string::npos) << r.err;
  EXPECT_EQ(TreeDiff(before, Tree(out)), "") << r.err;
}

// The output folder removed (rm -rf) while the run writes into it, as soon as its first file is
// there: the run ends by itself, without a crash (0, or 1 with what it could not write named), and
// leaves no temp file; a rerun then gives exactly the plain run's files.
TEST_P(JobsCli, OutputFolderRemovedMidRunThenRerunEqualsAPlainRun) {
  const fs::path plain = dir_ / "plain", out = dir_ / "out";
  auto r = RunCommand(Command(plain));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string q = ShellQuote(out.string());
  r = RunCommand(Command(out) + " & p=$!; while kill -0 $p 2>/dev/null && [ -z \"$(find " + q +
                 " -type f 2>/dev/null | head -n 1)\" ]; do sleep 0.005; done; kill -0 $p 2>/dev/null && echo removed-mid-run; rm -rf " +
                 q + "; wait $p");
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << "\n" << r.err;
  std::cout << "[ vanished ] " << GetParam().name << ": " << (r.out.find("removed-mid-run") != std::string::npos ? "removed mid-run" : "removed after the end")
            << ", exit " << r.exit_code << "\n";
  if (r.exit_code == 1) {
    EXPECT_NE(r.err.find(out.string() + "/"), std::string::npos) << r.err;
  }
  if (fs::exists(out)) {
    EXPECT_EQ(Temps(out), std::vector<fs::path>{});
  }
  r = RunCommand(Command(out));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(TreeDiff(Tree(plain), Tree(out)), "");
}

// vc1 and vc2 with a folder inside --out that is a symlink leading out of it: each view below it
// is refused by name, nothing is written through the link, the others are written, exit 1.
TEST(ViewsCli, FolderLinkedOutOfTheOutputIsRefused) {
  ASSERT_TRUE(JobInputs::Get().ok) << JobInputs::Get().error;
  const std::string ds = ShellQuote(JobInputs::Get().ds().string());
  const std::pair<std::string, std::string> cases[] = {{"vc1 " + ds + " --to equirect:32x16", "query_pinhole/nighttime_pinhole_1"},
                                                       {"vc2 " + ds + " --face-size 16 --faces 5", "mapping"}};
  for (const auto& [args, linked] : cases) {
    testing::TempDir dir;
    const fs::path out = dir / "out", elsewhere = dir / "elsewhere";
    fs::create_directories(elsewhere);
    fs::create_directories((out / linked).parent_path());
    fs::create_directory_symlink(elsewhere, out / linked);
    const auto r = RunCommand(testing::VircamCommand(args + " --out " + ShellQuote(out.string())));
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("leads out of the output folder " + out.string() + " through the symlink " + (out / linked).string()),
              std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(testing::ListFiles(elsewhere), std::vector<fs::path>{}) << args;
    size_t written = 0;
    for (const fs::path& f : testing::ListFiles(out)) written += f.extension() == ".jpg";
    if (linked != "mapping") {  // vc2 writes only below mapping/
      EXPECT_GT(written, 0u) << args << ": the views outside the link are written";
    }
  }
}

// synth and localize with a folder inside --out that is a symlink leading out of it: synth (whose
// names are all its own) refuses the run before writing anything; localize refuses the sequences
// below the link by name and writes the others. Nothing is written through the link; exit 1.
TEST(WritersCli, SynthAndLocalizeRefuseAFolderLinkedOutOfTheOutput) {
  ASSERT_TRUE(JobInputs::Get().ok) << JobInputs::Get().error;
  const std::string ds = ShellQuote(JobInputs::Get().ds().string());
  struct Case {
    std::string args, linked, written;  // written: an output the run still gives ("" if none)
  };
  const Case cases[] = {{"synth --scene hall --frames 2 --width 32 --cameras pinhole", "mapping", ""},
                        {"localize " + ds + " --reference-width 64 --retrieval-clusters 4", "query_360", "query_pinhole/daytime_pinhole_1.txt"}};
  for (const Case& c : cases) {
    testing::TempDir dir;
    const fs::path out = dir / "out", elsewhere = dir / "elsewhere";
    fs::create_directories(elsewhere);
    fs::create_directories(out);
    fs::create_directory_symlink(elsewhere, out / c.linked);
    const auto r = RunCommand(testing::VircamCommand(c.args + " --out " + ShellQuote(out.string())));
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find("leads out of the output folder " + out.string() + " through the symlink " + (out / c.linked).string()),
              std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(testing::ListFiles(elsewhere), std::vector<fs::path>{}) << c.args;
    if (c.written.empty()) {
      for (const fs::path& f : testing::ListFiles(out)) ADD_FAILURE() << c.args << ": wrote " << f;
    } else {
      EXPECT_TRUE(fs::exists(out / c.written)) << c.args << "\n" << r.err;
    }
  }
}

// Bad data in one item of a dataset (docs/reliability.md, "Hostile inputs and faults"): the run
// names the file with the reason, writes the others, exits 1. Each case corrupts a copy of the
// shared inputs: {DS} the dataset, {LOC} localize's results of it.
struct BadDataCase {
  std::string name;
  std::string args;  // {DS}, {LOC}, {OUT} replaced
  std::function<void(const fs::path& ds, const fs::path& loc)> corrupt;
  std::vector<std::string> errors;  // each must be in stderr ({DS}, {LOC} replaced)
  std::string written;              // an output (below {OUT}) that the others still give; "" if none can
  std::vector<std::string> absent = {};  // none of these may be said ({DS}, {LOC} replaced)
};
std::ostream& operator<<(std::ostream& os, const BadDataCase& c) { return os << c.name; }

void Truncate(const fs::path& f) {
  const std::string bytes = testing::ReadTextFile(f);
  ASSERT_GT(bytes.size(), 100u) << f;
  testing::WriteTextFile(f, bytes.substr(0, bytes.size() / 2));
}

// The dataset's pinhole camera file says fx: -5.
void MakePinholeImpossible(const fs::path& ds) {
  std::string yaml = testing::ReadTextFile(ds / "camera_config/pinhole.yaml");
  const size_t at = yaml.find("fx: ");
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, yaml.find('\n', at) - at, "fx: -5");
  testing::WriteTextFile(ds / "camera_config/pinhole.yaml", yaml);
}

class BadDataCli : public ::testing::TestWithParam<BadDataCase> {};

TEST_P(BadDataCli, TheBadItemIsNamedTheOthersFinishExitOne) {
  ASSERT_TRUE(JobInputs::Get().ok) << JobInputs::Get().error;
  testing::TempDir dir;
  const fs::path ds = dir / "ds", loc = dir / "loc", out = dir / "out";
  fs::copy(JobInputs::Get().ds(), ds, fs::copy_options::recursive);
  fs::copy(JobInputs::Get().root() / "loc", loc, fs::copy_options::recursive);
  GetParam().corrupt(ds, loc);
  auto fill = [&](std::string s) { return Replace(Replace(Replace(s, "{DS}", ds.string()), "{LOC}", loc.string()), "{OUT}", out.string()); };
  const std::string args = Replace(Replace(Replace(GetParam().args, "{DS}", ShellQuote(ds.string())), "{LOC}", ShellQuote(loc.string())),
                                   "{OUT}", ShellQuote(out.string()));
  const auto r = RunCommand(testing::VircamCommand(args));
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  std::string said = r.err;  // localize says why in its .log files
  if (fs::exists(out))
    for (const fs::path& f : testing::ListFiles(out))
      if (f.extension() == ".log") said += testing::ReadTextFile(out / f);
  for (const std::string& e : GetParam().errors) EXPECT_NE(said.find(fill(e)), std::string::npos) << fill(e) << "\n" << said;
  for (const std::string& e : GetParam().absent) EXPECT_EQ(said.find(fill(e)), std::string::npos) << fill(e) << "\n" << said;
  if (!GetParam().written.empty()) {
    EXPECT_TRUE(fs::exists(out / GetParam().written)) << GetParam().written << " not written\n" << r.err;
  }
}

INSTANTIATE_TEST_SUITE_P(
    OneBadItem, BadDataCli,
    ::testing::Values(
        BadDataCase{"vc1_truncated_jpeg", "vc1 {DS} --to equirect:32x16 --out {OUT}",
                    [](const fs::path& ds, const fs::path&) { Truncate(ds / "query_pinhole/daytime_pinhole_1/image/00000_0.jpg"); },
                    {"{DS}/query_pinhole/daytime_pinhole_1/image/00000_0.jpg: cannot read image: JPEG error: Premature end of JPEG file"},
                    "query_pinhole/daytime_pinhole_1/image/00001_0.jpg"},
        BadDataCase{"vc2_png_with_a_bad_crc", "vc2 {DS} --face-size 16 --faces 5 --out {OUT}",
                    [](const fs::path& ds, const fs::path&) {
                      testing::WriteTextFile(ds / "mapping/daytime_360_0/image/00001.jpg", testing::PngClaimingSize(64, 32, false));
                    },
                    {"{DS}/mapping/daytime_360_0/image/00001.jpg: cannot read image: ", "CRC error"},
                    "mapping/daytime_360_0/00002/cube_front.jpg"},
        BadDataCase{"crop_impossible_camera", "crop {DS} --sample 2 --cameras pinhole --ext png --out {OUT}",
                    [](const fs::path& ds, const fs::path&) { MakePinholeImpossible(ds); },
                    {"{DS}/camera_config/pinhole.yaml: pinhole camera: focal length must be positive (fx=-5"},
                    ""},  // the dataset's only crop camera
        // The same beside a good camera file ("wide", pinhole's original): wide's crops are written.
        BadDataCase{"crop_impossible_camera_beside_a_good_one", "crop {DS} --sample 2 --cameras pinhole,wide --ext png --out {OUT}",
                    [](const fs::path& ds, const fs::path&) {
                      fs::copy_file(ds / "camera_config/pinhole.yaml", ds / "camera_config/wide.yaml");
                      MakePinholeImpossible(ds);
                    },
                    {"{DS}/camera_config/pinhole.yaml: pinhole camera: focal length must be positive (fx=-5"},
                    "query_wide/daytime_wide_1/image/00000_1.png"},
        // vc2's views of a bad camera file are named once and not made; the cube faces are.
        BadDataCase{"vc2_impossible_camera", "vc2 {DS} --face-size 16 --faces 5 --cameras pinhole --yaws 2 --out {OUT}",
                    [](const fs::path& ds, const fs::path&) { MakePinholeImpossible(ds); },
                    {"{DS}/camera_config/pinhole.yaml: pinhole camera: focal length must be positive (fx=-5"},
                    "mapping/daytime_360_0/00002/cube_front.jpg"},
        // A bad reference is named once and left out; every query goes on with the other references.
        BadDataCase{"localize_truncated_reference_depth", "localize {DS} --reference-width 64 --retrieval-clusters 4 --out {OUT}",
                    [](const fs::path& ds, const fs::path&) { Truncate(ds / "mapping/daytime_360_0/depth/00001.exr"); },
                    {"vircam localize: error: {DS}/mapping/daytime_360_0/image/00001.jpg: left out of the 8 queries that retrieved it: "
                     "{DS}/mapping/daytime_360_0/depth/00001.exr: cannot read image: "},
                    "query_360/daytime_360_1.txt",
                    {"error: {DS}/query_"}},
        BadDataCase{"localize_reference_depth_with_nan_and_negative_values",
                    "localize {DS} --reference-width 64 --retrieval-clusters 4 --out {OUT}",
                    [](const fs::path& ds, const fs::path&) {
                      const fs::path f = ds / "mapping/daytime_360_0/depth/00002.exr";
                      Image depth = ReadImage(f);
                      depth.at<float>(3, 1, 0) = std::nanf("");
                      depth.at<float>(5, 2, 0) = -1.f;
                      depth.at<float>(6, 2, 0) = -INFINITY;
                      WriteImage(f, depth);
                    },
                    {"vircam localize: error: {DS}/mapping/daytime_360_0/image/00002.jpg: left out of the 8 queries that retrieved it: "
                     "{DS}/mapping/daytime_360_0/depth/00002.exr: depth map has 1 NaN and 2 negative values of ",
                     " values of 2048 (the first at pixel 3, 1); depth is metres >= 0"},
                    "query_360/daytime_360_1.txt",
                    {"error: {DS}/query_"}},
        BadDataCase{"eval_nan_result", "eval {DS} --results {LOC} --out {OUT}",
                    [](const fs::path&, const fs::path& loc) {
                      testing::WriteTextFile(loc / "query_360/daytime_360_1.txt", "00000.jpg 1 0 0 0 nan 0 0\n00001.jpg 1 0 0 0 0 0 0\n");
                    },
                    {"{LOC}/query_360/daytime_360_1.txt: line 1 (\"00000.jpg\"): field 6 is not a finite number: \"nan\""},
                    "metrics.json"}),
    [](const ::testing::TestParamInfo<BadDataCase>& info) { return info.param.name; });

INSTANTIATE_TEST_SUITE_P(
    EveryWriter, JobsCli,
    ::testing::Values(
        JobCase{"crop", "{DS} --sample 2 --cameras pinhole --ext png --batch 1 --threads 1 --out {OUT}"},
        JobCase{"vc1", "{DS} --to equirect:32x16 --batch 1 --threads 1 --out {OUT}"},
        JobCase{"vc2", "{DS} --face-size 16 --faces 5 --batch 1 --threads 1 --out {OUT}"},
        JobCase{"depth", "--scene {DS}/scene/hall.gltf --camera equirect:32x16 --poses {DS}/mapping/daytime_360_0/camera_pose.json "
                         "--png-mm --batch 1 --out {OUT}"},
        JobCase{"render", "--scene {DS}/scene/hall.gltf --camera equirect:32x16 --poses {DS}/mapping/daytime_360_0/camera_pose.json "
                          "--depth --batch 1 --out {OUT}"},
        JobCase{"synth", "--scene hall --frames 4 --width 32 --cameras pinhole --batch 1 --out {OUT}"},
        JobCase{"localize", "{DS} --reference-width 64 --retrieval-clusters 4 --out {OUT}"},
        JobCase{"eval", "{DS} --results {LOC} --out {OUT}"}),
    [](const ::testing::TestParamInfo<JobCase>& info) { return info.param.name; });

}  // namespace
}  // namespace vircam
