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
  // Absolute slack (metres) for the length along the major principal axis; 0: not compared.
  // Two surfaces within a Hausdorff distance d have extents along one direction within 2 d, so
  // the instancing stage passes twice its tolerance: long parts that differ only in length (pipes
  // cut 4 cm apart) are no candidates, instead of using up each other's comparisons.
  double major_extent_slack = 0;
  // Absolute slack (metres) for the volume: volumes within this times the larger area agree
  // whatever their ratio. Moving a surface by at most d changes its volume by at most about
  // area x d, which for a thin-walled duct is more than 3% of its (wall) volume.
  double volume_slack = 0;
  double major_extent_relative = 0.002;  // plus this fraction of the larger length (axis direction error)
  double major_axis_separation = 1.2;    // compared only when principal[0] >= this x principal[1] (a defined axis)
};

struct ShapeSignature {
  size_t primitive_count = 0;
  size_t vertex_count = 0;      // welded
  size_t triangle_count = 0;
  double area = 0;              // square metres
  double volume = 0;            // |signed volume about the area centroid|, cubic metres (open meshes too)
  Vec3 principal = {0, 0, 0};   // square roots of the surface's principal second moments, descending, metres
  bool closed = false;          // every welded edge has two triangles: the volume is defined
  double major_extent = 0;      // metres: length of the surface along the principal axis of largest moment
};

ShapeSignature computeShapeSignature(const SurfaceSample& surface, size_t primitive_count,
                                     const ShapeSignatureOptions& options = {});

// The five compared features as lengths (metres): sqrt(area), cbrt(volume), principal[0..2],
// each at least options.length_floor.
std::array<double, 5> signatureFeatures(const ShapeSignature& s, const ShapeSignatureOptions& options = {});

// True when two signatures may belong to one shape: equal primitive counts (and vertex and
// triangle counts when asked) and every feature within the relative tolerance (the volume only
// when both surfaces are closed: an open tube's volume about its centroid moves with noise), and
// the major extents within their slack when asked.
bool signaturesCompatible(const ShapeSignature& a, const ShapeSignature& b, const ShapeSignatureOptions& options = {});

// Hash of the welded, canonicalized geometry: positions relative to the mesh's AABB minimum on a
// grid of `quantum` metres, vertices sorted, triangles rotated to start at their smallest index
// (winding kept) and sorted; per primitive, with its material when include_materials. Two meshes
// with the same hash are translated copies up to the grid (verification still measures them).
uint64_t exactGeometryHash(const Mesh& mesh, double quantum = 1e-5, bool include_materials = true);

}  // namespace mepack
