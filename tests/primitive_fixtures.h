// Small hand-made primitives shared by codec tests, where the generator's closed shapes
// (assets/generator/shapes.h) would hide what a test is about.
#pragma once

#include <cmath>
#include <cstdint>

#include "pipeline/model.h"

namespace mepack::test {

// An open tube (no caps) of radius r and length len along +X, with analytic per-vertex normals:
// two rings of `segments` vertices, 2 * segments triangles.
inline Primitive openTube(float r, float len, int segments) {
  Primitive p;
  for (int ring = 0; ring < 2; ++ring) {
    for (int s = 0; s < segments; ++s) {
      float a = float(2 * M_PI * s / segments);
      p.positions.insert(p.positions.end(), {ring * len, r * std::cos(a), r * std::sin(a)});
      p.normals.insert(p.normals.end(), {0.f, std::cos(a), std::sin(a)});
    }
  }
  for (int s = 0; s < segments; ++s) {
    uint32_t a = s, b = (s + 1) % segments, c = a + segments, d = b + segments;
    p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
  }
  return p;
}

// openTube closed by two flat caps whose rims repeat the tube's ring positions with the caps'
// axial normals (a crease, as CAD exports send it): 4 * segments + 2 vertices, 4 * segments
// triangles, 2 * segments positions sent twice.
inline Primitive cappedTube(float r, float len, int segments) {
  Primitive p = openTube(r, len, segments);
  for (int end = 0; end < 2; ++end) {
    const uint32_t center = uint32_t(p.vertexCount());
    const float nx = end ? 1.f : -1.f;
    p.positions.insert(p.positions.end(), {end * len, 0.f, 0.f});
    p.normals.insert(p.normals.end(), {nx, 0.f, 0.f});
    for (int s = 0; s < segments; ++s) {
      float a = float(2 * M_PI * s / segments);
      p.positions.insert(p.positions.end(), {end * len, r * std::cos(a), r * std::sin(a)});
      p.normals.insert(p.normals.end(), {nx, 0.f, 0.f});
    }
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = center + 1 + s, b = center + 1 + (s + 1) % segments;
      if (end) p.indices.insert(p.indices.end(), {center, a, b});
      else p.indices.insert(p.indices.end(), {center, b, a});
    }
  }
  return p;
}

// `count` axis-aligned boxes in one primitive, as the walls, slabs and ducts of a building
// model: 8 shared vertices and 12 outward triangles each, sizes and places varying, no normals.
inline Primitive boxes(int count) {
  Primitive p;
  static const uint32_t kFaces[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                      1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
  for (int i = 0; i < count; ++i) {
    const float x0 = 1.3f * float(i), y0 = 0.2f * float(i % 3), z0 = 0.1f * float(i % 2);
    const float dx = 0.5f + 0.1f * float(i % 4), dy = 0.3f + 0.05f * float(i % 5), dz = 2.5f + 0.25f * float(i % 3);
    const uint32_t base = uint32_t(p.vertexCount());
    for (int k = 0; k < 8; ++k) {
      const float z = (k & 4) ? z0 + dz : z0;
      const bool right = k % 4 == 1 || k % 4 == 2, back = k % 4 >= 2;
      p.positions.insert(p.positions.end(), {right ? x0 + dx : x0, back ? y0 + dy : y0, z});
    }
    for (uint32_t f : kFaces) p.indices.push_back(base + f);
  }
  return p;
}

}  // namespace mepack::test
