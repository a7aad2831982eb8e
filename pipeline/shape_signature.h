// Rotation-invariant shape signatures (to bucket candidates for similarity) and exact-duplicate
// hashes (the fast path before any similarity is computed).
//
// The paper compares every pair of components, which is quadratic; a station has 100,000+.
// Two meshes that are equal up to a rigid motion have the same surface area, enclosed volume and
// principal second moments, so only pairs whose values agree within a relative tolerance need
// the full comparison. The values are compared directly (a window search on the first one, then
// all five), not quantized into bins: re-tessellated copies differ by about 1% in area, and
// fixed bins would split such pairs whenever a border fell between them.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>

#include "pipeline/model.h"
#include "pipeline/similarity.h"

namespace mepack {

struct ShapeSignatureOptions {
  double relative_tolerance = 0.03;  // features may differ by this fraction (3%)
  double length_floor = 1e-4;        // metres: lengths below this count as this (flat and tiny shapes)
  bool include_counts = false;       // also require equal welded vertex and triangle counts (exact repeats only)
};

struct ShapeSignature {
  size_t primitive_count = 0;
  size_t vertex_count = 0;      // welded
  size_t triangle_count = 0;
  double area = 0;              // square metres
  double volume = 0;            // |signed volume about the area centroid|, cubic metres (open meshes too)
  Vec3 principal = {0, 0, 0};   // square roots of the surface's principal second moments, descending, metres
};

ShapeSignature computeShapeSignature(const SurfaceSample& surface, size_t primitive_count,
                                     const ShapeSignatureOptions& options = {});

// The five compared features as lengths (metres): sqrt(area), cbrt(volume), principal[0..2],
// each at least options.length_floor.
std::array<double, 5> signatureFeatures(const ShapeSignature& s, const ShapeSignatureOptions& options = {});

// True when two signatures may belong to one shape: equal primitive counts (and vertex and
// triangle counts when asked) and every feature within the relative tolerance.
bool signaturesCompatible(const ShapeSignature& a, const ShapeSignature& b, const ShapeSignatureOptions& options = {});

// Hash of the welded, canonicalized geometry: positions relative to the mesh's AABB minimum on a
// grid of `quantum` metres, vertices sorted, triangles rotated to start at their smallest index
// (winding kept) and sorted; per primitive, with its material when include_materials. Two meshes
// with the same hash are translated copies up to the grid (verification still measures them).
uint64_t exactGeometryHash(const Mesh& mesh, double quantum = 1e-5, bool include_materials = true);

}  // namespace mepack
