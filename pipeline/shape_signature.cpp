#include "pipeline/shape_signature.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "pipeline/rigid_alignment.h"

namespace mepack {

namespace {

uint64_t mix(uint64_t h, uint64_t v) {
  // splitmix64-style combination: order-dependent and well spread.
  h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  return h;
}

}  // namespace

ShapeSignature computeShapeSignature(const SurfaceSample& s, size_t primitive_count, const ShapeSignatureOptions&) {
  ShapeSignature sig;
  sig.primitive_count = primitive_count;
  sig.vertex_count = s.points.size();
  sig.triangle_count = s.triangles.size() / 3;
  sig.area = s.total_area;
  SurfaceMoments moments = surfaceMoments(s);
  double volume = 0;
  for (size_t t = 0; t + 2 < s.triangles.size(); t += 3) {
    Vec3 a = sub(s.points[s.triangles[t]], moments.centroid);
    Vec3 b = sub(s.points[s.triangles[t + 1]], moments.centroid);
    Vec3 c = sub(s.points[s.triangles[t + 2]], moments.centroid);
    volume += dot(a, cross(b, c)) / 6.0;
  }
  sig.volume = std::fabs(volume);
  for (int k = 0; k < 3; ++k) sig.principal[k] = std::sqrt(std::max(0.0, moments.eigenvalues[k]));
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Vec3& p : s.points) {
    double x = dot(sub(p, moments.centroid), moments.axes[0]);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  sig.major_extent = s.points.empty() ? 0 : hi - lo;
  // Closed: every undirected edge is used exactly twice.
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(s.triangles.size());
  for (size_t t = 0; t + 2 < s.triangles.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = s.triangles[t + size_t(k)], b = s.triangles[t + size_t((k + 1) % 3)];
      edges.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(edges.begin(), edges.end());
  sig.closed = !edges.empty();
  for (size_t i = 0; i < edges.size() && sig.closed;) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) sig.closed = false;
    i = j;
  }

  return sig;
}

std::array<double, 5> signatureFeatures(const ShapeSignature& s, const ShapeSignatureOptions& options) {
  // Every quantity as a length, so that one relative tolerance means the same for all.
  std::array<double, 5> f = {std::sqrt(s.area), std::cbrt(s.volume), s.principal[0], s.principal[1], s.principal[2]};
  for (double& v : f) v = std::max(v, options.length_floor);
  return f;
}

bool signaturesCompatible(const ShapeSignature& a, const ShapeSignature& b, const ShapeSignatureOptions& options) {
  if (a.primitive_count != b.primitive_count) return false;
  if (options.include_counts && (a.vertex_count != b.vertex_count || a.triangle_count != b.triangle_count)) return false;
  std::array<double, 5> fa = signatureFeatures(a, options), fb = signatureFeatures(b, options);
  for (size_t k = 0; k < fa.size(); ++k) {
    if (k == 1 && (!(a.closed && b.closed) ||
                   std::fabs(a.volume - b.volume) <= options.volume_slack * std::max(a.area, b.area)))
      continue;  // volume
    if (std::max(fa[k], fb[k]) > std::min(fa[k], fb[k]) * (1.0 + options.relative_tolerance)) return false;
  }
  if (options.major_extent_slack > 0 && a.principal[0] >= options.major_axis_separation * a.principal[1] &&
      b.principal[0] >= options.major_axis_separation * b.principal[1]) {
    double slack = options.major_extent_slack + options.major_extent_relative * std::max(a.major_extent, b.major_extent);
    if (std::fabs(a.major_extent - b.major_extent) > slack) return false;
  }
  return true;
}

uint64_t exactGeometryHash(const Mesh& mesh, double quantum, bool include_materials) {
  Bounds bounds = computeBounds(mesh);
  double q = quantum > 0 ? quantum : 1e-9;
  uint64_t h = mix(0x65786163748ull, mesh.primitives.size());
  for (const Primitive& p : mesh.primitives) {
    h = mix(h, include_materials ? uint64_t(int64_t(p.material)) : 0);
    h = mix(h, (p.normals.empty() ? 0 : 1) | (p.uvs.empty() ? 0 : 2) | (p.colors.empty() ? 0 : 4));
    // Weld on the grid and number the distinct cells in sorted order: a canonical vertex list.
    using Cell = std::array<int64_t, 3>;
    std::vector<Cell> cells(p.vertexCount());
    for (size_t v = 0; v < p.vertexCount(); ++v)
      for (int k = 0; k < 3; ++k)
        cells[v][k] = int64_t(std::llround((double(p.positions[v * 3 + k]) - double(bounds.min[k])) / q));
    std::vector<Cell> sorted = cells;
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    std::vector<uint32_t> canonical(cells.size());
    for (size_t v = 0; v < cells.size(); ++v)
      canonical[v] = uint32_t(std::lower_bound(sorted.begin(), sorted.end(), cells[v]) - sorted.begin());
    std::vector<std::array<uint32_t, 3>> triangles;
    triangles.reserve(p.triangleCount());
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
      if (p.indices[t] >= cells.size() || p.indices[t + 1] >= cells.size() || p.indices[t + 2] >= cells.size())
        continue;
      std::array<uint32_t, 3> tri = {canonical[p.indices[t]], canonical[p.indices[t + 1]], canonical[p.indices[t + 2]]};
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
      // Rotate (not reorder) so the smallest index comes first: the winding stays.
      while (tri[0] > tri[1] || tri[0] > tri[2]) tri = {tri[1], tri[2], tri[0]};
      triangles.push_back(tri);
    }
    std::sort(triangles.begin(), triangles.end());
    h = mix(h, sorted.size());
    for (const Cell& c : sorted)
      for (int k = 0; k < 3; ++k) h = mix(h, uint64_t(c[k]));
    h = mix(h, triangles.size());
    for (const auto& tri : triangles)
      for (uint32_t v : tri) h = mix(h, v);
  }
  return h;
}

}  // namespace mepack
