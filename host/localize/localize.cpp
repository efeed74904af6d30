#include "host/localize/localize.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "host/io/atomic_file.h"
#include "host/dataset/pairs.h"
#include "host/dataset/pose.h"
#include "host/io/image_io.h"
#include "host/io/npy.h"
#include "host/localize/hloc_import.h"
#include "host/localize/reference_cache.h"
#include "host/stream/frame_pipeline.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

struct Reference {
  const Loc360Sequence* sequence = nullptr;
  std::string image;  // file name in image/
};

// A reference made ready for matching: loaded once, on first use.
struct LoadedReference {
  Camera camera = Camera::Equirect(2, 1);
  Pose cam_from_world;
  Features features;
  Image depth;
  VerificationView view;  // only with pose verification
  size_t bytes() const {
    return sizeof(*this) + features.keypoints.size() * sizeof(Eigen::Vector2d) + features.descriptors.size() * sizeof(float) +
           depth.byte_size() + view.points_in_world.size() * sizeof(Eigen::Vector3f) + view.values.size() * sizeof(float);
  }
};

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// How the names of a pairs file resolve to the scene's images: relative to the scene root
// (`query_360/<seq>/image/<file>`, hloc run on the scene), or to the query / mapping folder
// (`<seq>/image/<file>`, hloc run on that folder); `image/` before the file is optional.
class NameResolver {
 public:
  // Adds an image; `group` is its folder below the scene root.
  void Add(const std::string& group, const std::string& seq, const std::string& file) {
    const std::string key = PairsImageKey(group + "/" + seq + "/" + file);
    by_root_.emplace(key, key);
    auto [it, inserted] = by_group_.emplace(PairsImageKey(seq + "/" + file), key);
    if (!inserted) it->second.clear();  // ambiguous
  }
  // The image's key (as Add made it) and the rule that found it (0 root, 1 folder); nullopt if none.
  std::optional<std::pair<std::string, int>> Resolve(const std::string& name) const {
    const std::string key = PairsImageKey(name);
    if (auto it = by_root_.find(key); it != by_root_.end()) return std::pair{it->second, 0};
    if (auto it = by_group_.find(key); it != by_group_.end() && !it->second.empty()) return std::pair{it->second, 1};
    return std::nullopt;
  }

 private:
  std::unordered_map<std::string, std::string> by_root_, by_group_;
};

double DefaultDepthScale(const std::string& format) { return format == "png" ? 0.001 : 1.0; }

// A reference depth map holds metres >= 0, 0 where nothing was hit (docs/depth.md); +inf is taken
// as a miss too, as some tools write it. NaN or a negative value means the map is not what it
// claims (another convention, a broken writer), so the reference is refused rather than half used.
void CheckDepthValues(const Image& depth, const fs::path& path) {
  size_t nan = 0, negative = 0;
  std::optional<std::pair<int, int>> first;
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.at<float>(x, y, 0);
      const bool is_nan = std::isnan(d), is_negative = d < 0;
      nan += is_nan;
      negative += is_negative;
      if ((is_nan || is_negative) && !first) first = {{x, y}};
    }
  if (!first) return;
  std::string what;
  if (nan) what = std::to_string(nan) + " NaN";
  if (negative) what += (what.empty() ? "" : " and ") + std::to_string(negative) + " negative";
  throw std::runtime_error(path.string() + ": depth map has " + what + " values of " + std::to_string(size_t(depth.width) * depth.height) +
                           " (the first at pixel " + std::to_string(first->first) + ", " + std::to_string(first->second) +
                           "); depth is metres >= 0, 0 where nothing was hit");
}

// What one query gives: its pose if it got one, and its log line (without the newline).
struct QueryRecord {
  std::optional<Pose> cam_from_world;
  bool failed = false;  // could not be processed (its log line says why)
  std::string log_line;
};

constexpr const char* kLogHeader =
    "# name references matches correspondences inliers ms features_ms references_ms matching_ms pose_ms status\n";

// Journal lines: tab-separated, with \ t \n escaped; the pose in hexadecimal floats, so that it
// reads back to the same doubles and the outputs written from a journal are the bytes of a run
// that never stopped.
std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\') out += "\\\\";
    else if (c == '\t') out += "\\t";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}
std::string Unescape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\' || i + 1 == s.size()) {
      out += s[i];
      continue;
    }
    const char c = s[++i];
    out += c == 't' ? '\t' : c == 'n' ? '\n' : c;
  }
  return out;
}
std::string JournalLine(const std::string& name, const QueryRecord& r) {
  std::string line = Escape(name) + "\t" + (r.failed ? "1" : "0") + "\t" + (r.cam_from_world ? "1" : "0");
  const Pose p = r.cam_from_world.value_or(Pose{});
  for (double v : {p.rotation.w(), p.rotation.x(), p.rotation.y(), p.rotation.z(), p.translation.x(), p.translation.y(), p.translation.z()}) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "\t%a", v);
    line += buf;
  }
  return line + "\t" + Escape(r.log_line) + "\n";
}
// nullopt for a line that is not a whole journal line (a killed run's last, cut short).
std::optional<std::pair<std::string, QueryRecord>> ParseJournalLine(const std::string& line) {
  std::vector<std::string> f;
  for (size_t at = 0;;) {
    const size_t tab = line.find('\t', at);
    f.push_back(line.substr(at, tab == std::string::npos ? std::string::npos : tab - at));
    if (tab == std::string::npos) break;
    at = tab + 1;
  }
  if (f.size() != 11) return std::nullopt;
  QueryRecord r;
  r.failed = f[1] == "1";
  double v[7];
  for (int k = 0; k < 7; ++k) {
    char* end = nullptr;
    v[k] = std::strtod(f[3 + k].c_str(), &end);
    if (end == f[3 + k].c_str() || *end) return std::nullopt;
  }
  if (f[2] == "1") {
    Pose p;
    p.rotation = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
    p.translation = Eigen::Vector3d(v[4], v[5], v[6]);
    r.cam_from_world = p;
  }
  r.log_line = Unescape(f[10]);
  return std::pair{Unescape(f[0]), std::move(r)};
}

// A query sequence of the run: its outputs, the records of its queries known so far (this run's and
// those the journals of earlier runs and other shards hold), and this shard's journal.
struct DriverSequence {
  const Loc360Sequence* seq = nullptr;
  std::vector<fs::path> outputs;  // <group>/<seq>.txt, 360loc/<group>/<seq>.txt, <group>/<seq>.log
  std::vector<std::optional<QueryRecord>> records;  // one per image, in image order
  std::unordered_map<std::string, size_t> index;    // image name -> its index
  bool was_done = false;  // its outputs were there when the run started (and no --force)
  bool written = false;   // its outputs are there
  fs::path journal;       // this shard's: <group>/<seq>.shard-<I>-of-<N>.journal
  std::FILE* journal_file = nullptr;
  std::mutex mutex;

  bool has(size_t i) const { return written || records[i].has_value(); }
  size_t missing() const {
    return written ? 0 : size_t(std::count_if(records.begin(), records.end(), [](const auto& r) { return !r.has_value(); }));
  }
  size_t localized() const {
    return std::count_if(records.begin(), records.end(), [](const auto& r) { return r && r->cam_from_world; });
  }
  size_t failed() const {
    return std::count_if(records.begin(), records.end(), [](const auto& r) { return r && r->failed; });
  }
  // The journals of every shard of this sequence, this one's included.
  std::vector<fs::path> Journals() const {
    std::vector<fs::path> out;
    const std::string prefix = seq->name + ".shard-";
    std::error_code ec;
    for (fs::directory_iterator it(outputs[0].parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
      const std::string f = it->path().filename().string();
      if (f.size() > prefix.size() + 8 && f.compare(0, prefix.size(), prefix) == 0 && f.ends_with(".journal")) out.push_back(it->path());
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  // Takes the records of every journal for the queries that have none yet (and that `take` allows).
  void ReadJournals(const std::function<bool(size_t)>& take) {
    for (const fs::path& j : Journals()) {
      std::FILE* f = std::fopen(j.c_str(), "rb");
      if (!f) continue;
      std::string text;
      char buf[1 << 16];
      for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
      std::fclose(f);
      for (size_t at = 0, nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1) {
        auto rec = ParseJournalLine(text.substr(at, nl - at));
        if (!rec) continue;
        auto it = index.find(rec->first);
        if (it != index.end() && !records[it->second] && take(it->second)) records[it->second] = std::move(rec->second);
      }
    }
  }
  // The log lines of outputs written before this run (for the summary), in image order.
  std::vector<std::string> WrittenLogLines() const {
    std::vector<std::string> lines;
    if (!was_done) return lines;
    std::FILE* f = std::fopen(outputs[2].c_str(), "rb");
    if (!f) return lines;
    std::string text;
    char buf[1 << 16];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
    std::fclose(f);
    for (size_t at = 0, nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1)
      if (text[at] != '#') lines.push_back(text.substr(at, nl - at));
    return lines;
  }
  ~DriverSequence() {
    if (journal_file) std::fclose(journal_file);
  }
};

// The loop's state over every sequence of the run: resume from the outputs and the journals, one
// journal line per localized query (appended, so a killed run loses at most the queries under way),
// and a sequence's outputs written, atomically, once every query of it has a record — by whichever
// shard completes it, after which its journals are removed.
class QueryDriver {
 public:
  QueryDriver(fs::path out, Shard shard, bool force) : out_(std::move(out)), shard_(shard), force_(force) {}

  size_t Add(const Loc360Sequence& seq, size_t first) {
    auto ds = std::make_unique<DriverSequence>();
    ds->seq = &seq;
    const fs::path base = out_ / seq.group / seq.name;
    ds->outputs = {fs::path(base.string() + ".txt"), out_ / "360loc" / seq.group / (seq.name + ".txt"), fs::path(base.string() + ".log")};
    ds->records.resize(seq.images.size());
    for (size_t i = 0; i < seq.images.size(); ++i) ds->index.emplace(seq.images[i], i);
    ds->journal = fs::path(base.string() + ".shard-" + std::to_string(shard_.index) + "-of-" + std::to_string(shard_.count) + ".journal");
    std::error_code ec;
    if (!force_ && std::all_of(ds->outputs.begin(), ds->outputs.end(), [&](const fs::path& f) { return fs::exists(f, ec); })) {
      ds->was_done = ds->written = true;
      for (const fs::path& j : ds->Journals()) fs::remove(j, ec);  // left by two shards that ended together
    } else {
      if (force_) fs::remove(ds->journal, ec);
      // --force redoes this shard's queries; the other shards' come from their journals.
      ds->ReadJournals([&](size_t i) { return !force_ || !shard_.Contains(first + i); });
    }
    seqs_.push_back(std::move(ds));
    return seqs_.size() - 1;
  }
  DriverSequence& sequence(size_t s) { return *seqs_[s]; }
  size_t size() const { return seqs_.size(); }

  // Keeps the record (in this shard's journal first); returns whether it completed the sequence,
  // whose outputs are then written.
  bool Record(size_t s, size_t i, QueryRecord r) {
    DriverSequence& ds = *seqs_[s];
    std::lock_guard lock(ds.mutex);
    if (!ds.journal_file) {
      fs::create_directories(ds.journal.parent_path());
      TrimToWholeLines(ds.journal);
      ds.journal_file = std::fopen(ds.journal.c_str(), "ab");
      if (!ds.journal_file) throw std::runtime_error(ds.journal.string() + ": cannot open the journal for writing");
    }
    const std::string line = JournalLine(ds.seq->images[i], r);
    if (std::fwrite(line.data(), 1, line.size(), ds.journal_file) != line.size() || std::fflush(ds.journal_file) != 0)
      throw std::runtime_error(ds.journal.string() + ": cannot write the journal");
    ds.records[i] = std::move(r);
    return WriteLocked(ds);
  }
  // Records from the journals of other shards that ended since the run started.
  void Reload(size_t s) {
    DriverSequence& ds = *seqs_[s];
    std::lock_guard lock(ds.mutex);
    if (!ds.written) ds.ReadJournals([](size_t) { return true; });
  }
  bool WriteIfComplete(size_t s) {
    DriverSequence& ds = *seqs_[s];
    std::lock_guard lock(ds.mutex);
    return WriteLocked(ds);
  }

 private:
  // A killed run may have left half a line at the end: cut it, so that the next line starts whole.
  static void TrimToWholeLines(const fs::path& file) {
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (ec || size == 0) return;
    std::FILE* f = std::fopen(file.c_str(), "rb");
    if (!f) return;
    std::string text(size, '\0');
    text.resize(std::fread(text.data(), 1, size, f));
    std::fclose(f);
    if (text.empty() || text.back() == '\n') return;
    const size_t nl = text.rfind('\n');
    fs::resize_file(file, nl == std::string::npos ? 0 : nl + 1, ec);
  }
  bool WriteLocked(DriverSequence& ds) {
    if (ds.written || ds.missing() > 0) return false;
    PoseList results;
    std::string log = kLogHeader;
    for (size_t i = 0; i < ds.records.size(); ++i) {
      if (ds.records[i]->cam_from_world) results.push_back({ds.seq->images[i], *ds.records[i]->cam_from_world});
      log += ds.records[i]->log_line + "\n";
    }
    fs::create_directories(ds.outputs[0].parent_path());
    WritePoses(ds.outputs[0], results, PoseFormat::Hloc);
    fs::create_directories(ds.outputs[1].parent_path());
    WritePoses(ds.outputs[1], results, PoseFormat::Loc360Txt);
    WriteFileAtomic(ds.outputs[2], std::as_bytes(std::span(log.data(), log.size())));
    ds.written = true;
    if (ds.journal_file) std::fclose(ds.journal_file);
    ds.journal_file = nullptr;
    std::error_code ec;
    for (const fs::path& j : ds.Journals()) fs::remove(j, ec);
    return true;
  }

  fs::path out_;
  Shard shard_;
  bool force_;
  std::vector<std::unique_ptr<DriverSequence>> seqs_;
};

}  // namespace

void CameraSummary::Add(const std::string& name, const std::string& line) {
  ++queries;
  if (line.compare(0, name.size() + 1, name + " ") != 0) return;
  std::istringstream in(line.substr(name.size() + 1));
  size_t used = 0, matches = 0, corr = 0, inliers = 0;
  double t[5] = {0, 0, 0, 0, 0};
  std::string status;
  in >> used >> matches >> corr >> inliers >> t[0];
  const bool timed_line = bool(in >> t[1] >> t[2] >> t[3] >> t[4]);
  if (!timed_line) {
    // An older log: ms status.
    in.clear();
    std::istringstream old(line.substr(name.size() + 1));
    old >> used >> matches >> corr >> inliers >> t[0];
  }
  std::istringstream rest(line.substr(name.size() + 1));
  for (int k = 0; k < (timed_line ? 9 : 5); ++k) rest >> status;
  std::getline(rest >> std::ws, status);
  if (status == "ok") ++localized;
  else if (status == "no-pose") ++no_pose;
  else if (status == "no-pairs") ++no_pairs;
  else ++failed;
  ms += t[0];
  if (timed_line) {
    ++timed;
    features_ms += t[1];
    references_ms += t[2];
    matching_ms += t[3];
    pose_ms += t[4];
  }
}

std::string LocalizeSummary::DetailsJson() const {
  nlohmann::ordered_json j;
  j["queries"] = queries;
  j["localized"] = localized;
  j["queries_failed"] = failed;
  j["references_failed"] = bad_references.size();
  j["threads"] = threads;
  auto mean = [](double sum, size_t n) { return n ? sum / double(n) : 0.0; };
  nlohmann::ordered_json cams = nlohmann::ordered_json::object();
  for (const auto& [camera, c] : cameras) {
    nlohmann::ordered_json cj;
    cj["queries"] = c.queries;
    cj["localized"] = c.localized;
    cj["no_pose"] = c.no_pose;
    cj["no_pairs"] = c.no_pairs;
    cj["failed"] = c.failed;
    cj["success"] = mean(double(c.localized), c.queries);
    cj["mean_ms"] = {{"query", mean(c.ms, c.queries)},
                     {"features", mean(c.features_ms, c.timed)},
                     {"references", mean(c.references_ms, c.timed)},
                     {"matching", mean(c.matching_ms, c.timed)},
                     {"pose", mean(c.pose_ms, c.timed)}};
    cams[camera] = cj;
  }
  j["cameras"] = cams;
  j["reference_cache"] = {{"budget_bytes", cache_budget}, {"peak_bytes", cache.peak_bytes}, {"bytes", cache.bytes},
                          {"entries", cache.entries},      {"hits", cache.hits},            {"misses", cache.misses},
                          {"evictions", cache.evictions}};
  return j.dump();
}

void LocalizeOptions::Check() const {
  if (pairs.empty()) throw std::invalid_argument("localize: give at least one retrieval pairs file (--pairs)");
  if (top_k < 1) throw std::invalid_argument("localize: top-k must be >= 1");
  if (!(ratio > 0 && ratio <= 1)) throw std::invalid_argument("localize: ratio must be in (0, 1]");
  if (!(threshold_px > 0)) throw std::invalid_argument("localize: the pixel threshold must be positive");
  if (hloc_features.empty() != hloc_matches.empty())
    throw std::invalid_argument("localize: give both hloc files (--features and --matches) or neither");
  if (depth_format != "exr" && depth_format != "png" && depth_format != "npy")
    throw std::invalid_argument("localize: depth format \"" + depth_format + "\": use exr, png (16-bit) or npy");
  if (!(depth_scale >= 0) || !std::isfinite(depth_scale)) throw std::invalid_argument("localize: the depth scale must be positive");
  if (threads < 0) throw std::invalid_argument("localize: threads must be >= 0 (0: one per hardware thread)");
  reference_features.Check();
  query_features.Check();
  depth.Check();
  verify.Check();
}

LocalizeSummary LocalizeScene(const Loc360Scene& scene, const fs::path& out_dir, const LocalizeOptions& options) {
  options.Check();
  for (const std::string& c : options.cameras)
    if (c != "360" && !scene.cameras.count(c) && !scene.camera_errors.count(c))  // a bad file fails its queries
      throw std::invalid_argument("localize: no camera " + c + ": no camera file " + (scene.root / "camera_config" / (c + ".yaml")).string());
  RetrievalPairs pairs;
  for (const auto& p : options.pairs) pairs.Append(ReadPairs(p));
  // Every name of the pairs must be an image of the scene (a file made for another layout would
  // otherwise localize nothing, silently).
  NameResolver query_names, reference_names;
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Query360))
    for (const std::string& img : seq->images) query_names.Add(seq->group, seq->name, img);
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::QueryCamera))
    for (const std::string& img : seq->images) query_names.Add(seq->group, seq->name, img);
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Mapping))
    for (const std::string& img : seq->images) reference_names.Add(seq->group, seq->name, img);
  struct QueryPairs {
    std::string name;  // as the pairs file spells it (hloc's image name)
    const std::vector<std::string>* references;
    std::vector<std::string> reference_keys;  // resolved
  };
  std::unordered_map<std::string, QueryPairs> pairs_by_key;
  size_t rule_count[2] = {0, 0};
  for (const auto& [q, refs] : pairs.references) {
    const std::vector<std::string>& where = pairs.origins[q];
    auto bad = [&](size_t i, const std::string& what, const std::string& name, const std::string& example) {
      return std::runtime_error((i < where.size() ? where[i] : std::string("pairs")) + ": " + what + " " + name + " is no " + what +
                                " image of " + scene.root.string() +
                                " (names must be relative to the scene root, e.g. " + example + ", or to its " +
                                (what == "query" ? "query_<camera>" : "mapping") + " folder, as hloc names them when run there)");
    };
    const auto qr = query_names.Resolve(q);
    if (!qr) throw bad(0, "query", q, "query_360/daytime_360_1/image/00012.jpg");
    QueryPairs& entry = pairs_by_key[qr->first];
    entry = {q, &refs, {}};
    ++rule_count[qr->second];
    for (size_t i = 0; i < refs.size(); ++i) {
      const auto rr = reference_names.Resolve(refs[i]);
      if (!rr) throw bad(i, "reference", refs[i], "mapping/daytime_360_0/image/00340.jpg");
      entry.reference_keys.push_back(rr->first);
      ++rule_count[rr->second];
    }
  }
  if (options.on_sequence && !pairs.queries.empty())
    options.on_sequence("pairs: " + std::to_string(pairs.queries.size()) + " queries; names resolved relative to the scene root: " +
                        std::to_string(rule_count[0]) + ", relative to the query / mapping folder: " + std::to_string(rule_count[1]));
  std::optional<HlocFeatureFile> hloc_features;
  std::optional<HlocMatchFile> hloc_matches;
  if (!options.hloc_features.empty()) {
    hloc_features.emplace(options.hloc_features);
    hloc_matches.emplace(options.hloc_matches);
  }
  // Keypoints are in the pixels of the image hloc read; a features file made from another size of
  // the image (a resized copy) would put every keypoint in the wrong place.
  std::mutex hdf5_mutex;  // Debian's HDF5 is not built thread-safe
  auto hloc_read = [&](const std::string& name, const Image& image) {
    std::lock_guard lock(hdf5_mutex);
    auto f = hloc_features->Read(name);
    if (!f) throw std::runtime_error(options.hloc_features.string() + ": no features of " + name);
    if (const auto size = hloc_features->ImageSize(name); size && ((*size)[0] != image.width || (*size)[1] != image.height))
      throw std::runtime_error(options.hloc_features.string() + ": " + name + "/image_size: " + std::to_string((*size)[0]) + "x" +
                               std::to_string((*size)[1]) + ", but the image is " + std::to_string(image.width) + "x" +
                               std::to_string(image.height) + " (features of another copy of it?)");
    return std::move(*f);
  };

  std::unordered_map<std::string, Reference> references;
  std::map<const Loc360Sequence*, std::unordered_map<std::string, Pose>> reference_poses;
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Mapping))
    for (const std::string& img : seq->images) references[PairsImageKey(seq->group + "/" + seq->name + "/" + img)] = {seq, img};
  std::mutex poses_mutex;
  LruCache<LoadedReference> cache(options.reference_cache_bytes ? options.reference_cache_bytes : DefaultMemoryBudget());
  auto load_reference = [&](const Reference& r, const std::string& pairs_name) {
    Pose cam_from_world;
    {
      std::lock_guard lock(poses_mutex);
      auto& poses = reference_poses[r.sequence];
      if (poses.empty()) {
        if (!r.sequence->camera_pose_json) throw std::runtime_error(r.sequence->dir.string() + ": no camera_pose.json");
        for (const NamedPose& p : ReadPoses(*r.sequence->camera_pose_json, PoseFormat::Loc360Json)) poses.emplace(p.name, p.pose);
      }
      auto pose = poses.find(r.image);
      if (pose == poses.end())
        throw std::runtime_error(r.sequence->camera_pose_json->string() + ": no pose for " + r.image);
      cam_from_world = pose->second;
    }
    auto ref = std::make_shared<LoadedReference>();
    const Image img = ReadImage(r.sequence->image_dir / r.image);
    ref->camera = Camera::Equirect(img.width, img.height);
    ref->cam_from_world = cam_from_world;
    ref->features = hloc_features ? hloc_read(pairs_name, img) : ExtractFeatures(img, options.reference_features);
    fs::path depth_dir = r.sequence->dir / "depth";
    if (!options.depth_dir.empty()) {
      std::string d = options.depth_dir;
      for (size_t at; (at = d.find("{seq}")) != std::string::npos;) d.replace(at, 5, r.sequence->name);
      depth_dir = d;
    }
    const fs::path depth_path = depth_dir / (fs::path(r.image).stem().string() + "." + options.depth_format);
    if (!fs::exists(depth_path))
      throw std::runtime_error(depth_path.string() + ": no depth map. Make the references' depth from the scene mesh: vircam depth --scene MESH " +
                               "--camera 360 --poses " + r.sequence->camera_pose_json->string() + " --out " + (r.sequence->dir / "depth").string() +
                               " (or name yours: --depth-dir, --depth-format exr|png|npy, --depth-scale)");
    const double scale = options.depth_scale > 0 ? options.depth_scale : DefaultDepthScale(options.depth_format);
    if (options.depth_format == "npy") {
      ref->depth = ReadNpyAsFloatImage(depth_path);
    } else {
      ref->depth = ReadImage(depth_path);
      const PixelType want = options.depth_format == "png" ? PixelType::U16 : PixelType::F32;
      if (ref->depth.channels != 1 || ref->depth.type != want)
        throw std::runtime_error(depth_path.string() + ": a depth map must be one " + (want == PixelType::U16 ? "16-bit" : "float") + " channel");
      if (want == PixelType::U16) {
        Image f(ref->depth.width, ref->depth.height, 1, PixelType::F32);
        for (int y = 0; y < f.height; ++y)
          for (int x = 0; x < f.width; ++x) f.at<float>(x, y, 0) = float(ref->depth.at<uint16_t>(x, y, 0));
        ref->depth = std::move(f);
      }
    }
    if (scale != 1.0)
      for (int y = 0; y < ref->depth.height; ++y)
        for (int x = 0; x < ref->depth.width; ++x) ref->depth.at<float>(x, y, 0) = float(ref->depth.at<float>(x, y, 0) * scale);
    CheckDepthValues(ref->depth, depth_path);

    if (options.verify.candidates > 1)
      ref->view = MakeVerificationView(img, ref->camera, ref->cam_from_world, ref->depth, options.verify);
    return std::shared_ptr<const LoadedReference>(std::move(ref));
  };
  auto load = [&](const Reference& r, const std::string& pairs_name) {
    return cache.Get(r.sequence->group + "/" + r.sequence->name + "/" + r.image, [&] { return load_reference(r, pairs_name); },
                     [](const LoadedReference& ref) { return ref.bytes(); });
  };
  // A reference that cannot be loaded is bad data of the map, not of the query: it is noted once
  // (and never read again), and every query that retrieved it goes on with its other references.
  // Whether a reference loads depends only on its files, so the outputs stay independent of the
  // thread count and of what ran before.
  std::mutex bad_mutex;
  std::map<fs::path, LocalizeSummary::BadReference> bad_references;
  auto load_or_note = [&](const Reference& r, const std::string& pairs_name,
                          std::string& first_bad) -> std::shared_ptr<const LoadedReference> {
    const fs::path image = r.sequence->image_dir / r.image;
    {
      std::lock_guard lock(bad_mutex);
      if (auto bad = bad_references.find(image); bad != bad_references.end()) {
        ++bad->second.queries;
        if (first_bad.empty()) first_bad = bad->second.reason;
        return nullptr;
      }
    }
    try {
      return load(r, pairs_name);
    } catch (const std::exception& e) {
      std::lock_guard lock(bad_mutex);
      auto& bad = bad_references[image];
      bad.reason = e.what();
      ++bad.queries;
      if (first_bad.empty()) first_bad = bad.reason;
      return nullptr;
    }
  };

  // One query: its pose, or why there is none, and its log line. Depends only on the query, the
  // references and the options (the RANSAC seed is the same for every query), never on which
  // thread runs it or what ran before, so any thread count, shard or resume gives the same bytes.
  auto localize_query = [&](const Loc360Sequence* seq, const std::string& name) {
    QueryRecord out;
    const auto t0 = std::chrono::steady_clock::now();
    auto since = [](std::chrono::steady_clock::time_point t) {
      return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
    };
    double features_ms = 0, references_ms = 0, matching_ms = 0, pose_ms = 0;
    size_t used = 0, matches = 0, inliers = 0;
    Correspondences2D3D corr;
    std::string status = "ok";
    try {
      auto t = std::chrono::steady_clock::now();
      const Image img = ReadImage(seq->image_dir / name);
      if (seq->camera != "360" && scene.camera_errors.count(seq->camera)) throw std::runtime_error(scene.MissingCameraReason(seq->camera));
      if (seq->camera != "360" && !scene.cameras.count(seq->camera))
        throw std::runtime_error((scene.root / "camera_config" / (seq->camera + ".yaml")).string() + ": no camera file for " + seq->group +
                                 "/" + seq->name + " (360Loc's form: imgw imgh fx fy cx cy, + xi alpha for Double Sphere)");
      const Camera camera = seq->camera == "360" ? Camera::Equirect(img.width, img.height) : scene.cameras.at(seq->camera);
      if (camera.width() != img.width || camera.height() != img.height)
        throw std::runtime_error((seq->image_dir / name).string() + ": image is " + std::to_string(img.width) + "x" +
                                 std::to_string(img.height) + " but camera " + seq->camera + " is " +
                                 std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
      auto it = pairs_by_key.find(PairsImageKey(seq->group + "/" + seq->name + "/" + name));
      if (it == pairs_by_key.end()) {
        status = "no-pairs";
      } else {
        const Features f = hloc_features ? hloc_read(it->second.name, img) : ExtractFeatures(img, options.query_features);
        features_ms = since(t);
        std::vector<std::shared_ptr<const LoadedReference>> held;  // the cache may drop them meanwhile
        std::vector<const VerificationView*> views;
        std::string first_bad;  // why the first retrieved reference that could not be loaded failed
        for (size_t ri = 0; ri < it->second.references->size(); ++ri) {
          if (int(used) >= options.top_k) break;
          const std::string& ref_name = (*it->second.references)[ri];
          auto r = references.find(it->second.reference_keys[ri]);
          if (r == references.end()) throw std::runtime_error("pairs: reference " + ref_name + " is not a mapping image");
          t = std::chrono::steady_clock::now();
          std::shared_ptr<const LoadedReference> loaded = load_or_note(r->second, ref_name, first_bad);
          references_ms += since(t);
          if (!loaded) continue;  // a bad reference: the next one takes its place
          held.push_back(std::move(loaded));
          const LoadedReference& ref = *held.back();
          t = std::chrono::steady_clock::now();
          std::vector<Match> m;
          if (hloc_matches) {
            std::optional<std::vector<Match>> hm;
            {
              std::lock_guard lock(hdf5_mutex);
              hm = hloc_matches->Read(it->second.name, ref_name, f.size(), ref.features.size());
            }
            if (!hm) throw std::runtime_error(options.hloc_matches.string() + ": no matches of " + HlocPairKey(it->second.name, ref_name));
            m = std::move(*hm);
          } else {
            m = MatchFeatures(f, ref.features, options.ratio);
          }
          matches += m.size();
          AddCorrespondences(camera, f, ref.camera, ref.cam_from_world, ref.features, ref.depth, m, corr, options.depth);
          matching_ms += since(t);
          views.push_back(&ref.view);
          ++used;
        }
        if (used == 0 && !first_bad.empty())
          throw std::runtime_error("none of its " + std::to_string(it->second.references->size()) + " retrieved references could be loaded; the first: " + first_bad);
        t = std::chrono::steady_clock::now();
        PoseSolverOptions solver = options.solver;
        solver.threshold_deg = AngularThresholdDeg(camera, options.threshold_px);
        const auto sol = EstimateQueryPose(corr, solver, options.verify, img, camera, views);
        pose_ms = since(t);
        if (sol) {
          inliers = sol->inliers.size();
          out.cam_from_world = sol->cam_from_world;
        } else {
          status = "no-pose";
        }
      }
    } catch (const std::exception& e) {
      status = std::string("error: ") + e.what();
      out.failed = true;
    }
    for (char& c : status)
      if (c == '\n' || c == '\r') c = ' ';  // one line per query
    out.log_line = name + " " + std::to_string(used) + " " + std::to_string(matches) + " " + std::to_string(corr.points_in_world.size()) +
                   " " + std::to_string(inliers) + " " + Fixed(since(t0), 1) + " " + Fixed(features_ms, 1) + " " + Fixed(references_ms, 1) +
                   " " + Fixed(matching_ms, 1) + " " + Fixed(pose_ms, 1) + " " + status;
    return out;
  };

  std::vector<const Loc360Sequence*> seqs = scene.Find(Loc360Kind::Query360);
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) seqs.push_back(s);
  std::vector<const Loc360Sequence*> chosen;  // every sequence of the run, before shard and resume
  for (const Loc360Sequence* seq : seqs)
    if ((options.cameras.empty() || std::find(options.cameras.begin(), options.cameras.end(), seq->camera) != options.cameras.end()) &&
        !seq->images.empty())
      chosen.push_back(seq);
  Job* job = options.job;
  const Shard shard = job ? job->options().shard : Shard{};
  const bool force = job ? job->options().force : true;
  QueryDriver driver(out_dir, shard, force);
  std::vector<std::pair<size_t, size_t>> todo;  // (sequence, image) of the queries this run localizes, in order
  LocalizeSummary summary;
  {
    size_t global = 0;  // the query's index in the run: the shard's unit
    std::vector<fs::path> outputs;
    for (const Loc360Sequence* seq : chosen) {
      // A symlinked folder inside --out may not lead out of it (host/jobs/job.h, CheckInsideFolder):
      // the sequence is refused by name, the others go on.
      const fs::path base = out_dir / seq->group / seq->name;
      try {
        for (const fs::path& f : {fs::path(base.string() + ".txt"), out_dir / "360loc" / seq->group / (seq->name + ".txt")})
          CheckInsideFolder(out_dir, f);
      } catch (const std::exception& e) {
        size_t n = 0;
        for (size_t i = 0; i < seq->images.size(); ++i) n += shard.Contains(global + i);
        if (job) {
          job->summary().items += n;
          job->Fail({base.string() + ".txt", e.what(), n});
        }
        summary.failed += n;
        global += seq->images.size();
        continue;
      }
      const size_t s = driver.Add(*seq, global);
      for (const fs::path& f : driver.sequence(s).outputs) outputs.push_back(f);
      for (size_t i = 0; i < seq->images.size(); ++i, ++global) {
        if (!shard.Contains(global)) continue;
        if (job) ++job->summary().items;
        if (driver.sequence(s).has(i)) {
          if (job) job->Skipped();
          continue;
        }
        if (!options.merge_only) todo.emplace_back(s, i);
      }
    }
    if (job) job->RemoveStaleTemps(outputs);
    for (size_t k = 0; k < todo.size(); ++k) summary.sequences += k == 0 || todo[k].first != todo[k - 1].first;
  }
  {
    // Pairs that name none of the queries to run would localize nothing and exit 0.
    size_t with_pairs = 0;
    for (const auto& [s, i] : todo) {
      const Loc360Sequence& seq = *driver.sequence(s).seq;
      with_pairs += pairs_by_key.count(PairsImageKey(seq.group + "/" + seq.name + "/" + seq.images[i]));
    }
    if (!todo.empty() && with_pairs == 0) {
      std::string files;
      for (const auto& p : options.pairs) files += (files.empty() ? "" : ", ") + p.string();
      throw std::runtime_error(files + ": none of the " + std::to_string(todo.size()) + " query images to localize is in the pairs (" +
                               std::to_string(pairs.queries.size()) + " queries there)");
    }
  }
  auto report_written = [&](const DriverSequence& ds) {
    if (options.on_sequence)
      options.on_sequence(ds.seq->group + "/" + ds.seq->name + ": " + std::to_string(ds.seq->images.size()) + " queries, " +
                          std::to_string(ds.localized()) + " localized, " + std::to_string(ds.failed()) + " failed");
  };
  // Sequences already complete in the journals (every shard done, the outputs not yet written).
  for (size_t s = 0; s < driver.size(); ++s)
    if (driver.WriteIfComplete(s)) report_written(driver.sequence(s));

  std::atomic<size_t> next = 0, done = 0;
  std::mutex summary_mutex;
  auto worker = [&] {
    for (size_t k; (k = next++) < todo.size();) {
      const auto [s, i] = todo[k];
      const Loc360Sequence* seq = driver.sequence(s).seq;
      QueryRecord record = localize_query(seq, seq->images[i]);
      const bool failed = record.failed;
      const std::string reason = record.log_line;
      {
        std::lock_guard lock(summary_mutex);
        ++summary.queries;
        summary.localized += record.cam_from_world.has_value();
        summary.failed += failed;
      }
      try {
        if (driver.Record(s, i, std::move(record))) report_written(driver.sequence(s));
      } catch (const std::exception& e) {  // a journal or an output that cannot be written
        if (job) job->Fail({driver.sequence(s).outputs[2], e.what()});
        std::lock_guard lock(summary_mutex);
        ++summary.failed;
        continue;
      }
      if (job) {
        if (!failed) job->Written();
        else job->Fail({seq->image_dir / seq->images[i], reason.substr(reason.find(" error: ") + 8)});
        job->Progress(++done, todo.size());
      }
    }
  };
  const size_t threads = std::min(todo.size(), size_t(options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency())));
  {
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
  }
  // Queries of other shards: their journals may have been completed while this one ran (the last
  // shard to end writes the sequence's outputs); what is still missing is reported on --merge.
  for (size_t s = 0; s < driver.size(); ++s) {
    if (driver.sequence(s).written) continue;
    driver.Reload(s);
    if (driver.WriteIfComplete(s)) {
      report_written(driver.sequence(s));
    } else if (options.merge_only && job) {
      const DriverSequence& ds = driver.sequence(s);
      job->Fail({ds.outputs[2], std::to_string(ds.missing()) + " of its queries are in no shard's journal yet (run the missing shards, "
                                "or localize without --merge to run them here)", ds.missing()});
    }
  }
  summary.bad_references = bad_references;
  if (job)
    for (const auto& [image, bad] : bad_references)
      job->Fail({image, "left out of the " + std::to_string(bad.queries) + " " + (bad.queries == 1 ? "query" : "queries") +
                            " that retrieved it: " + bad.reason + " (fix it, then rerun with --force)", 0});
  summary.skipped = 0;
  for (size_t s = 0; s < driver.size(); ++s) summary.skipped += driver.sequence(s).was_done;
  summary.threads = std::max<size_t>(threads, 1);
  summary.cache = cache.stats();
  summary.cache_budget = cache.budget();
  // Per camera, over the queries of this shard whose records are known (this run's, the journals',
  // the logs of sequences written before).
  {
    size_t global = 0;
    for (size_t s = 0; s < driver.size(); ++s) {
      const DriverSequence& ds = driver.sequence(s);
      CameraSummary& c = summary.cameras[ds.seq->camera];
      const std::vector<std::string> logged = ds.WrittenLogLines();
      for (size_t i = 0; i < ds.seq->images.size(); ++i, ++global) {
        if (!shard.Contains(global)) continue;
        const std::string* line = ds.records[i] ? &ds.records[i]->log_line : (i < logged.size() ? &logged[i] : nullptr);
        if (line) c.Add(ds.seq->images[i], *line);
      }
    }
  }
  if (!options.hloc_results.empty()) {
    PoseList all;
    for (const Loc360Sequence* seq : chosen) {
      const fs::path file = out_dir / seq->group / (seq->name + ".txt");
      if (!fs::is_regular_file(file)) continue;  // another shard's, not written yet
      for (NamedPose& p : ReadPoses(file, PoseFormat::Hloc)) all.push_back({seq->group + "/" + seq->name + "/image/" + p.name, p.pose});
    }
    if (options.hloc_results.has_parent_path()) fs::create_directories(options.hloc_results.parent_path());
    WritePoses(options.hloc_results, all, PoseFormat::Hloc);
  }
  return summary;
}

}  // namespace vircam
