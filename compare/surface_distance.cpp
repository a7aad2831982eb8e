#include "compare/surface_distance.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

#include "pipeline/weld.h"

namespace mepack {

TriangleSoup soupFromPrimitive(const Primitive& p, const Transform& transform) {
  TriangleSoup soup;
  soup.corners.reserve(p.indices.size());
  for (uint32_t i : p.indices) soup.corners.push_back(transformPoint(transform, vertexPosition(p, i)));
  return soup;
}

TriangleSoup soupFromMesh(const Mesh& mesh, const Transform& transform) {
  TriangleSoup soup;
  for (const Primitive& p : mesh.primitives) soup.append(soupFromPrimitive(p, transform));
  return soup;
}

TriangleSoup soupFromModel(const Model& model) {
  TriangleSoup soup;
  for (const Component& c : model.components)
    if (c.mesh >= 0 && size_t(c.mesh) < model.meshes.size()) soup.append(soupFromMesh(model.meshes[c.mesh], c.transform));
  return soup;
}

TriangleBvh::TriangleBvh(const TriangleSoup& soup) : soup_(soup) {
  const uint32_t n = uint32_t(soup_.triangleCount());
  if (n == 0) return;
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  std::vector<Vec3> centroids(n);
  for (uint32_t t = 0; t < n; ++t)
    centroids[t] = scale(add(add(soup_.corners[t * 3], soup_.corners[t * 3 + 1]), soup_.corners[t * 3 + 2]), 1.0 / 3);
  nodes_.reserve(2 * n / 4 + 2);
  build(0, n, centroids);
}

uint32_t TriangleBvh::build(uint32_t begin, uint32_t end, std::vector<Vec3>& centroids) {
  uint32_t index = uint32_t(nodes_.size());
  nodes_.push_back({});
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300}, clo = lo, chi = hi;
  for (uint32_t i = begin; i < end; ++i) {
    uint32_t t = order_[i];
    for (int k = 0; k < 3; ++k) {
      const Vec3& q = soup_.corners[t * 3 + k];
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], q[d]);
        hi[d] = std::max(hi[d], q[d]);
      }
    }
    for (int d = 0; d < 3; ++d) {
      clo[d] = std::min(clo[d], centroids[t][d]);
      chi[d] = std::max(chi[d], centroids[t][d]);
    }
  }
  nodes_[index].min = lo;
  nodes_[index].max = hi;
  if (end - begin <= 4) {
    nodes_[index].first = begin;
    nodes_[index].count = end - begin;
    return index;
  }
  int axis = 0;
  for (int d = 1; d < 3; ++d)
    if (chi[d] - clo[d] > chi[axis] - clo[axis]) axis = d;
  uint32_t mid = begin + (end - begin) / 2;
  // Ties broken by triangle index so the tree (and every query) is deterministic.
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](uint32_t x, uint32_t y) {
    return centroids[x][axis] < centroids[y][axis] || (centroids[x][axis] == centroids[y][axis] && x < y);
  });
  uint32_t left = build(begin, mid, centroids);
  uint32_t right = build(mid, end, centroids);
  nodes_[index].first = left;
  nodes_[index].right = right;
  nodes_[index].count = 0;
  return index;
}

namespace {
double boxDistanceSquared(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  double s = 0;
  for (int d = 0; d < 3; ++d) {
    double v = p[d] < lo[d] ? lo[d] - p[d] : (p[d] > hi[d] ? p[d] - hi[d] : 0);
    s += v * v;
  }
  return s;
}
}  // namespace

TriangleBvh::Hit TriangleBvh::closest(const Vec3& query) const {
  Hit hit;
  if (nodes_.empty()) return hit;
  double best = 1e300;
  struct Item {
    uint32_t node;
    double d2;
  };
  // Median splits keep the depth below 2 log2(n) + 2; 128 slots cover any 32-bit count.
  Item stack[128];
  int top = 0;
  stack[top++] = {0, boxDistanceSquared(query, nodes_[0].min, nodes_[0].max)};
  while (top > 0) {
    Item item = stack[--top];
    if (item.d2 >= best) continue;
    const Node& node = nodes_[item.node];
    if (node.count > 0) {
      for (uint32_t i = node.first; i < node.first + node.count; ++i) {
        uint32_t t = order_[i];
        Vec3 q = closestPointOnTriangle(query, soup_.corners[t * 3], soup_.corners[t * 3 + 1], soup_.corners[t * 3 + 2]);
        Vec3 d = sub(q, query);
        double d2 = dot(d, d);
        if (d2 < best || (d2 == best && t < hit.triangle)) {
          best = d2;
          hit.triangle = t;
          hit.point = q;
        }
      }
      continue;
    }
    uint32_t left = node.first;
    uint32_t right = node.right;
    double dl = boxDistanceSquared(query, nodes_[left].min, nodes_[left].max);
    double dr = boxDistanceSquared(query, nodes_[right].min, nodes_[right].max);
    // Push the farther child first so the nearer one is searched first.
    if (dl < dr) {
      stack[top++] = {right, dr};
      stack[top++] = {left, dl};
    } else {
      stack[top++] = {left, dl};
      stack[top++] = {right, dr};
    }
  }
  hit.distance = std::sqrt(best);
  return hit;
}

void TriangleBvh::forEachWithin(const Vec3& query, double radius, const std::function<void(const Hit&)>& visit) const {
  if (nodes_.empty() || !(radius >= 0)) return;
  const double r2 = radius * radius;
  uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (boxDistanceSquared(query, node.min, node.max) > r2) continue;
    if (node.count > 0) {
      for (uint32_t i = node.first; i < node.first + node.count; ++i) {
        uint32_t t = order_[i];
        Vec3 q = closestPointOnTriangle(query, soup_.corners[t * 3], soup_.corners[t * 3 + 1], soup_.corners[t * 3 + 2]);
        Vec3 d = sub(q, query);
        double d2 = dot(d, d);
        if (d2 > r2) continue;
        Hit hit;
        hit.distance = std::sqrt(d2);
        hit.triangle = t;
        hit.point = q;
        visit(hit);
      }
      continue;
    }
    stack[top++] = node.right;
    stack[top++] = node.first;
  }
}

bool TriangleBvh::within(const Vec3& query, double radius) const { return findWithin(query, radius) >= 0; }

int64_t TriangleBvh::findWithin(const Vec3& query, double radius) const {
  if (nodes_.empty()) return -1;
  const double r2 = radius * radius;
  uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (boxDistanceSquared(query, node.min, node.max) > r2) continue;
    if (node.count > 0) {
      for (uint32_t i = node.first; i < node.first + node.count; ++i) {
        uint32_t t = order_[i];
        Vec3 d = sub(closestPointOnTriangle(query, soup_.corners[t * 3], soup_.corners[t * 3 + 1], soup_.corners[t * 3 + 2]), query);
        if (dot(d, d) <= r2) return int64_t(t);
      }
      continue;
    }
    stack[top++] = node.right;
    stack[top++] = node.first;
  }
  return -1;
}

double TriangleBvh::distanceWithin(const Vec3& query, double radius) const {
  const double r2 = radius * radius;
  double best = std::nextafter(r2, 1e300);
  if (nodes_.empty()) return 2 * radius + 1;
  uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (boxDistanceSquared(query, node.min, node.max) >= best) continue;
    if (node.count > 0) {
      for (uint32_t i = node.first; i < node.first + node.count; ++i) {
        uint32_t t = order_[i];
        Vec3 d = sub(closestPointOnTriangle(query, soup_.corners[t * 3], soup_.corners[t * 3 + 1], soup_.corners[t * 3 + 2]), query);
        best = std::min(best, dot(d, d));
      }
      if (best == 0) return 0;
      continue;
    }
    // Nearer child first (pushed last), so `best` shrinks early.
    const uint32_t left = node.first, right = node.right;
    if (boxDistanceSquared(query, nodes_[left].min, nodes_[left].max) < boxDistanceSquared(query, nodes_[right].min, nodes_[right].max)) {
      stack[top++] = right;
      stack[top++] = left;
    } else {
      stack[top++] = left;
      stack[top++] = right;
    }
  }
  return best <= r2 ? std::sqrt(best) : 2 * radius + 1;
}

std::vector<SurfacePointSample> sampleSurface(const TriangleSoup& soup, size_t samples, bool include_vertices) {
  std::vector<SurfacePointSample> out;
  const size_t n = soup.triangleCount();
  if (n == 0) return out;
  std::vector<double> cumulative(n);
  double total = 0;
  for (size_t t = 0; t < n; ++t) {
    total += 0.5 * length(cross(sub(soup.corners[t * 3 + 1], soup.corners[t * 3]), sub(soup.corners[t * 3 + 2], soup.corners[t * 3])));
    cumulative[t] = total;
  }
  out.reserve(samples + (include_vertices ? soup.corners.size() : 0));
  if (include_vertices)
    for (size_t i = 0; i < soup.corners.size(); ++i) out.push_back({soup.corners[i], uint32_t(i / 3)});
  if (!(total > 0)) return out;
  // R2 sequence (Roberts 2018): well spread barycentrics, the same on every run.
  const double g = 1.32471795724474602596;
  const double a1 = 1.0 / g, a2 = 1.0 / (g * g);
  size_t t = 0;
  for (size_t i = 0; i < samples; ++i) {
    double target = (double(i) + 0.5) / double(samples) * total;
    while (t + 1 < n && cumulative[t] < target) ++t;
    double u = std::fmod(0.5 + a1 * double(i + 1), 1.0), v = std::fmod(0.5 + a2 * double(i + 1), 1.0);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const Vec3& a = soup.corners[t * 3];
    Vec3 p = add(a, add(scale(sub(soup.corners[t * 3 + 1], a), u), scale(sub(soup.corners[t * 3 + 2], a), v)));
    out.push_back({p, uint32_t(t)});
  }
  return out;
}

namespace {

Vec3 soupNormal(const TriangleSoup& s, uint32_t t) {
  return normalized(cross(sub(s.corners[t * 3 + 1], s.corners[t * 3]), sub(s.corners[t * 3 + 2], s.corners[t * 3])));
}

struct OneSided {
  double max = 0, sum_squares = 0, normal_sum = 0, normal_max = 0;
  size_t count = 0, normal_count = 0;
};

OneSided measure(const TriangleSoup& from, const TriangleBvh& to_bvh, const TriangleSoup& to, const SurfaceDistanceOptions& o) {
  OneSided r;
  for (const SurfacePointSample& s : sampleSurface(from, o.samples, o.include_vertices)) {
    TriangleBvh::Hit h = to_bvh.closest(s.point);
    r.max = std::max(r.max, h.distance);
    r.sum_squares += h.distance * h.distance;
    ++r.count;
    Vec3 na = soupNormal(from, s.triangle), nb = soupNormal(to, h.triangle);
    if (dot(na, na) > 0 && dot(nb, nb) > 0) {
      double angle = std::acos(std::clamp(dot(na, nb), -1.0, 1.0)) * 180.0 / M_PI;
      r.normal_sum += angle;
      r.normal_max = std::max(r.normal_max, angle);
      ++r.normal_count;
    }
  }
  return r;
}

}  // namespace

SurfaceDistance surfaceDistance(const TriangleSoup& a, const TriangleSoup& b, const SurfaceDistanceOptions& options) {
  SurfaceDistance d;
  if (a.triangleCount() == 0 || b.triangleCount() == 0) return d;
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const Vec3& q : a.corners)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], q[k]);
      hi[k] = std::max(hi[k], q[k]);
    }
  d.diagonal = length(sub(hi, lo));
  TriangleBvh bvh_a(a), bvh_b(b);
  OneSided ab = measure(a, bvh_b, b, options);
  OneSided ba = measure(b, bvh_a, a, options);
  d.a_to_b_max = ab.max;
  d.b_to_a_max = ba.max;
  d.hausdorff = std::max(ab.max, ba.max);
  size_t count = ab.count + ba.count;
  d.rms = count ? std::sqrt((ab.sum_squares + ba.sum_squares) / double(count)) : 0;
  size_t ncount = ab.normal_count + ba.normal_count;
  d.normal_deviation_mean_degrees = ncount ? (ab.normal_sum + ba.normal_sum) / double(ncount) : 0;
  d.normal_deviation_max_degrees = std::max(ab.normal_max, ba.normal_max);
  d.samples_a = ab.count;
  d.samples_b = ba.count;
  d.hausdorff_relative = d.diagonal > 0 ? d.hausdorff / d.diagonal : 0;
  d.rms_relative = d.diagonal > 0 ? d.rms / d.diagonal : 0;
  d.valid = true;
  return d;
}

EdgeCounts countEdges(const Mesh& mesh, float position_epsilon) {
  // Merge all primitives into one position-only primitive so that material seams weld.
  Primitive merged;
  for (const Primitive& p : mesh.primitives) {
    uint32_t base = uint32_t(merged.vertexCount());
    merged.positions.insert(merged.positions.end(), p.positions.begin(), p.positions.end());
    for (uint32_t i : p.indices) merged.indices.push_back(base + i);
  }
  return countEdges(merged, position_epsilon);
}

EdgeCounts countEdges(const Primitive& p, float position_epsilon) {
  PositionWeld w = weldPositionsOnly(p, position_epsilon);
  std::vector<std::pair<uint64_t, uint32_t>> edges;
  edges.reserve(p.indices.size());
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    uint32_t v[3] = {w.remap[p.indices[t * 3]], w.remap[p.indices[t * 3 + 1]], w.remap[p.indices[t * 3 + 2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t x = v[k], y = v[(k + 1) % 3];
      if (x > y) std::swap(x, y);
      edges.push_back({(uint64_t(x) << 32) | y, 0});
    }
  }
  std::sort(edges.begin(), edges.end());
  EdgeCounts c;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    size_t uses = j - i;
    ++c.edges;
    if (uses == 1) ++c.boundary_edges;
    if (uses >= 3) ++c.non_manifold_edges;
    i = j;
  }
  return c;
}

}  // namespace mepack
