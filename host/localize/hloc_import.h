#pragma once
// hloc's HDF5 features and matches files (issue 7), so learned features made elsewhere
// (SuperPoint, DISK, LightGlue, ...) drive `vircam localize --features F.h5 --matches M.h5`.
//
// Features file (hloc's extract_features): one group per image, its path the image's name (names
// with '/' are nested groups), holding
//   keypoints    N x 2, x y, float (float16 when hloc wrote `as_half`); hloc's pixel convention
//                puts pixel centres at integers (extract_features.py rescales with
//                (kp + .5) * scale - .5; triangulation.py and localize_sfm.py add 0.5 for COLMAP),
//                so vircam's (0,0)-corner keypoint is hloc's + 0.5 (docs/conventions.md)
//   descriptors  D x N float (transposed: one column per keypoint; optional here)
//   scores       N float (optional; checked, not used)
//   image_size   2 ints, width height of the image hloc read (optional; ImageSize)
// Matches file (hloc's match_features): one group per pair, named as hloc's names_to_pair:
// `a/b` with every '/' inside a and b made '-' (so "q-img.jpg/mapping-seq-img.jpg", a group in a
// group), or the older `a_b` (same replacement, '_' between); either order (a pair stored as
// (reference, query) is read with its roles swapped). In it
//   matches0          N_a ints (int16 from match_features.py): the index into b's keypoints of
//                     a's keypoint i, or -1
//   matching_scores0  N_a floats (optional; not used)
// Errors are std::runtime_error naming the file, the dataset and what was expected (a wrong shape
// or type, a group where a dataset belongs, a missing dataset, an index out of range, a file that
// is not HDF5).
#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/localize/features.h"

namespace vircam {

// The group names hloc uses for the pair (a, b): names_to_pair and names_to_pair_old.
std::string HlocPairKey(const std::string& a, const std::string& b);
std::string HlocPairKeyOld(const std::string& a, const std::string& b);

class HlocFeatureFile {
 public:
  explicit HlocFeatureFile(const std::filesystem::path& path);  // throws if it cannot be opened
  ~HlocFeatureFile();
  HlocFeatureFile(HlocFeatureFile&&) noexcept;
  HlocFeatureFile& operator=(HlocFeatureFile&&) noexcept;
  const std::filesystem::path& path() const;

  // The image's keypoints in vircam's convention (and descriptors, if stored); nullopt when the
  // file has no group `name`.
  std::optional<Features> Read(const std::string& name) const;
  // The image's `image_size` (width, height of the image hloc read), when the file stores it.
  std::optional<std::array<int, 2>> ImageSize(const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class HlocMatchFile {
 public:
  explicit HlocMatchFile(const std::filesystem::path& path);
  ~HlocMatchFile();
  HlocMatchFile(HlocMatchFile&&) noexcept;
  HlocMatchFile& operator=(HlocMatchFile&&) noexcept;
  const std::filesystem::path& path() const;

  // The matches of (query, reference), ordered by query index; nullopt when the file has the pair
  // in none of its forms. Indices are checked against the keypoint counts.
  std::optional<std::vector<Match>> Read(const std::string& query, const std::string& reference, size_t query_keypoints,
                                         size_t reference_keypoints) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// hloc's global descriptors (extract_features with a global configuration: netvlad, openibl,
// eigenplaces, ...; pairs_from_retrieval.py's get_descriptors reads them): in each image's group a
// dataset `global_descriptor` of D floats (float16 when written `as_half`), compared by dot product.
struct HlocGlobalDescriptors {
  int dim = 0;
  std::vector<std::string> names;                              // the images' group paths
  std::vector<std::filesystem::path> files;                    // the file of each name
  std::vector<std::optional<std::array<int, 2>>> image_sizes;  // image_size (width, height), if stored
  std::vector<float> data;                                     // names.size() rows of dim floats
  const float* row(size_t i) const { return data.data() + i * size_t(dim); }
};
// Every `global_descriptor` in the files. Names must be unique across the files (as hloc assumes
// of its db_descriptors) and every vector the same length; errors name the file, the dataset and
// what was expected.
HlocGlobalDescriptors ReadHlocGlobalDescriptors(const std::vector<std::filesystem::path>& files);

}  // namespace vircam
