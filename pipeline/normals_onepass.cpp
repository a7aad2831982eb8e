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
// rim has 3). Fans with more than kMaxCompleteLinkageDirections directions (cone apexes of very fine cones) use a greedy
// one-pass leader clustering instead: each normal joins the first cluster it is within beta of
// every member of, else opens a new one.
//
// Angles are compared as dot products against cos(beta) (see clusterFanKMeansCos): the stream
// decoder and its JavaScript port run this same code.
#include <algorithm>
#include <cmath>
#include <limits>

#include "pipeline/normals_directions.h"
#include "pipeline/regenerate_normals.h"

namespace mepack {
namespace {

// Greedy leader clustering of the points with the complete-linkage condition.
void leaderClusters(const std::vector<Vec3>& points, double cos_beta, std::vector<int>& cluster_of,
                    FanClusterStats& stats) {
  const size_t n = points.size();
  std::vector<std::vector<size_t>> members;
  cluster_of.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    int chosen = -1;
    for (size_t c = 0; c < members.size() && chosen < 0; ++c) {
      bool fits = true;
      for (size_t m : members[c]) {
        ++stats.work;
        if (!(dot(points[i], points[m]) > cos_beta)) {
          fits = false;
          break;
        }
      }
      if (fits) chosen = int(c);
    }
    if (chosen < 0) chosen = int(members.size()), members.emplace_back();
    members[size_t(chosen)].push_back(i);
    cluster_of[i] = chosen;
  }
}

}  // namespace

int clusterFanLeaderCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats) {
  labels.assign(fan.normals.size(), 0);
  if (fan.normals.empty()) return 0;
  std::vector<Vec3> points;
  std::vector<double> weights;  // unused here
  std::vector<int> point_of, cluster_of;
  fanDistinctDirections(fan, points, weights, point_of, stats);
  leaderClusters(points, cos_beta, cluster_of, stats);
  return fanLabelsFromDirections(fan, point_of, cluster_of, points.size(), labels);
}

int clusterFanOnePassCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats) {
  labels.assign(fan.normals.size(), 0);
  if (fan.normals.empty()) return 0;
  std::vector<Vec3> points;
  std::vector<double> weights;  // unused here
  std::vector<int> point_of, cluster_of;
  fanDistinctDirections(fan, points, weights, point_of, stats);
  const size_t n = points.size();

  if (n > kMaxCompleteLinkageDirections) {
    leaderClusters(points, cos_beta, cluster_of, stats);
  } else {
    // Similarity matrix; s[i][j] is the smallest dot product between the members of clusters i
    // and j, i.e. the cosine of their union's diameter (Lance-Williams update for complete
    // linkage: the smaller of the two old similarities).
    std::vector<double> s(n * n, 0.0);
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) s[i * n + j] = s[j * n + i] = dot(points[i], points[j]);
    stats.work += n * n / 2;
    std::vector<char> alive(n, 1);
    cluster_of.resize(n);
    for (size_t i = 0; i < n; ++i) cluster_of[i] = int(i);
    for (;;) {
      double best = -std::numeric_limits<double>::infinity();
      size_t bi = 0, bj = 0;
      for (size_t i = 0; i < n; ++i) {
        if (!alive[i]) continue;
        for (size_t j = i + 1; j < n; ++j)
          if (alive[j] && s[i * n + j] > best) best = s[i * n + j], bi = i, bj = j;
      }
      stats.work += n * n / 2;
      if (!(best > cos_beta)) break;
      // Merge bj into bi.
      alive[bj] = 0;
      for (size_t k = 0; k < n; ++k) {
        if (!alive[k] || k == bi) continue;
        const double a = s[bi * n + k], b = s[bj * n + k];
        const double m = b < a ? b : a;
        s[bi * n + k] = s[k * n + bi] = m;
      }
      for (size_t i = 0; i < n; ++i)
        if (cluster_of[i] == int(bj)) cluster_of[i] = int(bi);
      stats.work += 2 * n;
    }
  }
  return fanLabelsFromDirections(fan, point_of, cluster_of, n, labels);
}

int clusterFanOnePass(const Fan& fan, double beta, std::vector<int>& labels) {
  FanClusterStats stats;
  return clusterFanOnePassCos(fan, std::cos(beta), labels, stats);
}

}  // namespace mepack
