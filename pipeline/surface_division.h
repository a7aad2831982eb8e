// Surface division and associated-point recognition (the paper's section 4.2.1, Figure 3).
//
// A mesh arrives with vertices split wherever normals or texture coordinates differ, so each CAD
// face (a cylinder's side, a flange's rim, a box face) is a separate index-connected patch.
// Triangles that share a vertex index belong to one surface; vertices of different surfaces at
// the same coordinates are associated (one "position"). Simplification collapses the edge in one
// surface together with its associated edges in the others, so the seams between surfaces never
// open (no holes, no overhangs).
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/model.h"

namespace mepack {

// A mesh's primitives concatenated: vertex v of primitive k is vertex primitive_vertex_base[k] + v,
// triangle t of primitive k is triangle primitive_triangle_base[k] + t.
struct SurfaceDivision {
  std::vector<uint32_t> primitive_vertex_base;
  std::vector<uint32_t> primitive_triangle_base;
  std::vector<uint32_t> triangles;          // three global vertex ids per triangle
  std::vector<uint32_t> triangle_primitive; // per triangle
  std::vector<uint32_t> triangle_surface;   // per triangle: surface id, 0..surface_count-1
  uint32_t surface_count = 0;
  std::vector<uint32_t> vertex_position;    // per vertex: associated position id
  uint32_t position_count = 0;
};

// Surfaces never span primitives (materials). When `associate` is false every vertex is its own
// position: the original QEM's view, in which split vertices move independently.
SurfaceDivision divideSurfaces(const Mesh& mesh, bool associate = true, float position_epsilon = 1e-5f);

}  // namespace mepack
