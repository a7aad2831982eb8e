// Crease-angle smoothing, the common method of modelling tools (Blender's auto smooth, 3ds Max
// smoothing by angle), for comparison with the paper's clustering.
//
// Around a vertex, two triangles that share an edge through the vertex belong to one smoothing
// group when their normals differ by less than the crease angle beta; groups are the connected
// components of that relation. Unlike the clustering methods it uses the mesh's connectivity,
// so two planes that touch only at the vertex stay apart, but a slow bend of many small steps
// chains into one group however far it turns (single linkage). "Differ by less than beta" is
// tested as dot > cos(beta), as in clusterFanKMeansCos. Union-find joins the larger root under the
// smaller, so the result does not depend on the path compression's order.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "pipeline/regenerate_normals.h"

namespace mepack {
namespace {

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

int clusterFanCreaseCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats,
                        FanScratch* scratch) {
  const size_t n = fan.normals.size();
  labels.assign(n, 0);
  if (n == 0) return 0;
  FanScratch local;
  FanScratch& s = scratch ? *scratch : local;
  std::vector<uint32_t>& parent = s.parent;
  parent.resize(n);
  std::iota(parent.begin(), parent.end(), 0u);

  // Triangles meet over an edge (vertex, other) when they name the same other corner.
  std::vector<std::pair<uint32_t, uint32_t>>& spokes = s.spokes;  // (other corner, triangle)
  spokes.clear();
  for (size_t i = 0; i < n; ++i)
    for (uint32_t o : fan.others[i]) spokes.push_back({o, uint32_t(i)});
  std::sort(spokes.begin(), spokes.end());
  stats.work += spokes.size();
  for (size_t a = 0; a < spokes.size();) {
    size_t b = a + 1;
    while (b < spokes.size() && spokes[b].first == spokes[a].first) ++b;
    stats.work += (b - a) * (b - a);
    for (size_t x = a; x < b; ++x)
      for (size_t y = x + 1; y < b; ++y) {
        uint32_t i = spokes[x].second, j = spokes[y].second;
        if (i != j && dot(fan.normals[i], fan.normals[j]) > cos_beta) {
          uint32_t ri = findRoot(parent, i), rj = findRoot(parent, j);
          if (ri != rj) parent[std::max(ri, rj)] = std::min(ri, rj);
        }
      }
    a = b;
  }

  std::vector<int>& renumber = s.renumber;
  renumber.assign(n, -1);
  int count = 0;
  for (size_t i = 0; i < n; ++i) {
    int& r = renumber[findRoot(parent, uint32_t(i))];
    if (r < 0) r = count++;
    labels[i] = r;
  }
  return count;
}

int clusterFanCrease(const Fan& fan, double beta, std::vector<int>& labels) {
  FanClusterStats stats;
  return clusterFanCreaseCos(fan, std::cos(beta), labels, stats);
}

}  // namespace mepack
