// Fan clustering without a search over k (beyond the paper; its section 5 names the search over k
// as the weak point of k-means): complete-linkage agglomerative clustering in one bottom-up pass.
//
// Every distinct normal of the fan starts as its own cluster; the two clusters whose union has the
// smallest diameter (largest angle between two members) are merged, and merging stops when the
// smallest such diameter reaches beta. The result meets the paper's acceptance test
// (alpha_max < beta) by construction, is independent of the order of the fan's triangles, and needs
// no seeding. Complete linkage, unlike single linkage (which the crease method resembles), cannot
// chain a slow bend around a corner into one cluster.
//
// Cost is O(n^3) in the number n of distinct directions, which is small on real fans (a cylinder
// rim has 3). Fans with more than kLargeFan directions (cone apexes of very fine cones) use a greedy
// one-pass leader clustering instead: each normal joins the first cluster it is within beta of
// every member of, else opens a new one.
#include <algorithm>
#include <cmath>
#include <limits>

#include "pipeline/regenerate_normals.h"

namespace mepack {
namespace {

constexpr double kSameDirection = 1e-5;
constexpr size_t kLargeFan = 256;

}  // namespace

int clusterFanOnePass(const Fan& fan, double beta, std::vector<int>& labels) {
  labels.assign(fan.normals.size(), 0);
  if (fan.normals.empty()) return 0;

  // Distinct directions.
  std::vector<Vec3> points;
  std::vector<int> point_of(fan.normals.size(), -1);
  for (size_t i = 0; i < fan.normals.size(); ++i) {
    for (size_t j = 0; j < points.size(); ++j)
      if (angleBetween(points[j], fan.normals[i]) < kSameDirection) {
        point_of[i] = int(j);
        break;
      }
    if (point_of[i] < 0) point_of[i] = int(points.size()), points.push_back(fan.normals[i]);
  }
  const size_t n = points.size();
  std::vector<int> cluster_of(n);

  if (n > kLargeFan) {
    // Greedy leader clustering with the complete-linkage condition.
    std::vector<std::vector<size_t>> members;
    for (size_t i = 0; i < n; ++i) {
      int chosen = -1;
      for (size_t c = 0; c < members.size() && chosen < 0; ++c) {
        bool fits = true;
        for (size_t m : members[c])
          if (angleBetween(points[i], points[m]) >= beta) {
            fits = false;
            break;
          }
        if (fits) chosen = int(c);
      }
      if (chosen < 0) chosen = int(members.size()), members.emplace_back();
      members[size_t(chosen)].push_back(i);
      cluster_of[i] = chosen;
    }
  } else {
    // Distance matrix; d[i][j] is the diameter of the union of clusters i and j (Lance-Williams
    // update for complete linkage: the larger of the two old distances).
    std::vector<double> d(n * n, 0.0);
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) d[i * n + j] = d[j * n + i] = angleBetween(points[i], points[j]);
    std::vector<char> alive(n, 1);
    for (size_t i = 0; i < n; ++i) cluster_of[i] = int(i);
    for (;;) {
      double best = std::numeric_limits<double>::infinity();
      size_t bi = 0, bj = 0;
      for (size_t i = 0; i < n; ++i) {
        if (!alive[i]) continue;
        for (size_t j = i + 1; j < n; ++j)
          if (alive[j] && d[i * n + j] < best) best = d[i * n + j], bi = i, bj = j;
      }
      if (!(best < beta)) break;
      // Merge bj into bi.
      alive[bj] = 0;
      for (size_t k = 0; k < n; ++k) {
        if (!alive[k] || k == bi) continue;
        double m = std::max(d[bi * n + k], d[bj * n + k]);
        d[bi * n + k] = d[k * n + bi] = m;
      }
      for (size_t i = 0; i < n; ++i)
        if (cluster_of[i] == int(bj)) cluster_of[i] = int(bi);
    }
  }

  // Number clusters in order of first appearance in the fan.
  std::vector<int> renumber(n, -1);
  int count = 0;
  for (size_t i = 0; i < fan.normals.size(); ++i) {
    int& r = renumber[size_t(cluster_of[size_t(point_of[i])])];
    if (r < 0) r = count++;
    labels[i] = r;
  }
  return count;
}

}  // namespace mepack
