#include "formats/mesh_stream_codec_clustered_normals.h"

#include <algorithm>
#include <string>

#include "formats/mesh_stream_codec_normals.h"
#include "pipeline/normals_directions.h"
#include "pipeline/regenerate_normals.h"

namespace mepack {
namespace {

enum class FanStart { OneCluster, KMeansFromTwo, General };

// Most fans are one cluster: a position inside a smooth surface (2CylinderEngine) or a planar
// face. This starts every fan without building the Fan: its distinct directions as
// fanDistinctDirections makes them (into s.points, s.weights, s.point_of), then k-means's k = 1
// acceptance test as clustersNarrowerThan, with the same operations in the same order (same
// bits) and the same work counted. OneCluster: the test passed, the cluster's normal (as
// fanClusterNormals makes it) is appended to `normals`. KMeansFromTwo: it failed, the work is
// counted and k-means goes on from k = 2 with these directions (clusterFanKMeansFromDirections).
// General: nothing was counted, the caller runs clusterFanCos, because the one-pass method met a
// second direction (only its one-direction fans are one cluster here: complete linkage counts
// other work) or k-means met more directions than it takes (the leader clustering's fans).
FanStart startFan(const std::vector<double>& unit, const std::vector<double>& corner_angle, const uint32_t* corners,
                  uint32_t count, bool kmeans, double cos_beta, FanScratch& s, FanClusterStats& stats,
                  std::vector<Vec3>& normals) {
  std::vector<Vec3>& points = s.points;
  std::vector<double>& weights = s.weights;
  std::vector<int>& point_of = s.point_of;
  points.clear();
  weights.clear();
  point_of.resize(count);
  uint64_t work = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const size_t t = corners[i] / 3;
    const Vec3 normal{unit[t * 3], unit[t * 3 + 1], unit[t * 3 + 2]};
    const double w = std::max(corner_angle[corners[i]], 1e-12);
    size_t j = 0;
    for (; j < points.size(); ++j) {
      ++work;
      if (dot(points[j], normal) > kSameDirectionCos) break;
    }
    point_of[i] = int(j);
    if (j < points.size()) {
      weights[j] += w;
      continue;
    }
    if (!points.empty() && (!kmeans || points.size() == kMaxKMeansDirections)) return FanStart::General;
    points.push_back(normal);
    weights.push_back(w);
  }
  const size_t n = points.size();
  stats.work += work + uint64_t(n) * uint64_t(n) / 2;
  if (kmeans) ++stats.kmeans_rounds;
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b)
      if (!(dot(points[a], points[b]) > cos_beta)) return FanStart::KMeansFromTwo;
  double sx = 0, sy = 0, sz = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const size_t t = corners[i] / 3;
    const double w = std::max(corner_angle[corners[i]], 1e-12);
    sx = sx + unit[t * 3] * w;
    sy = sy + unit[t * 3 + 1] * w;
    sz = sz + unit[t * 3 + 2] * w;
  }
  Vec3 m = fan_math::normalized({sx, sy, sz});
  if (fan_math::length(m) == 0) {
    // Opposite normals cancelled: the heaviest member's own normal (fanClusterNormals's rule).
    double best = -1;
    for (uint32_t i = 0; i < count; ++i) {
      const size_t t = corners[i] / 3;
      const double w = std::max(corner_angle[corners[i]], 1e-12);
      if (w > best) best = w, m = {unit[t * 3], unit[t * 3 + 1], unit[t * 3 + 2]};
    }
  }
  normals.push_back(m);
  return FanStart::OneCluster;
}

}  // namespace

Result<Primitive> regenerateClusteredNormals(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                             const ClusteredNormalsParams& params, uint64_t* work_out) {
  const size_t vertex_count = positions.size() / 3;
  // Valence over all corners, as the crease regeneration.
  std::vector<uint32_t> valence(vertex_count, 0);
  for (uint32_t v : indices) {
    if (++valence[v] > kMaxRegenerationValence) {
      return Status::error("mesh stream: a position is used by more than " + std::to_string(kMaxRegenerationValence) +
                           " corners, too many for regenerated normals");
    }
  }
  std::vector<double> unit, corner_angle;
  streamFacesAndCornerAngles(positions, indices, unit, corner_angle);
  const size_t triangle_count = indices.size() / 3;
  auto degenerate = [&](size_t t) { return unit[t * 3] == 0 && unit[t * 3 + 1] == 0 && unit[t * 3 + 2] == 0; };
  // Fans: the non-degenerate corners at each position, in corner order (CSR).
  std::vector<uint32_t> start(vertex_count + 1, 0);
  for (size_t t = 0; t < triangle_count; ++t) {
    if (degenerate(t)) continue;
    for (int k = 0; k < 3; ++k) ++start[size_t(indices[t * 3 + k]) + 1];
  }
  for (size_t v = 0; v < vertex_count; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> fan_corners(start.back());
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t t = 0; t < triangle_count; ++t) {
      if (degenerate(t)) continue;
      for (int k = 0; k < 3; ++k) fan_corners[fill[indices[t * 3 + k]]++] = uint32_t(t * 3 + k);
    }
  }

  const NormalMethod method = params.method == StreamNormalMethod::KMeans    ? NormalMethod::KMeans
                              : params.method == StreamNormalMethod::Crease  ? NormalMethod::Crease
                                                                             : NormalMethod::OnePass;
  const uint64_t work_limit = kClusterWorkBase + kClusterWorkPerCorner * uint64_t(indices.size());
  // At most one cluster per fan corner, plus the fallback: reserved, so that no push_back
  // reallocates (growing these vectors and the outputs below was a tenth of 2CylinderEngine's
  // regeneration, perf, session 7).
  std::vector<Vec3> cluster_normals;
  cluster_normals.reserve(fan_corners.size() + 1);
  std::vector<uint32_t> corner_cluster(indices.size(), UINT32_MAX);
  std::vector<uint32_t> main_cluster(vertex_count, UINT32_MAX);
  Fan fan;
  std::vector<int> labels;
  FanClusterStats stats;
  FanScratch scratch;
  // Only the crease method reads the fan's other corners.
  const bool crease = method == NormalMethod::Crease;
  auto too_costly = [&] {
    return Status::error("mesh stream: regenerating its normals would take more than " + std::to_string(work_limit) +
                         " steps");
  };
  for (size_t v = 0; v < vertex_count; ++v) {
    const uint32_t begin = start[v], end = start[v + 1];
    if (begin == end) continue;
    const FanStart fan_start = crease ? FanStart::General
                                      : startFan(unit, corner_angle, fan_corners.data() + begin, end - begin,
                                                 method == NormalMethod::KMeans, params.cos_beta, scratch, stats,
                                                 cluster_normals);
    if (fan_start == FanStart::OneCluster) {
      if (stats.work > work_limit) return too_costly();
      main_cluster[v] = uint32_t(cluster_normals.size() - 1);
      for (uint32_t i = begin; i < end; ++i) corner_cluster[fan_corners[i]] = main_cluster[v];
      continue;
    }
    fan.normals.clear();
    fan.weights.clear();
    fan.others.clear();
    for (uint32_t i = begin; i < end; ++i) {
      const uint32_t corner = fan_corners[i];
      const size_t t = corner / 3;
      const uint32_t k = corner % 3;
      fan.normals.push_back({unit[t * 3], unit[t * 3 + 1], unit[t * 3 + 2]});
      fan.weights.push_back(std::max(corner_angle[corner], 1e-12));
      if (crease) fan.others.push_back({indices[t * 3 + (k + 1) % 3], indices[t * 3 + (k + 2) % 3]});
    }
    const int count =
        fan_start == FanStart::KMeansFromTwo
            ? clusterFanKMeansFromDirections(fan, scratch, params.cos_beta, params.max_iterations, 2, labels, stats)
            : clusterFanCos(method, fan, params.cos_beta, params.max_iterations, labels, stats, &scratch);
    if (stats.work > work_limit) return too_costly();
    const uint32_t base = uint32_t(cluster_normals.size());
    main_cluster[v] = base + uint32_t(fanClusterNormals(fan, labels, count, cluster_normals, &scratch));
    for (uint32_t i = begin; i < end; ++i) corner_cluster[fan_corners[i]] = base + uint32_t(labels[i - begin]);
  }
  // Every cluster has a corner, so it makes one output vertex; the fallback one per position.
  size_t vertices = cluster_normals.size();
  uint32_t fallback = UINT32_MAX;
  for (size_t c = 0; c < indices.size(); ++c) {
    if (corner_cluster[c] != UINT32_MAX) continue;
    const uint32_t v = indices[c];
    if (main_cluster[v] == UINT32_MAX) {
      if (fallback == UINT32_MAX) {
        fallback = uint32_t(cluster_normals.size());
        cluster_normals.push_back({0, 0, 1});
      }
      main_cluster[v] = fallback;
      ++vertices;
    }
    corner_cluster[c] = main_cluster[v];
  }

  // One output vertex per (position, cluster), created in corner order. Every cluster but the
  // fallback belongs to one position, so its vertex is found by cluster; the fallback's by
  // position (no list per position: session 5's lists were an allocation per position).
  // Reserved and appended (vertices are made in id order): no zero-filling pass over the outputs.
  Primitive out;
  out.indices.reserve(indices.size());
  out.positions.reserve(3 * vertices);
  out.normals.reserve(3 * vertices);
  std::vector<uint32_t> cluster_vertex(cluster_normals.size(), UINT32_MAX);
  std::vector<uint32_t> fallback_vertex(fallback == UINT32_MAX ? 0 : vertex_count, UINT32_MAX);
  uint32_t made = 0;
  for (size_t c = 0; c < indices.size(); ++c) {
    const uint32_t v = indices[c], cluster = corner_cluster[c];
    uint32_t& id = cluster == fallback ? fallback_vertex[v] : cluster_vertex[cluster];
    if (id == UINT32_MAX) {
      id = made++;
      const Vec3& n = cluster_normals[cluster];
      for (int a = 0; a < 3; ++a) {
        out.positions.push_back(positions[size_t(v) * 3 + size_t(a)]);
        out.normals.push_back(float(n[size_t(a)]));
      }
    }
    out.indices.push_back(id);
  }
  if (made != vertices) return Status::error("mesh stream: internal error in the normal regeneration's vertex count");
  if (work_out) *work_out = stats.work;
  return out;
}

}  // namespace mepack
