#include "host/localize/hloc_import.h"

#include <algorithm>
#include <map>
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

// hloc's largest datasets are descriptors, D x N floats: 256 x 20000 (20 MB) at hloc's most
// keypoints. Ten times that is still a real file; more is a file that claims a shape it does not hold.
constexpr size_t kMaxDatasetBytes = size_t(256) << 20;

struct Array {
  std::vector<hsize_t> dims;
};

enum class Kind { Float, Integer };

std::string Shape(const Array& a) {
  std::string s;
  for (hsize_t d : a.dims) {
    if (!s.empty()) s += 'x';
    s += std::to_string(d);
  }
  return s.empty() ? "scalar" : s;
}

// The whole dataset `path` converted to `mem_type` (HDF5 converts float16, doubles, int16, ...).
// `kind` is what hloc stores there: a dataset of the other class (descriptors of int type, float
// match indices) or a group in its place is an error naming the file, the dataset and what was
// expected.
template <class T>
std::vector<T> ReadDataset(hid_t file, const fs::path& file_path, const std::string& path, hid_t mem_type, Kind kind,
                           const char* expected, Array& shape) {
  const std::string where = file_path.string() + ": " + path;
  {
    // H5Oopen + H5Iget_type, not H5Oget_info (its signature differs between HDF5 1.10 and 1.12).
    Id object(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose);
    if (!object.ok()) throw std::runtime_error(where + ": cannot be opened, expected a dataset (" + expected + ")");
    const H5I_type_t t = H5Iget_type(object.get());
    if (t != H5I_DATASET)
      throw std::runtime_error(where + ": is a " + (t == H5I_GROUP ? "group" : "named type") + ", expected a dataset (" + expected + ")");
  }
  Id d(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) throw std::runtime_error(where + ": cannot be opened, expected a dataset (" + expected + ")");
  Id type(H5Dget_type(d.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  const bool is_float = cls == H5T_FLOAT, is_int = cls == H5T_INTEGER;
  if (kind == Kind::Float && !is_float)
    throw std::runtime_error(where + ": " + (is_int ? "integer" : "non-numeric") + " data, expected float (" + expected + ")");
  if (kind == Kind::Integer && !is_int)
    throw std::runtime_error(where + ": " + (is_float ? "float" : "non-numeric") + " data, expected integers (" + expected + ")");
  Id space(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 4) throw std::runtime_error(where + ": unreadable shape, expected " + expected);
  shape.dims.assign(size_t(rank), 0);
  H5Sget_simple_extent_dims(space.get(), shape.dims.data(), nullptr);
  // The shape is whatever the file declares (a chunked dataset that was never written costs a few
  // bytes for any shape), so it is checked before the memory is allocated; the product without
  // overflow.
  const bool empty = std::find(shape.dims.begin(), shape.dims.end(), hsize_t(0)) != shape.dims.end();
  size_t count = empty ? 0 : 1;
  for (hsize_t n : shape.dims) {
    if (!empty && count > kMaxDatasetBytes / sizeof(T) / n)
      throw std::runtime_error(where + ": shape " + Shape(shape) + " is more than vircam reads from one dataset (" +
                               std::to_string(kMaxDatasetBytes >> 20) + " MiB)");
    count *= size_t(n);
  }
  std::vector<T> out(count);
  if (!out.empty() && H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw std::runtime_error(where + ": cannot be read as " + (kind == Kind::Float ? "float" : "integers"));
  return out;
}

hid_t OpenFile(const fs::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by our exceptions, not printed
  if (!fs::is_regular_file(path)) throw std::runtime_error(path.string() + ": no such file");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(path.string() + ": not an HDF5 file (or unreadable)");
  return f;
}


// image_size (width, height), as extract_features stores the original size; nullopt when absent.
std::optional<std::array<int, 2>> ReadHlocImageSize(hid_t f, const fs::path& file, const std::string& name) {
  const std::string path = name + "/image_size";
  if (!PathExists(f, path)) return std::nullopt;
  Array shape;
  const std::vector<double> v = ReadDataset<double>(f, file, path, H5T_NATIVE_DOUBLE, Kind::Integer, "2 ints: width height", shape);
  if (shape.dims.size() != 1 || v.size() != 2 || !(v[0] >= 1 && v[1] >= 1))
    throw std::runtime_error(file.string() + ": " + path + ": shape " + Shape(shape) + ", expected 2 positive ints (width height)");
  return std::array<int, 2>{int(v[0]), int(v[1])};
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

// The image's group `name`: nullopt when the file has no such link; an error when it is not a group.
bool ImageGroupExists(hid_t f, const fs::path& file, const std::string& name) {
  if (!PathExists(f, name)) return false;
  Id object(H5Oopen(f, name.c_str(), H5P_DEFAULT), H5Oclose);
  if (!object.ok() || H5Iget_type(object.get()) != H5I_GROUP)
    throw std::runtime_error(file.string() + ": " + name + ": is not a group, expected the image's group (keypoints, descriptors, ...)");
  return true;
}

std::optional<Features> HlocFeatureFile::Read(const std::string& name) const {
  const hid_t f = impl_->file.get();
  const std::string file = impl_->path.string();
  if (!ImageGroupExists(f, impl_->path, name)) return std::nullopt;
  const std::string kp_path = name + "/keypoints";
  if (!PathExists(f, kp_path)) throw std::runtime_error(file + ": " + kp_path + ": missing, expected a dataset (N x 2 float keypoints)");
  Array shape;
  const std::vector<float> kp = ReadDataset<float>(f, impl_->path, kp_path, H5T_NATIVE_FLOAT, Kind::Float, "N x 2 float keypoints", shape);
  if (shape.dims.size() != 2 || shape.dims[1] != 2)
    throw std::runtime_error(file + ": " + kp_path + ": shape " + Shape(shape) + ", expected N x 2");
  Features out;
  const size_t n = size_t(shape.dims[0]);
  out.keypoints.reserve(n);
  // hloc's keypoints put pixel centres at integers (extract_features.py: (kp + .5) * scale - .5;
  // triangulation.py adds 0.5 for COLMAP); vircam's are at +0.5 (docs/conventions.md).
  for (size_t i = 0; i < n; ++i) out.keypoints.emplace_back(double(kp[2 * i]) + 0.5, double(kp[2 * i + 1]) + 0.5);
  const std::string desc_path = name + "/descriptors";
  if (PathExists(f, desc_path)) {
    Array ds;
    const std::vector<float> d =
        ReadDataset<float>(f, impl_->path, desc_path, H5T_NATIVE_FLOAT, Kind::Float, "D x N float descriptors", ds);
    if (ds.dims.size() != 2 || ds.dims[1] != n) {
      const bool transposed = ds.dims.size() == 2 && ds.dims[0] == n;
      throw std::runtime_error(file + ": " + desc_path + ": shape " + Shape(ds) + ", expected D x " + std::to_string(n) +
                               (transposed ? " (hloc stores descriptors transposed, one column per keypoint)" : ""));
    }
    if (ds.dims[0] > 1u << 20)  // with N = 0 the data is empty whatever D says
      throw std::runtime_error(file + ": " + desc_path + ": shape " + Shape(ds) + ": descriptors of more than 2^20 dimensions");
    out.dim = int(ds.dims[0]);
    out.descriptors.resize(d.size());
    for (size_t i = 0; i < n; ++i)  // D x N -> N rows of D
      for (size_t j = 0; j < size_t(out.dim); ++j) out.descriptors[i * size_t(out.dim) + j] = d[j * n + i];
  } else {
    out.dim = 0;
  }
  const std::string scores_path = name + "/scores";
  if (PathExists(f, scores_path)) {  // not used, but a file whose scores disagree with its keypoints is not hloc's
    Array ss;
    ReadDataset<float>(f, impl_->path, scores_path, H5T_NATIVE_FLOAT, Kind::Float, "N float scores", ss);
    if (ss.dims.size() != 1 || ss.dims[0] != n)
      throw std::runtime_error(file + ": " + scores_path + ": shape " + Shape(ss) + ", expected " + std::to_string(n) + " (one per keypoint)");
  }
  return out;
}

std::optional<std::array<int, 2>> HlocFeatureFile::ImageSize(const std::string& name) const {
  return ReadHlocImageSize(impl_->file.get(), impl_->path, name);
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
    if (!PathExists(f, path))
      throw std::runtime_error(impl_->path.string() + ": " + path + ": missing, expected a dataset (one int per keypoint of the first image)");
    Array shape;
    const std::vector<long long> m =
        ReadDataset<long long>(f, impl_->path, path, H5T_NATIVE_LLONG, Kind::Integer, "one int per keypoint of the first image, -1 = none", shape);
    const size_t from_count = reversed ? reference_keypoints : query_keypoints;
    const size_t to_count = reversed ? query_keypoints : reference_keypoints;
    if (shape.dims.size() != 1 || m.size() != from_count)
      throw std::runtime_error(impl_->path.string() + ": " + path + ": shape " + Shape(shape) + ", expected " + std::to_string(from_count) +
                               " (one per keypoint of " + (reversed ? reference : query) + ")");
    std::vector<Match> out;
    for (size_t i = 0; i < m.size(); ++i) {
      if (m[i] == -1) continue;
      if (m[i] < -1 || size_t(m[i]) >= to_count)
        throw std::runtime_error(impl_->path.string() + ": " + path + ": match " + std::to_string(i) + " -> " + std::to_string(m[i]) +
                                 " is out of range, expected -1 or an index below " + std::to_string(to_count) + " (the keypoints of " +
                                 (reversed ? query : reference) + ")");
      out.push_back(reversed ? Match{int(m[i]), int(i)} : Match{int(i), int(m[i])});
    }
    if (reversed) std::sort(out.begin(), out.end(), [](const Match& a, const Match& b) { return a.query < b.query; });
    return out;
  }
  return std::nullopt;
}

}  // namespace vircam

namespace vircam {

HlocGlobalDescriptors ReadHlocGlobalDescriptors(const std::vector<fs::path>& files) {
  HlocGlobalDescriptors out;
  std::map<std::string, size_t> seen;
  for (const fs::path& path : files) {
    Id file(OpenFile(path), H5Fclose);
    // Every hard link named global_descriptor, wherever it is (names with '/' are nested groups).
    std::vector<std::string> groups;
    H5L_iterate_t visit = [](hid_t, const char* name, const auto* info, void* data) -> herr_t {
      static const std::string leaf = "global_descriptor";
      const std::string n = name;
      if (info->type == H5L_TYPE_HARD && n.size() > leaf.size() && n.compare(n.size() - leaf.size(), leaf.size(), leaf) == 0 &&
          n[n.size() - leaf.size() - 1] == '/')
        static_cast<std::vector<std::string>*>(data)->push_back(n.substr(0, n.size() - leaf.size() - 1));
      return 0;
    };
    if (H5Lvisit(file.get(), H5_INDEX_NAME, H5_ITER_INC, visit, &groups) < 0)
      throw std::runtime_error(path.string() + ": cannot list its groups");
    for (const std::string& g : groups) {
      const std::string dpath = g + "/global_descriptor";
      Array shape;
      std::vector<float> v = ReadDataset<float>(file.get(), path, dpath, H5T_NATIVE_FLOAT, Kind::Float, "D floats", shape);
      if (shape.dims.size() != 1 || v.empty())
        throw std::runtime_error(path.string() + ": " + dpath + ": shape " + Shape(shape) + ", expected D (one vector per image)");
      if (out.dim == 0) out.dim = int(v.size());
      if (int(v.size()) != out.dim)
        throw std::runtime_error(path.string() + ": " + dpath + ": " + std::to_string(v.size()) + " floats, expected " +
                                 std::to_string(out.dim) + " as in " + out.files[0].string() + ": " + out.names[0]);
      if (auto [it, inserted] = seen.emplace(g, out.names.size()); !inserted)
        throw std::runtime_error(path.string() + ": " + g + ": also in " + out.files[it->second].string() +
                                 " (image names must be unique across the descriptor files)");
      out.names.push_back(g);
      out.files.push_back(path);
      out.image_sizes.push_back(ReadHlocImageSize(file.get(), path, g));
      out.data.insert(out.data.end(), v.begin(), v.end());
    }
  }
  return out;
}

}  // namespace vircam
