#include "engine/core/mesh.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace vircam {

void Mesh::Append(const Mesh& o) {
  const uint32_t base = uint32_t(positions.size());
  const bool empty = positions.empty();
  auto merge = [&](auto& mine, const auto& theirs, size_t their_count) {
    if (empty || (!mine.empty() && theirs.size() == their_count)) {
      mine.insert(mine.end(), theirs.begin(), theirs.end());
    } else {
      mine.clear();
    }
  };
  merge(normals, o.normals, o.positions.size());
  merge(uvs, o.uvs, o.positions.size());
  merge(colors, o.colors, o.positions.size());
  positions.insert(positions.end(), o.positions.begin(), o.positions.end());
  for (const auto& t : o.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

MeshStats ValidateMesh(Mesh& mesh, std::string_view origin, std::vector<uint32_t>* kept_triangles) {
  const std::string where(origin);
  const size_t n = mesh.positions.size();
  auto check_attr = [&](size_t size, const char* name) {
    if (size != 0 && size != n)
      throw std::runtime_error(where + ": " + std::to_string(size) + " " + name + " for " + std::to_string(n) +
                               " vertices");
  };
  check_attr(mesh.normals.size(), "normals");
  check_attr(mesh.uvs.size(), "uvs");
  check_attr(mesh.colors.size(), "colours");
  MeshStats s;
  s.bounds_min = Eigen::Vector3f::Constant(INFINITY);
  s.bounds_max = Eigen::Vector3f::Constant(-INFINITY);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = mesh.positions[i];
    if (!p.allFinite())
      throw std::runtime_error(where + ": vertex " + std::to_string(i) + " has a non-finite position (" +
                               std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " + std::to_string(p.z()) +
                               ")");
    s.bounds_min = s.bounds_min.cwiseMin(p);
    s.bounds_max = s.bounds_max.cwiseMax(p);
  }
  size_t kept = 0;
  if (kept_triangles) kept_triangles->clear();
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto tri = mesh.triangles[t];
    for (uint32_t v : tri)
      if (v >= n)
        throw std::runtime_error(where + ": triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) +
                                 ", but there are " + std::to_string(n) + " vertices");
    const Eigen::Vector3f& a = mesh.positions[tri[0]];
    const bool degenerate = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] ||
                            (mesh.positions[tri[1]] - a).cross(mesh.positions[tri[2]] - a).squaredNorm() == 0.f;
    if (degenerate) {
      ++s.degenerate_removed;
    } else {
      mesh.triangles[kept++] = tri;
      if (kept_triangles) kept_triangles->push_back(uint32_t(t));
    }
  }
  mesh.triangles.resize(kept);
  s.vertices = n;
  s.triangles = kept;
  if (n == 0) s.bounds_min = s.bounds_max = Eigen::Vector3f::Zero();
  return s;
}

Mesh MakeUvSphere(const Eigen::Vector3f& center, float radius, int rings, int segments) {
  if (rings < 2 || segments < 3 || !(radius > 0))
    throw std::invalid_argument("MakeUvSphere: need rings >= 2, segments >= 3 and radius > 0");
  Mesh m;
  const double pi = std::numbers::pi;
  // Poles are single vertices; ring r (1..rings-1) has `segments` vertices.
  m.positions.push_back(center + Eigen::Vector3f(0, -radius, 0));  // north pole (up is -y)
  for (int r = 1; r < rings; ++r) {
    const double lat = pi / 2 - pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double lon = 2 * pi * s / segments;
      const Eigen::Vector3d d(std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon));
      m.positions.push_back(center + (radius * d).cast<float>());
    }
  }
  m.positions.push_back(center + Eigen::Vector3f(0, radius, 0));
  const uint32_t south = uint32_t(m.positions.size() - 1);
  auto ring_vertex = [&](int r, int s) { return uint32_t(1 + (r - 1) * segments + (s % segments)); };
  for (int s = 0; s < segments; ++s) {
    m.triangles.push_back({0, ring_vertex(1, s + 1), ring_vertex(1, s)});
    m.triangles.push_back({south, ring_vertex(rings - 1, s), ring_vertex(rings - 1, s + 1)});
  }
  for (int r = 1; r + 1 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = ring_vertex(r, s), b = ring_vertex(r, s + 1), c = ring_vertex(r + 1, s),
                     d = ring_vertex(r + 1, s + 1);
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  }
  return m;
}

double UvSphereMaxRelativeError(int rings, int segments) {
  // A cell spans dlat x dlon; every point of its flat triangles is within the cone spanned by its
  // corners, whose half angle is at most half the cell's angular diagonal. A point of a triangle
  // with vertices on the unit sphere and angular radius a is at distance >= cos(a).
  const double pi = std::numbers::pi;
  const double dlat = pi / rings, dlon = 2 * pi / segments;
  const double half_diag = 0.5 * std::sqrt(dlat * dlat + dlon * dlon);
  return 1 - std::cos(half_diag);
}

Mesh MakeBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int n) {
  if (n < 1 || !(hi.array() > lo.array()).all()) throw std::invalid_argument("MakeBox: need n >= 1 and hi > lo");
  Mesh m;
  // Vertices of the whole (n+1)^3 grid's surface, deduplicated through a grid index.
  const int g = n + 1;
  std::vector<int64_t> index(size_t(g) * g * g, -1);
  auto vertex = [&](int i, int j, int k) {
    int64_t& v = index[(size_t(k) * g + j) * g + i];
    if (v < 0) {
      v = int64_t(m.positions.size());
      const Eigen::Vector3f t(float(i) / n, float(j) / n, float(k) / n);
      // The last grid line is exactly hi (no rounding), so faces meet exactly.
      Eigen::Vector3f p = lo + (hi - lo).cwiseProduct(t);
      if (i == n) p.x() = hi.x();
      if (j == n) p.y() = hi.y();
      if (k == n) p.z() = hi.z();
      m.positions.push_back(p);
    }
    return uint32_t(v);
  };
  auto face = [&](auto corner) {  // corner(a, b) -> (i, j, k) over a, b in [0, n]
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        auto [i0, j0, k0] = corner(a, b);
        auto [i1, j1, k1] = corner(a + 1, b);
        auto [i2, j2, k2] = corner(a + 1, b + 1);
        auto [i3, j3, k3] = corner(a, b + 1);
        const uint32_t v0 = vertex(i0, j0, k0), v1 = vertex(i1, j1, k1), v2 = vertex(i2, j2, k2),
                       v3 = vertex(i3, j3, k3);
        m.triangles.push_back({v0, v1, v2});
        m.triangles.push_back({v0, v2, v3});
      }
  };
  using T = std::array<int, 3>;
  face([&](int a, int b) { return T{0, a, b}; });
  face([&](int a, int b) { return T{n, b, a}; });
  face([&](int a, int b) { return T{b, 0, a}; });
  face([&](int a, int b) { return T{a, n, b}; });
  face([&](int a, int b) { return T{a, b, 0}; });
  face([&](int a, int b) { return T{b, a, n}; });
  return m;
}

}  // namespace vircam
