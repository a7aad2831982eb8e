#include "formats/mesh_stream_codec_clustered_normals.h"

#include <algorithm>
#include <string>

#include "formats/mesh_stream_codec_normals.h"
#include "pipeline/regenerate_normals.h"

namespace mepack {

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
  std::vector<Vec3> cluster_normals;
  std::vector<uint32_t> corner_cluster(indices.size(), UINT32_MAX);
  std::vector<uint32_t> main_cluster(vertex_count, UINT32_MAX);
  Fan fan;
  std::vector<int> labels;
  FanClusterStats stats;
  FanScratch scratch;
  for (size_t v = 0; v < vertex_count; ++v) {
    const uint32_t begin = start[v], end = start[v + 1];
    if (begin == end) continue;
    fan.normals.clear();
    fan.weights.clear();
    fan.others.clear();
    for (uint32_t i = begin; i < end; ++i) {
      const uint32_t corner = fan_corners[i];
      const size_t t = corner / 3;
      const uint32_t k = corner % 3;
      fan.normals.push_back({unit[t * 3], unit[t * 3 + 1], unit[t * 3 + 2]});
      fan.weights.push_back(std::max(corner_angle[corner], 1e-12));
      fan.others.push_back({indices[t * 3 + (k + 1) % 3], indices[t * 3 + (k + 2) % 3]});
    }
    const int count = clusterFanCos(method, fan, params.cos_beta, params.max_iterations, labels, stats, &scratch);
    if (stats.work > work_limit) {
      return Status::error("mesh stream: regenerating its normals would take more than " + std::to_string(work_limit) +
                           " steps");
    }
    const uint32_t base = uint32_t(cluster_normals.size());
    main_cluster[v] = base + uint32_t(fanClusterNormals(fan, labels, count, cluster_normals, &scratch));
    for (uint32_t i = begin; i < end; ++i) corner_cluster[fan_corners[i]] = base + uint32_t(labels[i - begin]);
  }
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
    }
    corner_cluster[c] = main_cluster[v];
  }

  // One output vertex per (position, cluster), created in corner order. Every cluster but the
  // fallback belongs to one position, so its vertex is found by cluster; the fallback's by
  // position (no list per position: session 5's lists were an allocation per position).
  Primitive out;
  out.indices.resize(indices.size());
  std::vector<uint32_t> cluster_vertex(cluster_normals.size(), UINT32_MAX);
  std::vector<uint32_t> fallback_vertex(fallback == UINT32_MAX ? 0 : vertex_count, UINT32_MAX);
  for (size_t c = 0; c < indices.size(); ++c) {
    const uint32_t v = indices[c], cluster = corner_cluster[c];
    uint32_t& id = cluster == fallback ? fallback_vertex[v] : cluster_vertex[cluster];
    if (id == UINT32_MAX) {
      id = uint32_t(out.positions.size() / 3);
      const Vec3& n = cluster_normals[cluster];
      out.positions.insert(out.positions.end(), {positions[size_t(v) * 3], positions[size_t(v) * 3 + 1], positions[size_t(v) * 3 + 2]});
      out.normals.insert(out.normals.end(), {float(n[0]), float(n[1]), float(n[2])});
    }
    out.indices[c] = id;
  }
  if (work_out) *work_out = stats.work;
  return out;
}

}  // namespace mepack
