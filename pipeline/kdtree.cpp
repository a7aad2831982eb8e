#include "pipeline/kdtree.h"

#include <algorithm>
#include <numeric>

#include "pipeline/closest_point_on_triangle.h"

namespace mepack {

namespace {

void extendBox(Vec3& mn, Vec3& mx, const Vec3& p) {
  for (int k = 0; k < 3; ++k) {
    mn[k] = std::min(mn[k], p[k]);
    mx[k] = std::max(mx[k], p[k]);
  }
}

constexpr double kInfinity = std::numeric_limits<double>::infinity();

}  // namespace

PointKdTree::PointKdTree(std::vector<Vec3> points, size_t leaf_size) : points_(std::move(points)) {
  if (points_.empty()) return;
  order_.resize(points_.size());
  std::iota(order_.begin(), order_.end(), 0u);
  nodes_.reserve(2 * points_.size() / std::max<size_t>(1, leaf_size) + 2);
  build(0, uint32_t(points_.size()), std::max<size_t>(1, leaf_size));
}

int32_t PointKdTree::build(uint32_t begin, uint32_t end, size_t leaf_size) {
  int32_t index = int32_t(nodes_.size());
  nodes_.emplace_back();
  Node node;
  node.begin = begin;
  node.end = end;
  node.min = {kInfinity, kInfinity, kInfinity};
  node.max = {-kInfinity, -kInfinity, -kInfinity};
  for (uint32_t k = begin; k < end; ++k) extendBox(node.min, node.max, points_[order_[k]]);
  if (end - begin > leaf_size) {
    // Split at the median of the widest axis; ties broken by index so the tree is deterministic.
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (node.max[k] - node.min[k] > node.max[axis] - node.min[axis]) axis = k;
    uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](uint32_t a, uint32_t b) {
                       return points_[a][axis] < points_[b][axis] ||
                              (points_[a][axis] == points_[b][axis] && a < b);
                     });
    node.left = build(begin, mid, leaf_size);
    node.right = build(mid, end, leaf_size);
  }
  nodes_[size_t(index)] = node;
  return index;
}

double PointKdTree::boxDistance2(const Node& node, const Vec3& q) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    double d = std::max({node.min[k] - q[k], 0.0, q[k] - node.max[k]});
    d2 += d * d;
  }
  return d2;
}

// The plain Euclidean query is the hot path of alignment scoring and ICP: squared distances,
// no square roots, nearer child first.
void PointKdTree::nearestSearch(int32_t index, const Vec3& q, int64_t& best, double& best2) const {
  const Node& node = nodes_[size_t(index)];
  if (node.left < 0) {
    for (uint32_t k = node.begin; k < node.end; ++k) {
      uint32_t i = order_[k];
      Vec3 d = sub(points_[i], q);
      double d2 = dot(d, d);
      if (d2 < best2 || (d2 == best2 && int64_t(i) < best)) {
        best2 = d2;
        best = i;
      }
    }
    return;
  }
  double dl = boxDistance2(nodes_[size_t(node.left)], q);
  double dr = boxDistance2(nodes_[size_t(node.right)], q);
  if (dl <= dr) {
    if (dl <= best2) nearestSearch(node.left, q, best, best2);
    if (dr <= best2) nearestSearch(node.right, q, best, best2);
  } else {
    if (dr <= best2) nearestSearch(node.right, q, best, best2);
    if (dl <= best2) nearestSearch(node.left, q, best, best2);
  }
}

int64_t PointKdTree::nearest(const Vec3& q, double* distance2) const {
  int64_t best = -1;
  double best2 = kInfinity;
  if (!nodes_.empty()) nearestSearch(0, q, best, best2);
  if (distance2) *distance2 = best2;
  return best;
}


Vec3 TriangleTree::closestPoint(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  return detail::closestPointOnTriangleInline(p, a, b, c);
}

TriangleTree::TriangleTree(std::vector<Vec3> positions, const std::vector<uint32_t>& indices)
    : positions_(std::move(positions)) {
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (indices[t] >= positions_.size() || indices[t + 1] >= positions_.size() ||
        indices[t + 2] >= positions_.size())
      continue;
    triangles_.push_back({indices[t], indices[t + 1], indices[t + 2]});
  }
  if (triangles_.empty()) return;
  centres_.resize(triangles_.size());
  for (size_t t = 0; t < triangles_.size(); ++t)
    centres_[t] = scale(add(add(positions_[triangles_[t].a], positions_[triangles_[t].b]), positions_[triangles_[t].c]),
                        1.0 / 3.0);
  order_.resize(triangles_.size());
  std::iota(order_.begin(), order_.end(), 0u);
  nodes_.reserve(triangles_.size());
  build(0, uint32_t(triangles_.size()));
}

int32_t TriangleTree::build(uint32_t begin, uint32_t end) {
  int32_t index = int32_t(nodes_.size());
  nodes_.emplace_back();
  Node node;
  node.begin = begin;
  node.end = end;
  node.min = {kInfinity, kInfinity, kInfinity};
  node.max = {-kInfinity, -kInfinity, -kInfinity};
  Vec3 cmin = node.min, cmax = node.max;
  for (uint32_t k = begin; k < end; ++k) {
    const Triangle& t = triangles_[order_[k]];
    extendBox(node.min, node.max, positions_[t.a]);
    extendBox(node.min, node.max, positions_[t.b]);
    extendBox(node.min, node.max, positions_[t.c]);
    extendBox(cmin, cmax, centres_[order_[k]]);
  }
  if (end - begin > 4) {
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (cmax[k] - cmin[k] > cmax[axis] - cmin[axis]) axis = k;
    uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](uint32_t a, uint32_t b) {
                       return centres_[a][axis] < centres_[b][axis] ||
                              (centres_[a][axis] == centres_[b][axis] && a < b);
                     });
    node.left = build(begin, mid);
    node.right = build(mid, end);
  }
  nodes_[size_t(index)] = node;
  return index;
}

double TriangleTree::distance(const Vec3& q, double stop_below) const {
  return std::sqrt(search(q, stop_below, nullptr, nullptr));
}

double TriangleTree::closest(const Vec3& q, Vec3* point, uint32_t* triangle) const {
  return std::sqrt(search(q, 0.0, point, triangle));
}

double TriangleTree::distanceFacing(const Vec3& q, const Vec3& direction, double stop_below) const {
  return std::sqrt(search(q, stop_below, nullptr, nullptr, &direction));
}

double TriangleTree::search(const Vec3& q, double stop_below, Vec3* point, uint32_t* triangle, const Vec3* facing) const {
  if (nodes_.empty()) return kInfinity;
  double best2 = kInfinity;
  double stop2 = stop_below * stop_below;
  auto box2 = [&](const Node& n) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      double d = std::max({n.min[k] - q[k], 0.0, q[k] - n.max[k]});
      d2 += d * d;
    }
    return d2;
  };
  // Explicit stack, nearer child first. The median split halves every node, so the depth is at
  // most log2(triangles) + 1 and the stack never holds more than one entry per level plus one.
  std::pair<double, int32_t> stack[kStackDepth];
  size_t top = 0;
  stack[top++] = {box2(nodes_[0]), 0};
  while (top > 0) {
    auto [d2, index] = stack[--top];
    if (d2 >= best2) continue;
    const Node& node = nodes_[size_t(index)];
    if (node.left < 0) {
      for (uint32_t k = node.begin; k < node.end; ++k) {
        const Triangle& t = triangles_[order_[k]];
        if (facing && !(dot(cross(sub(positions_[t.b], positions_[t.a]), sub(positions_[t.c], positions_[t.a])), *facing) > 0))
          continue;
        Vec3 c = detail::closestPointOnTriangleInline(q, positions_[t.a], positions_[t.b], positions_[t.c]);
        Vec3 d = sub(c, q);
        double dd = dot(d, d);
        if (dd < best2) {
          best2 = dd;
          if (point) *point = c;
          if (triangle) *triangle = order_[k];
        }
      }
      if (best2 <= stop2) return best2;
      continue;
    }
    double dl = box2(nodes_[size_t(node.left)]);
    double dr = box2(nodes_[size_t(node.right)]);
    if (dl <= dr) {
      stack[top++] = {dr, node.right};
      stack[top++] = {dl, node.left};
    } else {
      stack[top++] = {dl, node.left};
      stack[top++] = {dr, node.right};
    }
  }
  return best2;
}

}  // namespace mepack
