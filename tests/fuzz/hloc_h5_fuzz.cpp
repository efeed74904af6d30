// hloc's HDF5 features and matches files (host/localize/hloc_import.h). Structure-aware: the input
// describes up to six datasets (path, type, shape, contents) that the harness writes into a real
// HDF5 file with HDF5's own writer, so the fuzzing reaches vircam's shape, type and index checks
// rather than spending itself on libhdf5's file-format parser (not vircam's code). Shapes may be
// huge: such datasets are chunked and left unwritten (read back as fill values), as a file from a
// stranger can declare them.
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/localize/hloc_import.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

hid_t PickType(vircam::fuzz::Bytes& in) {
  switch (int(in.Integer(0, 7))) {
    case 0: return H5T_NATIVE_FLOAT;
    case 1: return H5T_NATIVE_DOUBLE;
    case 2: return H5T_NATIVE_INT8;
    case 3: return H5T_NATIVE_INT32;
    case 4: return H5T_NATIVE_LLONG;
    case 5: return H5T_NATIVE_UINT64;
    case 6: return H5T_NATIVE_UINT16;
    default: return H5T_C_S1;  // not numbers
  }
}

void AddDataset(hid_t file, vircam::fuzz::Bytes& in) {
  static const char* const kPaths[] = {"q.jpg/keypoints", "q.jpg/descriptors", "r.jpg/keypoints", "r.jpg/descriptors",
                                       "q.jpg/r.jpg/matches0", "r.jpg/q.jpg/matches0", "q.jpg_r.jpg/matches0", "q.jpg"};
  const std::string path = in.Bool() ? kPaths[int(in.Integer(0, 7))] : in.String(24);
  const hid_t type = PickType(in);
  const int rank = int(in.Integer(0, 5));
  std::vector<hsize_t> dims(static_cast<size_t>(rank)), chunk(static_cast<size_t>(rank));
  double elements = 1;
  for (int i = 0; i < rank; ++i) {
    dims[size_t(i)] = in.Bool() ? in.Integer(0, 8) : in.Integer(0, UINT32_MAX);
    chunk[size_t(i)] = std::max<hsize_t>(1, std::min<hsize_t>(dims[size_t(i)], 16));
    elements *= double(dims[size_t(i)]);
  }
  const hid_t space = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims.data(), nullptr);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  const bool small = elements <= 4096;
  if (!small) H5Pset_chunk(dcpl, rank, chunk.data());
  const hid_t d = H5Dcreate2(file, path.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT);
  if (d >= 0 && small && elements > 0) {
    std::vector<uint8_t> bytes(size_t(elements) * H5Tget_size(type));
    in.Fill(bytes);
    H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
  }
  if (d >= 0) H5Dclose(d);
  H5Pclose(dcpl);
  H5Pclose(lcpl);
  H5Sclose(space);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vircam;
  fuzz::Bytes in(data, size);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string path = (fuzz::TempDir() / "input.h5").string();
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) return 0;
  const int datasets = int(in.Integer(0, 6));
  for (int i = 0; i < datasets; ++i) AddDataset(file, in);
  H5Fclose(file);

  size_t nq = size_t(in.Integer(0, 16)), nr = size_t(in.Integer(0, 16));
  fuzz::Try([&] {
    const HlocFeatureFile features(path);
    if (auto q = features.Read("q.jpg")) nq = q->keypoints.size();
    if (auto r = features.Read("r.jpg")) nr = r->keypoints.size();
  });
  fuzz::Try([&] { HlocMatchFile(path).Read("q.jpg", "r.jpg", nq, nr); });
  return 0;
}
