// The paper's fan clustering (section 4.3.2, Figure 8): k-means over the normals of the triangles
// around a vertex, with k growing from 1 until the largest angle between two normals in any one
// cluster is below the threshold beta (alpha_max < beta).
//
// Choices the paper leaves open, made here:
// - Points are the distinct normals of the fan (coplanar triangles collapse to one point whose
//   weight is their summed corner angle), so k never exceeds the number of distinct directions.
// - Initialisation is deterministic farthest-point seeding: the heaviest normal first, then each
//   next seed the normal farthest from the seeds so far (lowest index on ties). This is k-means++
//   without the random draw; on fans it finds the surfaces' directions directly.
// - Lloyd iterations on the unit sphere: assign to the nearest centre (largest dot product), the
//   centre is the normalised weighted mean of its members (spherical k-means).
#include <algorithm>
#include <cmath>

#include "pipeline/regenerate_normals.h"

namespace mepack {
namespace {

// Normals closer than this (radians) are one point: float noise between coplanar triangles.
constexpr double kSameDirection = 1e-5;

// Distinct directions of a fan with their summed weights; point_of[i] says which point fan
// normal i became.
void distinctDirections(const Fan& fan, std::vector<Vec3>& points, std::vector<double>& weights,
                        std::vector<int>& point_of) {
  points.clear();
  weights.clear();
  point_of.assign(fan.normals.size(), -1);
  for (size_t i = 0; i < fan.normals.size(); ++i) {
    for (size_t j = 0; j < points.size(); ++j) {
      if (angleBetween(points[j], fan.normals[i]) < kSameDirection) {
        point_of[i] = int(j);
        weights[j] += fan.weights[i];
        break;
      }
    }
    if (point_of[i] < 0) {
      point_of[i] = int(points.size());
      points.push_back(fan.normals[i]);
      weights.push_back(fan.weights[i]);
    }
  }
}

// One k-means run with k clusters; returns the label of each point.
std::vector<int> kMeans(const std::vector<Vec3>& points, const std::vector<double>& weights, int k,
                        int max_iterations) {
  const size_t n = points.size();
  // Farthest-point seeding.
  std::vector<Vec3> centres;
  centres.push_back(points[size_t(std::max_element(weights.begin(), weights.end()) - weights.begin())]);
  std::vector<double> nearest(n, 2.0);  // 1 - cos to the nearest seed
  while (int(centres.size()) < k) {
    size_t far = 0;
    double far_distance = -1;
    for (size_t i = 0; i < n; ++i) {
      nearest[i] = std::min(nearest[i], 1.0 - dot(points[i], centres.back()));
      if (nearest[i] > far_distance) far_distance = nearest[i], far = i;
    }
    centres.push_back(points[far]);
  }
  std::vector<int> labels(n, -1);
  for (int iteration = 0; iteration < std::max(1, max_iterations); ++iteration) {
    bool changed = false;
    for (size_t i = 0; i < n; ++i) {
      int best = 0;
      double best_dot = -2;
      for (int c = 0; c < k; ++c) {
        double d = dot(points[i], centres[size_t(c)]);
        if (d > best_dot) best_dot = d, best = c;
      }
      if (labels[i] != best) labels[i] = best, changed = true;
    }
    if (!changed) break;
    std::vector<Vec3> sums(size_t(k), Vec3{0, 0, 0});
    for (size_t i = 0; i < n; ++i) sums[size_t(labels[i])] = add(sums[size_t(labels[i])], scale(points[i], weights[i]));
    for (int c = 0; c < k; ++c) {
      Vec3 m = normalized(sums[size_t(c)]);
      if (length(m) > 0) centres[size_t(c)] = m;  // an empty or cancelling cluster keeps its centre
    }
  }
  return labels;
}

}  // namespace

int clusterFanKMeans(const Fan& fan, double beta, int max_iterations, std::vector<int>& labels,
                     FanClusterStats& stats) {
  labels.assign(fan.normals.size(), 0);
  if (fan.normals.empty()) return 0;
  std::vector<Vec3> points;
  std::vector<double> weights;
  std::vector<int> point_of;
  distinctDirections(fan, points, weights, point_of);

  // k = 1 .. n; at k = n every cluster holds one direction, so the loop always ends.
  std::vector<int> point_labels(points.size(), 0);
  const int n = int(points.size());
  for (int k = 1; k <= n; ++k) {
    ++stats.kmeans_rounds;
    point_labels = k == 1 ? std::vector<int>(points.size(), 0) : kMeans(points, weights, k, max_iterations);
    if (largestClusterAngle(points, point_labels) < beta) break;
    if (k == n) {
      for (int i = 0; i < n; ++i) point_labels[size_t(i)] = i;
    }
  }

  // Number the clusters in order of first appearance in the fan; empty clusters vanish.
  std::vector<int> renumber(points.size(), -1);
  int count = 0;
  for (size_t i = 0; i < fan.normals.size(); ++i) {
    int& r = renumber[size_t(point_labels[size_t(point_of[i])])];
    if (r < 0) r = count++;
    labels[i] = r;
  }
  return count;
}

}  // namespace mepack
