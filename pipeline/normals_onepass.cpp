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

// Greedy leader clustering of s.points with the complete-linkage condition into cluster_of. A
// cluster's members are a linked list in joining order (s.head, s.next, s.tail), so that no
// cluster allocates.
void leaderClusters(FanScratch& s, double cos_beta, std::vector<int>& cluster_of, FanClusterStats& stats) {
  const std::vector<Vec3>& points = s.points;
  const size_t n = points.size();
  s.head.clear();
  s.tail.clear();
  s.next.assign(n, -1);
  cluster_of.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    int chosen = -1;
    for (size_t c = 0; c < s.head.size() && chosen < 0; ++c) {
      bool fits = true;
      for (int m = s.head[c]; m >= 0; m = s.next[size_t(m)]) {
        ++stats.work;
        if (!(dot(points[i], points[size_t(m)]) > cos_beta)) {
          fits = false;
          break;
        }
      }
      if (fits) chosen = int(c);
    }
    if (chosen < 0) {
      chosen = int(s.head.size());
      s.head.push_back(int(i));
      s.tail.push_back(int(i));
    } else {
      s.next[size_t(s.tail[size_t(chosen)])] = int(i);
      s.tail[size_t(chosen)] = int(i);
    }
    cluster_of[i] = chosen;
  }
}

}  // namespace

int clusterFanLeaderCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats,
                        FanScratch* scratch) {
  labels.assign(fan.normals.size(), 0);
  if (fan.normals.empty()) return 0;
  FanScratch local;
  FanScratch& s = scratch ? *scratch : local;
  fanDistinctDirections(fan, s.points, s.weights, s.point_of, stats);  // the weights are unused here
  leaderClusters(s, cos_beta, s.point_labels, stats);
  return fanLabelsFromDirections(fan, s.point_of, s.point_labels, s.points.size(), labels, s.renumber);
}

int clusterFanOnePassCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats,
                         FanScratch* scratch) {
  labels.assign(fan.normals.size(), 0);
  if (fan.normals.empty()) return 0;
  FanScratch local;
  FanScratch& sc = scratch ? *scratch : local;
  fanDistinctDirections(fan, sc.points, sc.weights, sc.point_of, stats);  // the weights are unused here
  const std::vector<Vec3>& points = sc.points;
  std::vector<int>& cluster_of = sc.point_labels;
  const size_t n = points.size();

  if (n > kMaxCompleteLinkageDirections) {
    leaderClusters(sc, cos_beta, cluster_of, stats);
  } else {
    // Similarity matrix; s[i][j] is the smallest dot product between the members of clusters i
    // and j, i.e. the cosine of their union's diameter (Lance-Williams update for complete
    // linkage: the smaller of the two old similarities).
    std::vector<double>& s = sc.similarity;
    s.assign(n * n, 0.0);
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) s[i * n + j] = s[j * n + i] = dot(points[i], points[j]);
    stats.work += n * n / 2;
    std::vector<char>& alive = sc.alive;
    alive.assign(n, 1);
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
  return fanLabelsFromDirections(fan, sc.point_of, cluster_of, n, labels, sc.renumber);
}

int clusterFanOnePass(const Fan& fan, double beta, std::vector<int>& labels) {
  FanClusterStats stats;
  return clusterFanOnePassCos(fan, std::cos(beta), labels, stats);
}

}  // namespace mepack
