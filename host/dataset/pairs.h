#pragma once
// Image retrieval pairs in hloc's form (docs/formats.md): one `query reference` pair per line,
// each query's references ranked best first, in file order. Names are the images' paths relative
// to the scene root as hloc spells them, e.g.
//   query_pinhole/daytime_pinhole_1/image/00012.jpg mapping/daytime_360_0/image/00340.jpg
// Blank lines and lines starting with '#' are skipped; fields are separated by spaces or tabs; a
// carriage return is taken only as a line's last character (CRLF).
// Errors (std::runtime_error "pairs.txt:7: expected 2 fields (query reference), got 3") name the
// file and line; a pair listed twice is an error (it would count twice in Precision@k).
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace vircam {

struct RetrievalPairs {
  std::vector<std::string> queries;                            // in order of first appearance
  std::map<std::string, std::vector<std::string>> references;  // query -> its references, ranked
  std::map<std::string, std::vector<std::string>> origins;     // "file:line" of each of those pairs (read ones)

  // Adds the pairs of `other` after this one's (a query in both keeps this one's first).
  void Append(const RetrievalPairs& other);
};

RetrievalPairs ReadPairs(const std::filesystem::path& path);
RetrievalPairs PairsFromText(std::string_view text, std::string_view origin);
std::string PairsToText(const RetrievalPairs& pairs);
// Atomic (host/io/atomic_file.h). Names must be non-empty and free of whitespace (std::invalid_argument).
void WritePairs(const std::filesystem::path& path, const RetrievalPairs& pairs);

// The key by which vircam matches a name in a pairs file to a sequence's image: the path with
// backslashes made '/', a leading "./" dropped, and an "image/" folder just before the file name
// dropped, so "query_360/daytime_360_1/image/a.jpg" and "query_360/daytime_360_1/a.jpg" match.
std::string PairsImageKey(std::string_view name);

}  // namespace vircam
