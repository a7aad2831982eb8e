// Rotation-invariant shape signatures (to bucket candidates for similarity) and exact-duplicate
// hashes (the fast path before any similarity is computed).
//
// The paper compares every pair of components, which is quadratic; a station has 100,000+.
// Two meshes that are equal up to a rigid motion have the same surface area, enclosed volume and
// principal second moments, so quantized values of these form a key under which only plausible
// pairs meet. Quantization bins are on a log scale (a relative step); two values on either side
// of a bin border land in different buckets, which can only cost a missed match, never a wrong one.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pipeline/model.h"
#include "pipeline/similarity.h"

namespace mepack {

struct ShapeSignatureOptions {
  double relative_step = 0.05;   // bin width on a log scale (5%: re-tessellated copies usually share a bin)
  double length_floor = 1e-4;    // metres: lengths below this count as this (flat and tiny shapes)
  bool include_counts = false;   // welded vertex and triangle counts in the key (only exact repeats meet)
};

struct ShapeSignature {
  size_t primitive_count = 0;
  size_t vertex_count = 0;      // welded
  size_t triangle_count = 0;
  double area = 0;              // square metres
  double volume = 0;            // |signed volume about the area centroid|, cubic metres (open meshes too)
  Vec3 principal = {0, 0, 0};   // square roots of the surface's principal second moments, descending, metres
  uint64_t key = 0;             // quantized hash of the above (and the counts when asked)
};

ShapeSignature computeShapeSignature(const SurfaceSample& surface, size_t primitive_count,
                                     const ShapeSignatureOptions& options = {});

// Hash of the welded, canonicalized geometry: positions relative to the mesh's AABB minimum on a
// grid of `quantum` metres, vertices sorted, triangles rotated to start at their smallest index
// (winding kept) and sorted; per primitive, with its material when include_materials. Two meshes
// with the same hash are translated copies up to the grid (verification still measures them).
uint64_t exactGeometryHash(const Mesh& mesh, double quantum = 1e-5, bool include_materials = true);

}  // namespace mepack
