// Binned SAH build and the CPU reference traversal (engine/core/bvh.h).
#include "engine/core/bvh.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace vircam {
namespace {

constexpr int kSahDepthLimit = 30;  // then median splits: 30 + log2(2^32) < BVH_MAX_DEPTH
constexpr uint32_t kParallelMin = 1 << 14;  // subtrees smaller than this stay on their thread

struct Box {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY);
  Eigen::Vector3f hi = Eigen::Vector3f::Constant(-INFINITY);
  void Grow(const Eigen::Vector3f& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); }
  void Grow(const Box& b) { lo = lo.cwiseMin(b.lo), hi = hi.cwiseMax(b.hi); }
  float HalfArea() const {
    if (!(hi.array() >= lo.array()).all()) return 0.f;
    const Eigen::Vector3f d = hi - lo;
    return d.x() * d.y() + d.y() * d.z() + d.z() * d.x();
  }
};

// The temporary binary tree; inner nodes have count == 0.
struct BuildNode {
  Box box;
  uint32_t left = 0, right = 0;  // build-node indices (inner)
  uint32_t first = 0, count = 0; // range of the index array (leaf)
};

struct Builder {
  const BvhBuildOptions& opt;
  std::vector<Box> tri_box;
  std::vector<Eigen::Vector3f> centroid;
  std::vector<uint32_t> index;
  std::vector<BuildNode> nodes;      // preallocated: at most 2 N - 1
  std::atomic<uint32_t> next_node{0};
  std::atomic<int> free_threads{0};
  std::atomic<int> max_depth{0};

  uint32_t NewNode() { return next_node.fetch_add(1, std::memory_order_relaxed); }

  // Builds the subtree over index[first, first + count) into node `at`.
  void Build(uint32_t at, uint32_t first, uint32_t count, int depth) {
    BuildNode& node = nodes[at];
    Box box, cbox;
    for (uint32_t i = first; i < first + count; ++i) {
      box.Grow(tri_box[index[i]]);
      cbox.Grow(centroid[index[i]]);
    }
    node.box = box;
    int d = max_depth.load();
    while (depth + 1 > d && !max_depth.compare_exchange_weak(d, depth + 1)) {
    }
    auto make_leaf = [&] {
      node.first = first;
      node.count = count;
    };
    if (count <= 1) return make_leaf();

    // Best binned SAH split over the three axes.
    const int nb = opt.bins;
    float best_cost = INFINITY;
    int best_axis = -1, best_bin = 0;
    const Eigen::Vector3f extent = cbox.hi - cbox.lo;
    if (depth < kSahDepthLimit) {
      for (int axis = 0; axis < 3; ++axis) {
        if (!(extent[axis] > 0)) continue;
        const float scale = float(nb) / extent[axis];
        thread_local std::vector<Box> bin_box(256);
        uint32_t bin_count[256];
        for (int k = 0; k < nb; ++k) bin_box[k] = Box(), bin_count[k] = 0;
        for (uint32_t i = first; i < first + count; ++i) {
          const uint32_t t = index[i];
          const int b = std::min(nb - 1, int((centroid[t][axis] - cbox.lo[axis]) * scale));
          bin_box[b].Grow(tri_box[t]);
          ++bin_count[b];
        }
        // Sweep from the right, then from the left.
        float right_area[256];
        uint32_t right_count[256];
        Box acc;
        uint32_t n = 0;
        for (int b = nb - 1; b > 0; --b) {
          acc.Grow(bin_box[b]);
          n += bin_count[b];
          right_area[b] = acc.HalfArea();
          right_count[b] = n;
        }
        acc = Box();
        n = 0;
        for (int b = 0; b < nb - 1; ++b) {
          acc.Grow(bin_box[b]);
          n += bin_count[b];
          if (n == 0 || right_count[b + 1] == 0) continue;
          const float cost = acc.HalfArea() * float(n) + right_area[b + 1] * float(right_count[b + 1]);
          if (cost < best_cost) best_cost = cost, best_axis = axis, best_bin = b;
        }
      }
    }
    // Costs relative to one triangle test; a traversal step costs opt.traversal_cost of them.
    const float leaf_cost = box.HalfArea() * float(count);
    const float split_cost = box.HalfArea() * opt.traversal_cost + best_cost;
    if (count <= uint32_t(opt.max_leaf_size) && (best_axis < 0 || leaf_cost <= split_cost)) return make_leaf();

    uint32_t mid;
    if (best_axis >= 0) {
      const int axis = best_axis;
      const float scale = float(nb) / extent[axis];
      const float lo = cbox.lo[axis];
      auto* m = std::partition(index.data() + first, index.data() + first + count, [&](uint32_t t) {
        return std::min(nb - 1, int((centroid[t][axis] - lo) * scale)) <= best_bin;
      });
      mid = uint32_t(m - index.data());
    } else {
      // No SAH split (deep, or all centroids equal): the object median of the longest axis.
      int axis = 0;
      extent.maxCoeff(&axis);
      mid = first + count / 2;
      std::nth_element(index.data() + first, index.data() + mid, index.data() + first + count,
                       [&](uint32_t a, uint32_t b) {
                         return centroid[a][axis] < centroid[b][axis] || (centroid[a][axis] == centroid[b][axis] && a < b);
                       });
    }
    const uint32_t left = NewNode(), right = NewNode();
    node.left = left;
    node.right = right;
    const uint32_t nl = mid - first, nr = first + count - mid;
    // The larger half goes to another thread when one is free.
    if (std::min(nl, nr) >= kParallelMin && free_threads.fetch_sub(1) > 0) {
      std::thread t([&, left, first, nl, depth] { Build(left, first, nl, depth + 1); });
      Build(right, mid, nr, depth + 1);
      t.join();
      free_threads.fetch_add(1);
    } else {
      free_threads.fetch_add(std::min(nl, nr) >= kParallelMin ? 1 : 0);
      Build(left, first, nl, depth + 1);
      Build(right, mid, nr, depth + 1);
    }
  }
};

// The plane the kernel decodes (shaders/shared/bvh_math.h bvh_plane), in float as it runs it.
float Plane(float origin, float step, uint32_t q) { return shared::f32::bvh_plane(origin, step, q); }
float StepOf(uint32_t biased) { return std::bit_cast<float>(biased << 23); }

// A node's grid on one axis: origin = lo, the smallest power-of-two step with which 255 steps
// reach hi. Returns the biased exponent.
uint32_t GridExponent(float lo, float hi) {
  int e = -126;
  if (hi > lo) {
    std::frexp((hi - lo) / 255.f, &e);  // (hi - lo) / 255 <= 2^e
    e = std::clamp(e, -126, 127);
  }
  uint32_t biased = uint32_t(e + 127);
  while (biased < 254 && Plane(lo, StepOf(biased), 255) < hi) ++biased;
  return biased;
}

// Child planes on the grid, outward: the decoded lo is <= the box's, the decoded hi >= it.
uint32_t QuantLo(float origin, float step, float lo) {
  double q = std::floor((double(lo) - origin) / step);
  uint32_t u = uint32_t(std::clamp(q, 0.0, 255.0));
  while (u > 0 && Plane(origin, step, u) > lo) --u;
  return u;
}
uint32_t QuantHi(float origin, float step, float hi) {
  double q = std::ceil((double(hi) - origin) / step);
  uint32_t u = uint32_t(std::clamp(q, 0.0, 255.0));
  while (u < 255 && Plane(origin, step, u) < hi) ++u;
  return u;
}

struct Child {
  Box box;
  uint32_t index = 0;  // node or first triangle
  uint32_t kind = BVH_EMPTY_CHILD;  // 0 inner, else the leaf's triangle count
};

shared::BvhNode MakeNode(const Box& box, const Child (&kids)[BVH_WIDTH]) {
  shared::BvhNode g{};
  uint32_t biased[3];
  float step[3];
  for (int k = 0; k < 3; ++k) {
    g.origin[k] = box.lo[k];
    biased[k] = GridExponent(box.lo[k], box.hi[k]);
    step[k] = StepOf(biased[k]);
  }
  g.exponents = biased[0] | biased[1] << 8 | biased[2] << 16;
  uint32_t* lo_words[3] = {&g.qlo_x, &g.qlo_y, &g.qlo_z};
  uint32_t* hi_words[3] = {&g.qhi_x, &g.qhi_y, &g.qhi_z};
  for (int c = 0; c < BVH_WIDTH; ++c) {
    const Child& ch = kids[c];
    g.child[c] = ch.index;
    g.kinds |= ch.kind << (8 * c);
    for (int k = 0; k < 3; ++k) {
      // An empty slot keeps planes 0 (it is never entered: its kind says so).
      if (ch.kind == BVH_EMPTY_CHILD) continue;
      const uint32_t ql = QuantLo(g.origin[k], step[k], ch.box.lo[k]);
      const uint32_t qh = QuantHi(g.origin[k], step[k], ch.box.hi[k]);
      if (Plane(g.origin[k], step[k], ql) > ch.box.lo[k] || Plane(g.origin[k], step[k], qh) < ch.box.hi[k])
        throw std::logic_error("bvh: a quantised child box does not contain the child");
      *lo_words[k] |= ql << (8 * c);
      *hi_words[k] |= qh << (8 * c);
    }
  }
  return g;
}

}  // namespace

void BvhBuildOptions::Check() const {
  if (max_leaf_size < 1 || max_leaf_size > 64) throw std::invalid_argument("bvh: max_leaf_size must be in 1..64");
  if (bins < 2 || bins > 256) throw std::invalid_argument("bvh: bins must be in 2..256");
  if (!(traversal_cost > 0.f && traversal_cost <= 1000.f))
    throw std::invalid_argument("bvh: traversal_cost must be in (0, 1000]");
  if (threads < 1) throw std::invalid_argument("bvh: threads must be >= 1");
}

Bvh BuildBvh(const Mesh& mesh, const BvhBuildOptions& opt) {
  opt.Check();
  const auto start = std::chrono::steady_clock::now();
  const size_t n = mesh.triangles.size();
  if (n == 0) throw std::invalid_argument("bvh: the mesh has no triangles");
  if (n >= (size_t(1) << 31)) throw std::invalid_argument("bvh: more than 2^31 triangles");
  Builder b{opt, {}, {}, {}, {}};
  b.tri_box.resize(n);
  b.centroid.resize(n);
  b.index.resize(n);
  {
    auto prep = [&](size_t lo, size_t hi) {
      for (size_t t = lo; t < hi; ++t) {
        Box box;
        for (uint32_t v : mesh.triangles[t]) box.Grow(mesh.positions[v]);
        b.tri_box[t] = box;
        b.centroid[t] = 0.5f * (box.lo + box.hi);
        b.index[t] = uint32_t(t);
      }
    };
    std::vector<std::thread> pool;
    const size_t per = (n + opt.threads - 1) / opt.threads;
    for (int i = 1; i < opt.threads; ++i)
      pool.emplace_back(prep, std::min(n, per * i), std::min(n, per * (i + 1)));
    prep(0, std::min(n, per));
    for (auto& t : pool) t.join();
  }
  b.nodes.resize(2 * n - 1);
  b.free_threads = opt.threads - 1;
  b.Build(b.NewNode(), 0, uint32_t(n), 0);

  Bvh bvh;
  bvh.depth = b.max_depth.load();
  if (bvh.depth > BVH_MAX_DEPTH) throw std::logic_error("bvh: depth above BVH_MAX_DEPTH");
  bvh.triangles.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t t = b.index[i];
    shared::BvhTriangle& g = bvh.triangles[i];
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      g.v0[k] = mesh.positions[tri[0]][k];
      g.v1[k] = mesh.positions[tri[1]][k];
      g.v2[k] = mesh.positions[tri[2]][k];
    }
    g.id = t;
    g.pad1 = g.pad2 = 0;
  }
  // Flatten into 4-wide nodes, depth first: a node's children are its binary node's two, then
  // the inner child of largest area replaced by its two until there are four (or only leaves).
  const auto child_of = [&](uint32_t bi) {
    const BuildNode& k = b.nodes[bi];
    return Child{k.box, k.count > 0 ? k.first : bi, k.count};  // inner: build index for now
  };
  const BuildNode& root = b.nodes[0];
  if (root.count > 0) {
    Child kids[BVH_WIDTH];
    kids[0] = child_of(0);
    bvh.nodes.push_back(MakeNode(root.box, kids));
  } else {
    std::vector<std::pair<uint32_t, uint32_t>> todo{{0u, 0u}};  // (build node, gpu node)
    bvh.nodes.emplace_back();
    while (!todo.empty()) {
      auto [bi, gi] = todo.back();
      todo.pop_back();
      const BuildNode& bn = b.nodes[bi];
      std::vector<uint32_t> kids{bn.left, bn.right};  // build nodes
      while (kids.size() < BVH_WIDTH) {
        int best = -1;
        float best_area = -1;
        for (size_t c = 0; c < kids.size(); ++c) {
          const BuildNode& k = b.nodes[kids[c]];
          if (k.count == 0 && k.box.HalfArea() > best_area) best = int(c), best_area = k.box.HalfArea();
        }
        if (best < 0) break;
        const BuildNode& k = b.nodes[kids[best]];
        kids[best] = k.left;
        kids.insert(kids.begin() + best + 1, k.right);
      }
      Child slots[BVH_WIDTH];
      for (size_t c = 0; c < kids.size(); ++c) {
        slots[c] = child_of(kids[c]);
        if (slots[c].kind == 0) {
          slots[c].index = uint32_t(bvh.nodes.size());
          bvh.nodes.emplace_back();
          todo.push_back({kids[c], slots[c].index});
        }
      }
      bvh.nodes[gi] = MakeNode(bn.box, slots);
    }
  }
  bvh.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return bvh;
}

namespace {

// The traversal of shaders/bvh_traverse.glsl (bvh_trace_) for one ray: closest hit, or with `any`
// the first hit found. Leaves of a node are tested in child order as the node is visited (the
// kernel tests them later, once the SIMD group's lanes have all stopped: the same closest hit),
// then the inner children entered are visited nearest first, in the kernel's order for a packet
// of one ray (a packet of several takes the nearest entry among its rays: the same hits).
std::optional<RayHit> Traverse(const Bvh& bvh, const Eigen::Vector3f& org_e, const Eigen::Vector3f& dir_e, float t_min,
                               float t_max, bool any) {
  namespace s = shared::f32;
  using V = s::real3;
  const V org(org_e.x(), org_e.y(), org_e.z());
  const V dir(dir_e.x(), dir_e.y(), dir_e.z());
  const s::WoopRay ray = s::woop_setup(dir);
  const V inv = s::safe_inverse(dir);
  uint32_t stack[BVH_STACK_SIZE];
  int sp = 0;
  uint32_t node = 0;
  float best = t_max;
  bool hit = false;
  RayHit h;
  // True if a triangle of the leaf was hit.
  auto leaf = [&](uint32_t first, uint32_t count) {
    bool found = false;
    for (uint32_t i = first; i < first + count; ++i) {
      const shared::BvhTriangle& tr = bvh.triangles[i];
      float t, u, v;
      if (s::woop_intersect(ray, org, V(tr.v0[0], tr.v0[1], tr.v0[2]), V(tr.v1[0], tr.v1[1], tr.v1[2]),
                            V(tr.v2[0], tr.v2[1], tr.v2[2]), t_min, best, t, u, v)) {
        best = t, hit = found = true;
        h = RayHit{t, tr.id, u, v};
        if (any) break;
      }
    }
    return found;
  };
  for (;;) {
    const shared::BvhNode& n = bvh.nodes[node];
    float step[3];
    for (int k = 0; k < 3; ++k) step[k] = StepOf((n.exponents >> (8 * k)) & 0xffu);
    const auto byte = [](uint32_t w, int c) { return (w >> (8 * c)) & 0xffu; };
    uint32_t leaves = 0, kids = 0;
    float key[BVH_WIDTH];
    for (int c = 0; c < BVH_WIDTH; ++c) {
      const V lo(Plane(n.origin[0], step[0], byte(n.qlo_x, c)), Plane(n.origin[1], step[1], byte(n.qlo_y, c)),
                 Plane(n.origin[2], step[2], byte(n.qlo_z, c)));
      const V hi(Plane(n.origin[0], step[0], byte(n.qhi_x, c)), Plane(n.origin[1], step[1], byte(n.qhi_y, c)),
                 Plane(n.origin[2], step[2], byte(n.qhi_z, c)));
      const uint32_t kind = byte(n.kinds, c);
      float tn;
      const bool h = s::box_hit(lo, hi, org, inv, best, tn) && kind != BVH_EMPTY_CHILD;
      if (h && kind != 0) leaves |= 1u << c;
      const bool inner = h && kind == 0;
      key[c] = inner ? tn : INFINITY;
      kids += inner ? 1 : 0;
    }
    for (int c = 0; c < BVH_WIDTH; ++c)
      if ((leaves >> c) & 1u) {
        if (leaf(n.child[c], byte(n.kinds, c)) && any) return h;
      }
    // Inner children nearest first: the kernel's sorting network, so ties break the same way.
    uint32_t v[BVH_WIDTH] = {n.child[0], n.child[1], n.child[2], n.child[3]};
    const auto order = [&](int a, int b) {
      if (key[b] < key[a]) std::swap(key[a], key[b]), std::swap(v[a], v[b]);
    };
    order(0, 1), order(2, 3), order(0, 2), order(1, 3), order(1, 2);
    for (uint32_t c = kids; c-- > 1;) stack[sp++] = v[c];
    if (kids > 0) {
      node = v[0];
    } else {
      if (sp == 0) break;
      node = stack[--sp];
    }
  }
  if (!hit) return std::nullopt;
  return h;
}

}  // namespace

std::optional<RayHit> Intersect(const Bvh& bvh, const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float t_min,
                                float t_max) {
  return Traverse(bvh, org, dir, t_min, t_max, false);
}

bool AnyHit(const Bvh& bvh, const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float t_min, float t_max) {
  return Traverse(bvh, org, dir, t_min, t_max, true).has_value();
}

void CheckKernelNodeCount(uint64_t nodes) {
  if (nodes > BVH_MAX_NODES)
    throw std::runtime_error("BVH of " + std::to_string(nodes) + " nodes: the ray-cast kernel addresses at most " +
                             std::to_string(BVH_MAX_NODES) + " (2^24); split the mesh into parts");
}

ChunkPlan PlanChunks(uint64_t count, uint64_t element_bytes, uint64_t max_binding_bytes, const std::string& what) {
  if (element_bytes == 0 || element_bytes > max_binding_bytes)
    throw std::runtime_error(what + ": one element (" + std::to_string(element_bytes) +
                             " bytes) is larger than a binding may be (" + std::to_string(max_binding_bytes) + ")");
  ChunkPlan p;
  p.shift = 0;
  while (p.shift < 31 && (element_bytes << (p.shift + 1)) <= max_binding_bytes) ++p.shift;
  const uint64_t per = p.elements_per_chunk();
  p.chunks = uint32_t(std::max<uint64_t>(1, (count + per - 1) / per));
  if (p.chunks > BVH_MAX_CHUNKS)
    throw std::runtime_error(what + ": " + std::to_string(count * element_bytes >> 20) + " MiB needs " +
                             std::to_string(p.chunks) + " bindings of " + std::to_string((per * element_bytes) >> 20) +
                             " MiB, more than the kernel's " + std::to_string(BVH_MAX_CHUNKS));
  return p;
}

}  // namespace vircam
