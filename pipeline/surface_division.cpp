#include "pipeline/surface_division.h"

#include <numeric>

#include "pipeline/weld.h"

namespace mepack {
namespace {
uint32_t root(std::vector<uint32_t>& parent, uint32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}
}  // namespace

SurfaceDivision divideSurfaces(const Mesh& mesh, bool associate, float position_epsilon) {
  SurfaceDivision d;
  Primitive all;  // positions of every primitive, for the association
  for (size_t k = 0; k < mesh.primitives.size(); ++k) {
    const Primitive& p = mesh.primitives[k];
    uint32_t base = uint32_t(all.vertexCount());
    d.primitive_vertex_base.push_back(base);
    d.primitive_triangle_base.push_back(uint32_t(d.triangle_primitive.size()));
    all.positions.insert(all.positions.end(), p.positions.begin(), p.positions.end());
    for (size_t t = 0; t < p.triangleCount(); ++t) {
      for (int c = 0; c < 3; ++c) d.triangles.push_back(base + p.indices[t * 3 + c]);
      d.triangle_primitive.push_back(uint32_t(k));
    }
  }
  const uint32_t n = uint32_t(all.vertexCount());

  // Step a): triangles sharing an index are one surface (union of their vertices).
  std::vector<uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  for (size_t t = 0; t < d.triangle_primitive.size(); ++t)
    for (int c = 1; c < 3; ++c) {
      uint32_t a = root(parent, d.triangles[t * 3]), b = root(parent, d.triangles[t * 3 + c]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<uint32_t> surface_of_root(n, UINT32_MAX);
  d.triangle_surface.resize(d.triangle_primitive.size());
  for (size_t t = 0; t < d.triangle_primitive.size(); ++t) {
    uint32_t r = root(parent, d.triangles[t * 3]);
    if (surface_of_root[r] == UINT32_MAX) surface_of_root[r] = d.surface_count++;
    d.triangle_surface[t] = surface_of_root[r];
  }

  // Step b): vertices at the same coordinates (across surfaces and primitives) are associated.
  if (associate) {
    PositionWeld w = weldPositionsOnly(all, position_epsilon);
    d.vertex_position = std::move(w.remap);
    d.position_count = w.unique_count;
  } else {
    d.vertex_position.resize(n);
    std::iota(d.vertex_position.begin(), d.vertex_position.end(), 0u);
    d.position_count = n;
  }
  return d;
}

}  // namespace mepack
