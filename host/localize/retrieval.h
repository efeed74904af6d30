#pragma once
// Built-in image retrieval for self-contained runs (issue 7): VLAD over RootSIFT with a codebook
// learnt from the scene's references, in the paper's three modes, written as hloc pairs (pairs.h).
//
//   codebook   k-means (k-means++ seeding, then Lloyd iterations) over RootSIFT descriptors of the
//              reference panoramas (a seeded subsample of at most `max_samples`); every random
//              choice comes from `seed` through a fixed generator (splitmix64), so the same seed and
//              images give the same codebook bit for bit. An empty cluster is re-seeded with the
//              descriptor farthest from its centre.
//   VLAD       (Jégou et al. 2010) the sum of residuals to the nearest centre, per centre; then the
//              signed square root of each component (Jégou et al. 2012), intra-normalisation (each
//              centre's block to unit L2, Arandjelović & Zisserman 2013) and a global L2; zero for
//              an image without descriptors. Similarity = dot product (cosine), in [-1, 1].
//   modes      plain  the query image as is against the reference panoramas as they are.
//              vc1    the query painted onto the sphere first (Ψ⁻¹: an equirect of `sphere_width`
//                     with the query's field of view filled at identity rotation, as `vircam vc1`
//                     makes it); features only where the query sees (its mask, eroded so no
//                     keypoint sits on the boundary).
//              vc2    each reference described by its group: the panorama itself and its virtual
//                     views (as `vircam vc2`: cube faces of sphere_width / 4 pixels, 90°, and
//                     `vc2_yaws` views of each non-360 query camera of the run at evenly spaced
//                     yaws, pitch 0); a query (as is) scores a reference by the maximum similarity
//                     over the group, so the top-k are distinct references.
//              Ties rank the reference that comes first (mapping order) first.
// Memory: the references' features are held until the codebook is built (about 1.5 MB per
// reference at 3000 features), then one VLAD (clusters × 128 floats) per reference and view.
// Query names in the pairs are `<group>/<sequence>/image/<file>`, references
// `mapping/<sequence>/image/<file>`, each query's references best first.
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "host/dataset/loc360.h"
#include "host/dataset/pairs.h"
#include "host/localize/features.h"

namespace vircam {

class Remapper;

struct KMeansOptions {
  int clusters = 64;
  int iterations = 25;
  size_t max_samples = 100000;  // descriptors drawn (without replacement) when there are more
  uint64_t seed = 0;
  void Check() const;           // throws std::invalid_argument
};

struct VladCodebook {
  int clusters = 0;
  int dim = 128;
  std::vector<float> centres;  // clusters rows of dim floats
  const float* centre(int k) const { return centres.data() + size_t(k) * size_t(dim); }
};

// Throws std::invalid_argument when there are fewer descriptors than clusters.
VladCodebook TrainVladCodebook(std::span<const Features* const> features, const KMeansOptions& options);
// Index of the nearest centre (L2) of each descriptor.
std::vector<int> AssignToCentres(const Features& features, const VladCodebook& codebook);
// clusters * dim floats, unit L2 (or all zero).
std::vector<float> VladDescriptor(const Features& features, const VladCodebook& codebook);
double VladSimilarity(std::span<const float> a, std::span<const float> b);

enum class RetrievalMode { Plain, Vc1, Vc2 };
std::string_view RetrievalModeName(RetrievalMode mode);              // "plain", "vc1", "vc2"
std::optional<RetrievalMode> RetrievalModeFromName(std::string_view name);

struct RetrievalOptions {
  RetrievalMode mode = RetrievalMode::Plain;
  std::vector<std::string> cameras;  // query cameras; empty: all
  int top_k = 10;
  FeatureOptions features = {.max_width = 1024, .max_features = 3000, .root_sift = true};
  KMeansOptions kmeans;
  int sphere_width = 1024;           // vc1's equirect (width x width/2); vc2's cube faces are width/4
  int vc2_cube_faces = 6;            // 6, or 5 without the bottom face
  int vc2_yaws = 4;                  // views per non-360 query camera and reference (0: cube faces only)
  std::function<void(const std::string&)> on_progress;
  void Check() const;                // throws std::invalid_argument
};

// The top-k references of every query image of the scene (query_360/ and query_<camera>/, limited
// to `cameras`). vc1 and vc2 remap on `remapper` (std::invalid_argument when it is null). Throws
// std::runtime_error for an unreadable image (naming it) and std::invalid_argument for a scene
// without mapping images or queries, or an unknown camera.
RetrievalPairs RetrieveScene(const Loc360Scene& scene, const RetrievalOptions& options, Remapper* remapper);

// The query sequences retrieval ranks for: those with images, query_360/ then query_<camera>/,
// limited to `cameras` (empty: all). std::invalid_argument when there are none.
std::vector<const Loc360Sequence*> RetrievalQuerySequences(const Loc360Scene& scene, const std::vector<std::string>& cameras);

}  // namespace vircam
