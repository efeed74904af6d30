#include "host/localize/hloc_import.h"

#include <algorithm>
#include <stdexcept>

#include <hdf5.h>

namespace vircam {
namespace {

namespace fs = std::filesystem;

// One owner per HDF5 id.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

std::string Replace(std::string s, char from, char to) {
  std::replace(s.begin(), s.end(), from, to);
  return s;
}

// True when every group on the way to `path` and the last link exist (H5Lexists fails, rather
// than saying no, on a path through a missing group).
bool PathExists(hid_t file, const std::string& path) {
  size_t start = 0;
  while (start <= path.size()) {
    const size_t slash = path.find('/', start);
    const std::string prefix = path.substr(0, slash == std::string::npos ? path.size() : slash);
    if (!prefix.empty() && H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
  return true;
}

struct Array {
  std::vector<hsize_t> dims;
  size_t count() const {
    size_t n = 1;
    for (hsize_t d : dims) n *= size_t(d);
    return n;
  }
};

// The whole dataset `path` converted to `mem_type` (HDF5 converts float16, doubles, int16, ...).
template <class T>
std::vector<T> ReadDataset(hid_t file, const fs::path& file_path, const std::string& path, hid_t mem_type, Array& shape) {
  const std::string where = file_path.string() + ": " + path;
  Id d(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) throw std::runtime_error(where + ": not a dataset");
  Id type(H5Dget_type(d.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) throw std::runtime_error(where + ": not numbers");
  Id space(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 4) throw std::runtime_error(where + ": unreadable shape");
  shape.dims.assign(size_t(rank), 0);
  H5Sget_simple_extent_dims(space.get(), shape.dims.data(), nullptr);
  std::vector<T> out(shape.count());
  if (!out.empty() && H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw std::runtime_error(where + ": cannot be read as " + (cls == H5T_FLOAT ? "float" : "int"));
  return out;
}

hid_t OpenFile(const fs::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by our exceptions, not printed
  if (!fs::is_regular_file(path)) throw std::runtime_error(path.string() + ": no such file");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(path.string() + ": not an HDF5 file (or unreadable)");
  return f;
}

std::string Shape(const Array& a) {
  std::string s;
  for (hsize_t d : a.dims) {
    if (!s.empty()) s += 'x';
    s += std::to_string(d);
  }
  return s.empty() ? "scalar" : s;
}

}  // namespace

std::string HlocPairKey(const std::string& a, const std::string& b) { return Replace(a, '/', '-') + "/" + Replace(b, '/', '-'); }
std::string HlocPairKeyOld(const std::string& a, const std::string& b) { return Replace(a, '/', '-') + "_" + Replace(b, '/', '-'); }

struct HlocFeatureFile::Impl {
  fs::path path;
  Id file;
};

HlocFeatureFile::HlocFeatureFile(const fs::path& path) : impl_(new Impl{path, Id(OpenFile(path), H5Fclose)}) {}
HlocFeatureFile::~HlocFeatureFile() = default;
HlocFeatureFile::HlocFeatureFile(HlocFeatureFile&&) noexcept = default;
HlocFeatureFile& HlocFeatureFile::operator=(HlocFeatureFile&&) noexcept = default;
const fs::path& HlocFeatureFile::path() const { return impl_->path; }

std::optional<Features> HlocFeatureFile::Read(const std::string& name) const {
  const hid_t f = impl_->file.get();
  if (!PathExists(f, name)) return std::nullopt;
  const std::string kp_path = name + "/keypoints";
  if (!PathExists(f, kp_path)) throw std::runtime_error(impl_->path.string() + ": " + name + ": no keypoints dataset");
  Array shape;
  const std::vector<float> kp = ReadDataset<float>(f, impl_->path, kp_path, H5T_NATIVE_FLOAT, shape);
  if (shape.dims.size() != 2 || shape.dims[1] != 2)
    throw std::runtime_error(impl_->path.string() + ": " + kp_path + ": shape " + Shape(shape) + ", expected N x 2");
  Features out;
  const size_t n = size_t(shape.dims[0]);
  out.keypoints.reserve(n);
  for (size_t i = 0; i < n; ++i) out.keypoints.emplace_back(double(kp[2 * i]) + 0.5, double(kp[2 * i + 1]) + 0.5);
  const std::string desc_path = name + "/descriptors";
  if (PathExists(f, desc_path)) {
    Array ds;
    const std::vector<float> d = ReadDataset<float>(f, impl_->path, desc_path, H5T_NATIVE_FLOAT, ds);
    if (ds.dims.size() != 2 || ds.dims[1] != n)
      throw std::runtime_error(impl_->path.string() + ": " + desc_path + ": shape " + Shape(ds) + ", expected D x " + std::to_string(n));
    out.dim = int(ds.dims[0]);
    out.descriptors.resize(d.size());
    for (size_t i = 0; i < n; ++i)  // D x N -> N rows of D
      for (size_t j = 0; j < size_t(out.dim); ++j) out.descriptors[i * size_t(out.dim) + j] = d[j * n + i];
  } else {
    out.dim = 0;
  }
  return out;
}

struct HlocMatchFile::Impl {
  fs::path path;
  Id file;
};

HlocMatchFile::HlocMatchFile(const fs::path& path) : impl_(new Impl{path, Id(OpenFile(path), H5Fclose)}) {}
HlocMatchFile::~HlocMatchFile() = default;
HlocMatchFile::HlocMatchFile(HlocMatchFile&&) noexcept = default;
HlocMatchFile& HlocMatchFile::operator=(HlocMatchFile&&) noexcept = default;
const fs::path& HlocMatchFile::path() const { return impl_->path; }

std::optional<std::vector<Match>> HlocMatchFile::Read(const std::string& query, const std::string& reference, size_t query_keypoints,
                                                      size_t reference_keypoints) const {
  const hid_t f = impl_->file.get();
  // hloc's own lookup order (find_pair): new form both ways, then the old form both ways.
  const std::pair<std::string, bool> candidates[] = {{HlocPairKey(query, reference), false},
                                                     {HlocPairKey(reference, query), true},
                                                     {HlocPairKeyOld(query, reference), false},
                                                     {HlocPairKeyOld(reference, query), true}};
  for (const auto& [key, reversed] : candidates) {
    if (!PathExists(f, key)) continue;
    const std::string path = key + "/matches0";
    if (!PathExists(f, path)) throw std::runtime_error(impl_->path.string() + ": " + key + ": no matches0 dataset");
    Array shape;
    const std::vector<long long> m = ReadDataset<long long>(f, impl_->path, path, H5T_NATIVE_LLONG, shape);
    const size_t from_count = reversed ? reference_keypoints : query_keypoints;
    const size_t to_count = reversed ? query_keypoints : reference_keypoints;
    if (shape.dims.size() != 1 || m.size() != from_count)
      throw std::runtime_error(impl_->path.string() + ": " + path + ": shape " + Shape(shape) + ", expected " + std::to_string(from_count) +
                               " (the keypoints of " + (reversed ? reference : query) + ")");
    std::vector<Match> out;
    for (size_t i = 0; i < m.size(); ++i) {
      if (m[i] < 0) continue;
      if (size_t(m[i]) >= to_count)
        throw std::runtime_error(impl_->path.string() + ": " + path + ": match " + std::to_string(i) + " -> " + std::to_string(m[i]) +
                                 " is out of range (" + std::to_string(to_count) + " keypoints)");
      out.push_back(reversed ? Match{int(m[i]), int(i)} : Match{int(i), int(m[i])});
    }
    if (reversed) std::sort(out.begin(), out.end(), [](const Match& a, const Match& b) { return a.query < b.query; });
    return out;
  }
  return std::nullopt;
}

}  // namespace vircam
