#include "pipeline/similarity.h"

#include <algorithm>
#include <array>
#include <cmath>


namespace mepack {

SurfaceSample sampleMeshSurface(const Mesh& mesh, const Transform& transform, double weld_epsilon) {
  SurfaceSample s;
  // Welded per primitive on a grid of weld_epsilon: split vertices of a flat-shaded export
  // (bit-identical copies) always share a cell and become one vertex; two positions within
  // epsilon across a cell border stay apart, which only costs a duplicate vertex. (The shared
  // union-find weld of pipeline/weld.h is exact about epsilon but several times slower, and
  // this runs for every comparison.) Primitives are not welded to each other.
  double eps = weld_epsilon > 0 ? weld_epsilon : 1e-9;
  for (const Primitive& p : mesh.primitives) {
    size_t n = p.vertexCount();
    std::vector<std::pair<std::array<int64_t, 3>, uint32_t>> cells(n);
    for (size_t v = 0; v < n; ++v) {
      for (int k = 0; k < 3; ++k) cells[v].first[size_t(k)] = std::llround(double(p.positions[v * 3 + size_t(k)]) / eps);
      cells[v].second = uint32_t(v);
    }
    std::sort(cells.begin(), cells.end());
    std::vector<uint32_t> remap(n);
    for (size_t i = 0; i < n; ++i) {
      if (i == 0 || cells[i].first != cells[i - 1].first)
        s.points.push_back(transformPoint(transform, vertexPosition(p, cells[i].second)));
      remap[cells[i].second] = uint32_t(s.points.size() - 1);
    }
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
      uint32_t a = p.indices[t], b = p.indices[t + 1], c = p.indices[t + 2];
      if (a >= n || b >= n || c >= n) continue;
      a = remap[a], b = remap[b], c = remap[c];
      if (a == b || b == c || a == c) continue;
      s.triangles.insert(s.triangles.end(), {a, b, c});
    }
  }
  // Area-weighted vertex normals (the cross product's length is twice the area) and A_i.
  s.normals.assign(s.points.size(), Vec3{0, 0, 0});
  s.areas.assign(s.points.size(), 0.0);
  for (size_t t = 0; t < s.triangles.size(); t += 3) {
    const uint32_t* v = &s.triangles[t];
    Vec3 n = cross(sub(s.points[v[1]], s.points[v[0]]), sub(s.points[v[2]], s.points[v[0]]));
    double area = 0.5 * length(n);
    s.total_area += area;
    for (int k = 0; k < 3; ++k) {
      s.normals[v[k]] = add(s.normals[v[k]], n);
      s.areas[v[k]] += area;
    }
  }
  for (Vec3& n : s.normals) n = normalized(n);
  return s;
}

SimilarityShape prepareSimilarityShape(SurfaceSample surface, bool with_surface_tree) {
  SimilarityShape shape;
  Vec3 mn = {0, 0, 0}, mx = {0, 0, 0};
  for (size_t i = 0; i < surface.points.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      mn[k] = i == 0 ? surface.points[i][k] : std::min(mn[k], surface.points[i][k]);
      mx[k] = i == 0 ? surface.points[i][k] : std::max(mx[k], surface.points[i][k]);
    }
  // Coordinate initialization: the AABB centre goes to the origin.
  shape.centre = scale(add(mn, mx), 0.5);
  shape.extents = sub(mx, mn);
  shape.l_average = (shape.extents[0] + shape.extents[1] + shape.extents[2]) / 3.0;
  for (Vec3& p : surface.points) {
    p = sub(p, shape.centre);
    shape.sum_squared_norm += dot(p, p);
  }
  // Area-weighted surface centroid: independent of how the surface is tessellated.
  Vec3 centroid = {0, 0, 0};
  double area_sum = 0;
  for (size_t t = 0; t < surface.triangles.size(); t += 3) {
    const Vec3& a = surface.points[surface.triangles[t]];
    const Vec3& b = surface.points[surface.triangles[t + 1]];
    const Vec3& c = surface.points[surface.triangles[t + 2]];
    double area = 0.5 * length(cross(sub(b, a), sub(c, a)));
    centroid = add(centroid, scale(add(add(a, b), c), area / 3.0));
    area_sum += area;
  }
  if (area_sum > 0) centroid = scale(centroid, 1.0 / area_sum);
  for (int k = 0; k < 3; ++k)
    shape.centroid_in_box[k] = shape.extents[k] > 0 ? (centroid[k] + 0.5 * shape.extents[k]) / shape.extents[k] : 0.5;
  shape.tree = PointKdTree(surface.points);
  if (with_surface_tree) shape.surface_tree = TriangleTree(surface.points, surface.triangles);
  shape.surface = std::move(surface);
  return shape;
}

SimilarityShape prepareSimilarityShape(const Mesh& mesh, const Transform& transform, const SimilarityOptions& options) {
  return prepareSimilarityShape(sampleMeshSurface(mesh, transform, options.weld_epsilon), options.surface_correspondence);
}

bool passesDiscoveryJudgement(const SimilarityShape& a, const SimilarityShape& b, const SimilarityOptions& options) {
  double size = std::max(a.l_average, b.l_average);
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(a.extents[k] - b.extents[k]) > options.aabb_tolerance * size) return false;
    if (std::fabs(a.centroid_in_box[k] - b.centroid_in_box[k]) > options.centroid_tolerance) return false;
  }
  return true;
}

namespace {

// The normal at point c of triangle t of `shape`: its vertex normals interpolated by the
// barycentric coordinates of c (the face normal when the triangle is degenerate).
Vec3 surfaceNormal(const SimilarityShape& shape, uint32_t t, const Vec3& c) {
  std::array<uint32_t, 3> v = shape.surface_tree.triangle(t);
  const Vec3& a = shape.surface.points[v[0]];
  Vec3 e0 = sub(shape.surface.points[v[1]], a), e1 = sub(shape.surface.points[v[2]], a), e2 = sub(c, a);
  double d00 = dot(e0, e0), d01 = dot(e0, e1), d11 = dot(e1, e1), d20 = dot(e2, e0), d21 = dot(e2, e1);
  double denom = d00 * d11 - d01 * d01;
  if (!(denom > 0)) return normalized(cross(e0, e1));
  double wb = (d11 * d20 - d01 * d21) / denom, wc = (d00 * d21 - d01 * d20) / denom, wa = 1.0 - wb - wc;
  const std::vector<Vec3>& n = shape.surface.normals;
  Vec3 mixed = add(add(scale(n[v[0]], wa), scale(n[v[1]], wb)), scale(n[v[2]], wc));
  double len = length(mixed);
  return len > 1e-12 ? scale(mixed, 1.0 / len) : normalized(cross(e0, e1));
}

// One direction of the core calculation: for every vertex of `from`, its minimiser of Eq. 1 in
// `to`; returns sum A_i |P_i - Q_j|^2 and adds sum A_i to *area_sum.
double nearestUnderEq1(const SimilarityShape& from, const SimilarityShape& to, double l_average,
                       const SimilarityOptions& options, double* area_sum) {
  double weighted = 0;
  const std::vector<Vec3>& q_points = to.surface.points;
  const std::vector<Vec3>& q_normals = to.surface.normals;
  // D >= w1 |P - Q|; with w1 = 0 there is no bound and the search degenerates to a full scan.
  double lower = options.w1 > 0 ? options.w1 : 1e-300;
  bool surface = options.surface_correspondence && !to.surface_tree.empty();
  for (size_t i = 0; i < from.surface.points.size(); ++i) {
    const Vec3& p = from.surface.points[i];
    const Vec3& np = from.surface.normals[i];
    auto cost = [&](size_t j) {
      double c = std::clamp(dot(np, q_normals[j]), -1.0, 1.0);
      return options.w1 * length(sub(p, q_points[j])) + options.w2 * std::acos(c) * l_average;  // Eq. 1
    };
    double best_cost = 0;
    int64_t j = to.tree.minimize(p, lower, cost, &best_cost);
    if (j < 0) continue;
    Vec3 d = sub(p, q_points[size_t(j)]);
    if (surface) {
      Vec3 c;
      uint32_t t = 0;
      if (std::isfinite(to.surface_tree.closest(p, &c, &t))) {
        double value = options.w1 * length(sub(p, c)) +
                       options.w2 * std::acos(std::clamp(dot(np, surfaceNormal(to, t, c)), -1.0, 1.0)) * l_average;
        if (value < best_cost) d = sub(p, c);
      }
    }
    weighted += from.surface.areas[i] * dot(d, d);
    *area_sum += from.surface.areas[i];
  }
  return weighted;
}

}  // namespace

SimilarityResult coreSimilarity(const SimilarityShape& a, const SimilarityShape& b, const SimilarityOptions& options) {
  SimilarityResult r;
  r.m = a.surface.points.size();
  r.n = b.surface.points.size();
  if (r.m == 0 || r.n == 0) return r;
  double l_average = 0.5 * (a.l_average + b.l_average);
  double area_sum = 0;
  double weighted = nearestUnderEq1(a, b, l_average, options, &area_sum) +  // ListA
                    nearestUnderEq1(b, a, l_average, options, &area_sum);   // ListB
  r.sd = area_sum > 0 ? weighted / area_sum : 0;  // Eq. 2
  double norms = a.sum_squared_norm + b.sum_squared_norm;
  r.mean_squared_norm = norms / double(r.m + r.n);
  if (norms > 0)
    r.similarity = std::exp(-r.sd * double(r.m + r.n) / norms);  // Eq. 3
  else
    r.similarity = r.sd == 0 ? 1.0 : 0.0;  // both meshes are a single point
  return r;
}

SimilarityResult meshSimilarity(const Mesh& a, const Mesh& b, const SimilarityOptions& options) {
  return coreSimilarity(prepareSimilarityShape(a, kIdentityTransform, options),
                        prepareSimilarityShape(b, kIdentityTransform, options), options);
}

}  // namespace mepack
