#include "pipeline/weld.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "pipeline/parallel.h"

namespace mepack {
namespace {

struct CellKey {
  int64_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

struct CellKeyHash {
  size_t operator()(const CellKey& k) const {
    uint64_t h = uint64_t(k.x) * 0x9E3779B97F4A7C15ull;
    h ^= uint64_t(k.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= uint64_t(k.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return size_t(h ^ (h >> 29));
  }
};

int64_t cellOf(float value, double inverse_cell) {
  double c = std::floor(double(value) * inverse_cell);
  constexpr double kLimit = double(int64_t(1) << 60);
  return int64_t(std::clamp(c, -kLimit, kLimit));
}

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t v) {
  while (parent[v] != v) {
    parent[v] = parent[parent[v]];
    v = parent[v];
  }
  return v;
}

// Joins so that the root is always the lowest index: the representative is then independent
// of the order of unions.
void unite(std::vector<uint32_t>& parent, uint32_t a, uint32_t b) {
  a = findRoot(parent, a);
  b = findRoot(parent, b);
  if (a == b) return;
  if (a < b) parent[b] = a; else parent[a] = b;
}

bool closeArrays(const std::vector<float>& values, size_t width, uint32_t a, uint32_t b, float epsilon) {
  if (values.empty()) return true;
  for (size_t k = 0; k < width; ++k)
    if (!(std::fabs(values[a * width + k] - values[b * width + k]) <= epsilon)) return false;
  return true;
}

float effectiveEpsilon(const Primitive& p, float epsilon) {
  float largest = 0;
  for (float v : p.positions) largest = std::max(largest, std::fabs(v));
  // Two ULPs of the largest coordinate: below that, "equal" positions differ only by rounding.
  float ulp = largest * std::numeric_limits<float>::epsilon() * 2.f;
  return std::max({epsilon, ulp, std::numeric_limits<float>::min()});
}

// Cell -> vertices of that cell, as an open-addressing table of list heads plus a `next` chain
// per vertex (no per-cell allocation: the hash map of vectors this replaces spent most of the
// weld's time in malloc). Lists hold their vertices in ascending index order.
class CellGrid {
 public:
  explicit CellGrid(const std::vector<CellKey>& keys) : keys_(keys), next_(keys.size(), kNone) {
    size_t capacity = 16;
    while (capacity < keys.size() * 2) capacity *= 2;
    heads_.assign(capacity, kNone);
    mask_ = capacity - 1;
    // Prepending from the highest index down leaves every list in ascending order.
    for (uint32_t v = uint32_t(keys.size()); v-- > 0;) {
      size_t slot = slotOf(keys[v]);
      next_[v] = heads_[slot];
      heads_[slot] = v;
    }
  }
  // First vertex of the cell, kNone when the cell is empty.
  uint32_t first(const CellKey& key) const { return heads_[slotOf(key)]; }
  uint32_t next(uint32_t v) const { return next_[v]; }
  static constexpr uint32_t kNone = UINT32_MAX;

 private:
  // The slot holding `key`'s list, or the empty slot where it belongs (linear probing).
  size_t slotOf(const CellKey& key) const {
    size_t slot = CellKeyHash()(key) & mask_;
    while (heads_[slot] != kNone && !(keys_[heads_[slot]] == key)) slot = (slot + 1) & mask_;
    return slot;
  }
  const std::vector<CellKey>& keys_;
  std::vector<uint32_t> heads_;
  std::vector<uint32_t> next_;
  size_t mask_ = 0;
};

// Returns, for every vertex, the lowest index of its welded group.
std::vector<uint32_t> clusterVertices(const Primitive& p, float position_epsilon, const WeldOptions* attributes) {
  const uint32_t n = uint32_t(p.vertexCount());
  std::vector<uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  if (n == 0) return parent;
  const float eps = effectiveEpsilon(p, position_epsilon);
  const double inverse_cell = 1.0 / double(eps);

  std::vector<CellKey> keys(n);
  for (uint32_t v = 0; v < n; ++v)
    keys[v] = {cellOf(p.positions[v * 3], inverse_cell), cellOf(p.positions[v * 3 + 1], inverse_cell),
               cellOf(p.positions[v * 3 + 2], inverse_cell)};
  const CellGrid grid(keys);

  auto compatible = [&](uint32_t a, uint32_t b) {
    if (!closeArrays(p.positions, 3, a, b, eps)) return false;
    if (!attributes) return true;
    return closeArrays(p.normals, 3, a, b, attributes->normal_epsilon) &&
           closeArrays(p.uvs, 2, a, b, attributes->uv_epsilon) &&
           closeArrays(p.colors, 4, a, b, attributes->color_epsilon);
  };

  // Every pair within epsilon lies in the same or adjacent cells; visiting each pair once
  // (b < a) over all 27 neighbours makes the union set independent of visiting order.
  for (uint32_t a = 0; a < n; ++a) {
    const CellKey& k = keys[a];
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          for (uint32_t b = grid.first({k.x + dx, k.y + dy, k.z + dz}); b < a; b = grid.next(b)) {
            // (lists are ascending, so the loop ends at the first b >= a or at the end, kNone)
            if (findRoot(parent, a) == findRoot(parent, b)) continue;
            if (compatible(a, b)) unite(parent, a, b);
          }
        }
  }
  for (uint32_t v = 0; v < n; ++v) parent[v] = findRoot(parent, v);
  return parent;
}

template <class T>
void gather(std::vector<T>& values, size_t width, const std::vector<uint32_t>& kept) {
  if (values.empty()) return;
  std::vector<T> out(kept.size() * width);
  for (size_t i = 0; i < kept.size(); ++i)
    for (size_t k = 0; k < width; ++k) out[i * width + k] = values[kept[i] * width + k];
  values.swap(out);
}

}  // namespace

WeldStats weldPrimitive(Primitive& p, const WeldOptions& options) {
  WeldStats stats;
  stats.primitives = 1;
  stats.vertices_before = p.vertexCount();
  stats.triangles_before = p.triangleCount();

  std::vector<uint32_t> representative = clusterVertices(p, options.position_epsilon, &options);

  // Rewrite indices to representatives, dropping triangles that became degenerate.
  std::vector<uint32_t> indices;
  indices.reserve(p.indices.size());
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    uint32_t a = representative[p.indices[t * 3]], b = representative[p.indices[t * 3 + 1]],
             c = representative[p.indices[t * 3 + 2]];
    if (options.remove_degenerate && (a == b || b == c || a == c)) {
      ++stats.degenerate_triangles_removed;
      continue;
    }
    indices.insert(indices.end(), {a, b, c});
  }

  // Compact: keep referenced representatives in the order of their first use as vertices.
  const uint32_t n = uint32_t(p.vertexCount());
  std::vector<uint8_t> used(n, 0);
  for (uint32_t i : indices) used[i] = 1;
  std::vector<uint32_t> new_index(n, UINT32_MAX);
  std::vector<uint32_t> kept;
  for (uint32_t v = 0; v < n; ++v)
    if (used[v]) {
      new_index[v] = uint32_t(kept.size());
      kept.push_back(v);
    }
  for (uint32_t& i : indices) i = new_index[i];
  gather(p.positions, 3, kept);
  gather(p.normals, 3, kept);
  gather(p.uvs, 2, kept);
  gather(p.colors, 4, kept);
  p.indices.swap(indices);

  stats.vertices_after = p.vertexCount();
  stats.triangles_after = p.triangleCount();
  return stats;
}

WeldStats weldVertices(Model& model, const WeldOptions& options) {
  std::vector<WeldStats> per_mesh(model.meshes.size());
  parallelFor(model.meshes.size(), resolveThreadCount(options.threads), [&](size_t m) {
    for (Primitive& p : model.meshes[m].primitives) {
      WeldStats s = weldPrimitive(p, options);
      WeldStats& total = per_mesh[m];
      total.vertices_before += s.vertices_before;
      total.vertices_after += s.vertices_after;
      total.triangles_before += s.triangles_before;
      total.triangles_after += s.triangles_after;
      total.degenerate_triangles_removed += s.degenerate_triangles_removed;
      total.primitives += 1;
    }
  });
  WeldStats total;
  for (const WeldStats& s : per_mesh) {
    total.vertices_before += s.vertices_before;
    total.vertices_after += s.vertices_after;
    total.triangles_before += s.triangles_before;
    total.triangles_after += s.triangles_after;
    total.degenerate_triangles_removed += s.degenerate_triangles_removed;
    total.primitives += s.primitives;
  }
  return total;
}

PositionWeld weldPositionsOnly(const Primitive& p, float position_epsilon) {
  std::vector<uint32_t> representative = clusterVertices(p, position_epsilon, nullptr);
  PositionWeld out;
  out.remap.assign(representative.size(), 0);
  std::vector<uint32_t> id(representative.size(), UINT32_MAX);
  for (size_t v = 0; v < representative.size(); ++v) {
    uint32_t r = representative[v];
    if (id[r] == UINT32_MAX) id[r] = out.unique_count++;
    out.remap[v] = id[r];
  }
  return out;
}

}  // namespace mepack
