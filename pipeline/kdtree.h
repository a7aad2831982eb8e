// Nearest-neighbour queries for the similarity stage: a k-d tree over points and a bounding-volume
// tree over triangles.
//
// The paper's Eq. 1 does not look for the Euclidean nearest neighbour but for the vertex Q that
// minimises D(P, Q) = w1 |P - Q| + w2 acos(N_P . N_Q) l_average. Since the second term is never
// negative, D(P, Q) >= w1 |P - Q|, so a branch-and-bound search that prunes every node whose box
// lies farther than best_D / w1 from P is *exact*: it returns the same minimiser as comparing
// against every vertex, only in about O(log n) instead of O(n) per query. `PointKdTree::minimize`
// implements that search for any cost with such a lower bound.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "pipeline/mesh_geometry.h"

namespace mepack {

class PointKdTree {
 public:
  PointKdTree() = default;
  explicit PointKdTree(std::vector<Vec3> points, size_t leaf_size = 8);

  size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const Vec3& point(size_t i) const { return points_[i]; }

  // Index of the point nearest to q (Euclidean), -1 when empty; *distance2 gets its squared distance.
  int64_t nearest(const Vec3& q, double* distance2 = nullptr) const;

  // Exact minimiser over all points i of cost(i), given that cost(i) >= lower_scale * |q - p_i|
  // for every i (lower_scale > 0). Ties go to the lowest index. Returns -1 when empty.
  template <class Cost>
  int64_t minimize(const Vec3& q, double lower_scale, Cost&& cost, double* best_cost = nullptr) const {
    int64_t best = -1;
    double best_value = std::numeric_limits<double>::infinity();
    if (!nodes_.empty()) search(0, q, lower_scale, cost, best, best_value);
    if (best_cost) *best_cost = best_value;
    return best;
  }

 private:
  struct Node {
    Vec3 min, max;       // bounding box of the node's points
    uint32_t begin = 0;  // range in order_
    uint32_t end = 0;
    int32_t left = -1;   // children; -1 for a leaf
    int32_t right = -1;
  };
  int32_t build(uint32_t begin, uint32_t end, size_t leaf_size);
  static double boxDistance2(const Node& node, const Vec3& q);
  void nearestSearch(int32_t index, const Vec3& q, int64_t& best, double& best2) const;

  template <class Cost>
  void search(int32_t index, const Vec3& q, double lower_scale, Cost& cost, int64_t& best,
              double& best_value) const {
    const Node& node = nodes_[size_t(index)];
    if (node.left < 0) {
      for (uint32_t k = node.begin; k < node.end; ++k) {
        uint32_t i = order_[k];
        double bound = lower_scale * length(sub(points_[i], q));
        if (bound > best_value) continue;
        double value = cost(size_t(i));
        if (value < best_value || (value == best_value && int64_t(i) < best)) {
          best_value = value;
          best = i;
        }
      }
      return;
    }
    // Visit the nearer child first so that best_value shrinks early and prunes more.
    double dl = boxDistance2(nodes_[size_t(node.left)], q);
    double dr = boxDistance2(nodes_[size_t(node.right)], q);
    int32_t first = dl <= dr ? node.left : node.right;
    int32_t second = dl <= dr ? node.right : node.left;
    double d_first = dl <= dr ? dl : dr;
    double d_second = dl <= dr ? dr : dl;
    // '<=' rather than '<' so that an equal-cost point in another node can still win a tie by index.
    if (lower_scale * std::sqrt(d_first) <= best_value) search(first, q, lower_scale, cost, best, best_value);
    if (lower_scale * std::sqrt(d_second) <= best_value) search(second, q, lower_scale, cost, best, best_value);
  }

  std::vector<Vec3> points_;
  std::vector<uint32_t> order_;
  std::vector<Node> nodes_;
};

// Point-to-surface distances against a triangle soup: a bounding-volume tree over triangles.
class TriangleTree {
 public:
  TriangleTree() = default;
  // positions: x, y, z per vertex; indices: three per triangle.
  TriangleTree(std::vector<Vec3> positions, const std::vector<uint32_t>& indices);

  bool empty() const { return triangles_.empty(); }
  size_t triangleCount() const { return triangles_.size(); }

  // Distance from q to the nearest point of the surface; infinity when empty. Stops early and
  // returns a value <= stop_below as soon as it finds a point that close (for thresholds).
  double distance(const Vec3& q, double stop_below = 0.0) const;

  // Distance from q to the surface, with the closest point and the index of its triangle (in
  // the order of the valid input triangles); infinity (outputs untouched) when empty.
  double closest(const Vec3& q, Vec3* point, uint32_t* triangle) const;
  // Distance from q to the nearest triangle whose face normal (by winding) points along
  // `direction` (positive dot product); infinity when there is none. Stops early, like
  // distance(), once one within stop_below is found.
  double distanceFacing(const Vec3& q, const Vec3& direction, double stop_below = 0.0) const;
  // Vertex indices of triangle t (as given to the constructor).
  std::array<uint32_t, 3> triangle(uint32_t t) const { return {triangles_[t].a, triangles_[t].b, triangles_[t].c}; }
  const Vec3& position(uint32_t v) const { return positions_[v]; }

  // Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
  static Vec3 closestPoint(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

 private:
  struct Triangle {
    uint32_t a, b, c;
  };
  struct Node {
    Vec3 min, max;
    uint32_t begin = 0, end = 0;
    int32_t left = -1, right = -1;
  };
  static constexpr size_t kStackDepth = 128;  // > 2 x (log2(2^32) + 2): any triangle count fits
  int32_t build(uint32_t begin, uint32_t end);
  // Squared distance of the closest point; stops once one is within stop_below.
  double search(const Vec3& q, double stop_below, Vec3* point, uint32_t* triangle,
                const Vec3* facing = nullptr) const;

  std::vector<Vec3> positions_;
  std::vector<Triangle> triangles_;
  std::vector<Vec3> centres_;
  std::vector<uint32_t> order_;
  std::vector<Node> nodes_;
};

}  // namespace mepack
