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
// - "alpha_max < beta" is tested as "every pair in a cluster has dot > cos(beta)", and every other
//   step uses only +, -, *, / and sqrt in a fixed order: the stream decoder
//   (formats/mesh_stream_codec_clustered_normals.h) and its JavaScript port run this same code and
//   must get the same labels bit for bit.
// - Fans with more than kMaxKMeansDirections distinct directions (cone apexes) use the leader
//   clustering of normals_onepass.cpp: the search over k would cost O(n^3 * iterations).
#include <algorithm>
#include <cmath>

#include "pipeline/normals_directions.h"
#include "pipeline/regenerate_normals.h"

namespace mepack {
namespace {

// One k-means run with k clusters over s.points; the label of each point goes to `labels`.
void kMeans(FanScratch& s, int k, int max_iterations, std::vector<int>& labels, FanClusterStats& stats) {
  const std::vector<Vec3>& points = s.points;
  const std::vector<double>& weights = s.weights;
  const size_t n = points.size();
  // Farthest-point seeding: the heaviest point (first of equal weights), then the point farthest
  // from the seeds so far (first of equal distances).
  size_t heaviest = 0;
  for (size_t i = 1; i < n; ++i)
    if (weights[i] > weights[heaviest]) heaviest = i;
  std::vector<Vec3>& centres = s.centres;
  centres.assign(1, points[heaviest]);
  std::vector<double>& nearest = s.nearest;
  nearest.assign(n, 2.0);  // 1 - cos to the nearest seed
  while (int(centres.size()) < k) {
    size_t far = 0;
    double far_distance = -1;
    for (size_t i = 0; i < n; ++i) {
      const double d = 1.0 - dot(points[i], centres.back());
      if (d < nearest[i]) nearest[i] = d;
      if (nearest[i] > far_distance) far_distance = nearest[i], far = i;
    }
    stats.work += n;
    centres.push_back(points[far]);
  }
  labels.assign(n, -1);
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
    stats.work += n * size_t(k);
    if (!changed) break;
    std::vector<Vec3>& sums = s.sums;
    sums.assign(size_t(k), Vec3{0, 0, 0});
    for (size_t i = 0; i < n; ++i) sums[size_t(labels[i])] = add(sums[size_t(labels[i])], scale(points[i], weights[i]));
    for (int c = 0; c < k; ++c) {
      Vec3 m = fan_math::normalized(sums[size_t(c)]);
      if (fan_math::length(m) > 0) centres[size_t(c)] = m;  // an empty or cancelling cluster keeps its centre
    }
  }
}

// Every two points with one label less than beta apart (dot > cos_beta)?
bool clustersNarrowerThan(const std::vector<Vec3>& points, const std::vector<int>& labels, double cos_beta,
                          FanClusterStats& stats) {
  const size_t n = points.size();
  stats.work += n * n / 2;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      if (labels[i] == labels[j] && !(dot(points[i], points[j]) > cos_beta)) return false;
  return true;
}

// Is every point a unit vector (|p|^2 within 1e-9 of 1; false for NaN)? Face normals of finite
// float positions always are.
bool unitPoints(const std::vector<Vec3>& points) {
  for (const Vec3& p : points)
    if (!(std::fabs(dot(p, p) - 1.0) < 1e-9)) return false;
  return true;
}

}  // namespace

int clusterFanKMeansCos(const Fan& fan, double cos_beta, int max_iterations, std::vector<int>& labels,
                        FanClusterStats& stats, FanScratch* scratch) {
  labels.assign(fan.normals.size(), 0);
  if (fan.normals.empty()) return 0;
  FanScratch local;
  FanScratch& s = scratch ? *scratch : local;
  fanDistinctDirections(fan, s.points, s.weights, s.point_of, stats);
  if (s.points.size() > kMaxKMeansDirections) return clusterFanLeaderCos(fan, cos_beta, labels, stats, &s);
  return clusterFanKMeansFromDirections(fan, s, cos_beta, max_iterations, 1, labels, stats);
}

int clusterFanKMeansFromDirections(const Fan& fan, FanScratch& s, double cos_beta, int max_iterations, int first_k,
                                   std::vector<int>& labels, FanClusterStats& stats) {
  labels.resize(fan.normals.size());
  // k = first_k .. n; at k = n every cluster holds one direction, so the loop always ends.
  std::vector<int>& point_labels = s.point_labels;
  const int n = int(s.points.size());
  point_labels.assign(s.points.size(), 0);
  for (int k = first_k; k <= n; ++k) {
    ++stats.kmeans_rounds;
    if (k > 1 && k == n && unitPoints(s.points)) {
      // k = n (a box corner's third direction, an edge's second): the run's outcome is known.
      // The farthest-point seeds are all n directions (a seed is ~1e-16 from itself, any other
      // direction at least 1 - kSameDirectionCos = 5e-11 away), so each direction is its own
      // cluster: labels are a permutation of 0..n-1, which the renumbering below turns into the
      // same labels as the identity; the first Lloyd pass changes every label, the second (the
      // centres move by rounding only) none. Count the work of those steps and of the
      // acceptance test (which passes: no two directions share a label) without doing them.
      // Only for unit directions: a hostile stream's infinite positions make NaN normals, on
      // which the Lloyd passes may run differently (and count other work).
      const uint64_t passes = max_iterations >= 2 ? 2 : 1;
      stats.work += uint64_t(n) * uint64_t(k - 1) + passes * uint64_t(n) * uint64_t(k) + uint64_t(n) * uint64_t(n) / 2;
      for (int i = 0; i < n; ++i) point_labels[size_t(i)] = i;
      break;
    }
    if (k > 1) kMeans(s, k, max_iterations, point_labels, stats);  // k = 1: every label 0
    if (clustersNarrowerThan(s.points, point_labels, cos_beta, stats)) break;
  }

  // Number the clusters in order of first appearance in the fan; empty clusters vanish.
  return fanLabelsFromDirections(fan, s.point_of, point_labels, s.points.size(), labels, s.renumber);
}

int clusterFanKMeans(const Fan& fan, double beta, int max_iterations, std::vector<int>& labels,
                     FanClusterStats& stats) {
  return clusterFanKMeansCos(fan, std::cos(beta), max_iterations, labels, stats);
}

}  // namespace mepack
