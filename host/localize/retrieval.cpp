#include "host/localize/retrieval.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <set>
#include <stdexcept>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/ops/remap.h"
#include "host/io/image_io.h"
#include "host/views/virtual_views.h"

namespace vircam {
namespace {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// splitmix64: a fixed generator, so a seed means the same stream on every platform and library.
struct SplitMix64 {
  uint64_t state;
  uint64_t Next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double Uniform() { return double(Next() >> 11) * 0x1.0p-53; }  // [0, 1)
  size_t Below(size_t n) { return size_t(Uniform() * double(n)) % n; }
};

// Squared L2 distances of each row of `x` to each centre: ||x||² − 2 x·c + ||c||², in blocks of
// rows so the distance matrix stays small.
template <class F>
void ForEachNearest(const float* x, size_t n, int dim, const VladCodebook& cb, F&& f) {
  const Eigen::Map<const RowMatrixF> c(cb.centres.data(), cb.clusters, dim);
  const Eigen::VectorXf c2 = c.rowwise().squaredNorm();
  constexpr size_t kBlock = 4096;
  for (size_t start = 0; start < n; start += kBlock) {
    const size_t rows = std::min(kBlock, n - start);
    const Eigen::Map<const RowMatrixF> xb(x + start * size_t(dim), Eigen::Index(rows), dim);
    const RowMatrixF d = (-2.0f * (xb * c.transpose())).rowwise() + c2.transpose();
    for (size_t i = 0; i < rows; ++i) {
      Eigen::Index best;
      const float v = d.row(Eigen::Index(i)).minCoeff(&best);
      f(start + i, int(best), v + xb.row(Eigen::Index(i)).squaredNorm());
    }
  }
}

}  // namespace

void KMeansOptions::Check() const {
  if (clusters < 1) throw std::invalid_argument("k-means: clusters must be >= 1");
  if (iterations < 1) throw std::invalid_argument("k-means: iterations must be >= 1");
  if (max_samples < size_t(clusters)) throw std::invalid_argument("k-means: max_samples must be >= clusters");
}

VladCodebook TrainVladCodebook(std::span<const Features* const> features, const KMeansOptions& options) {
  options.Check();
  const int dim = features.empty() ? 128 : features[0]->dim;
  size_t total = 0;
  for (const Features* f : features) {
    if (f->dim != dim) throw std::invalid_argument("k-means: descriptor sizes differ");
    total += f->size();
  }
  if (total < size_t(options.clusters))
    throw std::invalid_argument("k-means: " + std::to_string(total) + " descriptors for " + std::to_string(options.clusters) +
                                " clusters (the references have too few features)");
  SplitMix64 rng{options.seed};
  // The sample: all descriptors, or max_samples of them drawn by a partial Fisher-Yates shuffle.
  std::vector<size_t> index(total);
  std::iota(index.begin(), index.end(), size_t(0));
  const size_t n = std::min(total, options.max_samples);
  if (n < total) {
    for (size_t i = 0; i < n; ++i) std::swap(index[i], index[i + rng.Below(total - i)]);
    index.resize(n);
    std::sort(index.begin(), index.end());
  }
  RowMatrixF x(Eigen::Index(n), dim);
  {
    size_t image = 0, offset = 0;  // offset: the first global index of `image`
    for (size_t i = 0; i < n; ++i) {
      while (index[i] >= offset + features[image]->size()) offset += features[image++]->size();
      std::copy_n(features[image]->descriptor(index[i] - offset), dim, x.row(Eigen::Index(i)).data());
    }
  }
  VladCodebook cb;
  cb.clusters = options.clusters;
  cb.dim = dim;
  cb.centres.resize(size_t(cb.clusters) * size_t(dim));
  Eigen::Map<RowMatrixF> c(cb.centres.data(), cb.clusters, dim);

  // k-means++ seeding (Arthur & Vassilvitskii 2007): each next centre drawn with probability
  // proportional to the squared distance to the nearest centre so far.
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  size_t pick = rng.Below(n);
  for (int k = 0; k < cb.clusters; ++k) {
    c.row(k) = x.row(Eigen::Index(pick));
    double sum = 0;
    for (size_t i = 0; i < n; ++i) {
      d2[i] = std::min(d2[i], double((x.row(Eigen::Index(i)) - c.row(k)).squaredNorm()));
      sum += d2[i];
    }
    if (k + 1 == cb.clusters) break;
    if (sum <= 0) {  // every descriptor already sits on a centre: any pick will do
      pick = rng.Below(n);
      continue;
    }
    double target = rng.Uniform() * sum;
    pick = n - 1;
    for (size_t i = 0; i < n; ++i) {
      target -= d2[i];
      if (target < 0 && d2[i] > 0) {
        pick = i;
        break;
      }
    }
  }

  std::vector<int> assign(n, -1);
  for (int it = 0; it < options.iterations; ++it) {
    bool changed = false;
    std::vector<float> dist(n);
    ForEachNearest(x.data(), n, dim, cb, [&](size_t i, int k, float d) {
      changed |= assign[i] != k;
      assign[i] = k;
      dist[i] = d;
    });
    if (!changed) break;
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(cb.clusters, dim);
    std::vector<size_t> count(size_t(cb.clusters), 0);
    for (size_t i = 0; i < n; ++i) {
      sums.row(assign[i]) += x.row(Eigen::Index(i)).cast<double>();
      ++count[size_t(assign[i])];
    }
    std::vector<char> taken(n, 0);
    for (int k = 0; k < cb.clusters; ++k) {
      if (count[size_t(k)] > 0) {
        c.row(k) = (sums.row(k) / double(count[size_t(k)])).cast<float>();
        continue;
      }
      // An empty cluster takes the descriptor farthest from its centre (ties: the first).
      size_t far = 0;
      float best = -1;
      for (size_t i = 0; i < n; ++i)
        if (!taken[i] && dist[i] > best) best = dist[i], far = i;
      taken[far] = 1;
      c.row(k) = x.row(Eigen::Index(far));
    }
  }
  return cb;
}

std::vector<int> AssignToCentres(const Features& features, const VladCodebook& codebook) {
  if (features.dim != codebook.dim) throw std::invalid_argument("vlad: descriptor and codebook sizes differ");
  std::vector<int> out(features.size());
  ForEachNearest(features.descriptors.data(), features.size(), features.dim, codebook, [&](size_t i, int k, float) { out[i] = k; });
  return out;
}

std::vector<float> VladDescriptor(const Features& features, const VladCodebook& codebook) {
  const int dim = codebook.dim;
  std::vector<double> v(size_t(codebook.clusters) * size_t(dim), 0.0);
  const std::vector<int> assign = AssignToCentres(features, codebook);
  for (size_t i = 0; i < features.size(); ++i) {
    const float* d = features.descriptor(i);
    const float* c = codebook.centre(assign[i]);
    double* out = v.data() + size_t(assign[i]) * size_t(dim);
    for (int j = 0; j < dim; ++j) out[j] += double(d[j]) - double(c[j]);
  }
  for (double& x : v) x = std::copysign(std::sqrt(std::abs(x)), x);  // signed square root
  double total = 0;
  for (int k = 0; k < codebook.clusters; ++k) {  // intra-normalisation
    double* block = v.data() + size_t(k) * size_t(dim);
    double norm = 0;
    for (int j = 0; j < dim; ++j) norm += block[j] * block[j];
    if (norm <= 0) continue;
    const double inv = 1.0 / std::sqrt(norm);
    for (int j = 0; j < dim; ++j) block[j] *= inv;
    total += 1.0;
  }
  std::vector<float> out(v.size(), 0.f);
  if (total > 0) {
    const double inv = 1.0 / std::sqrt(total);  // each non-empty block has unit norm
    for (size_t i = 0; i < v.size(); ++i) out[i] = float(v[i] * inv);
  }
  return out;
}

double VladSimilarity(std::span<const float> a, std::span<const float> b) {
  if (a.size() != b.size()) throw std::invalid_argument("vlad: descriptor sizes differ");
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += double(a[i]) * double(b[i]);
  return s;
}

std::string_view RetrievalModeName(RetrievalMode mode) {
  switch (mode) {
    case RetrievalMode::Plain: return "plain";
    case RetrievalMode::Vc1: return "vc1";
    case RetrievalMode::Vc2: return "vc2";
  }
  return "plain";
}

std::optional<RetrievalMode> RetrievalModeFromName(std::string_view name) {
  for (RetrievalMode m : {RetrievalMode::Plain, RetrievalMode::Vc1, RetrievalMode::Vc2})
    if (RetrievalModeName(m) == name) return m;
  return std::nullopt;
}

void RetrievalOptions::Check() const {
  if (top_k < 1) throw std::invalid_argument("retrieval: top-k must be >= 1");
  if (sphere_width < 8 || sphere_width % 2) throw std::invalid_argument("retrieval: the sphere width must be even and >= 8");
  if (vc2_cube_faces != 5 && vc2_cube_faces != 6) throw std::invalid_argument("retrieval: vc2 cube faces must be 5 or 6");
  if (vc2_yaws < 0) throw std::invalid_argument("retrieval: vc2 yaws must be >= 0");
  features.Check();
  kmeans.Check();
}

namespace {

struct ReferenceImage {
  const Loc360Sequence* sequence;
  std::string image;
  std::string name() const { return sequence->group + "/" + sequence->name + "/image/" + image; }
};

// The mask shrunk by a few pixels, so no keypoint's support straddles the edge of what the camera
// sees (the black outside would make strong, meaningless gradients).
Image ErodeMask(const Image& mask, int radius) {
  Image out = mask;
  const cv::Mat in(mask.height, mask.width, CV_8UC1, const_cast<std::byte*>(mask.data.data()));
  cv::Mat o(out.height, out.width, CV_8UC1, out.data.data());
  cv::erode(in, o, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)), cv::Point(-1, -1), 1,
            cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

bool MaskIsFull(const Image& mask) {
  return std::all_of(mask.data.begin(), mask.data.end(), [](std::byte b) { return b != std::byte{0}; });
}

Features MaskedFeatures(const RemapResult& r, const FeatureOptions& options) {
  if (MaskIsFull(r.mask)) return ExtractFeatures(r.image, options);
  // 6 pixels at the detection scale (the image may be resized to max_width before detection).
  const int detect_width = options.max_width > 0 ? std::min(r.image.width, options.max_width) : r.image.width;
  const int radius = int(std::lround(6.0 * r.image.width / detect_width));
  return ExtractFeatures(r.image, options, ErodeMask(r.mask, radius));
}

}  // namespace

std::vector<const Loc360Sequence*> RetrievalQuerySequences(const Loc360Scene& scene, const std::vector<std::string>& cameras) {
  std::vector<const Loc360Sequence*> queries = scene.Find(Loc360Kind::Query360);
  for (const Loc360Sequence* s : scene.Find(Loc360Kind::QueryCamera)) queries.push_back(s);
  std::erase_if(queries, [&](const Loc360Sequence* s) {
    return s->images.empty() || (!cameras.empty() && std::find(cameras.begin(), cameras.end(), s->camera) == cameras.end());
  });
  if (queries.empty()) throw std::invalid_argument("retrieval: no query images in " + scene.root.string());
  return queries;
}

RetrievalPairs RetrieveScene(const Loc360Scene& scene, const RetrievalOptions& options, Remapper* remapper) {
  options.Check();
  if (options.mode != RetrievalMode::Plain && remapper == nullptr)
    throw std::invalid_argument("retrieval: mode " + std::string(RetrievalModeName(options.mode)) + " needs a GPU remapper");
  for (const std::string& c : options.cameras)
    if (c != "360" && !scene.cameras.count(c))
      throw std::invalid_argument("retrieval: no camera " + c + ": " + scene.MissingCameraReason(c));
  auto progress = [&](const std::string& line) {
    if (options.on_progress) options.on_progress(line);
  };

  std::vector<ReferenceImage> refs;
  for (const Loc360Sequence* seq : scene.Find(Loc360Kind::Mapping))
    for (const std::string& img : seq->images) refs.push_back({seq, img});
  if (refs.empty()) throw std::invalid_argument("retrieval: no mapping images in " + (scene.root / "mapping").string());
  const std::vector<const Loc360Sequence*> queries = RetrievalQuerySequences(scene, options.cameras);

  // The codebook, from the reference panoramas as they are (the same codebook in every mode, so
  // the modes differ only in what is described).
  std::vector<std::unique_ptr<Features>> ref_features;
  for (size_t i = 0; i < refs.size(); ++i) {
    ref_features.push_back(std::make_unique<Features>(ExtractFeatures(ReadImage(refs[i].sequence->image_dir / refs[i].image), options.features)));
    if ((i + 1) % 50 == 0 || i + 1 == refs.size()) progress("retrieval: references described " + std::to_string(i + 1) + "/" + std::to_string(refs.size()));
  }
  std::vector<const Features*> ptrs;
  for (const auto& f : ref_features) ptrs.push_back(f.get());
  const VladCodebook codebook = TrainVladCodebook(ptrs, options.kmeans);
  progress("retrieval: codebook of " + std::to_string(codebook.clusters) + " words");

  // Each reference's group of descriptors (one in plain and vc1 mode).
  std::vector<std::vector<std::vector<float>>> groups(refs.size());
  std::vector<std::pair<Camera, Mat3>> views;  // vc2: (camera, reference_from_view)
  if (options.mode == RetrievalMode::Vc2) {
    for (const CubeFace& f : CubeFaces(options.vc2_cube_faces)) views.emplace_back(CubeFaceCamera(options.sphere_width / 4), f.reference_from_face);
    std::set<std::string> cams;
    for (const Loc360Sequence* q : queries)
      if (q->camera != "360") cams.insert(q->camera);
    for (const std::string& c : cams)
      for (int k = 0; k < options.vc2_yaws; ++k)
        views.emplace_back(scene.CameraOrPreset(c), RotationFromYawPitchRoll(360.0 * k / options.vc2_yaws, 0, 0));
  }
  for (size_t i = 0; i < refs.size(); ++i) {
    groups[i].push_back(VladDescriptor(*ref_features[i], codebook));
    ref_features[i].reset();
    if (views.empty()) continue;
    const Image pano = ReadImage(refs[i].sequence->image_dir / refs[i].image);
    const std::vector<Remapper::Input> inputs = {{.image = &pano, .camera = Camera::Equirect(pano.width, pano.height)}};
    std::vector<Remapper::Job> jobs;
    for (const auto& [cam, rot] : views) jobs.push_back({.input = 0, .output = {cam, rot, Interp::Bilinear}});
    for (const RemapResult& r : remapper->Run(inputs, jobs)) groups[i].push_back(VladDescriptor(MaskedFeatures(r, options.features), codebook));
    if ((i + 1) % 50 == 0 || i + 1 == refs.size())
      progress("retrieval: vc2 views of references " + std::to_string(i + 1) + "/" + std::to_string(refs.size()));
  }

  RetrievalPairs pairs;
  const Camera sphere = Camera::Equirect(options.sphere_width, options.sphere_width / 2);
  for (const Loc360Sequence* seq : queries) {
    for (const std::string& name : seq->images) {
      const std::filesystem::path path = seq->image_dir / name;
      const Image img = ReadImage(path);
      const Camera camera = seq->camera == "360" ? Camera::Equirect(img.width, img.height) : scene.CameraOrPreset(seq->camera);
      if (camera.width() != img.width || camera.height() != img.height)
        throw std::runtime_error(path.string() + ": image is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                                 " but camera " + seq->camera + " is " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
      Features f;
      if (options.mode == RetrievalMode::Vc1)
        f = MaskedFeatures(remapper->Run(img, camera, {sphere, Mat3::Identity(), Interp::Bilinear}), options.features);
      else
        f = ExtractFeatures(img, options.features);
      const std::vector<float> v = VladDescriptor(f, codebook);
      std::vector<std::pair<double, size_t>> scored;
      scored.reserve(refs.size());
      for (size_t i = 0; i < refs.size(); ++i) {
        double best = -std::numeric_limits<double>::infinity();
        for (const auto& g : groups[i]) best = std::max(best, VladSimilarity(v, g));
        scored.emplace_back(best, i);
      }
      const size_t k = std::min(size_t(options.top_k), scored.size());
      std::partial_sort(scored.begin(), scored.begin() + std::ptrdiff_t(k), scored.end(),
                        [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
      const std::string qname = seq->group + "/" + seq->name + "/image/" + name;
      pairs.queries.push_back(qname);
      auto& out = pairs.references[qname];
      for (size_t j = 0; j < k; ++j) out.push_back(refs[scored[j].second].name());
    }
    progress("retrieval: " + seq->group + "/" + seq->name + ": " + std::to_string(seq->images.size()) + " queries");
  }
  return pairs;
}

}  // namespace vircam
