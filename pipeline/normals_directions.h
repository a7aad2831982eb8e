// The distinct directions of a fan, the first step of the k-means, complete-linkage and leader
// clusterings (pipeline/normals_kmeans.cpp, pipeline/normals_onepass.cpp). Coplanar triangles
// (normals with a dot product above kSameDirectionCos) are one direction, whose weight is the sum
// of their corner angles. The clusterings then label the directions, and fanLabelsFromDirections
// turns those into the fan triangles' labels. The stream decoder's JavaScript port
// (formats/js/mepack_decoder.js, distinctDirections and renumberFan) does the same comparisons in
// the same order and counts the same work.
#pragma once

#include <cmath>
#include <vector>

#include "pipeline/regenerate_normals.h"

namespace mepack {

// length and normalized of pipeline/mesh_geometry.h, inline: the clusterings call them for every
// centre and cluster, and the out-of-line calls were 8-12 % of the stream decoder's normal
// regeneration (perf, docs/codecs.md). Same operations, same bits.
namespace fan_math {
inline double length(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalized(const Vec3& a) {
  const double l = length(a);
  return l > 0 ? scale(a, 1.0 / l) : Vec3{0, 0, 0};
}
}  // namespace fan_math

// points: each direction once, in order of first appearance in the fan; weights: their summed
// weights; point_of[i]: the direction fan normal i became. One unit of stats.work per comparison.
void fanDistinctDirections(const Fan& fan, std::vector<Vec3>& points, std::vector<double>& weights,
                           std::vector<int>& point_of, FanClusterStats& stats);

// Labels of the fan's triangles from the cluster of each direction (cluster_of[point], each below
// clusters), numbered in order of first appearance in the fan; returns the number of labels.
// renumber: working vector.
int fanLabelsFromDirections(const Fan& fan, const std::vector<int>& point_of, const std::vector<int>& cluster_of,
                            size_t clusters, std::vector<int>& labels, std::vector<int>& renumber);

// clusterFanKMeansCos after its first step: s.points, s.weights and s.point_of hold the fan's
// directions (at most kMaxKMeansDirections, as fanDistinctDirections makes them, work counted),
// and the rounds k < first_k were run and counted and their acceptance tests failed. The stream
// decoder (formats/mesh_stream_codec_clustered_normals.cpp) tries k = 1 itself on the fan's
// corners and continues here from k = 2 when it fails.
int clusterFanKMeansFromDirections(const Fan& fan, FanScratch& s, double cos_beta, int max_iterations, int first_k,
                                   std::vector<int>& labels, FanClusterStats& stats);

}  // namespace mepack
