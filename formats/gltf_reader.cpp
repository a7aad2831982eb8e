#include "formats/gltf_reader.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "formats/gltf_extras_split.h"
#include "formats/gltf_gpu_instancing.h"
#include "formats/gltf_metadata.h"
#include "formats/gltf_writer.h"
#include "pipeline/check_model.h"
#include "pipeline/parallel.h"

namespace mepack {

namespace {

using nlohmann::json;

// Deepest JSON nesting accepted: tinygltf parses JSON values recursively, so a hostile
// "[[[[..." must be refused before it reaches the parser.
constexpr int kMaxJsonDepth = 64;
// Vertices/indices per accessor; far above any real BIM product, far below what would exhaust memory.
constexpr uint64_t kMaxAccessorCount = uint64_t(1) << 28;

std::string firstLine(const std::string& text) {
  size_t start = text.find_first_not_of(" \n\r\t");
  if (start == std::string::npos) return "";
  size_t end = text.find_first_of("\n\r", start);
  std::string line = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
  while (!line.empty() && (line.back() == '.' || line.back() == ' ')) line.pop_back();
  return line;
}

uint32_t read32(const uint8_t* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }

// Nesting depth of a JSON text, ignoring brackets in strings; stops counting past the limit.
int jsonDepth(const char* text, size_t size) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < size; ++i) {
    char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > kMaxJsonDepth) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

// The GLB container, checked before tinygltf sees it so the messages say what is wrong.
Status checkGlb(const uint8_t* data, size_t size, size_t* json_offset, size_t* json_size) {
  if (size < 12) return Status::error("truncated GLB (header shorter than 12 bytes)");
  if (read32(data + 4) != 2) return Status::error("unsupported GLB version " + std::to_string(read32(data + 4)) + " (expected 2)");
  uint64_t length = read32(data + 8);
  if (length > size) return Status::error("truncated GLB (length in header past end of file)");
  if (length < 20) return Status::error("truncated GLB (no JSON chunk)");
  uint64_t offset = 12;
  bool first = true;
  while (offset < length) {
    if (offset + 8 > length) return Status::error("truncated GLB (chunk header past end of file)");
    uint64_t chunk_length = read32(data + offset);
    uint32_t chunk_type = read32(data + offset + 4);
    if (offset + 8 + chunk_length > length) return Status::error("truncated GLB (chunk length past end of file)");
    if (first) {
      if (chunk_type != 0x4E4F534A) return Status::error("invalid GLB (first chunk is not JSON)");
      if (chunk_length == 0) return Status::error("invalid GLB (empty JSON chunk)");
      *json_offset = size_t(offset + 8);
      *json_size = size_t(chunk_length);
      first = false;
    }
    offset += 8 + chunk_length;
    offset = (offset + 3) & ~uint64_t(3);
  }
  return Status();
}

// File access for tinygltf: only regular files, bounded size, no shell-like path expansion.
struct FsContext {
  std::string base_dir;
};

bool fsFileExists(const std::string& path, void*) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string fsExpandFilePath(const std::string& path, void*) { return path; }

bool fsReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  const FsContext* context = static_cast<const FsContext*>(user);
  if (!context || context->base_dir.empty()) {
    if (err) *err = "external file not allowed here";
    return false;
  }
  struct stat st;
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    if (err) *err = "not a regular file";
    return false;
  }
  if (uint64_t(st.st_size) > kMaxGltfFileBytes) {
    if (err) *err = "file too large";
    return false;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    if (err) *err = "cannot open";
    return false;
  }
  out->resize(size_t(st.st_size));
  size_t got = out->empty() ? 0 : std::fread(out->data(), 1, out->size(), f);
  std::fclose(f);
  if (got != out->size()) {
    if (err) *err = "short read";
    return false;
  }
  return true;
}

bool fsWriteWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "writing is not allowed while reading";
  return false;
}

// Images are not our concern: accept and ignore them.
bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

json toJson(const tinygltf::Value& v) {
  switch (v.Type()) {
    case tinygltf::NULL_TYPE: return nullptr;
    case tinygltf::BOOL_TYPE: return v.Get<bool>();
    case tinygltf::INT_TYPE: return v.Get<int>();
    case tinygltf::REAL_TYPE: return v.Get<double>();
    case tinygltf::STRING_TYPE: return v.Get<std::string>();
    case tinygltf::ARRAY_TYPE: {
      json a = json::array();
      for (size_t i = 0; i < v.ArrayLen(); ++i) a.push_back(toJson(v.Get(int(i))));
      return a;
    }
    case tinygltf::OBJECT_TYPE: {
      json o = json::object();
      for (const std::string& key : v.Keys()) o[key] = toJson(v.Get(key));
      return o;
    }
    default: return nullptr;  // binary blobs: not expected in extras
  }
}

// ---------------------------------------------------------------------------------------------
// Accessors

int componentSize(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

int componentsOf(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    default: return 0;
  }
}

// One component of an element as double, normalized integers mapped to 0..1 / -1..1 (glTF 3.11).
double readComponent(const uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(double(v) / 127.0, -1.0) : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : double(p[0]);
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(double(v) / 32767.0, -1.0) : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? v / 4294967295.0 : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return double(v);
    }
  }
  return 0;
}

struct Reader {
  const tinygltf::Model& gltf;
  uint64_t input_bytes;
  std::vector<std::string>& warnings;
  // Bytes decoded so far. Primitives may share accessors, so a small file could otherwise ask
  // for the same large accessor thousands of times.
  mutable uint64_t decoded_bytes = 0;

  Status spend(uint64_t bytes, const std::string& where) const {
    decoded_bytes += bytes;
    if (decoded_bytes > 32 * input_bytes + (uint64_t(64) << 20))
      return Status::error(where + ": decoded geometry out of proportion to the file (accessors reused too often)");
    return Status();
  }

  // Checks that `count` elements of `element_size` bytes with `stride` starting at `offset`
  // of bufferView `view` lie inside the view and the view inside its buffer; returns the start.
  Result<const uint8_t*> viewRange(int view, uint64_t offset, uint64_t count, uint64_t element_size,
                                   uint64_t stride, const std::string& what) const {
    if (view < 0 || size_t(view) >= gltf.bufferViews.size())
      return Status::error(what + ": bufferView " + std::to_string(view) + " does not exist");
    const tinygltf::BufferView& bv = gltf.bufferViews[size_t(view)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= gltf.buffers.size())
      return Status::error("bufferView " + std::to_string(view) + ": buffer " + std::to_string(bv.buffer) + " does not exist");
    const tinygltf::Buffer& buffer = gltf.buffers[size_t(bv.buffer)];
    if (uint64_t(bv.byteOffset) > buffer.data.size() || uint64_t(bv.byteLength) > buffer.data.size() - bv.byteOffset)
      return Status::error("bufferView " + std::to_string(view) + " extends past the end of buffer " +
                           std::to_string(bv.buffer) + " (offset " + std::to_string(bv.byteOffset) + " + length " +
                           std::to_string(bv.byteLength) + " > " + std::to_string(buffer.data.size()) + " bytes)");
    if (count > 0) {
      uint64_t end = offset + (count - 1) * stride + element_size;  // count < 2^28, stride < 256: no overflow
      if (offset > bv.byteLength || end > bv.byteLength)
        return Status::error(what + " extends past the end of bufferView " + std::to_string(view) + " (needs " +
                             std::to_string(end) + " bytes, has " + std::to_string(bv.byteLength) + ")");
    }
    return buffer.data.data() + bv.byteOffset + offset;
  }

  // Reads accessor `index` as `out_components` floats per element (extra components dropped,
  // missing ones filled from `fill`); `allowed` lists the accepted element sizes.
  Status readFloats(int index, const std::string& what, std::initializer_list<int> allowed, int out_components,
                    float fill, std::vector<float>& out) const {
    if (index < 0 || size_t(index) >= gltf.accessors.size())
      return Status::error(what + ": accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = gltf.accessors[size_t(index)];
    const std::string where = what + " (accessor " + std::to_string(index) + ")";
    int components = componentsOf(a.type);
    int csize = componentSize(a.componentType);
    if (csize == 0 || a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      return Status::error(where + ": invalid componentType " + std::to_string(a.componentType));
    if (std::find(allowed.begin(), allowed.end(), components) == allowed.end())
      return Status::error(where + ": unexpected element type");
    if (a.count == 0 || uint64_t(a.count) > kMaxAccessorCount)
      return Status::error(where + ": count " + std::to_string(a.count) + " out of range");
    const uint64_t count = a.count;
    const uint64_t element = uint64_t(csize) * components;
    auto store = [&](uint64_t i, const uint8_t* p) {
      for (int k = 0; k < std::min(components, out_components); ++k)
        out[i * out_components + k] = float(readComponent(p + k * csize, a.componentType, a.normalized));
    };
    if (a.bufferView >= 0) {
      const tinygltf::BufferView* bv = size_t(a.bufferView) < gltf.bufferViews.size() ? &gltf.bufferViews[size_t(a.bufferView)] : nullptr;
      uint64_t stride = bv && bv->byteStride ? bv->byteStride : element;
      if (bv && bv->byteStride && (bv->byteStride < 4 || bv->byteStride > 252 || bv->byteStride < element))
        return Status::error("bufferView " + std::to_string(a.bufferView) + ": invalid byteStride " + std::to_string(bv->byteStride));
      if (a.byteOffset % size_t(csize) != 0) return Status::error(where + ": byteOffset not aligned to its component size");
      Result<const uint8_t*> start = viewRange(a.bufferView, a.byteOffset, count, element, stride, where);
      if (!start.ok()) return start.status();
      const uint8_t* base = start.value();
      MEPACK_RETURN_IF_ERROR(spend(count * out_components * sizeof(float), where));
      out.assign(count * out_components, fill);  // only now: the range check bounds count by the file size
      for (uint64_t i = 0; i < count; ++i) store(i, base + i * stride);
    } else {
      // No bufferView: all zeros by the spec (sparse values may follow). Bounded by the input
      // size so a tiny file cannot ask for gigabytes.
      if (count * element > 16 * input_bytes + (1u << 20)) return Status::error(where + ": count out of proportion to the file");
      MEPACK_RETURN_IF_ERROR(spend(count * out_components * sizeof(float), where));
      out.assign(count * out_components, 0.f);
      if (out_components > components)
        for (uint64_t i = 0; i < count; ++i)
          for (int k = components; k < out_components; ++k) out[i * out_components + k] = fill;
    }
    if (a.sparse.isSparse) {
      const auto& s = a.sparse;
      if (s.count <= 0 || uint64_t(s.count) > count) return Status::error(where + ": sparse count out of range");
      int isize = componentSize(s.indices.componentType);
      if (isize == 0 || s.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT || s.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
          s.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT)
        return Status::error(where + ": invalid sparse index type");
      if (s.indices.byteOffset < 0 || s.values.byteOffset < 0) return Status::error(where + ": negative sparse offset");
      Result<const uint8_t*> indices = viewRange(s.indices.bufferView, uint64_t(s.indices.byteOffset), uint64_t(s.count),
                                                 uint64_t(isize), uint64_t(isize), where + " sparse indices");
      if (!indices.ok()) return indices.status();
      Result<const uint8_t*> values = viewRange(s.values.bufferView, uint64_t(s.values.byteOffset), uint64_t(s.count),
                                                element, element, where + " sparse values");
      if (!values.ok()) return values.status();
      for (int i = 0; i < s.count; ++i) {
        uint64_t target = uint64_t(readComponent(indices.value() + i * isize, s.indices.componentType, false));
        if (target >= count) return Status::error(where + ": sparse index " + std::to_string(target) + " out of range");
        store(target, values.value() + uint64_t(i) * element);
      }
    }
    return Status();
  }

  Status readIndices(int index, size_t vertex_count, std::vector<uint32_t>& out) const {
    const std::string where = "indices (accessor " + std::to_string(index) + ")";
    if (index < 0 || size_t(index) >= gltf.accessors.size()) return Status::error(where + " does not exist");
    const tinygltf::Accessor& a = gltf.accessors[size_t(index)];
    if (a.type != TINYGLTF_TYPE_SCALAR || a.sparse.isSparse || a.bufferView < 0 ||
        (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
         a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
      return Status::error(where + ": must be an unsigned scalar accessor with a bufferView");
    if (uint64_t(a.count) > kMaxAccessorCount) return Status::error(where + ": count " + std::to_string(a.count) + " out of range");
    int csize = componentSize(a.componentType);
    if (a.byteOffset % size_t(csize) != 0) return Status::error(where + ": byteOffset not aligned to its component size");
    const tinygltf::BufferView* bv = size_t(a.bufferView) < gltf.bufferViews.size() ? &gltf.bufferViews[size_t(a.bufferView)] : nullptr;
    if (bv && bv->byteStride != 0 && bv->byteStride != size_t(csize))
      return Status::error(where + ": index bufferView has a byteStride");
    Result<const uint8_t*> start = viewRange(a.bufferView, a.byteOffset, a.count, uint64_t(csize), uint64_t(csize), where);
    if (!start.ok()) return start.status();
    MEPACK_RETURN_IF_ERROR(spend(uint64_t(a.count) * 4, where));
    out.resize(a.count);
    for (size_t i = 0; i < a.count; ++i) {
      uint32_t v = uint32_t(readComponent(start.value() + i * size_t(csize), a.componentType, false));
      if (v >= vertex_count)
        return Status::error(where + ": index " + std::to_string(v) + " out of range (" + std::to_string(vertex_count) + " vertices)");
      out[i] = v;
    }
    return Status();
  }

  // One glTF primitive -> one Primitive with a triangle list; *skipped when it has no triangles.
  Status readPrimitive(const tinygltf::Primitive& gp, const std::string& where, Primitive& p, bool* skipped) const {
    *skipped = false;
    int mode = gp.mode < 0 ? TINYGLTF_MODE_TRIANGLES : gp.mode;
    if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE || mode == TINYGLTF_MODE_LINE_LOOP ||
        mode == TINYGLTF_MODE_LINE_STRIP) {
      warnings.push_back(where + ": points/lines primitive skipped");
      *skipped = true;
      return Status();
    }
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
      return Status::error(where + ": invalid primitive mode " + std::to_string(mode));
    auto attribute = [&](const char* name) {
      auto it = gp.attributes.find(name);
      return it == gp.attributes.end() ? -1 : it->second;
    };
    int position = attribute("POSITION");
    if (position < 0) {
      warnings.push_back(where + ": primitive without POSITION skipped");
      *skipped = true;
      return Status();
    }
    MEPACK_RETURN_IF_ERROR(readFloats(position, where + " POSITION", {3}, 3, 0.f, p.positions));
    size_t n = p.vertexCount();
    auto sameCount = [&](const std::vector<float>& v, size_t per, const char* name) -> Status {
      if (v.size() != n * per) return Status::error(where + ": " + name + " count differs from POSITION count");
      return Status();
    };
    if (int a = attribute("NORMAL"); a >= 0) {
      MEPACK_RETURN_IF_ERROR(readFloats(a, where + " NORMAL", {3}, 3, 0.f, p.normals));
      MEPACK_RETURN_IF_ERROR(sameCount(p.normals, 3, "NORMAL"));
    }
    if (int a = attribute("TEXCOORD_0"); a >= 0) {
      MEPACK_RETURN_IF_ERROR(readFloats(a, where + " TEXCOORD_0", {2}, 2, 0.f, p.uvs));
      MEPACK_RETURN_IF_ERROR(sameCount(p.uvs, 2, "TEXCOORD_0"));
    }
    if (int a = attribute("COLOR_0"); a >= 0) {
      MEPACK_RETURN_IF_ERROR(readFloats(a, where + " COLOR_0", {3, 4}, 4, 1.f, p.colors));
      MEPACK_RETURN_IF_ERROR(sameCount(p.colors, 4, "COLOR_0"));
    }
    std::vector<uint32_t> indices;
    if (gp.indices >= 0) {
      MEPACK_RETURN_IF_ERROR(readIndices(gp.indices, n, indices));
    } else {
      indices.resize(n);
      for (size_t i = 0; i < n; ++i) indices[i] = uint32_t(i);
    }
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (indices.size() % 3 != 0) {
        warnings.push_back(where + ": index count not a multiple of 3, trailing indices dropped");
        indices.resize(indices.size() / 3 * 3);
      }
      p.indices = std::move(indices);
    } else {
      // Strips alternate winding so every triangle faces the same way; fans pivot on the first vertex.
      for (size_t i = 2; i < indices.size(); ++i) {
        uint32_t a, b, c = indices[i];
        if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
          a = indices[0], b = indices[i - 1];
        } else if (i % 2 == 0) {
          a = indices[i - 2], b = indices[i - 1];
        } else {
          a = indices[i - 1], b = indices[i - 2];
        }
        if (a == b || b == c || a == c) continue;  // strip restarts / degenerate joins
        p.indices.insert(p.indices.end(), {a, b, c});
      }
    }
    if (gp.material >= 0) {
      if (size_t(gp.material) >= gltf.materials.size()) return Status::error(where + ": material " + std::to_string(gp.material) + " does not exist");
      p.material = gp.material;
    }
    if (p.indices.empty()) {
      *skipped = true;
      warnings.push_back(where + ": primitive without triangles skipped");
    }
    return Status();
  }

  Status readMesh(int index, Mesh& mesh) const {
    const tinygltf::Mesh& gm = gltf.meshes[size_t(index)];
    mesh.name = gm.name;
    for (size_t k = 0; k < gm.primitives.size(); ++k) {
      Primitive p;
      bool skipped = false;
      MEPACK_RETURN_IF_ERROR(readPrimitive(gm.primitives[k], "mesh " + std::to_string(index) + " primitive " + std::to_string(k), p, &skipped));
      if (!skipped) mesh.primitives.push_back(std::move(p));
    }
    return Status();
  }
};

Result<Transform> nodeTransform(const tinygltf::Node& node, size_t index) {
  Transform t = kIdentityTransform;
  const std::string where = "node " + std::to_string(index);
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) return Status::error(where + ": matrix must have 16 numbers");
    std::copy(node.matrix.begin(), node.matrix.end(), t.begin());
  } else {
    double tx = 0, ty = 0, tz = 0, qx = 0, qy = 0, qz = 0, qw = 1, sx = 1, sy = 1, sz = 1;
    if (!node.translation.empty()) {
      if (node.translation.size() != 3) return Status::error(where + ": translation must have 3 numbers");
      tx = node.translation[0], ty = node.translation[1], tz = node.translation[2];
    }
    if (!node.rotation.empty()) {
      if (node.rotation.size() != 4) return Status::error(where + ": rotation must have 4 numbers");
      qx = node.rotation[0], qy = node.rotation[1], qz = node.rotation[2], qw = node.rotation[3];
      double len = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
      if (!(len > 1e-12) || !std::isfinite(len)) return Status::error(where + ": rotation is not a unit quaternion");
      qx /= len, qy /= len, qz /= len, qw /= len;
    }
    if (!node.scale.empty()) {
      if (node.scale.size() != 3) return Status::error(where + ": scale must have 3 numbers");
      sx = node.scale[0], sy = node.scale[1], sz = node.scale[2];
    }
    // T * R * S, column-major.
    double r[9] = {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qz * qw),     2 * (qx * qz - qy * qw),
                   2 * (qx * qy - qz * qw),     1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qx * qw),
                   2 * (qx * qz + qy * qw),     2 * (qy * qz - qx * qw),     1 - 2 * (qx * qx + qy * qy)};
    double s[3] = {sx, sy, sz};
    for (int c = 0; c < 3; ++c)
      for (int row = 0; row < 3; ++row) t[c * 4 + row] = r[c * 3 + row] * s[c];
    t[12] = tx, t[13] = ty, t[14] = tz;
  }
  for (double v : t)
    if (!std::isfinite(v)) return Status::error(where + ": non-finite transform");
  return t;
}

// `value` is the node's extras (null when it has none).
void readComponentMetadata(const json& value, size_t node_index, Component& c, bool* has_ours,
                           std::vector<std::string>& warnings) {
  *has_ours = false;
  if (value.is_null()) return;
  if (!value.is_object()) {
    c.properties.push_back(foreignProperty("extras", value));
    return;
  }
  if (auto it = value.find(kMepackExtrasKey); it != value.end()) {
    Component parsed;
    std::string error = componentFromExtras(*it, parsed);
    if (error.empty()) {
      *has_ours = true;
      c.id = parsed.id, c.ifc_class = parsed.ifc_class, c.predefined_type = parsed.predefined_type;
      c.object_type = parsed.object_type, c.type_name = parsed.type_name, c.storey = parsed.storey;
      c.systems = std::move(parsed.systems);
      c.properties = std::move(parsed.properties);
    } else {
      warnings.push_back("node " + std::to_string(node_index) + ": " + error + "; kept as a loose property");
      c.properties.push_back(foreignProperty(kMepackExtrasKey, *it));
    }
  }
  for (auto it = value.begin(); it != value.end(); ++it)
    if (it.key() != kMepackExtrasKey) c.properties.push_back(foreignProperty(it.key(), it.value()));
}

// Extensions we can read (their data is plain glTF once tinygltf has parsed it).
bool canRead(const std::string& extension) {
  static const char* kReadable[] = {
      "KHR_mesh_quantization", "KHR_materials_emissive_strength", "KHR_materials_unlit",
      "KHR_texture_transform", "MSFT_lod", "EXT_mesh_gpu_instancing",
#ifdef MEPACK_TINYGLTF_DRACO
      "KHR_draco_mesh_compression",
#endif
  };
  for (const char* name : kReadable)
    if (extension == name) return true;
  return false;
}

// Node extras: from `split` (cut out of the JSON text before tinygltf saw it, see
// formats/gltf_extras_split.h) where it has them, else from tinygltf.
struct NodeExtrasSource {
  const char* text = nullptr;              // the original JSON text
  const SplitNodeExtras* split = nullptr;  // null or !ok: all extras are in tinygltf's nodes
};

Result<Model> convert(const tinygltf::Model& gltf, uint64_t input_bytes, const NodeExtrasSource& extras_source,
                      unsigned threads, GltfReadInfo* info) {
  Model model;
  Reader reader{gltf, input_bytes, model.warnings};
  if (info) {
    info->nodes = gltf.nodes.size();
    info->meshes = gltf.meshes.size();
    info->primitives = 0;
    for (const auto& m : gltf.meshes) info->primitives += m.primitives.size();
  }
  for (const std::string& ext : gltf.extensionsRequired)
    if (!canRead(ext)) return Status::error("requires extension " + ext + ", which mepack cannot read");

  // Materials, in file order, so primitive material indices carry over unchanged.
  for (const tinygltf::Material& gm : gltf.materials) {
    Material m;
    m.name = gm.name;
    const auto& pbr = gm.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4)
      for (int k = 0; k < 4; ++k) m.base_color[k] = float(std::min(1.0, std::max(0.0, pbr.baseColorFactor[k])));
    // OPAQUE ignores alpha (glTF 3.9.4); keep what a viewer would show.
    if (gm.alphaMode != "BLEND") m.base_color[3] = 1.f;
    m.metallic = float(std::min(1.0, std::max(0.0, pbr.metallicFactor)));
    m.roughness = float(std::min(1.0, std::max(0.0, pbr.roughnessFactor)));
    for (float v : m.base_color)
      if (!std::isfinite(v)) return Status::error("material '" + gm.name + "': non-finite colour");
    if (!std::isfinite(m.metallic) || !std::isfinite(m.roughness)) return Status::error("material '" + gm.name + "': non-finite factor");
    m.double_sided = gm.doubleSided;
    model.materials.push_back(std::move(m));
  }

  // Scene roots: the default scene, else scene 0, else every node that is nobody's child.
  const size_t node_count = gltf.nodes.size();
  std::vector<int> parent(node_count, -1);
  for (size_t i = 0; i < node_count; ++i)
    for (int child : gltf.nodes[i].children) {
      if (child < 0 || size_t(child) >= node_count) return Status::error("node " + std::to_string(i) + ": child " + std::to_string(child) + " does not exist");
      if (parent[size_t(child)] >= 0 || size_t(child) == i) return Status::error("node hierarchy is not a tree (node " + std::to_string(child) + " has two parents)");
      parent[size_t(child)] = int(i);
    }
  std::vector<int> roots;
  int scene = gltf.defaultScene >= 0 ? gltf.defaultScene : (gltf.scenes.empty() ? -1 : 0);
  if (scene >= 0) {
    if (size_t(scene) >= gltf.scenes.size()) return Status::error("scene " + std::to_string(scene) + " does not exist");
    roots = gltf.scenes[size_t(scene)].nodes;
    if (gltf.scenes.size() > 1) model.warnings.push_back("file has " + std::to_string(gltf.scenes.size()) + " scenes; reading scene " + std::to_string(scene));
  } else {
    for (size_t i = 0; i < node_count; ++i)
      if (parent[i] < 0) roots.push_back(int(i));
  }

  // Depth-first, iteratively (hostile files can nest deeply), children in file order.
  struct Visit {
    int node;
    Transform world;
  };
  std::vector<Visit> order;
  std::vector<char> visited(node_count, 0);
  std::vector<Visit> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) {
    if (*it < 0 || size_t(*it) >= node_count) return Status::error("scene node " + std::to_string(*it) + " does not exist");
    if (parent[size_t(*it)] >= 0) return Status::error("scene node " + std::to_string(*it) + " is not a root node");
    stack.push_back({*it, kIdentityTransform});
  }
  while (!stack.empty()) {
    Visit v = stack.back();
    stack.pop_back();
    if (visited[size_t(v.node)]) return Status::error("node " + std::to_string(v.node) + " appears twice in the scene");
    visited[size_t(v.node)] = 1;
    const tinygltf::Node& node = gltf.nodes[size_t(v.node)];
    Result<Transform> local = nodeTransform(node, size_t(v.node));
    if (!local.ok()) return local.status();
    v.world = multiply(v.world, local.value());
    order.push_back(v);
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back({*it, v.world});
  }

  // Meshes that the scene uses, converted in file order; sharing carries over.
  std::vector<int> mesh_map(gltf.meshes.size(), -2);  // -2 unused, -1 no triangles
  for (const Visit& v : order) {
    int m = gltf.nodes[size_t(v.node)].mesh;
    if (m >= 0 && size_t(m) >= gltf.meshes.size()) return Status::error("node " + std::to_string(v.node) + ": mesh " + std::to_string(m) + " does not exist");
    if (m >= 0) mesh_map[size_t(m)] = -1;
  }
  for (size_t m = 0; m < gltf.meshes.size(); ++m) {
    if (mesh_map[m] == -2) continue;
    Mesh mesh;
    MEPACK_RETURN_IF_ERROR(reader.readMesh(int(m), mesh));
    if (mesh.primitives.empty()) {
      model.warnings.push_back("mesh " + std::to_string(m) + " has no triangles");
      continue;
    }
    mesh_map[m] = int(model.meshes.size());
    model.meshes.push_back(std::move(mesh));
  }

  // Node metadata first, in parallel over nodes: in a BIM file most of the JSON is node extras.
  // Each visit fills its own slot; the slots are merged in visit order below, so the model
  // (warnings included) is the same for any thread count.
  struct NodeMetadata {
    Component component;
    bool ours = false;
    std::vector<std::string> warnings;
    std::string error;
    json instancing_extras;  // kept for EXT_mesh_gpu_instancing nodes only
  };
  std::vector<NodeMetadata> metadata(order.size());
  parallelFor(order.size(), threads, [&](size_t k) {
    const size_t index = size_t(order[k].node);
    const tinygltf::Node& node = gltf.nodes[index];
    NodeMetadata& m = metadata[k];
    json value;
    const SplitNodeExtras* split = extras_source.split;
    if (split && split->ok && index < split->node_extras.size() &&
        split->node_extras[index].first != split->node_extras[index].second) {
      const auto& range = split->node_extras[index];
      value = json::parse(extras_source.text + range.first, extras_source.text + range.second, nullptr, false);
      if (value.is_discarded()) {
        m.error = "invalid glTF JSON: node " + std::to_string(index) + ": extras are not valid JSON";
        return;
      }
    } else if (node.extras.Type() != tinygltf::NULL_TYPE) {
      value = toJson(node.extras);
    }
    readComponentMetadata(value, index, m.component, &m.ours, m.warnings);
    if (node.mesh >= 0 && node.extensions.count("EXT_mesh_gpu_instancing")) m.instancing_extras = std::move(value);
  });

  for (size_t k = 0; k < order.size(); ++k) {
    const Visit& v = order[k];
    const tinygltf::Node& node = gltf.nodes[size_t(v.node)];
    NodeMetadata& m = metadata[k];
    if (!m.error.empty()) return Status::error(m.error);
    for (std::string& w : m.warnings) model.warnings.push_back(std::move(w));
    Component c = std::move(m.component);
    bool ours = m.ours;
    if (node.mesh < 0 && !ours) continue;  // grouping node: its transform lives on in its children
    c.name = node.name;
    if (!ours) c.id = "node-" + std::to_string(v.node);
    c.transform = v.world;
    c.mesh = node.mesh >= 0 ? mesh_map[size_t(node.mesh)] : -1;
    if (auto ext = node.extensions.find("EXT_mesh_gpu_instancing"); ext != node.extensions.end() && node.mesh >= 0) {
      // One component per instance, metadata from extras.mepack.instances (formats/gltf_gpu_instancing.h).
      json attributes = toJson(ext->second).value("attributes", json::object());
      std::vector<float> trs[3];
      const char* names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
      for (int k = 0; k < 3; ++k)
        if (attributes.contains(names[k]) && attributes[names[k]].is_number_integer())
          MEPACK_RETURN_IF_ERROR(reader.readFloats(attributes[names[k]].get<int>(), std::string("node ") + std::to_string(v.node) + " " + names[k],
                                                   {k == 1 ? 4 : 3}, k == 1 ? 4 : 3, 0.f, trs[k]));
      MEPACK_RETURN_IF_ERROR(expandGpuInstances(trs[0], trs[1], trs[2], m.instancing_extras, v.world, c, model.components));
      continue;
    }
    model.components.push_back(std::move(c));
  }

  if (gltf.asset.extras.IsObject()) {
    json extras = toJson(gltf.asset.extras);
    if (auto it = extras.find(kMepackExtrasKey); it != extras.end() && it->is_object() && it->contains("properties")) {
      std::string error = propertiesFromJson((*it)["properties"], model.properties);
      if (!error.empty()) model.warnings.push_back("asset.extras.mepack: " + error);
    }
  }

  std::string problem = checkModel(model);
  if (!problem.empty()) return Status::error(problem);
  return model;
}

}  // namespace

Result<Model> readGltfFromMemory(const uint8_t* data, size_t size, const std::string& base_dir,
                                 const ReadOptions& options, GltfReadInfo* info) {
  if (size == 0) return Status::error("empty file");
  if (size > kMaxGltfFileBytes) return Status::error("file too large (over 4 GiB)");
  bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  if (info) info->binary = binary;
  size_t json_offset = 0, json_size = size;
  if (binary) {
    MEPACK_RETURN_IF_ERROR(checkGlb(data, size, &json_offset, &json_size));
  } else {
    size_t first = 0;
    if (size >= 3 && std::memcmp(data, "\xEF\xBB\xBF", 3) == 0) first = 3;  // UTF-8 byte order mark
    while (first < size && std::isspace(data[first])) ++first;
    if (first >= size || data[first] != '{') return Status::error("not a glTF file (neither GLB magic nor a JSON object)");
  }
  if (jsonDepth(reinterpret_cast<const char*>(data + json_offset), json_size) > kMaxJsonDepth)
    return Status::error("JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");

  // Node extras cut out before tinygltf parses the rest (formats/gltf_extras_split.h). For GLB
  // the container is rebuilt around the shorter JSON chunk; the BIN chunk is copied as it is.
  const char* json_text = reinterpret_cast<const char*>(data + json_offset);
  SplitNodeExtras split = splitNodeExtras(json_text, json_size, kMaxJsonDepth);
  bool any_extras = false;
  for (const auto& range : split.node_extras) any_extras = any_extras || range.first != range.second;
  if (!any_extras) split = SplitNodeExtras();
  std::vector<uint8_t> rebuilt;
  if (split.ok && binary) {
    const size_t rest = std::min<uint64_t>(read32(data + 8), size);  // checked by checkGlb
    const size_t after_json = std::min(rest, (json_offset + json_size + 3) & ~size_t(3));
    const size_t padded = (split.json.size() + 3) & ~size_t(3);
    rebuilt.reserve(20 + padded + (rest - after_json));
    rebuilt.insert(rebuilt.end(), data, data + 12);
    auto put32 = [&](size_t at, uint32_t x) {
      for (int k = 0; k < 4; ++k) rebuilt[at + k] = uint8_t(x >> (8 * k));
    };
    rebuilt.resize(20);
    put32(8, uint32_t(20 + padded + (rest - after_json)));
    put32(12, uint32_t(padded));
    put32(16, 0x4E4F534A);  // "JSON"
    rebuilt.insert(rebuilt.end(), split.json.begin(), split.json.end());
    rebuilt.resize(20 + padded, uint8_t(' '));
    rebuilt.insert(rebuilt.end(), data + after_json, data + rest);
    std::string().swap(split.json);
  }

  tinygltf::TinyGLTF loader;
  FsContext context{base_dir};
  tinygltf::FsCallbacks fs{&fsFileExists, &fsExpandFilePath, &fsReadWholeFile, &fsWriteWholeFile, &context};
  loader.SetFsCallbacks(fs);
  loader.SetImageLoader(&ignoreImage, nullptr);
  tinygltf::Model gltf;
  std::string err, warn;
  bool ok = false;
  // tinygltf resolves external files against base_dir; "" would mean the working folder.
  const std::string dir = base_dir.empty() ? std::string("/nonexistent-mepack-dir") : base_dir;
  try {
    if (binary && split.ok)
      ok = loader.LoadBinaryFromMemory(&gltf, &err, &warn, rebuilt.data(), unsigned(rebuilt.size()), dir);
    else if (binary)
      ok = loader.LoadBinaryFromMemory(&gltf, &err, &warn, data, unsigned(size), dir);
    else if (split.ok)
      ok = loader.LoadASCIIFromString(&gltf, &err, &warn, split.json.data(), unsigned(split.json.size()), dir);
    else
      ok = loader.LoadASCIIFromString(&gltf, &err, &warn, reinterpret_cast<const char*>(data), unsigned(size), dir);
  } catch (const std::exception& e) {
    return Status::error(std::string("invalid glTF JSON: ") + e.what());
  }
  if (!ok) {
    std::string line = firstLine(err);
    return Status::error(line.empty() ? "invalid glTF" : "invalid glTF: " + line);
  }
  uint64_t input_bytes = size;
  for (const auto& b : gltf.buffers) input_bytes += b.data.size();
  std::vector<uint8_t>().swap(rebuilt);  // tinygltf holds its own copy of the BIN chunk
  Result<Model> model = convert(gltf, input_bytes, NodeExtrasSource{json_text, &split},
                                resolveThreadCount(options.threads), info);
  if (model.ok()) {
    std::string line = firstLine(warn);
    if (!line.empty()) model.value().warnings.insert(model.value().warnings.begin(), "tinygltf: " + line);
  }
  return model;
}

Result<Model> readGltf(const std::string& path, const ReadOptions& options, GltfReadInfo* info) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return Status::error("cannot open (" + std::string(std::strerror(errno)) + ")");
  if (!S_ISREG(st.st_mode)) return Status::error("not a regular file");
  if (uint64_t(st.st_size) > kMaxGltfFileBytes) return Status::error("file too large (over 4 GiB)");
  std::vector<uint8_t> bytes(size_t(st.st_size));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Status::error("cannot open (" + std::string(std::strerror(errno)) + ")");
  size_t got = bytes.empty() ? 0 : std::fread(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  if (got != bytes.size()) return Status::error("short read");
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  return readGltfFromMemory(bytes.data(), bytes.size(), dir, options, info);
}

}  // namespace mepack
