#include "pipeline/vertex_classification.h"

#include <algorithm>
#include <cmath>

namespace mepack {

VertexClassification classifyVertices(const SurfaceDivision& d, const std::vector<Vec3>& pts, double feature_angle_degrees) {
  const size_t vertex_count = d.vertex_position.size();
  const size_t triangle_count = d.triangle_surface.size();
  const double cos_feature = std::cos(feature_angle_degrees * M_PI / 180.0);

  std::vector<Vec3> face_normal(triangle_count);
  for (size_t t = 0; t < triangle_count; ++t) {
    const Vec3& a = pts[d.triangles[t * 3]];
    face_normal[t] = normalized(cross(sub(pts[d.triangles[t * 3 + 1]], a), sub(pts[d.triangles[t * 3 + 2]], a)));
  }

  // Triangles around each vertex (CSR).
  std::vector<uint32_t> offset(vertex_count + 1, 0), fan(triangle_count * 3);
  for (uint32_t v : d.triangles) ++offset[v + 1];
  for (size_t v = 0; v < vertex_count; ++v) offset[v + 1] += offset[v];
  {
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (size_t t = 0; t < triangle_count; ++t)
      for (int c = 0; c < 3; ++c) fan[fill[d.triangles[t * 3 + c]]++] = uint32_t(t);
  }

  VertexClassification out;
  out.vertex_type.assign(vertex_count, VertexType::Ordinary);
  // Lines each vertex may slide along, as neighbour vertex ids; empty = free or fixed.
  std::vector<std::vector<uint32_t>> vertex_lines(vertex_count);
  std::vector<uint8_t> vertex_fixed(vertex_count, 0);
  std::vector<std::vector<uint32_t>> vertex_features(vertex_count);

  struct EdgeUse {
    uint32_t other;
    uint32_t triangles[2];
    uint32_t count;
  };
  std::vector<EdgeUse> edges;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    edges.clear();
    // Every edge (v, w) of the fan with the triangles using it.
    for (uint32_t i = offset[v]; i < offset[v + 1]; ++i) {
      uint32_t t = fan[i];
      for (int c = 0; c < 3; ++c) {
        uint32_t w = d.triangles[t * 3 + c];
        if (w == v) continue;
        auto it = std::find_if(edges.begin(), edges.end(), [w](const EdgeUse& e) { return e.other == w; });
        if (it == edges.end()) {
          edges.push_back({w, {t, 0}, 1});
        } else {
          if (it->count < 2) it->triangles[it->count] = t;
          ++it->count;
        }
      }
    }
    if (edges.empty()) continue;  // unused vertex
    size_t boundary = 0, feature = 0;
    bool complex = false;
    for (const EdgeUse& e : edges) {
      if (e.count == 1) ++boundary;
      else if (e.count == 2) {
        if (dot(face_normal[e.triangles[0]], face_normal[e.triangles[1]]) < cos_feature) ++feature;
      } else complex = true;
    }
    // A disc has as many edges as triangles; a half-disc one more (and two boundary edges).
    const size_t fan_size = offset[v + 1] - offset[v];
    if (!complex) {
      if (boundary == 0 && edges.size() != fan_size) complex = true;  // two cones touching
      if (boundary > 0 && (boundary != 2 || edges.size() != fan_size + 1)) complex = true;
    }
    if (!complex)
      for (const EdgeUse& e : edges)
        if (e.count == 1 || dot(face_normal[e.triangles[0]], face_normal[e.triangles[1]]) < cos_feature)
          vertex_features[v].push_back(e.other);
    if (complex) {
      out.vertex_type[v] = VertexType::Complex;
      vertex_fixed[v] = 1;
      continue;
    }
    if (boundary == 2) {
      out.vertex_type[v] = VertexType::Boundary;
      uint32_t w[2];
      size_t k = 0;
      for (const EdgeUse& e : edges)
        if (e.count == 1) w[k++] = e.other;
      Vec3 in = normalized(sub(pts[v], pts[w[0]])), outd = normalized(sub(pts[w[1]], pts[v]));
      // The two boundary edges run w0 -> v -> w1 (or reversed): the turn is the angle between
      // (v - w0) and (w1 - v).
      bool smooth = dot(in, outd) >= cos_feature && feature == 0;
      if (smooth) vertex_lines[v] = {w[0], w[1]};
      else vertex_fixed[v] = 1;
      continue;
    }
    if (feature == 0) {
      out.vertex_type[v] = VertexType::Ordinary;
    } else if (feature == 2) {
      out.vertex_type[v] = VertexType::InnerEdge;
      for (const EdgeUse& e : edges)
        if (e.count == 2 && dot(face_normal[e.triangles[0]], face_normal[e.triangles[1]]) < cos_feature)
          vertex_lines[v].push_back(e.other);
    } else {
      out.vertex_type[v] = VertexType::PoignantAngular;
      vertex_fixed[v] = 1;
    }
    out.feature_edges += feature;
  }
  out.feature_edges /= 2;

  // Combine associated vertices into one class per position.
  out.position_kind.assign(d.position_count, Reducibility::Reducible);
  out.lines.assign(d.position_count, {});
  out.feature_neighbours.assign(d.position_count, {});
  std::vector<uint8_t> position_no_slide(d.position_count, 0);
  for (uint32_t v = 0; v < vertex_count; ++v) {
    uint32_t p = d.vertex_position[v];
    // No slides where a surface or material boundary meets the position: there moving the
    // corner moves the boundary, which the geometric guard cannot see on a flat seam.
    if (out.vertex_type[v] == VertexType::Complex || out.vertex_type[v] == VertexType::Boundary) position_no_slide[p] = 1;
    for (uint32_t w : vertex_features[v]) {
      uint32_t q = d.vertex_position[w];
      std::vector<uint32_t>& f = out.feature_neighbours[p];
      if (std::find(f.begin(), f.end(), q) == f.end()) f.push_back(q);
    }
    if (vertex_fixed[v]) out.position_kind[p] = Reducibility::Irreducible;
    for (uint32_t w : vertex_lines[v]) {
      uint32_t q = d.vertex_position[w];
      if (std::find(out.lines[p].begin(), out.lines[p].end(), q) == out.lines[p].end()) out.lines[p].push_back(q);
    }
  }
  for (uint32_t p = 0; p < d.position_count; ++p) {
    if (position_no_slide[p]) out.feature_neighbours[p].clear();
    std::sort(out.feature_neighbours[p].begin(), out.feature_neighbours[p].end());
    if (out.position_kind[p] == Reducibility::Irreducible) {
      out.lines[p].clear();
      continue;
    }
    if (out.lines[p].empty()) continue;  // ordinary everywhere
    if (out.lines[p].size() == 2) out.position_kind[p] = Reducibility::LaggingReducible;
    else {
      out.position_kind[p] = Reducibility::Irreducible;
      out.lines[p].clear();
    }
  }
  return out;
}

}  // namespace mepack
