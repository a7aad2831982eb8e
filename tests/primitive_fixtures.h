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

}  // namespace mepack::test
