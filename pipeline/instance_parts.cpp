#include "pipeline/instance_parts.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "pipeline/instance.h"
#include "pipeline/instance_geometry.h"
#include "pipeline/parallel.h"

namespace mepack {

namespace {

using Key = std::array<int64_t, 3>;
using CanonicalTriangle = std::array<int64_t, 9>;
using Canonical = std::vector<CanonicalTriangle>;

Key keyOf(const Primitive& p, uint32_t v, double quantum) {
  return {std::llround(double(p.positions[size_t(v) * 3]) / quantum), std::llround(double(p.positions[size_t(v) * 3 + 1]) / quantum),
          std::llround(double(p.positions[size_t(v) * 3 + 2]) / quantum)};
}

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

// Connected pieces of a primitive: lists of triangle indices, in order of their first triangle.
// Vertices at the same grid position are joined (split vertices of one corner).
std::vector<std::vector<uint32_t>> connectedParts(const Primitive& p, double quantum) {
  const uint32_t n = uint32_t(p.vertexCount());
  std::vector<uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  auto join = [&](uint32_t a, uint32_t b) {
    a = findRoot(parent, a), b = findRoot(parent, b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  std::vector<std::pair<Key, uint32_t>> keys(n);
  for (uint32_t v = 0; v < n; ++v) keys[v] = {keyOf(p, v, quantum), v};
  std::sort(keys.begin(), keys.end());
  for (size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first) join(keys[i].second, keys[i - 1].second);
  const size_t triangles = p.indices.size() / 3;
  for (size_t t = 0; t < triangles; ++t) {
    uint32_t a = p.indices[t * 3], b = p.indices[t * 3 + 1], c = p.indices[t * 3 + 2];
    if (a >= n || b >= n || c >= n) continue;
    join(a, b);
    join(a, c);
  }
  std::map<uint32_t, size_t> part_of_root;
  std::vector<std::vector<uint32_t>> parts;
  for (size_t t = 0; t < triangles; ++t) {
    uint32_t a = p.indices[t * 3];
    if (a >= n) continue;
    auto [it, fresh] = part_of_root.emplace(findRoot(parent, a), parts.size());
    if (fresh) parts.emplace_back();
    parts[it->second].push_back(uint32_t(t));
  }
  return parts;
}

// The part's triangles on the grid, each rotated to start at its smallest corner (winding kept),
// sorted: equal for copies of the part at the same place, whatever their vertex order.
Canonical canonicalForm(const Primitive& p, const std::vector<uint32_t>& triangles, double quantum) {
  Canonical out;
  out.reserve(triangles.size());
  for (uint32_t t : triangles) {
    std::array<Key, 3> k = {keyOf(p, p.indices[t * 3], quantum), keyOf(p, p.indices[t * 3 + 1], quantum),
                            keyOf(p, p.indices[t * 3 + 2], quantum)};
    size_t first = size_t(std::min_element(k.begin(), k.end()) - k.begin());
    CanonicalTriangle c;
    for (size_t j = 0; j < 3; ++j)
      for (size_t a = 0; a < 3; ++a) c[j * 3 + a] = k[(first + j) % 3][a];
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The triangles as a primitive of their own (vertices in order of first use, every attribute).
Primitive extract(const Primitive& p, const std::vector<uint32_t>& triangles) {
  Primitive out;
  out.material = p.material;
  std::map<uint32_t, uint32_t> remap;
  const bool normals = p.normals.size() == p.positions.size();
  const bool uvs = p.uvs.size() / 2 == p.vertexCount() && !p.uvs.empty();
  const bool colors = p.colors.size() / 4 == p.vertexCount() && !p.colors.empty();
  for (uint32_t t : triangles)
    for (size_t j = 0; j < 3; ++j) {
      uint32_t v = p.indices[t * 3 + j];
      auto [it, fresh] = remap.emplace(v, uint32_t(remap.size()));
      if (fresh) {
        for (size_t a = 0; a < 3; ++a) out.positions.push_back(p.positions[size_t(v) * 3 + a]);
        if (normals)
          for (size_t a = 0; a < 3; ++a) out.normals.push_back(p.normals[size_t(v) * 3 + a]);
        if (uvs)
          for (size_t a = 0; a < 2; ++a) out.uvs.push_back(p.uvs[size_t(v) * 2 + a]);
        if (colors)
          for (size_t a = 0; a < 4; ++a) out.colors.push_back(p.colors[size_t(v) * 4 + a]);
      }
      out.indices.push_back(it->second);
    }
  return out;
}

// All primitives of a mesh as one, for measuring meshes whose primitive layout differs.
Mesh merged(const Mesh& mesh) {
  Mesh out;
  out.primitives.emplace_back();
  Primitive& all = out.primitives[0];
  for (const Primitive& p : mesh.primitives) {
    const uint32_t base = uint32_t(all.vertexCount());
    all.positions.insert(all.positions.end(), p.positions.begin(), p.positions.end());
    for (uint32_t i : p.indices) all.indices.push_back(base + i);
  }
  return out;
}

struct PartOccurrence {
  uint32_t mesh = 0, primitive = 0, part = 0;
};

}  // namespace

PartSharingStats shareParts(Model& model, std::vector<double>& component_deviation, const PartSharingOptions& options) {
  PartSharingStats stats;
  const unsigned threads = resolveThreadCount(options.threads);
  const double quantum = options.quantum > 0 ? options.quantum : 1e-5;
  if (component_deviation.size() < model.components.size()) component_deviation.resize(model.components.size(), 0.0);

  // Meshes components draw, with the components and the largest stretch of their transforms.
  std::vector<std::vector<uint32_t>> users(model.meshes.size());
  std::vector<char> eligible(model.meshes.size(), 1);
  for (size_t c = 0; c < model.components.size(); ++c) {
    const Component& comp = model.components[c];
    if (comp.mesh < 0 || size_t(comp.mesh) >= model.meshes.size()) continue;
    users[size_t(comp.mesh)].push_back(uint32_t(c));
    if (!comp.lod_meshes.empty()) eligible[size_t(comp.mesh)] = 0;
  }
  std::vector<uint32_t> meshes;
  for (uint32_t m = 0; m < model.meshes.size(); ++m)
    if (!users[m].empty() && eligible[m]) meshes.push_back(m);

  // Parts of every primitive and the canonical forms of those large enough.
  std::vector<std::vector<std::vector<std::vector<uint32_t>>>> parts(model.meshes.size());  // [mesh][primitive][part]
  std::vector<std::vector<std::vector<Canonical>>> forms(model.meshes.size());
  parallelFor(meshes.size(), threads, [&](size_t i) {
    const uint32_t m = meshes[i];
    const Mesh& mesh = model.meshes[m];
    size_t count = 0;
    parts[m].resize(mesh.primitives.size());
    forms[m].resize(mesh.primitives.size());
    for (size_t k = 0; k < mesh.primitives.size(); ++k) {
      parts[m][k] = connectedParts(mesh.primitives[k], quantum);
      count += parts[m][k].size();
    }
    if (count < 2) return;  // one piece: whole-mesh instancing already had its chance
    for (size_t k = 0; k < mesh.primitives.size(); ++k)
      for (const auto& triangles : parts[m][k])
        forms[m][k].push_back(triangles.size() >= options.min_part_triangles ? canonicalForm(mesh.primitives[k], triangles, quantum)
                                                                             : Canonical{});
  });

  // Groups of equal parts over several meshes; the first occurrence (mesh order) is the stored one.
  std::map<Canonical, std::vector<PartOccurrence>> groups;
  for (uint32_t m : meshes)
    for (uint32_t k = 0; k < forms[m].size(); ++k)
      for (uint32_t j = 0; j < forms[m][k].size(); ++j)
        if (!forms[m][k][j].empty()) {
          auto& occurrences = groups[forms[m][k][j]];
          if (occurrences.empty() || occurrences.back().mesh != m) occurrences.push_back({m, k, j});
        }
  // Per mesh: its shared parts (primitive, part) -> group id, ids in order of the group's stored copy.
  // Only parts in meshes of two or more geometries save anything: meshes of one geometry in
  // other materials (the stage's material variants) already share whole primitives.
  std::vector<int64_t> geometry_of(model.meshes.size(), -1);
  {
    GeometryIndex primitives;
    int64_t next = 0;
    std::map<std::vector<int64_t>, int64_t> ids;
    for (uint32_t m : meshes) {
      std::vector<int64_t> key;
      for (const Primitive& p : model.meshes[m].primitives) {
        int64_t id = primitives.find(p);
        if (id < 0) primitives.add(p, id = next++);
        key.push_back(id);
      }
      geometry_of[m] = ids.emplace(key, int64_t(ids.size())).first->second;
    }
  }
  std::vector<const std::vector<PartOccurrence>*> shared;
  for (const auto& [form, occurrences] : groups) {
    std::set<int64_t> geometries;
    for (const PartOccurrence& o : occurrences) geometries.insert(geometry_of[o.mesh]);
    if (geometries.size() >= 2) shared.push_back(&occurrences);
  }
  std::sort(shared.begin(), shared.end(), [](const auto* a, const auto* b) {
    const PartOccurrence &x = a->front(), &y = b->front();
    return std::tie(x.mesh, x.primitive, x.part) < std::tie(y.mesh, y.primitive, y.part);
  });
  std::vector<std::map<std::pair<uint32_t, uint32_t>, size_t>> shared_in(model.meshes.size());
  for (size_t g = 0; g < shared.size(); ++g)
    for (const PartOccurrence& o : *shared[g]) shared_in[o.mesh][{o.primitive, o.part}] = g;
  // A primitive per shared part costs a draw call: a mesh keeps only its largest shared parts.
  for (uint32_t m : meshes) {
    auto& in = shared_in[m];
    if (in.size() <= options.max_parts_per_mesh) continue;
    std::vector<std::pair<size_t, std::pair<uint32_t, uint32_t>>> by_size;  // (triangles, where)
    for (const auto& [where, g] : in) by_size.push_back({parts[m][where.first][where.second].size(), where});
    std::stable_sort(by_size.begin(), by_size.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (size_t i = options.max_parts_per_mesh; i < by_size.size(); ++i) in.erase(by_size[i].second);
  }
  std::vector<Primitive> stored(shared.size());
  for (size_t g = 0; g < shared.size(); ++g) {
    const PartOccurrence& o = shared[g]->front();
    stored[g] = extract(model.meshes[o.mesh].primitives[o.primitive], parts[o.mesh][o.primitive][o.part]);
  }

  // Rebuild each mesh that has a shared part: per primitive, its shared parts (the stored copy,
  // with this primitive's material) and then the rest; measure; keep within what is left.
  struct Rebuilt {
    bool changed = false, accepted = false;
    double deviation = 0;  // world
    Mesh mesh;
  };
  std::vector<uint32_t> touched;
  for (uint32_t m : meshes)
    if (!shared_in[m].empty()) touched.push_back(m);
  std::vector<Rebuilt> rebuilt(touched.size());
  parallelFor(touched.size(), threads, [&](size_t i) {
    const uint32_t m = touched[i];
    const Mesh& mesh = model.meshes[m];
    Rebuilt& r = rebuilt[i];
    r.mesh.name = mesh.name;
    for (uint32_t k = 0; k < mesh.primitives.size(); ++k) {
      std::vector<uint32_t> rest;
      std::vector<std::pair<size_t, uint32_t>> in_primitive;  // (group, part)
      for (uint32_t j = 0; j < parts[m][k].size(); ++j) {
        auto it = shared_in[m].find({k, j});
        if (it == shared_in[m].end()) rest.insert(rest.end(), parts[m][k][j].begin(), parts[m][k][j].end());
        else in_primitive.push_back({it->second, j});
      }
      std::sort(in_primitive.begin(), in_primitive.end());
      for (const auto& [g, j] : in_primitive) {
        Primitive p = stored[g];
        p.material = mesh.primitives[k].material;
        r.mesh.primitives.push_back(std::move(p));
      }
      std::sort(rest.begin(), rest.end());
      if (!rest.empty()) r.mesh.primitives.push_back(extract(mesh.primitives[k], rest));
    }
    r.changed = true;
    // A mesh that holds only the stored copies of its shared parts moves nothing: its triangles
    // are only regrouped.
    bool substitutes = false;
    for (const auto& [where, g] : shared_in[m]) substitutes = substitutes || shared[g]->front().mesh != m;
    if (!substitutes) {
      r.accepted = true;
      return;
    }
    double stretch = 0, left = options.tolerance;
    for (uint32_t c : users[m]) {
      stretch = std::max(stretch, maxStretch(model.components[c].transform));
      left = std::min(left, options.tolerance - component_deviation[c]);
    }
    if (!(stretch > 0) || !std::isfinite(stretch) || !(left >= 0)) return;
    const double local = symmetricDeviation(merged(r.mesh), kIdentityTransform, merged(mesh), left / stretch);
    r.deviation = local * stretch;
    r.accepted = r.deviation <= left;
  });
  std::vector<char> accepted(model.meshes.size(), 0);
  for (size_t i = 0; i < touched.size(); ++i) {
    const uint32_t m = touched[i];
    Rebuilt& r = rebuilt[i];
    if (!r.accepted) {
      ++stats.rejected;
      continue;
    }
    accepted[m] = 1;
    ++stats.meshes_split;
    stats.max_deviation = std::max(stats.max_deviation, r.deviation);
    for (uint32_t c : users[m]) component_deviation[c] += r.deviation;
    model.meshes[m] = std::move(r.mesh);
  }
  // Parts now stored once: a group counts for the meshes that took it.
  for (const auto* occurrences : shared) {
    size_t taken = 0;
    std::set<int64_t> geometries;  // of the meshes that took it: copies in material variants saved nothing new
    for (const PartOccurrence& o : *occurrences)
      if (accepted[o.mesh] && shared_in[o.mesh].count({o.primitive, o.part})) {
        ++taken;
        geometries.insert(geometry_of[o.mesh]);
      }
    if (taken < 2 || geometries.size() < 2) continue;
    ++stats.shared_parts;
    stats.part_copies += taken - 1;
    const PartOccurrence& o = occurrences->front();
    stats.triangles_shared += (geometries.size() - 1) * parts[o.mesh][o.primitive][o.part].size();
  }
  return stats;
}

}  // namespace mepack
