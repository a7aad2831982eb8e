// Mesh similarity after the paper's section 4.1 (Figure 2, Eq. 1-3).
//
// "Geometric Optimization of Building Information Models in MEP Projects: Algorithms and
// Techniques for Improving Storage, Transmission and Display", section 4.1:
//  1. coordinate initialization: each mesh is expressed relative to the centre of its
//     axis-aligned bounding box;
//  2. discovery judgement: same component type (compared by the caller, which knows the
//     components), AABB sizes within a threshold, centroid positions inside the boxes within a
//     threshold; otherwise the meshes are dissimilar;
//  3. core calculation: for every vertex P_i of A the vertex Q_j of B that minimises
//        D(P_i, Q_j) = w1 |P_i - Q_j| + w2 acos(N_Pi . N_Qj) l_average          (Eq. 1)
//     and the same from B to A; then the area-weighted mean squared distance of those pairs
//        SD = (sum A_i |P_i - Q_j|^2 + sum A_k |Q_k - P_s|^2) / (sum A_i + sum A_k)   (Eq. 2)
//     and similarity = exp(-SD (m + n) / (sum |P_i|^2 + sum |Q_j|^2))              (Eq. 3).
//
// Readings of the paper where it is ambiguous, kept as options where they are choices:
//  - Eq. 1 writes "N_P x N_Q" inside arccos; only the dot product makes arccos meaningful, so we
//    use acos(clamp(N_P . N_Q, -1, 1)), the angle between the normals in radians.
//  - l_average is the mean of the AABB's three extents; A and B each have one, and we use the
//    mean of the two so that D is symmetric.
//  - vertices are the mesh's welded positions (all primitives together): split vertices of a
//    flat-shaded export would otherwise count several times and get face rather than vertex
//    normals. Vertex normals are area-weighted averages of adjacent face normals, A_i the sum of
//    the adjacent triangle areas (pipeline/mesh_geometry.h conventions).
//  - the nearest neighbour under D is exact: a k-d tree over B's vertices is searched with the
//    bound D >= w1 |P - Q| (pipeline/kdtree.h), so no pair is approximated.
#pragma once

#include <cstddef>
#include <vector>

#include "pipeline/kdtree.h"
#include "pipeline/mesh_geometry.h"
#include "pipeline/model.h"

namespace mepack {

struct SimilarityOptions {
  double w1 = 0.8;  // Eq. 1 weight of the Euclidean distance
  double w2 = 0.2;  // Eq. 1 weight of the normal angle (radians) times l_average
  // Discovery judgement: per axis, |extent_A - extent_B| <= aabb_tolerance * max(l_average_A, l_average_B).
  double aabb_tolerance = 0.05;
  // Discovery judgement: per axis, the centroids' relative positions in their boxes (0..1) differ by at most this.
  double centroid_tolerance = 0.05;
  // Positions closer than this (metres, per axis) are one vertex when the mesh is prepared.
  double weld_epsilon = 1e-5;
  // Beyond the paper: Eq. 1's Q ranges over B's vertices and, in addition, the point of B's
  // surface closest to P (its normal interpolated from the triangle's vertex normals); the
  // candidate with the smaller D is kept. The paper's vertex-to-vertex pairs make a copy with
  // more segments look dissimilar (its extra vertices are half a segment from any vertex of the
  // other) although the surfaces coincide. Needs shapes prepared with a surface tree.
  bool surface_correspondence = false;
};

// A mesh reduced to what Eq. 1-3 and rigid alignment need: welded vertices of all primitives,
// area-weighted vertex normals, adjacent areas A_i, and the welded triangles.
struct SurfaceSample {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;
  std::vector<double> areas;       // A_i: summed area of the triangles adjacent to vertex i
  std::vector<uint32_t> triangles; // three indices into points per triangle
  double total_area = 0;
};

// Welds and samples a mesh after applying `transform` (use a rigid one) to its positions.
SurfaceSample sampleMeshSurface(const Mesh& mesh, const Transform& transform = kIdentityTransform,
                                double weld_epsilon = 1e-5);

// A mesh after the paper's coordinate initialization, ready for repeated comparisons.
struct SimilarityShape {
  SurfaceSample surface;          // points relative to the AABB centre
  Vec3 centre = {0, 0, 0};        // AABB centre in the input frame
  Vec3 extents = {0, 0, 0};       // AABB size per axis
  Vec3 centroid_in_box = {0.5, 0.5, 0.5};  // area-weighted surface centroid, 0..1 of the box per axis
  double l_average = 0;           // mean of the three extents
  double sum_squared_norm = 0;    // sum |P_i|^2 over the centred points (Eq. 3 denominator part)
  PointKdTree tree;               // over surface.points
  TriangleTree surface_tree;      // over surface.triangles; only when prepared with_surface_tree
};

SimilarityShape prepareSimilarityShape(const Mesh& mesh, const Transform& transform = kIdentityTransform,
                                       const SimilarityOptions& options = {});
SimilarityShape prepareSimilarityShape(SurfaceSample surface, bool with_surface_tree = false);

// Discovery judgement steps 2 and 3 (AABB sizes, centroid positions). Step 1, the component
// type, is the caller's: it knows which components use the mesh.
bool passesDiscoveryJudgement(const SimilarityShape& a, const SimilarityShape& b, const SimilarityOptions& options);

struct SimilarityResult {
  double similarity = 0;  // Eq. 3, in (0, 1]; 1 for identical vertex sets
  double sd = 0;          // Eq. 2, square metres
  double mean_squared_norm = 0;  // (sum |P|^2 + sum |Q|^2) / (m + n), square metres
  size_t m = 0, n = 0;    // vertex counts of A and B
};

// The core calculation (Eq. 1-3) between two prepared shapes, without the discovery judgement.
SimilarityResult coreSimilarity(const SimilarityShape& a, const SimilarityShape& b, const SimilarityOptions& options);

// Convenience: coordinate initialization + core calculation on two meshes in their own frames.
SimilarityResult meshSimilarity(const Mesh& a, const Mesh& b, const SimilarityOptions& options = {});

}  // namespace mepack
