// The distinct directions of a fan, the first step of the k-means, complete-linkage and leader
// clusterings (pipeline/normals_kmeans.cpp, pipeline/normals_onepass.cpp). Coplanar triangles
// (normals with a dot product above kSameDirectionCos) are one direction, whose weight is the sum
// of their corner angles. The clusterings then label the directions, and fanLabelsFromDirections
// turns those into the fan triangles' labels. The stream decoder's JavaScript port
// (formats/js/mepack_decoder.js, distinctDirections and renumberFan) does the same comparisons in
// the same order and counts the same work.
#pragma once

#include <vector>

#include "pipeline/regenerate_normals.h"

namespace mepack {

// points: each direction once, in order of first appearance in the fan; weights: their summed
// weights; point_of[i]: the direction fan normal i became. One unit of stats.work per comparison.
void fanDistinctDirections(const Fan& fan, std::vector<Vec3>& points, std::vector<double>& weights,
                           std::vector<int>& point_of, FanClusterStats& stats);

// Labels of the fan's triangles from the cluster of each direction (cluster_of[point], each below
// clusters), numbered in order of first appearance in the fan; returns the number of labels.
// renumber: working vector.
int fanLabelsFromDirections(const Fan& fan, const std::vector<int>& point_of, const std::vector<int>& cluster_of,
                            size_t clusters, std::vector<int>& labels, std::vector<int>& renumber);

}  // namespace mepack
