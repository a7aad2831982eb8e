// The driver of normal regeneration (paper section 4.3.2, Figure 9): weld positions, decide
// whether the mesh needs it, gather each position's fan, cluster it with the chosen method,
// give each cluster an angle-weighted normal and split the vertex once per cluster.
#include "pipeline/regenerate_normals.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include "pipeline/normals_directions.h"
#include "pipeline/parallel.h"
#include "pipeline/weld.h"

namespace mepack {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegrees = kPi / 180.0;
// Flat shading still lets coplanar triangles share a vertex; float noise on one plane is far
// below this (radians).
constexpr double kFlatAngle = 0.1 * kDegrees;

struct PrimitiveResult {
  NormalStats stats;  // this primitive's contribution
};

// Interior angle of triangle t at its corner k (radians): the angle weight of [51].
double cornerAngle(const Primitive& p, size_t t, int k) {
  Vec3 a = vertexPosition(p, p.indices[t * 3 + k]);
  Vec3 b = vertexPosition(p, p.indices[t * 3 + (k + 1) % 3]);
  Vec3 c = vertexPosition(p, p.indices[t * 3 + (k + 2) % 3]);
  Vec3 u = sub(b, a), v = sub(c, a);
  return std::atan2(length(cross(u, v)), dot(u, v));
}

enum class MeshVerdict { Regenerate, Planar, Dense };

// The paper's first step: are the triangles already a good enough description? Interior edges
// (two triangles over one welded edge) are classified flat, curved (between flat and beta) or
// sharp (beta and more); face normals show flat and sharp edges exactly.
// The component type shifts the "mostly planar" bar (see NormalOptions::use_component_type).
MeshVerdict judgeMesh(const Primitive& p, const std::vector<uint32_t>& pos_id,
                      const std::vector<Vec3>& face_normals, const NormalOptions& options, ShapeHint hint) {
  struct EdgeRecord {
    uint64_t key;
    uint32_t triangle;
    bool operator<(const EdgeRecord& o) const { return key != o.key ? key < o.key : triangle < o.triangle; }
  };
  std::vector<EdgeRecord> edges;
  edges.reserve(p.indices.size());
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    if (face_normals[t][0] == 0 && face_normals[t][1] == 0 && face_normals[t][2] == 0) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t a = pos_id[p.indices[t * 3 + k]], b = pos_id[p.indices[t * 3 + (k + 1) % 3]];
      if (a == b) continue;
      uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      edges.push_back({key, uint32_t(t)});
    }
  }
  std::sort(edges.begin(), edges.end());
  const double flat = options.flat_edge_degrees * kDegrees;
  const double beta = options.angle_degrees * kDegrees;
  size_t interior = 0, curved = 0;
  double largest_curved = 0;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    // Non-manifold edges: compare every further triangle with the first.
    for (size_t m = i + 1; m < j; ++m) {
      double angle = angleBetween(face_normals[edges[i].triangle], face_normals[edges[m].triangle]);
      ++interior;
      if (angle > flat && angle < beta) {
        ++curved;
        largest_curved = std::max(largest_curved, angle);
      }
    }
    i = j;
  }
  if (curved == 0) return MeshVerdict::Planar;
  double planar_share = hint == ShapeHint::Curved   ? -1.0
                        : hint == ShapeHint::Planar ? options.planar_type_curved_edge_share
                                                    : options.curved_edge_share;
  if (double(curved) <= planar_share * double(interior)) return MeshVerdict::Planar;
  if (largest_curved < options.dense_edge_degrees * kDegrees) return MeshVerdict::Dense;
  return MeshVerdict::Regenerate;
}

// Regenerates one primitive in place and returns its statistics.
NormalStats regeneratePrimitive(Primitive& p, const NormalOptions& options, ShapeHint hint) {
  NormalStats stats;
  stats.primitives = 1;
  stats.typed_curved = hint == ShapeHint::Curved ? 1 : 0;
  stats.typed_planar = hint == ShapeHint::Planar ? 1 : 0;
  stats.vertices_before = p.vertexCount();
  stats.vertices_after = p.vertexCount();
  const size_t triangle_count = p.triangleCount();
  if (options.method == NormalMethod::Keep || triangle_count == 0) return stats;

  // Weld positions first, so that triangles meet across split vertices.
  PositionWeld weld = weldPositionsOnly(p, options.weld_epsilon);
  const size_t position_count = weld.unique_count;
  const std::vector<uint32_t>& pos_id = weld.remap;
  std::vector<Vec3> face_normals = faceNormals(p);

  NormalMethod method = options.method;
  if (options.skip_accurate_meshes && method != NormalMethod::Flat) {
    MeshVerdict verdict = judgeMesh(p, pos_id, face_normals, options, hint);
    if (verdict != MeshVerdict::Regenerate) {
      (verdict == MeshVerdict::Planar ? stats.kept_planar : stats.kept_dense) = 1;
      // Normals that are there stay; a mesh without any gets its face normals, as the paper says.
      if (!p.normals.empty()) return stats;
      method = NormalMethod::Flat;
    }
  }
  if (!stats.kept_planar && !stats.kept_dense) stats.regenerated = 1;

  // Fans as compressed rows: the non-degenerate triangle corners at each welded position.
  auto degenerate = [&](size_t t) {
    return face_normals[t][0] == 0 && face_normals[t][1] == 0 && face_normals[t][2] == 0;
  };
  std::vector<uint32_t> fan_offsets(position_count + 1, 0);
  for (size_t t = 0; t < triangle_count; ++t) {
    if (degenerate(t)) continue;
    for (int k = 0; k < 3; ++k) ++fan_offsets[pos_id[p.indices[t * 3 + k]] + 1];
  }
  for (size_t i = 0; i < position_count; ++i) fan_offsets[i + 1] += fan_offsets[i];
  std::vector<uint32_t> fan_corners(fan_offsets.back());
  {
    std::vector<uint32_t> fill(fan_offsets.begin(), fan_offsets.end() - 1);
    for (size_t t = 0; t < triangle_count; ++t) {
      if (degenerate(t)) continue;
      for (int k = 0; k < 3; ++k) fan_corners[fill[pos_id[p.indices[t * 3 + k]]]++] = uint32_t(t * 3 + k);
    }
  }

  // Cluster every fan; each cluster becomes one normal.
  const double cos_beta = method == NormalMethod::Flat ? flatClusterCos() : std::cos(options.angle_degrees * kDegrees);
  std::vector<Vec3> cluster_normals;
  std::vector<uint32_t> corner_cluster(p.indices.size(), UINT32_MAX);
  std::vector<uint32_t> position_main_cluster(position_count, UINT32_MAX);
  Fan fan;
  std::vector<int> labels;
  FanClusterStats fan_stats;
  FanScratch scratch;
  for (size_t v = 0; v < position_count; ++v) {
    const uint32_t begin = fan_offsets[v], end = fan_offsets[v + 1];
    if (begin == end) continue;
    fan.normals.clear();
    fan.weights.clear();
    fan.others.clear();
    for (uint32_t c = begin; c < end; ++c) {
      uint32_t corner = fan_corners[c];
      size_t t = corner / 3;
      int k = int(corner % 3);
      fan.normals.push_back(face_normals[t]);
      // A tiny floor keeps a needle corner from vanishing from its cluster's average.
      fan.weights.push_back(std::max(cornerAngle(p, t, k), 1e-12));
      fan.others.push_back({pos_id[p.indices[t * 3 + (k + 1) % 3]], pos_id[p.indices[t * 3 + (k + 2) % 3]]});
    }
    const int count = clusterFanCos(method, fan, cos_beta, options.max_kmeans_iterations, labels, fan_stats, &scratch);
    // Angle-weighted average normal per cluster.
    const uint32_t base = uint32_t(cluster_normals.size());
    const int heaviest = fanClusterNormals(fan, labels, count, cluster_normals, &scratch);
    position_main_cluster[v] = base + uint32_t(heaviest);
    for (uint32_t c = begin; c < end; ++c) corner_cluster[fan_corners[c]] = base + uint32_t(labels[c - begin]);
    stats.positions += 1;
    stats.clusters += size_t(count);
    if (count > 1) stats.split_positions += 1;
    stats.max_clusters_at_position = std::max(stats.max_clusters_at_position, count);
  }
  stats.kmeans_rounds = fan_stats.kmeans_rounds;

  // Corners of degenerate triangles take their position's heaviest cluster (or a fixed normal
  // when the position touches only degenerate triangles), so every vertex has a unit normal.
  uint32_t fallback = UINT32_MAX;
  for (size_t corner = 0; corner < corner_cluster.size(); ++corner) {
    if (corner_cluster[corner] != UINT32_MAX) continue;
    uint32_t v = pos_id[p.indices[corner]];
    if (position_main_cluster[v] == UINT32_MAX) {
      if (fallback == UINT32_MAX) {
        fallback = uint32_t(cluster_normals.size());
        cluster_normals.push_back({0, 0, 1});
      }
      position_main_cluster[v] = fallback;
    }
    corner_cluster[corner] = position_main_cluster[v];
  }

  // Vertices that differ only in their normal are one before splitting: same position, uv, colour.
  const size_t old_count = p.vertexCount();
  std::vector<uint32_t> attribute_class(old_count);
  if (p.uvs.empty() && p.colors.empty()) {
    attribute_class = pos_id;
  } else {
    struct Key {
      uint32_t pos;
      std::array<uint32_t, 6> bits;
      bool operator==(const Key& o) const { return pos == o.pos && bits == o.bits; }
    };
    struct KeyHash {
      size_t operator()(const Key& k) const {
        uint64_t h = k.pos * 0x9E3779B97F4A7C15ull;
        for (uint32_t b : k.bits) h = (h ^ b) * 0x100000001B3ull;
        return size_t(h ^ (h >> 29));
      }
    };
    std::unordered_map<Key, uint32_t, KeyHash> classes;
    classes.reserve(old_count);
    for (size_t v = 0; v < old_count; ++v) {
      Key key{pos_id[v], {}};
      if (!p.uvs.empty()) std::memcpy(key.bits.data(), &p.uvs[v * 2], 2 * sizeof(float));
      if (!p.colors.empty()) std::memcpy(key.bits.data() + 2, &p.colors[v * 4], 4 * sizeof(float));
      auto it = classes.emplace(key, uint32_t(classes.size())).first;
      attribute_class[v] = it->second;
    }
  }

  // Split: one new vertex per (attribute class, cluster), numbered in order of first use.
  std::unordered_map<uint64_t, uint32_t> new_index;
  new_index.reserve(p.indices.size());
  std::vector<uint32_t> source_vertex;
  std::vector<uint32_t> source_cluster;
  std::vector<uint32_t> indices(p.indices.size());
  for (size_t corner = 0; corner < p.indices.size(); ++corner) {
    uint32_t v = p.indices[corner];
    uint64_t key = (uint64_t(attribute_class[v]) << 32) | corner_cluster[corner];
    auto [it, inserted] = new_index.emplace(key, uint32_t(source_vertex.size()));
    if (inserted) {
      source_vertex.push_back(v);
      source_cluster.push_back(corner_cluster[corner]);
    }
    indices[corner] = it->second;
  }
  const size_t new_count = source_vertex.size();
  std::vector<float> positions(new_count * 3), normals(new_count * 3), uvs, colors;
  if (!p.uvs.empty()) uvs.resize(new_count * 2);
  if (!p.colors.empty()) colors.resize(new_count * 4);
  for (size_t i = 0; i < new_count; ++i) {
    uint32_t v = source_vertex[i];
    for (int c = 0; c < 3; ++c) positions[i * 3 + c] = p.positions[v * 3 + c];
    const Vec3& n = cluster_normals[source_cluster[i]];
    for (int c = 0; c < 3; ++c) normals[i * 3 + c] = float(n[size_t(c)]);
    if (!uvs.empty()) std::copy_n(&p.uvs[v * 2], 2, &uvs[i * 2]);
    if (!colors.empty()) std::copy_n(&p.colors[v * 4], 4, &colors[i * 4]);
  }
  p.positions = std::move(positions);
  p.normals = std::move(normals);
  p.uvs = std::move(uvs);
  p.colors = std::move(colors);
  p.indices = std::move(indices);
  stats.vertices_after = new_count;
  return stats;
}

void accumulate(NormalStats& total, const NormalStats& s) {
  total.primitives += s.primitives;
  total.regenerated += s.regenerated;
  total.kept_planar += s.kept_planar;
  total.kept_dense += s.kept_dense;
  total.typed_curved += s.typed_curved;
  total.typed_planar += s.typed_planar;
  total.vertices_before += s.vertices_before;
  total.vertices_after += s.vertices_after;
  total.positions += s.positions;
  total.split_positions += s.split_positions;
  total.clusters += s.clusters;
  total.kmeans_rounds += s.kmeans_rounds;
  total.max_clusters_at_position = std::max(total.max_clusters_at_position, s.max_clusters_at_position);
}

}  // namespace

const char* normalMethodName(NormalMethod method) {
  switch (method) {
    case NormalMethod::Keep: return "keep";
    case NormalMethod::Flat: return "flat";
    case NormalMethod::KMeans: return "kmeans";
    case NormalMethod::OnePass: return "onepass";
    case NormalMethod::Crease: return "crease";
  }
  return "?";
}

bool parseNormalMethod(const std::string& name, NormalMethod& method) {
  for (NormalMethod m : {NormalMethod::Keep, NormalMethod::Flat, NormalMethod::KMeans, NormalMethod::OnePass,
                         NormalMethod::Crease}) {
    if (name == normalMethodName(m)) {
      method = m;
      return true;
    }
  }
  return false;
}

int clusterFanCos(NormalMethod method, const Fan& fan, double cos_beta, int max_iterations, std::vector<int>& labels,
                  FanClusterStats& stats, FanScratch* scratch) {
  switch (method) {
    case NormalMethod::KMeans: return clusterFanKMeansCos(fan, cos_beta, max_iterations, labels, stats, scratch);
    case NormalMethod::Crease: return clusterFanCreaseCos(fan, cos_beta, labels, stats, scratch);
    default: return clusterFanOnePassCos(fan, cos_beta, labels, stats, scratch);
  }
}

int fanClusterNormals(const Fan& fan, const std::vector<int>& labels, int count, std::vector<Vec3>& normals,
                      FanScratch* scratch) {
  FanScratch local;
  FanScratch& s = scratch ? *scratch : local;
  std::vector<Vec3>& sums = s.sums;
  std::vector<double>& weight = s.cluster_weight;
  sums.assign(size_t(count), Vec3{0, 0, 0});
  weight.assign(size_t(count), 0.0);
  for (size_t i = 0; i < fan.normals.size(); ++i) {
    sums[size_t(labels[i])] = add(sums[size_t(labels[i])], scale(fan.normals[i], fan.weights[i]));
    weight[size_t(labels[i])] += fan.weights[i];
  }
  int heaviest = 0;
  for (int c = 0; c < count; ++c) {
    Vec3 n = fan_math::normalized(sums[size_t(c)]);
    if (fan_math::length(n) == 0) {
      // Opposite normals cancelled: take the heaviest member's own normal.
      double best = -1;
      for (size_t i = 0; i < fan.normals.size(); ++i)
        if (labels[i] == c && fan.weights[i] > best) best = fan.weights[i], n = fan.normals[i];
    }
    normals.push_back(n);
    if (weight[size_t(c)] > weight[size_t(heaviest)]) heaviest = c;
  }
  return heaviest;
}

double flatClusterCos() { return std::cos(kFlatAngle); }

bool normalsMadeBy(const Primitive& p, NormalMethod method, const NormalOptions& options, double max_degrees) {
  if (p.normals.size() != p.positions.size() || p.indices.empty()) return false;
  NormalOptions o = options;
  o.method = method;
  o.skip_accurate_meshes = false;
  Primitive made = p;
  regeneratePrimitive(made, o, ShapeHint::Unknown);
  if (made.indices.size() != p.indices.size()) return false;
  const double limit = std::cos(max_degrees * kDegrees);
  std::vector<Vec3> face_normals = faceNormals(p);
  for (size_t c = 0; c < p.indices.size(); ++c) {
    const Vec3& f = face_normals[c / 3];
    if (f[0] == 0 && f[1] == 0 && f[2] == 0) continue;
    const float* a = &p.normals[size_t(p.indices[c]) * 3];
    const float* b = &made.normals[size_t(made.indices[c]) * 3];
    const Vec3 x = normalized({a[0], a[1], a[2]}), y = normalized({b[0], b[1], b[2]});
    if (!(dot(x, y) >= limit)) return false;
  }
  return true;
}

double angleBetween(const Vec3& a, const Vec3& b) {
  // atan2 of |a x b| and a . b keeps full precision near 0 and pi, where acos does not.
  return std::atan2(length(cross(a, b)), dot(a, b));
}

double largestClusterAngle(const std::vector<Vec3>& normals, const std::vector<int>& labels) {
  double largest = 0;
  for (size_t i = 0; i < normals.size(); ++i)
    for (size_t j = i + 1; j < normals.size(); ++j)
      if (labels[i] == labels[j]) largest = std::max(largest, angleBetween(normals[i], normals[j]));
  return largest;
}

NormalStats regenerateNormals(Model& model, const NormalOptions& options) {
  std::vector<NormalStats> per_mesh(model.meshes.size());
  std::vector<ShapeHint> hints =
      options.use_component_type ? meshShapeHints(model) : std::vector<ShapeHint>(model.meshes.size(), ShapeHint::Unknown);
  parallelFor(model.meshes.size(), resolveThreadCount(options.threads), [&](size_t m) {
    for (Primitive& p : model.meshes[m].primitives) accumulate(per_mesh[m], regeneratePrimitive(p, options, hints[m]));
  });
  // Summed in mesh order, so the totals do not depend on which thread did what.
  NormalStats total;
  for (const NormalStats& s : per_mesh) accumulate(total, s);
  return total;
}

}  // namespace mepack
