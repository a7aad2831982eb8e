#include "pipeline/instance_geometry.h"

#include <algorithm>
#include <cstring>
#include <set>

namespace mepack {

namespace {

template <class T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

uint64_t mix(uint64_t h, uint64_t x) {
  h ^= x + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
  return h * 0xff51afd7ed558ccdull;
}

// Sizes and up to 256 evenly spaced 32-bit words of the array.
template <class T>
uint64_t sampleHash(uint64_t h, const std::vector<T>& v) {
  static_assert(sizeof(T) == 4, "32-bit words");
  h = mix(h, v.size());
  const size_t n = v.size();
  const size_t step = std::max<size_t>(1, n / 256);
  for (size_t i = 0; i < n; i += step) {
    uint32_t w;
    std::memcpy(&w, &v[i], 4);
    h = mix(h, w);
  }
  if (n) {
    uint32_t w;
    std::memcpy(&w, &v[n - 1], 4);
    h = mix(h, w);
  }
  return h;
}

size_t primitiveBytes(const Primitive& p) {
  return (p.positions.size() + p.normals.size() + p.uvs.size() + p.colors.size()) * sizeof(float) +
         p.indices.size() * sizeof(uint32_t);
}

}  // namespace

bool sameGeometry(const Primitive& a, const Primitive& b) {
  return sameBits(a.positions, b.positions) && sameBits(a.indices, b.indices) && sameBits(a.normals, b.normals) &&
         sameBits(a.uvs, b.uvs) && sameBits(a.colors, b.colors);
}

uint64_t geometryHash(const Primitive& p) {
  uint64_t h = 0x51ed270b27d1f3a5ull;
  h = sampleHash(h, p.positions);
  h = sampleHash(h, p.normals);
  h = sampleHash(h, p.uvs);
  h = sampleHash(h, p.colors);
  h = sampleHash(h, p.indices);
  return h;
}

int64_t GeometryIndex::find(const Primitive& primitive) const {
  auto range = entries_.equal_range(geometryHash(primitive));
  int64_t best = -1;
  for (auto it = range.first; it != range.second; ++it)
    if (sameGeometry(*it->second.first, primitive) && (best < 0 || it->second.second < best)) best = it->second.second;
  return best;
}

void GeometryIndex::add(const Primitive& primitive, int64_t id) {
  entries_.emplace(geometryHash(primitive), std::make_pair(&primitive, id));
}

GeometrySharing measureGeometrySharing(const Model& model) {
  GeometrySharing out;
  std::vector<char> component_mesh(model.meshes.size(), 0), stored(model.meshes.size(), 0);
  for (const Component& c : model.components) {
    if (c.mesh >= 0 && size_t(c.mesh) < model.meshes.size()) component_mesh[size_t(c.mesh)] = stored[size_t(c.mesh)] = 1;
    for (int32_t l : c.lod_meshes)
      if (l >= 0 && size_t(l) < model.meshes.size()) stored[size_t(l)] = 1;
  }
  // Geometry sets: a mesh is the tuple of its primitives' geometry ids.
  GeometryIndex index;
  int64_t next_id = 0;
  std::set<std::vector<int64_t>> sets;
  for (size_t m = 0; m < model.meshes.size(); ++m) {
    if (!stored[m]) continue;
    std::vector<int64_t> ids;
    for (const Primitive& p : model.meshes[m].primitives) {
      int64_t id = index.find(p);
      if (id < 0) {
        id = next_id++;
        index.add(p, id);
        out.triangles += p.triangleCount();
        out.vertices += p.vertexCount();
        out.bytes += primitiveBytes(p);
      }
      ids.push_back(id);
    }
    if (component_mesh[m]) {
      ++out.meshes;
      sets.insert(ids);
    }
  }
  out.geometries = sets.size();
  return out;
}

}  // namespace mepack
