// Vertex welding: merge vertices that are equal in position and attributes within an epsilon.
//
// IFC triangulations and many glTF exports arrive split at every face (each triangle or each
// planar face owns its vertices), which hides the connectivity that simplification, similarity
// and normal regeneration need. Welding restores it.
//
// Determinism: vertices are hashed on a quantized grid (cell size = epsilon) and compared with
// every vertex in the 27 neighbouring cells; pairs within epsilon are joined with a union-find,
// so the partition into welded groups is the transitive closure of "within epsilon" and does
// not depend on the order in which vertices are visited. Each group is represented by its
// lowest-index member, and output vertices keep the order of their first occurrence.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "pipeline/model.h"

namespace mepack {

struct WeldOptions {
  bool enabled = true;  // pipeline switch (--no-weld)
  // Positions closer than this on every axis are equal (metres). The effective epsilon is never
  // below two float ULPs of the primitive's largest coordinate, so far-from-origin data welds too.
  float position_epsilon = 1e-5f;
  float normal_epsilon = 1e-3f;  // per-component difference of unit normals (~0.06 degrees)
  float uv_epsilon = 1e-5f;      // per-component difference of texture coordinates
  float color_epsilon = 1e-3f;   // per-component difference of RGBA colours (0..1)
  // Drop triangles that repeat a vertex after welding (zero area by construction).
  bool remove_degenerate = true;
  int threads = 0;  // 0: hardware concurrency
};

struct WeldStats {
  size_t vertices_before = 0;
  size_t vertices_after = 0;
  size_t triangles_before = 0;
  size_t triangles_after = 0;
  size_t degenerate_triangles_removed = 0;
  size_t primitives = 0;
};

// Welds every primitive of every mesh in place (parallel over meshes, deterministic).
WeldStats weldVertices(Model& model, const WeldOptions& options = {});

// Welds one primitive in place; unused vertices are dropped.
WeldStats weldPrimitive(Primitive& primitive, const WeldOptions& options = {});

// Position-only welding, for topology analysis (boundary edges, surface association): maps each
// vertex to a welded position id in [0, unique_count). The primitive is not changed; ids are
// numbered in the order of first occurrence.
struct PositionWeld {
  std::vector<uint32_t> remap;  // one per vertex
  uint32_t unique_count = 0;
};
PositionWeld weldPositionsOnly(const Primitive& primitive, float position_epsilon = 1e-5f);

}  // namespace mepack
