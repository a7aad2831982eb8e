#include "pipeline/simplify_similarity.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "compare/surface_distance.h"
#include "pipeline/mesh_geometry.h"
#include "pipeline/weld.h"

namespace mepack {
namespace {

constexpr double kW1 = 0.8, kW2 = 0.2;

struct Shape {
  std::vector<Vec3> points, normals;
  std::vector<double> areas;
  double sum_squared = 0;
  double l_average = 0;
};

// Surface samples instead of vertices: `count` area-uniform points (face normals, equal areas).
Shape prepareSampled(const Mesh& mesh, size_t count) {
  Shape s;
  TriangleSoup soup = soupFromMesh(mesh);
  std::vector<SurfacePointSample> samples = sampleSurface(soup, count, false);
  if (samples.empty()) return s;
  Bounds b = computeBounds(mesh);
  double total = 0;
  for (size_t t = 0; t < soup.triangleCount(); ++t)
    total += 0.5 * length(cross(sub(soup.corners[t * 3 + 1], soup.corners[t * 3]), sub(soup.corners[t * 3 + 2], soup.corners[t * 3])));
  Vec3 centre{(b.min[0] + b.max[0]) * 0.5, (b.min[1] + b.max[1]) * 0.5, (b.min[2] + b.max[2]) * 0.5};
  s.l_average = ((b.max[0] - b.min[0]) + (b.max[1] - b.min[1]) + (b.max[2] - b.min[2])) / 3.0;
  for (const SurfacePointSample& x : samples) {
    const Vec3* c = &soup.corners[size_t(x.triangle) * 3];
    Vec3 p = sub(x.point, centre);
    s.points.push_back(p);
    s.normals.push_back(normalized(cross(sub(c[1], c[0]), sub(c[2], c[0]))));
    s.areas.push_back(total / double(samples.size()));
    s.sum_squared += dot(p, p);
  }
  return s;
}

Shape prepare(const Mesh& mesh) {
  Primitive all;
  for (const Primitive& p : mesh.primitives) {
    uint32_t base = uint32_t(all.vertexCount());
    all.positions.insert(all.positions.end(), p.positions.begin(), p.positions.end());
    for (uint32_t i : p.indices) all.indices.push_back(base + i);
  }
  PositionWeld w = weldPositionsOnly(all, 1e-6f);
  Primitive welded;
  welded.positions.assign(size_t(w.unique_count) * 3, 0.f);
  for (size_t v = 0; v < all.vertexCount(); ++v)
    for (int k = 0; k < 3; ++k) welded.positions[w.remap[v] * 3 + k] = all.positions[v * 3 + k];
  for (uint32_t i : all.indices) welded.indices.push_back(w.remap[i]);
  // Keep only vertices used by triangles.
  std::vector<uint8_t> used(w.unique_count, 0);
  for (uint32_t i : welded.indices) used[i] = 1;
  Shape s;
  std::vector<Vec3> normals = areaWeightedVertexNormals(welded);
  std::vector<double> areas = vertexAdjacentAreas(welded);
  Bounds b = computeBounds(welded);
  Vec3 centre{(b.min[0] + b.max[0]) * 0.5, (b.min[1] + b.max[1]) * 0.5, (b.min[2] + b.max[2]) * 0.5};
  s.l_average = ((b.max[0] - b.min[0]) + (b.max[1] - b.min[1]) + (b.max[2] - b.min[2])) / 3.0;
  for (uint32_t v = 0; v < w.unique_count; ++v) {
    if (!used[v]) continue;
    Vec3 p = sub(vertexPosition(welded, v), centre);
    s.points.push_back(p);
    s.normals.push_back(normals[v]);
    s.areas.push_back(areas[v]);
    s.sum_squared += dot(p, p);
  }
  return s;
}

struct Key {
  int64_t x, y, z;
  bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct KeyHash {
  size_t operator()(const Key& k) const {
    return size_t(k.x * 73856093ll ^ k.y * 19349663ll ^ k.z * 83492791ll);
  }
};

// Sum over A's vertices of A_i |P_i - Q_j|^2 with Q_j the Eq. 1 nearest neighbour in B.
double weightedSquaredSum(const Shape& a, const Shape& b, double l_average) {
  if (b.points.empty()) return 0;
  double extent = std::max(l_average, 1e-9);
  double cell = extent / std::max(1.0, std::cbrt(double(b.points.size()))) * 2;
  std::unordered_map<Key, std::vector<uint32_t>, KeyHash> grid;
  Key lo{INT64_MAX, INT64_MAX, INT64_MAX}, hi{INT64_MIN, INT64_MIN, INT64_MIN};
  auto key = [cell](const Vec3& p) {
    return Key{int64_t(std::floor(p[0] / cell)), int64_t(std::floor(p[1] / cell)), int64_t(std::floor(p[2] / cell))};
  };
  for (uint32_t i = 0; i < b.points.size(); ++i) {
    Key k = key(b.points[i]);
    grid[k].push_back(i);
    lo = {std::min(lo.x, k.x), std::min(lo.y, k.y), std::min(lo.z, k.z)};
    hi = {std::max(hi.x, k.x), std::max(hi.y, k.y), std::max(hi.z, k.z)};
  }
  double sum = 0;
  for (size_t i = 0; i < a.points.size(); ++i) {
    const Vec3& p = a.points[i];
    Key c = key(p);
    double best = 1e300, best_d2 = 0;
    int64_t max_ring = std::max({std::abs(c.x - lo.x), std::abs(c.x - hi.x), std::abs(c.y - lo.y), std::abs(c.y - hi.y),
                                 std::abs(c.z - lo.z), std::abs(c.z - hi.z)});
    for (int64_t r = 0; r <= max_ring; ++r) {
      // Points beyond ring r are at least (r) * cell away (their cell is r + 1 steps off).
      if (kW1 * double(r > 0 ? r - 1 : 0) * cell > best) break;
      for (int64_t dx = -r; dx <= r; ++dx)
        for (int64_t dy = -r; dy <= r; ++dy)
          for (int64_t dz = -r; dz <= r; ++dz) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
            auto it = grid.find({c.x + dx, c.y + dy, c.z + dz});
            if (it == grid.end()) continue;
            for (uint32_t j : it->second) {
              Vec3 d = sub(p, b.points[j]);
              double d2 = dot(d, d);
              double angle = std::acos(std::clamp(dot(a.normals[i], b.normals[j]), -1.0, 1.0));
              double D = kW1 * std::sqrt(d2) + kW2 * angle * l_average;  // Eq. 1
              if (D < best) {
                best = D;
                best_d2 = d2;
              }
            }
          }
    }
    sum += a.areas[i] * best_d2;
  }
  return sum;
}

}  // namespace

double simplificationSimilarity(const Mesh& original, const Mesh& simplified, SimilaritySampling sampling) {
  Shape a, b;
  if (sampling == SimilaritySampling::Vertices) {
    a = prepare(original);
    b = prepare(simplified);
  } else {
    // The same number of samples on both, from the original's size: the two densities match
    // wherever the surfaces do.
    const size_t count = std::clamp<size_t>(original.triangleCount(), 500, 1500);
    a = prepareSampled(original, count);
    b = prepareSampled(simplified, count);
  }
  if (a.points.empty() || b.points.empty()) return a.points.empty() && b.points.empty() ? 1.0 : 0.0;
  double l_average = 0.5 * (a.l_average + b.l_average);
  double area_sum = 0;
  for (double x : a.areas) area_sum += x;
  for (double x : b.areas) area_sum += x;
  if (!(area_sum > 0)) return 1.0;
  double sd = (weightedSquaredSum(a, b, l_average) + weightedSquaredSum(b, a, l_average)) / area_sum;  // Eq. 2
  double norm = a.sum_squared + b.sum_squared;
  if (!(norm > 0)) return 1.0;
  return std::exp(-sd * double(a.points.size() + b.points.size()) / norm);  // Eq. 3
}

}  // namespace mepack
