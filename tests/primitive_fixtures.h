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

}  // namespace mepack::test
