#include "host/localize/global_retrieval.h"

#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "host/localize/hloc_import.h"

namespace vircam {
namespace {

namespace fs = std::filesystem;

std::string WithoutExtension(const std::string& key) {
  const size_t slash = key.rfind('/');
  const size_t dot = key.rfind('.');
  return dot != std::string::npos && (slash == std::string::npos || dot > slash) ? key.substr(0, dot) : key;
}

// Descriptor rows by name key, and by key without extension where that is unique.
class NameIndex {
 public:
  explicit NameIndex(const HlocGlobalDescriptors& d) {
    for (size_t i = 0; i < d.names.size(); ++i) {
      const std::string key = PairsImageKey(d.names[i]);
      exact_.emplace(key, i);
      auto [it, inserted] = stem_.emplace(WithoutExtension(key), i);
      if (!inserted) it->second = kAmbiguous;
    }
  }
  std::optional<size_t> Find(const std::string& name, bool exact_first) const {
    const std::string key = PairsImageKey(name);
    if (exact_first)
      if (auto it = exact_.find(key); it != exact_.end()) return it->second;
    if (auto it = stem_.find(WithoutExtension(key)); it != stem_.end() && it->second != kAmbiguous) return it->second;
    return std::nullopt;
  }

 private:
  static constexpr size_t kAmbiguous = std::numeric_limits<size_t>::max();
  std::map<std::string, size_t> exact_, stem_;
};

std::string FileList(const std::vector<fs::path>& files) {
  std::string s;
  for (const fs::path& f : files) s += (s.empty() ? "" : ", ") + f.string();
  return s;
}

double Dot(const float* a, const float* b, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += double(a[i]) * double(b[i]);
  return s;
}

}  // namespace

void GlobalRetrievalOptions::Check() const {
  if (top_k < 1) throw std::invalid_argument("retrieval: top-k must be >= 1");
  if (descriptors.empty()) throw std::invalid_argument("retrieval: give at least one global-descriptor file");
  if (mode == RetrievalMode::Vc2 && vc2_index.empty())
    throw std::invalid_argument("retrieval: vc2 with imported descriptors needs vircam vc2's vc2_index.json (--vc2-index)");
  if (mode != RetrievalMode::Vc2 && !vc2_index.empty()) throw std::invalid_argument("retrieval: --vc2-index is for --mode vc2 only");
}

RetrievalPairs RetrieveWithGlobalDescriptors(const Loc360Scene& scene, const GlobalRetrievalOptions& options) {
  options.Check();
  for (const std::string& c : options.cameras)
    if (c != "360" && !scene.cameras.count(c))
      throw std::invalid_argument("retrieval: no camera " + c + ": " + scene.MissingCameraReason(c));
  const HlocGlobalDescriptors desc = ReadHlocGlobalDescriptors(options.descriptors);
  if (desc.names.empty()) throw std::runtime_error(FileList(options.descriptors) + ": no global_descriptor dataset in any image group");
  const NameIndex index(desc);
  const std::string files = FileList(options.descriptors);
  auto missing = [&](const std::string& what, const std::string& name, const std::string& rule) {
    return std::runtime_error(files + ": no global_descriptor for " + what + " " + name + " (" + rule +
                              "; hloc names images by their path below the image_dir it ran on)");
  };

  struct Ref {
    std::string name;           // mapping/<seq>/image/<file>
    std::vector<size_t> group;  // descriptor rows
  };
  std::vector<Ref> refs;
  std::map<std::string, size_t> ref_by_key;
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Mapping))
    for (const std::string& img : seq->images) {
      ref_by_key[PairsImageKey(seq->group + "/" + seq->name + "/image/" + img)] = refs.size();
      refs.push_back({seq->group + "/" + seq->name + "/image/" + img, {}});
    }
  if (refs.empty()) throw std::invalid_argument("retrieval: no mapping images in " + (scene.root / "mapping").string());

  for (Ref& r : refs) {
    if (auto row = index.Find(r.name, true)) r.group.push_back(*row);
    else if (options.mode != RetrievalMode::Vc2) throw missing("reference", r.name, "run hloc's extractor on the scene root");
  }
  if (options.mode == RetrievalMode::Vc2) {
    std::ifstream in(options.vc2_index, std::ios::binary);
    if (!in) throw std::runtime_error(options.vc2_index.string() + ": cannot open the vc2 index");
    std::stringstream text;
    text << in.rdbuf();
    nlohmann::json doc;
    try {
      doc = nlohmann::json::parse(text.str());
    } catch (const std::exception& e) {
      throw std::runtime_error(options.vc2_index.string() + ": not JSON: " + e.what());
    }
    if (!doc.is_object() || !doc.contains("views") || !doc["views"].is_array())
      throw std::runtime_error(options.vc2_index.string() + ": expected {\"views\": [{\"view\": ..., \"reference\": ...}, ...]} (vircam vc2's index)");
    for (size_t i = 0; i < doc["views"].size(); ++i) {
      const auto& v = doc["views"][i];
      if (!v.is_object() || !v.contains("view") || !v["view"].is_string() || !v.contains("reference") || !v["reference"].is_string())
        throw std::runtime_error(options.vc2_index.string() + ": views[" + std::to_string(i) + "]: expected strings view and reference");
      const std::string view = v["view"], reference = v["reference"];
      auto r = ref_by_key.find(PairsImageKey(reference));
      if (r == ref_by_key.end())
        throw std::runtime_error(options.vc2_index.string() + ": views[" + std::to_string(i) + "]: reference " + reference +
                                 " is no mapping image of " + scene.root.string() + " (an index of another scene?)");
      auto row = index.Find(view, true);
      if (!row) throw missing("vc2 view", view, "run hloc's extractor on vircam vc2's output folder");
      refs[r->second].group.push_back(*row);
    }
    for (const Ref& r : refs)
      if (r.group.empty())
        throw std::runtime_error(options.vc2_index.string() + ": no view of reference " + r.name + " and no descriptor of it in " + files);
  }

  const std::vector<const Loc360Sequence*> queries = RetrievalQuerySequences(scene, options.cameras);

  RetrievalPairs pairs;
  for (const Loc360Sequence* seq : queries)
    for (const std::string& name : seq->images) {
      const std::string qname = seq->group + "/" + seq->name + "/image/" + name;
      const bool vc1 = options.mode == RetrievalMode::Vc1;
      const auto row = index.Find(qname, !vc1);
      if (!row)
        throw missing(vc1 ? "the VC1 sphere of query" : "query", qname,
                      vc1 ? "run hloc's extractor on vircam vc1's output folder" : "run hloc's extractor on the scene root");
      if (vc1 && desc.image_sizes[*row] && (*desc.image_sizes[*row])[0] != 2 * (*desc.image_sizes[*row])[1])
        throw std::runtime_error(desc.files[*row].string() + ": " + desc.names[*row] + "/image_size: " +
                                 std::to_string((*desc.image_sizes[*row])[0]) + "x" + std::to_string((*desc.image_sizes[*row])[1]) +
                                 ", expected a 2:1 equirect (vc1 needs the descriptors of vircam vc1's spheres, not of the query images)");
      std::vector<std::pair<double, size_t>> scored;
      scored.reserve(refs.size());
      for (size_t i = 0; i < refs.size(); ++i) {
        double best = -std::numeric_limits<double>::infinity();
        for (size_t g : refs[i].group) best = std::max(best, Dot(desc.row(*row), desc.row(g), desc.dim));
        scored.emplace_back(best, i);
      }
      const size_t k = std::min(size_t(options.top_k), scored.size());
      std::partial_sort(scored.begin(), scored.begin() + std::ptrdiff_t(k), scored.end(),
                        [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
      pairs.queries.push_back(qname);
      auto& out = pairs.references[qname];
      for (size_t j = 0; j < k; ++j) out.push_back(refs[scored[j].second].name);
    }
  return pairs;
}

}  // namespace vircam
