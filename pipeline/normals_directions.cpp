#include "pipeline/normals_directions.h"

namespace mepack {

void fanDistinctDirections(const Fan& fan, std::vector<Vec3>& points, std::vector<double>& weights,
                           std::vector<int>& point_of, FanClusterStats& stats) {
  points.clear();
  weights.clear();
  point_of.assign(fan.normals.size(), -1);
  for (size_t i = 0; i < fan.normals.size(); ++i) {
    for (size_t j = 0; j < points.size(); ++j) {
      ++stats.work;
      if (dot(points[j], fan.normals[i]) > kSameDirectionCos) {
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

int fanLabelsFromDirections(const Fan& fan, const std::vector<int>& point_of, const std::vector<int>& cluster_of,
                            size_t clusters, std::vector<int>& labels, std::vector<int>& renumber) {
  renumber.assign(clusters, -1);
  int count = 0;
  for (size_t i = 0; i < fan.normals.size(); ++i) {
    int& r = renumber[size_t(cluster_of[size_t(point_of[i])])];
    if (r < 0) r = count++;
    labels[i] = r;
  }
  return count;
}

}  // namespace mepack
