// Surface-distance metrics between two triangle meshes, for benchmarks and tests.
//
// Symmetric Hausdorff and RMS distance by dense, deterministic, area-uniform sampling of each
// surface (plus its vertices, where the worst deviation of a simplified mesh usually sits) and
// exact point-to-triangle distances through a bounding-volume hierarchy over the other surface.
// Distances are in metres (world space) and also relative to the bounding-box diagonal of the
// first mesh (the reference). Topology counts (boundary and non-manifold edges) are taken on
// the positions-welded mesh, so seams where vertices are split for normals or uvs do not count.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "pipeline/mesh_geometry.h"
#include "pipeline/model.h"

namespace mepack {

// World-space triangles, three corners each.
struct TriangleSoup {
  std::vector<Vec3> corners;  // 3 per triangle
  size_t triangleCount() const { return corners.size() / 3; }
  void append(const TriangleSoup& other) { corners.insert(corners.end(), other.corners.begin(), other.corners.end()); }
};

TriangleSoup soupFromPrimitive(const Primitive& primitive, const Transform& transform = kIdentityTransform);
TriangleSoup soupFromMesh(const Mesh& mesh, const Transform& transform = kIdentityTransform);
// Every component's mesh placed by its transform (instanced meshes appear once per component).
TriangleSoup soupFromModel(const Model& model);

// Closest-point queries against a fixed set of triangles (median-split BVH, leaf size <= 4).
class TriangleBvh {
 public:
  explicit TriangleBvh(const TriangleSoup& soup);
  struct Hit {
    double distance = -1;  // metres; -1 when the soup is empty
    uint32_t triangle = 0;
    Vec3 point{0, 0, 0};
  };
  Hit closest(const Vec3& query) const;
  // Calls `visit` with the closest point of every triangle within `radius` of the query, in a
  // fixed order (e.g. to choose among near-ties by another criterion than distance).
  void forEachWithin(const Vec3& query, double radius, const std::function<void(const Hit&)>& visit) const;
  // True when some triangle is within `radius` of the query (stops at the first one found).
  bool within(const Vec3& query, double radius) const;
  // Like within(), but returns the triangle found within `radius` (its index in the soup), or -1.
  int64_t findWithin(const Vec3& query, double radius) const;
  const TriangleSoup& soup() const { return soup_; }
  // Distance to the closest triangle when it is at most `radius`; otherwise a value > radius
  // (the search prunes everything farther than radius, so it is cheaper than closest()).
  double distanceWithin(const Vec3& query, double radius) const;
  bool empty() const { return nodes_.empty(); }

 private:
  struct Node {
    Vec3 min, max;
    uint32_t first = 0;  // leaf: first triangle in order_; inner: index of the left child
    uint32_t count = 0;  // leaf: number of triangles; inner: 0
    uint32_t right = 0;  // inner: index of the right child
  };
  uint32_t build(uint32_t begin, uint32_t end, std::vector<Vec3>& centroids);
  TriangleSoup soup_;  // own copy: the BVH stays valid when the caller's soup goes away
  std::vector<Node> nodes_;
  std::vector<uint32_t> order_;
};


struct SurfaceDistanceOptions {
  size_t samples = 40000;        // area-uniform samples per surface, besides its vertices
  bool include_vertices = true;  // also measure from every triangle corner
};

struct SurfaceDistance {
  double hausdorff = 0;   // metres: max of both one-sided maxima
  double rms = 0;         // metres: root mean square over the samples of both directions
  double a_to_b_max = 0;  // metres: farthest sample of A from B
  double b_to_a_max = 0;
  double diagonal = 0;    // bounding-box diagonal of A, metres
  double hausdorff_relative = 0;  // hausdorff / diagonal
  double rms_relative = 0;
  // Angle between a sample's face normal and the face normal at its closest point on the other
  // surface (degrees), over both directions: orientation flips show up as 180.
  double normal_deviation_mean_degrees = 0;
  double normal_deviation_max_degrees = 0;
  size_t samples_a = 0, samples_b = 0;
  bool valid = false;  // false when either surface has no area
};

SurfaceDistance surfaceDistance(const TriangleSoup& a, const TriangleSoup& b, const SurfaceDistanceOptions& options = {});

// Deterministic area-uniform sample points of a soup (stratified along the cumulative area,
// barycentric coordinates from the R2 low-discrepancy sequence). Each sample keeps its triangle.
struct SurfacePointSample {
  Vec3 point;
  uint32_t triangle;
};
std::vector<SurfacePointSample> sampleSurface(const TriangleSoup& soup, size_t samples, bool include_vertices);

struct EdgeCounts {
  size_t boundary_edges = 0;      // edges of exactly one triangle
  size_t non_manifold_edges = 0;  // edges of three or more triangles
  size_t edges = 0;
};
// Over all primitives of the mesh together, on positions welded within epsilon (metres), so
// material and attribute seams are not boundaries. Degenerate triangles are ignored.
EdgeCounts countEdges(const Mesh& mesh, float position_epsilon = 1e-5f);
EdgeCounts countEdges(const Primitive& primitive, float position_epsilon = 1e-5f);

}  // namespace mepack
