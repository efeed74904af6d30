#pragma once
// Retrieval from imported global descriptors (issue 17): hloc's NetVLAD / OpenIBL / EigenPlaces
// outputs (hloc_import.h, ReadHlocGlobalDescriptors) ranked into hloc pairs, in the paper's three
// modes, for `vircam retrieve --global-descriptors` (docs/cli.md, docs/formats.md).
//
//   plain  each query image's descriptor (its name `<group>/<seq>/image/<file>`, as hloc names it
//          when run on the scene root) against each reference panorama's (`mapping/<seq>/image/<file>`).
//   vc1    the query's descriptor comes from its VC1 equirect (hloc run on `vircam vc1`'s output
//          folder: `<group>/<seq>/image/<stem>.<ext>`; matched by name without extension, and a
//          stored image_size that is not 2:1 is an error: that is the crop, not its sphere).
//   vc2    each reference is scored by the max over its group: the views `vircam vc2` listed for it
//          in vc2_index.json (hloc run on vc2's output folder: names as the index's `view`), and
//          the panorama itself where its descriptor is in the files too.
// Similarity is the dot product (as hloc's pairs_from_retrieval.py); ties rank the reference that
// comes first (mapping order) first. Names are compared by PairsImageKey (an `image/` folder before
// the file is optional), then without the extension where that is unique.
// Errors (std::runtime_error): an image with no descriptor (the first one named, with the files
// and the rule), a vc2 index entry that names no mapping image, a reference with no view.
#include <filesystem>
#include <string>
#include <vector>

#include "host/dataset/loc360.h"
#include "host/dataset/pairs.h"
#include "host/localize/retrieval.h"

namespace vircam {

struct GlobalRetrievalOptions {
  RetrievalMode mode = RetrievalMode::Plain;
  std::vector<std::string> cameras;                // query cameras; empty: all
  int top_k = 10;
  std::vector<std::filesystem::path> descriptors;  // hloc global-descriptor files (names unique across them)
  std::filesystem::path vc2_index;                 // vc2: `vircam vc2`'s DIR/vc2_index.json
  void Check() const;                              // throws std::invalid_argument
};

RetrievalPairs RetrieveWithGlobalDescriptors(const Loc360Scene& scene, const GlobalRetrievalOptions& options);

}  // namespace vircam
