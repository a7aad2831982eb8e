#include "pipeline/edge_collapse.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <queue>

namespace mepack {

CollapseMesh::CollapseMesh(const Mesh& mesh, SurfaceDivision division) : division_(std::move(division)) {
  const size_t vertex_count = division_.vertex_position.size();
  std::vector<Vec3> points(vertex_count);
  normals_.assign(vertex_count * 3, 0.0);
  uvs_.assign(vertex_count * 2, 0.0);
  colors_.assign(vertex_count * 4, 0.0);
  for (size_t k = 0; k < mesh.primitives.size(); ++k) {
    const Primitive& p = mesh.primitives[k];
    const size_t base = division_.primitive_vertex_base[k];
    for (size_t v = 0; v < p.vertexCount(); ++v) {
      points[base + v] = vertexPosition(p, v);
      for (int c = 0; c < 3 && !p.normals.empty(); ++c) normals_[(base + v) * 3 + c] = p.normals[v * 3 + c];
      for (int c = 0; c < 2 && !p.uvs.empty(); ++c) uvs_[(base + v) * 2 + c] = p.uvs[v * 2 + c];
      for (int c = 0; c < 4 && !p.colors.empty(); ++c) colors_[(base + v) * 4 + c] = p.colors[v * 4 + c];
    }
  }
  vertex_position_ = division_.vertex_position;
  triangles_ = division_.triangles;
  const uint32_t position_count = division_.position_count;
  position_.assign(position_count, Vec3{0, 0, 0});
  position_alive_.assign(position_count, 0);
  position_vertices_.assign(position_count, {});
  position_triangles_.assign(position_count, {});
  for (uint32_t v = uint32_t(vertex_count); v-- > 0;) position_[vertex_position_[v]] = points[v];  // lowest vertex wins
  const size_t triangle_count = triangles_.size() / 3;
  triangle_alive_.assign(triangle_count, 0);
  std::vector<uint8_t> used(vertex_count, 0);
  // Exact duplicates (same primitive, same positions in the same cyclic order) are dropped: they
  // add nothing visible, and they make every edge they touch non-manifold, which would freeze
  // the whole part (some IFC exporters write a body once per representation item). A copy
  // with the opposite orientation (a double-sided face) is kept.
  std::vector<std::array<uint32_t, 4>> keys;
  keys.reserve(triangle_count);
  for (uint32_t t = 0; t < triangle_count; ++t) {
    std::array<uint32_t, 3> f = {trianglePosition(t, 0), trianglePosition(t, 1), trianglePosition(t, 2)};
    std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    keys.push_back({division_.triangle_primitive[t], f[0], f[1], f[2]});
  }
  std::vector<uint32_t> order(triangle_count);
  for (uint32_t t = 0; t < triangle_count; ++t) order[t] = t;
  std::sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return keys[x] != keys[y] ? keys[x] < keys[y] : x < y; });
  std::vector<uint8_t> duplicate(triangle_count, 0);
  for (size_t i = 1; i < order.size(); ++i)
    if (keys[order[i]] == keys[order[i - 1]]) duplicate[order[i]] = 1;  // the lowest index stays
  for (uint32_t t = 0; t < triangle_count; ++t) {
    uint32_t p0 = trianglePosition(t, 0), p1 = trianglePosition(t, 1), p2 = trianglePosition(t, 2);
    if (p0 == p1 || p1 == p2 || p0 == p2) continue;  // degenerate at position level: dropped
    if (duplicate[t]) continue;
    triangle_alive_[t] = 1;
    ++alive_triangles_;
    for (int c = 0; c < 3; ++c) {
      uint32_t p = trianglePosition(t, c);
      position_triangles_[p].push_back(t);
      position_alive_[p] = 1;
      used[triangles_[t * 3 + c]] = 1;
    }
  }
  for (uint32_t v = 0; v < vertex_count; ++v)
    if (used[v]) position_vertices_[vertex_position_[v]].push_back(v);
}

const std::vector<uint32_t>& CollapseMesh::trianglesAround(uint32_t p) {
  std::vector<uint32_t>& list = position_triangles_[p];
  list.erase(std::remove_if(list.begin(), list.end(), [this](uint32_t t) { return !triangle_alive_[t]; }), list.end());
  return list;
}

void CollapseMesh::neighbours(uint32_t p, std::vector<uint32_t>& out) {
  out.clear();
  for (uint32_t t : trianglesAround(p))
    for (int c = 0; c < 3; ++c) {
      uint32_t q = trianglePosition(t, c);
      if (q != p) out.push_back(q);
    }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

void CollapseMesh::edgeTriangles(uint32_t a, uint32_t b, std::vector<uint32_t>& out) {
  out.clear();
  for (uint32_t t : trianglesAround(a))
    if (trianglePosition(t, 0) == b || trianglePosition(t, 1) == b || trianglePosition(t, 2) == b) out.push_back(t);
}

namespace {

struct HeapEntry {
  double cost;
  uint32_t a, b;
  uint32_t version_a, version_b;
  bool operator>(const HeapEntry& o) const {
    if (cost != o.cost) return cost > o.cost;
    if (a != o.a) return a > o.a;
    return b > o.b;
  }
};

// Spacing of the grid on new triangles, in units of the error bound.
constexpr double kGridSpacing = 4.0;

double pointTriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  return length(sub(closestPointOnTriangle(p, a, b, c), p));
}

}  // namespace

bool CollapseMesh::validate(const CollapseCandidate& c, CollapseCounters& counters, const CollapseSettings& settings, bool measure) {
  const uint32_t a = c.from, b = c.to;
  std::vector<uint32_t>& edge = scratch_a_;
  edgeTriangles(a, b, edge);
  if (edge.empty()) {
    ++counters.rejected_topology;
    return false;
  }
  // Link condition: the common neighbours of a and b are exactly the apexes of the edge's triangles.
  std::vector<uint32_t>& na = scratch_b_;
  std::vector<uint32_t>& nb = scratch_c_;
  neighbours(a, na);
  neighbours(b, nb);
  std::vector<uint32_t> common, apex;
  std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
  for (uint32_t t : edge)
    for (int k = 0; k < 3; ++k) {
      uint32_t q = trianglePosition(t, k);
      if (q != a && q != b) apex.push_back(q);
    }
  std::sort(apex.begin(), apex.end());
  apex.erase(std::unique(apex.begin(), apex.end()), apex.end());
  if (common != apex) {
    ++counters.rejected_topology;
    return false;
  }

  auto corner = [&](uint32_t t, int k) -> const Vec3& {
    uint32_t q = trianglePosition(t, k);
    return (q == a || q == b) ? c.position : position_[q];
  };
  auto in_edge = [&](uint32_t t) { return std::find(edge.begin(), edge.end(), t) != edge.end(); };

  // The survivor's new fan: every surviving triangle of a or b.
  std::vector<uint32_t> fan;
  for (uint32_t t : trianglesAround(a))
    if (!in_edge(t)) fan.push_back(t);
  for (uint32_t t : trianglesAround(b))
    if (!in_edge(t) && std::find(fan.begin(), fan.end(), t) == fan.end()) fan.push_back(t);

  // No flips, no new degenerate triangles.
  const double cos_max = std::cos(settings.max_normal_change_degrees * M_PI / 180.0);
  const double cos_facing = settings.max_facing_change_degrees > 0 ? std::cos(settings.max_facing_change_degrees * M_PI / 180.0) : cos_max;

  for (uint32_t t : fan) {
    const Vec3 &p0 = position_[trianglePosition(t, 0)], &p1 = position_[trianglePosition(t, 1)], &p2 = position_[trianglePosition(t, 2)];
    Vec3 before = cross(sub(p1, p0), sub(p2, p0));
    Vec3 after = cross(sub(corner(t, 1), corner(t, 0)), sub(corner(t, 2), corner(t, 0)));
    double lb = length(before), la = length(after);
    if (!(la > 1e-9 * lb) || !(la > 0)) {
      ++counters.rejected_flip;
      return false;
    }
    if (lb > 0 && dot(before, after) < cos_max * lb * la) {
      ++counters.rejected_flip;
      return false;
    }
  }

  measured_error_ = 0;
  if (settings.max_error > 0 && original_bvh_) {
    const double tol = settings.max_error;
    double worst = 0;
    const TriangleSoup& original = original_bvh_->soup();
    auto near_original = [&](const Vec3& p) {
      if (measure) {
        double d = original_bvh_->distanceWithin(p, tol);
        worst = std::max(worst, d);
        return d <= tol;
      }
      // Samples of one fan mostly lie over the same few original triangles: try those first.
      const double t2 = tol * tol;
      for (uint32_t h : hints_) {
        if (h >= original.triangleCount()) continue;
        Vec3 d = sub(closestPointOnTriangle(p, original.corners[h * 3], original.corners[h * 3 + 1], original.corners[h * 3 + 2]), p);
        if (dot(d, d) <= t2) return true;
      }
      int64_t t = original_bvh_->findWithin(p, tol);
      if (t < 0) return false;
      std::memmove(hints_ + 1, hints_, sizeof(hints_) - sizeof(hints_[0]));
      hints_[0] = uint32_t(t);
      return true;
    };
    // An original point must stay near simplified triangles that face the same way as its own
    // original triangle (within max_normal_change): near any triangle is not enough, since a
    // chord cut across a cylinder's rim stays close to the cap while the side moves in by the
    // chord's sagitta. Returns the distance to the nearest such triangle (> tol: none in reach).
    // Without `measure` the search stops at the first triangle within the bound.
    const double enough = measure ? 0.0 : tol;
    // Triangles after the collapse with their unit normals, computed once per list.
    auto geometry = [&](const std::vector<uint32_t>& triangles, std::vector<FanTriangle>& out) {
      out.clear();
      for (uint32_t t : triangles) {
        FanTriangle f{t, corner(t, 0), corner(t, 1), corner(t, 2), {0, 0, 0}};
        Vec3 n = cross(sub(f.q1, f.q0), sub(f.q2, f.q0));
        double ln = length(n);
        if (!(ln > 0)) continue;
        f.normal = scale(n, 1.0 / ln);
        out.push_back(f);
      }
    };
    auto fan_distance = [&](const OwnedPoint& p, const std::vector<FanTriangle>& triangles, uint32_t* nearest = nullptr) {
      double best = 2 * tol + 1;
      for (const FanTriangle& f : triangles) {
        if (dot(f.normal, p.normal) < cos_facing) continue;
        double d = pointTriangleDistance(p.point, f.q0, f.q1, f.q2);
        if (d < best) {
          best = d;
          if (nearest) *nearest = f.t;
          if (best <= enough) break;
        }
      }
      return best;
    };
    auto touches_edge = [&](uint32_t t) {
      for (int k = 0; k < 3; ++k) {
        uint32_t q = trianglePosition(t, k);
        if (q == a || q == b) return true;
      }
      return false;
    };
    // Simplified -> original: the new vertex and a barycentric grid on each new triangle (n
    // steps per side: 3 for small triangles -- the centre and the edge thirds -- up to 8 for
    // long ones, where the surface under a sliver can leave a coarse grid's points).
    bool ok = near_original(c.position);
    for (size_t i = 0; ok && i < fan.size(); ++i) {
      uint32_t t = fan[i];
      const Vec3 &p0 = corner(t, 0), &p1 = corner(t, 1), &p2 = corner(t, 2);
      const double longest = std::max({length(sub(p1, p0)), length(sub(p2, p1)), length(sub(p0, p2))});
      const int n = int(std::clamp(std::ceil(longest / (kGridSpacing * tol)), 3.0, 8.0));
      for (int u = 0; ok && u <= n; ++u)
        for (int v = 0; ok && u + v <= n; ++v) {
          const int w = n - u - v;
          if (u == n || v == n || w == n) continue;  // corners: checked as vertices
          ok = near_original(add(add(scale(p0, double(u) / n), scale(p1, double(v) / n)), scale(p2, double(w) / n)));
        }
    }
    // Original -> simplified. Each original point is owned by a position and lies near one
    // of its triangles. The points of the two ends must lie near the new fan, the neighbours'
    // points near their own changed fans; a point that does not is looked up among all
    // triangles of the neighbourhood after the collapse and handed to a corner of the nearest
    // (so ownership follows the surface instead of failing where the surface is still close).
    pending_moves_.clear();
    std::vector<uint32_t>& ring = ring_;
    ring.clear();
    std::set_union(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(ring));
    std::vector<uint32_t>& wide = wide_;
    wide.clear();
    bool have_wide = false;
    auto ensure_wide = [&]() {
      if (have_wide) return;
      have_wide = true;
      wide = fan;
      for (uint32_t u : ring) {
        if (u == a || u == b) continue;
        for (uint32_t t : trianglesAround(u))
          if (!in_edge(t)) wide.push_back(t);
      }
      std::sort(wide.begin(), wide.end());
      wide.erase(std::unique(wide.begin(), wide.end()), wide.end());
      geometry(wide, wide_geo_);
    };
    auto check = [&](uint32_t owner, uint32_t i, const std::vector<FanTriangle>& first) {
      OwnedPoint& p = owned_points_[owner][i];
      // Its witness is untouched by this collapse and unchanged since it was found: still near.
      if (owner != a && owner != b && p.witness != UINT32_MAX && triangle_alive_[p.witness] &&
          triangle_stamp_[p.witness] == p.witness_stamp && !touches_edge(p.witness)) {
        worst = std::max(worst, p.witness_distance);
        return true;
      }
      uint32_t found = UINT32_MAX;
      double d = fan_distance(p, first, &found);
      if (d > tol) {
        ensure_wide();
        uint32_t t = UINT32_MAX;
        double w = fan_distance(p, wide_geo_, &t);
        if (w <= tol) {
          uint32_t to = trianglePosition(t, 0);
          if (to == a) to = b;
          if (to != owner) pending_moves_.push_back({owner, i, to});
        }
        d = std::min(d, w);
        found = UINT32_MAX;
      }
      // Remember a triangle of the owner's own fan that this collapse leaves as it is (then the
      // witness holds whether or not the collapse happens, and the owner is re-checked whenever
      // a collapse changes it, since the owner is one of its corners).
      if (d <= tol && found != UINT32_MAX && owner != a && owner != b && !touches_edge(found)) {
        p.witness = found;
        p.witness_stamp = triangle_stamp_[found];
        p.witness_distance = d;
      }
      worst = std::max(worst, d);
      return d <= tol;
    };
    geometry(fan, fan_geo_);
    for (uint32_t owner : {a, b})
      for (uint32_t i = 0; ok && i < owned_points_[owner].size(); ++i) ok = check(owner, i, fan_geo_);
    if (ok) {
      std::vector<uint32_t>& own_fan = own_fan_;
      for (uint32_t u : ring) {
        if (u == a || u == b) continue;
        own_fan.clear();
        for (uint32_t t : trianglesAround(u))
          if (!in_edge(t)) own_fan.push_back(t);
        bool have_geometry = false;
        for (uint32_t i = 0; ok && i < owned_points_[u].size(); ++i) {
          // Most points are settled by their witness; build the fan's geometry only if needed.
          const OwnedPoint& p = owned_points_[u][i];
          if (!have_geometry && !(p.witness != UINT32_MAX && triangle_alive_[p.witness] &&
                                  triangle_stamp_[p.witness] == p.witness_stamp && !touches_edge(p.witness))) {
            geometry(own_fan, own_geo_);
            have_geometry = true;
          }
          ok = check(u, i, own_geo_);
        }
        if (!ok) break;
      }
    }
    if (!ok) {
      ++counters.rejected_error;
      return false;
    }
    measured_error_ = worst;
  }
  return true;
}

void CollapseMesh::apply(const CollapseCandidate& c) {
  const uint32_t a = c.from, b = c.to;
  std::vector<uint32_t> edge;
  edgeTriangles(a, b, edge);
  const Vec3 pa = position_[a], pb = position_[b];
  const Vec3 d = sub(pb, pa);
  const double dd = dot(d, d);
  const double s = dd > 0 ? std::clamp(dot(sub(c.position, pa), d) / dd, 0.0, 1.0) : 1.0;

  for (uint32_t t : edge) {
    triangle_alive_[t] = 0;
    --alive_triangles_;
  }
  std::vector<uint32_t> moved;
  for (uint32_t va : position_vertices_[a]) {
    // The partner of va: its neighbour at b in a triangle on the edge (lowest id if several).
    uint32_t vb = UINT32_MAX;
    for (uint32_t t : edge) {
      bool has = false;
      uint32_t cand = UINT32_MAX;
      for (int k = 0; k < 3; ++k) {
        uint32_t v = triangles_[t * 3 + k];
        if (v == va) has = true;
        if (vertex_position_[v] == b) cand = v;
      }
      if (has && cand != UINT32_MAX) vb = std::min(vb, cand);
    }
    if (vb == UINT32_MAX) {
      // Associated vertex of another surface (or across a seam): it moves with the position.
      vertex_position_[va] = b;
      moved.push_back(va);
      continue;
    }
    auto lerp = [&](std::vector<double>& values, int width) {
      for (int k = 0; k < width; ++k)
        values[vb * width + k] = (1 - s) * values[va * width + k] + s * values[vb * width + k];
    };
    lerp(normals_, 3);
    Vec3 n = normalized({normals_[vb * 3], normals_[vb * 3 + 1], normals_[vb * 3 + 2]});
    for (int k = 0; k < 3; ++k) normals_[vb * 3 + k] = n[k];
    lerp(uvs_, 2);
    lerp(colors_, 4);
    for (uint32_t t : position_triangles_[a]) {
      if (!triangle_alive_[t]) continue;
      for (int k = 0; k < 3; ++k)
        if (triangles_[t * 3 + k] == va) triangles_[t * 3 + k] = vb;
    }
    vertex_position_[va] = b;  // dead vertex; kept consistent
  }
  for (uint32_t v : moved) position_vertices_[b].push_back(v);
  position_vertices_[a].clear();
  position_[b] = c.position;
  position_alive_[a] = 0;
  for (uint32_t t : position_triangles_[a])
    if (triangle_alive_[t]) position_triangles_[b].push_back(t);
  position_triangles_[a].clear();
  position_triangles_[a].shrink_to_fit();
  if (!triangle_stamp_.empty())
    for (uint32_t t : position_triangles_[b]) ++triangle_stamp_[t];  // b moved: its fan changed

  if (!owned_points_.empty()) {
    // Hand points found near other triangles to their new owners (per owner, highest index
    // first, so the remaining indices stay valid); the vanishing end's remaining points go to
    // the survivor.
    std::sort(pending_moves_.begin(), pending_moves_.end(), [](const PendingMove& x, const PendingMove& y) {
      return x.owner != y.owner ? x.owner < y.owner : x.index > y.index;
    });
    for (const PendingMove& m : pending_moves_) {
      owned_points_[m.to].push_back(owned_points_[m.owner][m.index]);
      owned_points_[m.owner].erase(owned_points_[m.owner].begin() + m.index);
    }
    pending_moves_.clear();
    owned_points_[b].insert(owned_points_[b].end(), owned_points_[a].begin(), owned_points_[a].end());
    owned_points_[a].clear();
    owned_points_[a].shrink_to_fit();
  }
}

CollapseCounters CollapseMesh::simplify(CollapsePolicy& policy, const CollapseSettings& settings) {
  CollapseCounters counters;
  policy.initialize(*this);
  const uint32_t n = positionCount();
  if (settings.max_error > 0) {
    TriangleSoup soup;
    owned_points_.assign(n, {});
    // Each original point is owned by one position and tagged with the unit normal of the
    // original triangle it samples: the triangle's centre (owned by its lowest corner), its edge
    // midpoints (by the lower end) and its corners (by themselves; one copy per direction).
    for (uint32_t t = 0; t < triangles_.size() / 3; ++t) {
      if (!triangle_alive_[t]) continue;
      uint32_t p[3] = {trianglePosition(t, 0), trianglePosition(t, 1), trianglePosition(t, 2)};
      for (uint32_t q : p) soup.corners.push_back(position_[q]);
      Vec3 n = normalized(cross(sub(position_[p[1]], position_[p[0]]), sub(position_[p[2]], position_[p[0]])));
      if (!(dot(n, n) > 0)) continue;
      uint32_t owner = std::min({p[0], p[1], p[2]});
      owned_points_[owner].push_back({scale(add(add(position_[p[0]], position_[p[1]]), position_[p[2]]), 1.0 / 3), n});
      for (int k = 0; k < 3; ++k) {
        uint32_t a = std::min(p[k], p[(k + 1) % 3]), b = std::max(p[k], p[(k + 1) % 3]);
        owned_points_[a].push_back({scale(add(position_[a], position_[b]), 0.5), n});
        std::vector<OwnedPoint>& own = owned_points_[p[k]];
        bool have = false;
        for (const OwnedPoint& o : own)
          if (o.point == position_[p[k]] && dot(o.normal, n) > 0.94) have = true;  // within ~20 degrees
        if (!have) own.push_back({position_[p[k]], n});
      }
    }
    original_bvh_ = std::make_unique<TriangleBvh>(soup);
    triangle_stamp_.assign(triangles_.size() / 3, 0);
  }

  std::vector<uint32_t> version(n, 0);
  std::priority_queue<HeapEntry, std::vector<HeapEntry>, std::greater<HeapEntry>> heap;
  CollapseCandidate candidate;
  auto push = [&](uint32_t a, uint32_t b) {
    if (a > b) std::swap(a, b);
    if (policy.evaluate(*this, a, b, candidate)) heap.push({candidate.cost, a, b, version[a], version[b]});
  };
  {
    std::vector<uint64_t> edges;
    for (uint32_t t = 0; t < triangles_.size() / 3; ++t) {
      if (!triangle_alive_[t]) continue;
      for (int k = 0; k < 3; ++k) {
        uint32_t a = trianglePosition(t, k), b = trianglePosition(t, (k + 1) % 3);
        if (a > b) std::swap(a, b);
        edges.push_back((uint64_t(a) << 32) | b);
      }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (uint64_t e : edges) push(uint32_t(e >> 32), uint32_t(e & 0xffffffffu));
  }

  const bool measure = settings.max_error > 0 && policy.measuresError();
  size_t next_checkpoint = 0;
  std::vector<uint32_t> edge, surfaces, affected, around;
  std::vector<CollapseCandidate> alternatives;
  std::vector<PendingMove> best_moves;
  while (!heap.empty()) {
    if (alive_triangles_ <= settings.target_triangles || policy.exhausted()) break;
    while (next_checkpoint < settings.checkpoints.size() && alive_triangles_ < settings.checkpoints[next_checkpoint]) {
      ++next_checkpoint;
      if (settings.on_checkpoint && !settings.on_checkpoint(alive_triangles_)) {
        counters.stopped_by_checkpoint = true;
        return counters;
      }
    }
    HeapEntry top = heap.top();
    heap.pop();
    if (!position_alive_[top.a] || !position_alive_[top.b]) continue;
    if (version[top.a] != top.version_a || version[top.b] != top.version_b) continue;
    if (!policy.evaluate(*this, top.a, top.b, candidate)) continue;
    if (measure) {
      // Measure every candidate of the edge; keep the one with the lowest measured cost.
      policy.alternatives(*this, top.a, top.b, alternatives);
      if (alternatives.empty()) alternatives.push_back(candidate);
      CollapseCounters trial;
      double best_key = 0;
      bool found = false;
      for (CollapseCandidate& alt : alternatives) {
        if (!validate(alt, trial, settings, true)) continue;
        alt.error = measured_error_;
        const double key = policy.measuredCost(alt);
        if (!found || key < best_key) {
          found = true;
          best_key = key;
          candidate = alt;
          best_moves.swap(pending_moves_);
        }
      }
      if (!found) {
        // Count the rejection once, by the first reason.
        if (trial.rejected_topology) ++counters.rejected_topology;
        else if (trial.rejected_flip) ++counters.rejected_flip;
        else ++counters.rejected_error;
        continue;
      }
      pending_moves_.swap(best_moves);
      // Lazy update: the key was an estimate (or a measurement before the neighbourhood
      // changed); collapse only if the measured cost does not rank it later.
      if (best_key > top.cost * (1 + 1e-9) + 1e-300) {
        heap.push({best_key, top.a, top.b, top.version_a, top.version_b});
        continue;
      }
    } else if (!validate(candidate, counters, settings, false)) {
      // The policy's next choices for the same edge (counted once, as the first rejection).
      policy.fallbacks(*this, top.a, top.b, candidate, alternatives);
      CollapseCounters trial;
      bool found = false;
      for (const CollapseCandidate& alt : alternatives)
        if (validate(alt, trial, settings, false)) {
          candidate = alt;
          found = true;
          break;
        }
      if (!found) continue;
    }
    edgeTriangles(candidate.from, candidate.to, edge);
    surfaces.clear();
    for (uint32_t t : edge) surfaces.push_back(triangleSurface(t));
    std::sort(surfaces.begin(), surfaces.end());
    surfaces.erase(std::unique(surfaces.begin(), surfaces.end()), surfaces.end());
    if (!policy.admit(*this, candidate)) {
      ++counters.rejected_policy;
      continue;
    }
    apply(candidate);
    ++counters.collapses;
    policy.committed(*this, candidate, surfaces);

    // Re-evaluate the edges whose candidates changed.
    affected.clear();
    affected.push_back(candidate.to);
    if (policy.refreshNeighbourhood()) {
      neighbours(candidate.to, around);
      affected.insert(affected.end(), around.begin(), around.end());
    }
    for (uint32_t u : affected) ++version[u];
    std::sort(affected.begin(), affected.end());
    for (uint32_t u : affected) {
      neighbours(u, around);
      for (uint32_t w : around) {
        if (w < u && std::binary_search(affected.begin(), affected.end(), w)) continue;  // pushed from w
        push(u, w);
      }
    }
  }
  return counters;
}

Mesh CollapseMesh::extract(const Mesh& original) const {
  Mesh out;
  out.name = original.name;
  for (size_t k = 0; k < original.primitives.size(); ++k) {
    const Primitive& src = original.primitives[k];
    Primitive p;
    p.material = src.material;
    const uint32_t vbase = division_.primitive_vertex_base[k];
    const uint32_t tbase = division_.primitive_triangle_base[k];
    const uint32_t tcount = uint32_t(src.triangleCount());
    std::vector<uint32_t> remap(src.vertexCount(), UINT32_MAX);
    // Vertices keep their input order.
    for (uint32_t t = tbase; t < tbase + tcount; ++t)
      if (triangle_alive_[t])
        for (int c = 0; c < 3; ++c) remap[triangles_[t * 3 + c] - vbase] = 0;
    uint32_t next = 0;
    for (uint32_t v = 0; v < remap.size(); ++v) {
      if (remap[v] == UINT32_MAX) continue;
      remap[v] = next++;
      const uint32_t g = vbase + v;
      const Vec3& q = position_[vertex_position_[g]];
      p.positions.insert(p.positions.end(), {float(q[0]), float(q[1]), float(q[2])});
      if (!src.normals.empty())
        for (int c = 0; c < 3; ++c) p.normals.push_back(float(normals_[g * 3 + c]));
      if (!src.uvs.empty())
        for (int c = 0; c < 2; ++c) p.uvs.push_back(float(uvs_[g * 2 + c]));
      if (!src.colors.empty())
        for (int c = 0; c < 4; ++c) p.colors.push_back(float(colors_[g * 4 + c]));
    }
    for (uint32_t t = tbase; t < tbase + tcount; ++t)
      if (triangle_alive_[t])
        for (int c = 0; c < 3; ++c) p.indices.push_back(remap[triangles_[t * 3 + c] - vbase]);
    out.primitives.push_back(std::move(p));
  }
  return out;
}

}  // namespace mepack
