#include "host/dataset/pairs.h"

#include <fstream>
#include <set>
#include <span>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "host/io/atomic_file.h"

namespace vircam {
namespace {

std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

}  // namespace

void RetrievalPairs::Append(const RetrievalPairs& other) {
  for (const std::string& q : other.queries) {
    auto [it, inserted] = references.try_emplace(q);
    if (inserted) queries.push_back(q);
    for (const std::string& r : other.references.at(q)) it->second.push_back(r);
    if (auto o = other.origins.find(q); o != other.origins.end())
      for (const std::string& w : o->second) origins[q].push_back(w);
  }
}

RetrievalPairs PairsFromText(std::string_view text, std::string_view origin) {
  RetrievalPairs pairs;
  std::set<std::pair<std::string, std::string>> seen;
  size_t line_no = 0;
  while (!text.empty()) {
    const size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const auto f = Fields(line);
    if (f.empty() || f[0].front() == '#') continue;
    const std::string where = std::string(origin) + ":" + std::to_string(line_no) + ": ";
    if (f.size() != 2)
      throw std::runtime_error(where + "expected 2 fields (query reference), got " + std::to_string(f.size()));
    // A carriage return inside a line (old Mac line ends, a broken file) would end up in a name.
    if (line.find('\r') != std::string_view::npos) throw std::runtime_error(where + "a carriage return inside the line");
    std::string q(f[0]), r(f[1]);
    if (!seen.emplace(q, r).second) throw std::runtime_error(where + "duplicate pair " + q + " " + r);
    auto [it, inserted] = pairs.references.try_emplace(q);
    if (inserted) pairs.queries.push_back(q);
    it->second.push_back(std::move(r));
    pairs.origins[q].push_back(std::string(origin) + ":" + std::to_string(line_no));
  }
  return pairs;
}

RetrievalPairs ReadPairs(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open pairs file");
  std::stringstream ss;
  ss << in.rdbuf();
  return PairsFromText(ss.str(), path.string());
}

std::string PairsToText(const RetrievalPairs& pairs) {
  std::string out;
  // What PairsFromText reads back: a '#' only starts a comment as a line's first field.
  auto check = [](const std::string& n, bool query) {
    if (n.empty() || n.find_first_of(" \t\r\n") != std::string::npos || (query && n.front() == '#'))
      throw std::invalid_argument("pairs: name \"" + n + "\" is empty, has whitespace or is a query starting with '#'");
  };
  for (const std::string& q : pairs.queries) {
    check(q, true);
    for (const std::string& r : pairs.references.at(q)) {
      check(r, false);
      out += q + " " + r + "\n";
    }
  }
  return out;
}

void WritePairs(const std::filesystem::path& path, const RetrievalPairs& pairs) {
  const std::string text = PairsToText(pairs);
  WriteFileAtomic(path, std::as_bytes(std::span(text.data(), text.size())));
}

std::string PairsImageKey(std::string_view name) {
  std::string s(name);
  for (char& c : s)
    if (c == '\\') c = '/';
  while (s.rfind("./", 0) == 0) s.erase(0, 2);
  const size_t slash = s.rfind('/');
  if (slash != std::string::npos) {
    const size_t start = slash >= 5 ? slash - 5 : std::string::npos;
    if (start != std::string::npos && s.compare(start, 6, "image/") == 0 && (start == 0 || s[start - 1] == '/'))
      s.erase(start, 6);
  }
  return s;
}

}  // namespace vircam
