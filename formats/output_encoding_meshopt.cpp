#include "formats/output_encoding_meshopt.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include <meshoptimizer.h>

namespace mepack {

using nlohmann::json;

namespace {

constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125,
              kFloat = 5126;

int componentSize(int type) {
  switch (type) {
    case kByte:
    case kUnsignedByte: return 1;
    case kShort:
    case kUnsignedShort: return 2;
    case kUnsignedInt:
    case kFloat: return 4;
  }
  return 0;
}

int componentCount(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT4") return 16;
  return 0;
}

using Mat4 = std::array<double, 16>;  // column-major, as glTF

Mat4 nodeMatrix(const json& node) {
  Mat4 m = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  if (node.contains("matrix")) {
    for (int i = 0; i < 16; ++i) m[size_t(i)] = node["matrix"][size_t(i)].get<double>();
    return m;
  }
  std::array<double, 3> t = {0, 0, 0}, s = {1, 1, 1};
  std::array<double, 4> q = {0, 0, 0, 1};
  if (node.contains("translation")) for (int i = 0; i < 3; ++i) t[size_t(i)] = node["translation"][size_t(i)].get<double>();
  if (node.contains("scale")) for (int i = 0; i < 3; ++i) s[size_t(i)] = node["scale"][size_t(i)].get<double>();
  if (node.contains("rotation")) for (int i = 0; i < 4; ++i) q[size_t(i)] = node["rotation"][size_t(i)].get<double>();
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                       2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                       2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k) m[size_t(c * 4 + k)] = r[c * 3 + k] * s[size_t(c)];
  for (int k = 0; k < 3; ++k) m[size_t(12 + k)] = t[size_t(k)];
  return m;
}

// Rotates v by the unit quaternion q (x, y, z, w).
std::array<double, 3> rotate(const double q[4], const double v[3]) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  // t = 2 cross(q.xyz, v); v' = v + w t + cross(q.xyz, t)
  const double tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]), tz = 2 * (x * v[1] - y * v[0]);
  return {v[0] + w * tx + (y * tz - z * ty), v[1] + w * ty + (z * tx - x * tz), v[2] + w * tz + (x * ty - y * tx)};
}

int bitsForExtent(double extent, double axis_tolerance) {
  if (!(extent > 0) || !(axis_tolerance > 0)) return 16;
  int bits = int(std::ceil(std::log2(extent / (2 * axis_tolerance) + 1)));
  return std::max(1, std::min(16, bits));
}

json floatAccessorFor(GltfDocument& doc, const std::vector<float>& values, const char* type, size_t count) {
  return {{"bufferView", appendBufferView(doc, values.data(), values.size() * 4)}, {"componentType", kFloat},
          {"count", count}, {"type", type}};
}

}  // namespace

Status quantizeMeshes(GltfDocument& doc, const QuantizeOptions& options, QuantizeStats* stats_out) {
  QuantizeStats stats;
  try {
    if (!doc.json.contains("meshes")) {
      if (stats_out) *stats_out = stats;
      return Status();
    }
    json& meshes = doc.json["meshes"];
    json& nodes = doc.json["nodes"];
    // Which nodes show each mesh; a mesh shown by a node with children stays float (the
    // dequantisation would scale the children too).
    std::map<size_t, std::vector<size_t>> shown_by;
    std::set<size_t> blocked;
    for (size_t n = 0; nodes.is_array() && n < nodes.size(); ++n) {
      if (!nodes[n].contains("mesh") || !isIndex(nodes[n]["mesh"])) continue;
      size_t m = nodes[n]["mesh"].get<size_t>();
      shown_by[m].push_back(n);
      if (nodes[n].contains("children") && !nodes[n]["children"].empty()) blocked.insert(m);
      if (nodes[n].contains("skin")) blocked.insert(m);
    }
    // Accessors shared by several primitives (a geometry stored once, formats/gltf_writer.h)
    // are quantized once: by source accessor and, for positions, the mesh's grid.
    std::map<std::tuple<size_t, double, double, double, double, uint32_t>, json> quantized_positions;
    std::map<size_t, json> quantized_normals;
    for (size_t m = 0; m < meshes.size(); ++m) {
      json& mesh = meshes[m];
      if (!mesh.contains("primitives") || blocked.count(m)) {
        ++stats.skipped_meshes;
        continue;
      }
      // Read every primitive's positions; all must be float VEC3 and target-free.
      std::vector<AccessorData> positions;
      bool codable = true;
      for (json& prim : mesh["primitives"]) {
        if (prim.contains("targets") || prim.contains("extensions") || !prim.contains("attributes") ||
            !prim["attributes"].contains("POSITION") || !isIndex(prim["attributes"]["POSITION"])) {
          codable = false;
          break;
        }
        Result<AccessorData> p = readAccessor(doc, prim["attributes"]["POSITION"].get<size_t>());
        if (!p.ok()) return Status::error(p.error());
        if (p.value().component_type != kFloat || p.value().components != 3 || p.value().count == 0) {
          codable = false;
          break;
        }
        positions.push_back(p.take());
      }
      if (!codable || positions.empty()) {
        ++stats.skipped_meshes;
        continue;
      }
      double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
      bool first = true;
      for (const AccessorData& p : positions) {
        for (size_t v = 0; v < p.count; ++v)
          for (int a = 0; a < 3; ++a) {
            double x = p.values[v * 3 + size_t(a)];
            if (first || x < lo[a]) lo[a] = x;
            if (first || x > hi[a]) hi[a] = x;
            if (a == 2) first = false;
          }
      }
      // Offset and step in float32, as a viewer computes them from the node transform.
      const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
      const int bits = options.position_bits > 0 ? std::min(16, options.position_bits)
                                                 : bitsForExtent(extent, options.position_tolerance / std::sqrt(3.0));
      const double scale = extent > 0 ? double(float(extent / double((1u << bits) - 1))) : 1.0;
      const double offset[3] = {double(float(lo[0])), double(float(lo[1])), double(float(lo[2]))};
      const uint32_t top = (1u << bits) - 1;
      size_t p_index = 0;
      for (json& prim : mesh["primitives"]) {
        const AccessorData& p = positions[p_index++];
        const auto position_key = std::make_tuple(prim["attributes"]["POSITION"].get<size_t>(), offset[0], offset[1],
                                                  offset[2], scale, top);
        const bool has_normal = prim["attributes"].contains("NORMAL") && isIndex(prim["attributes"]["NORMAL"]);
        const auto cached_position = quantized_positions.find(position_key);
        const auto cached_normal = has_normal ? quantized_normals.find(prim["attributes"]["NORMAL"].get<size_t>())
                                              : quantized_normals.end();
        if (cached_position != quantized_positions.end() && (!has_normal || cached_normal != quantized_normals.end())) {
          prim["attributes"]["POSITION"] = cached_position->second;
          if (has_normal) prim["attributes"]["NORMAL"] = cached_normal->second;
          ++stats.primitives;
          continue;
        }
        std::vector<uint16_t> q(p.count * 4, 0);
        json qmin = json::array({65535, 65535, 65535}), qmax = json::array({0, 0, 0});
        for (size_t v = 0; v < p.count; ++v) {
          double err2 = 0;
          for (int a = 0; a < 3; ++a) {
            double x = p.values[v * 3 + size_t(a)];
            double c = std::round((x - offset[a]) / scale);
            uint32_t code = uint32_t(std::max(0.0, std::min(double(top), c)));
            q[v * 4 + size_t(a)] = uint16_t(code);
            qmin[size_t(a)] = std::min(qmin[size_t(a)].get<uint32_t>(), code);
            qmax[size_t(a)] = std::max(qmax[size_t(a)].get<uint32_t>(), code);
            double d = offset[a] + double(code) * scale - x;
            err2 += d * d;
          }
          stats.max_position_error = std::max(stats.max_position_error, std::sqrt(err2));
        }
        int view = appendBufferView(doc, q.data(), q.size() * 2, 34962);
        doc.json["bufferViews"][size_t(view)]["byteStride"] = 8;
        prim["attributes"]["POSITION"] = appendAccessor(
            doc, {{"bufferView", view}, {"componentType", kUnsignedShort}, {"count", p.count}, {"type", "VEC3"},
                  {"min", qmin}, {"max", qmax}});
        quantized_positions.emplace(position_key, prim["attributes"]["POSITION"]);
        if (prim["attributes"].contains("NORMAL") && isIndex(prim["attributes"]["NORMAL"])) {
          const size_t normal_source = prim["attributes"]["NORMAL"].get<size_t>();
          Result<AccessorData> n = readAccessor(doc, normal_source);
          if (!n.ok()) return Status::error(n.error());
          if (n.value().component_type == kFloat && n.value().components == 3) {
            std::vector<int8_t> b(n.value().count * 4, 0);
            for (size_t v = 0; v < n.value().count; ++v)
              for (int a = 0; a < 3; ++a) {
                double x = n.value().values[v * 3 + size_t(a)];
                b[v * 4 + size_t(a)] = int8_t(std::max(-127.0, std::min(127.0, std::round(x * 127))));
              }
            int nview = appendBufferView(doc, b.data(), b.size(), 34962);
            doc.json["bufferViews"][size_t(nview)]["byteStride"] = 4;
            prim["attributes"]["NORMAL"] = appendAccessor(
                doc, {{"bufferView", nview}, {"componentType", kByte}, {"normalized", true},
                      {"count", n.value().count}, {"type", "VEC3"}});
            quantized_normals.emplace(normal_source, prim["attributes"]["NORMAL"]);
          }
        }
        ++stats.primitives;
      }
      // The dequantisation v = offset + scale * q goes into whoever places the mesh.
      for (size_t n : shown_by[m]) {
        json& node = nodes[n];
        if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing")) {
          json& attributes = node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
          size_t count = 0;
          std::vector<double> t, r, s;
          auto read = [&](const char* name, int width, std::vector<double>& out, double fill) -> Status {
            if (attributes.contains(name)) {
              Result<AccessorData> d = readAccessor(doc, attributes[name].get<size_t>());
              if (!d.ok()) return Status::error(d.error());
              if (d.value().components != width) return Status::error(std::string("instancing ") + name + " has the wrong type");
              count = d.value().count;
              out = d.take().values;
            } else {
              out.clear();
              (void)fill;
            }
            return Status();
          };
          MEPACK_RETURN_IF_ERROR(read("TRANSLATION", 3, t, 0));
          MEPACK_RETURN_IF_ERROR(read("ROTATION", 4, r, 0));
          MEPACK_RETURN_IF_ERROR(read("SCALE", 3, s, 1));
          if (t.empty()) t.assign(count * 3, 0);
          if (r.empty()) for (size_t i = 0; i < count; ++i) r.insert(r.end(), {0, 0, 0, 1});
          if (s.empty()) s.assign(count * 3, 1);
          if (t.size() != count * 3 || r.size() != count * 4 || s.size() != count * 3) {
            return Status::error("EXT_mesh_gpu_instancing attributes of different counts");
          }
          std::vector<float> nt(count * 3), ns(count * 3);
          for (size_t i = 0; i < count; ++i) {
            const double so[3] = {s[i * 3] * offset[0], s[i * 3 + 1] * offset[1], s[i * 3 + 2] * offset[2]};
            std::array<double, 3> ro = rotate(&r[i * 4], so);
            for (int a = 0; a < 3; ++a) {
              nt[i * 3 + size_t(a)] = float(t[i * 3 + size_t(a)] + ro[size_t(a)]);
              ns[i * 3 + size_t(a)] = float(s[i * 3 + size_t(a)] * scale);
            }
          }
          attributes["TRANSLATION"] = appendAccessor(doc, floatAccessorFor(doc, nt, "VEC3", count));
          attributes["SCALE"] = appendAccessor(doc, floatAccessorFor(doc, ns, "VEC3", count));
          continue;
        }
        Mat4 a = nodeMatrix(node);
        Mat4 out = a;
        for (int c = 0; c < 3; ++c)
          for (int k = 0; k < 4; ++k) out[size_t(c * 4 + k)] = a[size_t(c * 4 + k)] * scale;
        for (int k = 0; k < 4; ++k) {
          out[size_t(12 + k)] = a[size_t(k)] * offset[0] + a[size_t(4 + k)] * offset[1] + a[size_t(8 + k)] * offset[2] +
                                a[size_t(12 + k)];
        }
        node.erase("translation");
        node.erase("rotation");
        node.erase("scale");
        node["matrix"] = out;
      }
      ++stats.meshes;
    }
    if (stats.meshes) addExtensionUsed(doc, kKhrMeshQuantization, true);
    compactDocument(doc);
  } catch (const json::exception& e) {
    return Status::error(std::string("malformed glTF JSON: ") + e.what());
  }
  if (stats_out) *stats_out = stats;
  return Status();
}

namespace {

struct ViewPlan {
  std::string mode;  // "ATTRIBUTES" or "TRIANGLES"
  size_t count = 0;
  size_t stride = 0;
  bool conflict = false;
};

}  // namespace

Status compressMeshopt(GltfDocument& doc, MeshoptStats* stats_out) {
  MeshoptStats stats;
  try {
    if (doc.json.contains("buffers") && doc.json["buffers"].size() > 1) {
      return Status::error("EXT_meshopt_compression output needs a single-buffer document");
    }
    json& views = doc.json["bufferViews"];
    json& accessors = doc.json["accessors"];
    if (!views.is_array() || !accessors.is_array()) {
      if (stats_out) *stats_out = stats;
      return Status();
    }
    std::map<size_t, ViewPlan> plans;
    std::map<size_t, int> uses;  // accessors per view
    for (const json& a : accessors) {
      if (a.contains("bufferView") && isIndex(a["bufferView"])) ++uses[a["bufferView"].get<size_t>()];
    }
    auto plan = [&](size_t accessor, bool indices) {
      if (accessor >= accessors.size()) return;
      const json& a = accessors[accessor];
      if (!a.contains("bufferView") || !isIndex(a["bufferView"]) || a.value("byteOffset", 0) != 0) return;
      size_t v = a["bufferView"].get<size_t>();
      if (v >= views.size() || uses[v] != 1) return;
      const json& view = views[v];
      const int type = a.value("componentType", 0);
      const size_t elem = size_t(componentSize(type) * componentCount(a.value("type", std::string())));
      const size_t count = a.value("count", size_t(0));
      ViewPlan p;
      p.count = count;
      if (indices) {
        if ((type != kUnsignedShort && type != kUnsignedInt) || count % 3) return;
        p.mode = "TRIANGLES";
        p.stride = size_t(componentSize(type));
        if (view.contains("byteStride")) return;
      } else {
        p.mode = "ATTRIBUTES";
        p.stride = view.value("byteStride", elem);
        if (p.stride == 0 || p.stride % 4 || p.stride > 256 || elem > p.stride) return;
      }
      if (count == 0 || view.value("byteLength", size_t(0)) != count * p.stride || view.value("buffer", 0) != 0) return;
      auto [it, fresh] = plans.emplace(v, p);
      if (!fresh && (it->second.mode != p.mode || it->second.stride != p.stride)) it->second.conflict = true;
    };
    if (doc.json.contains("meshes")) {
      for (const json& mesh : doc.json["meshes"]) {
        const json primitives = mesh.value("primitives", json::array());
        for (const json& prim : primitives) {
          const json attributes = prim.value("attributes", json::object());
          for (const auto& item : attributes.items()) {
            if (isIndex(item.value())) plan(item.value().get<size_t>(), false);
          }
          if (prim.contains("indices") && isIndex(prim["indices"]) && prim.value("mode", 4) == 4) {
            plan(prim["indices"].get<size_t>(), true);
          }
        }
      }
    }
    if (doc.json.contains("nodes")) {
      for (const json& node : doc.json["nodes"]) {
        if (!node.contains("extensions") || !node["extensions"].contains("EXT_mesh_gpu_instancing")) continue;
        const json attributes = node["extensions"]["EXT_mesh_gpu_instancing"].value("attributes", json::object());
        for (const auto& item : attributes.items()) {
          if (isIndex(item.value())) plan(item.value().get<size_t>(), false);
        }
      }
    }
    std::vector<uint8_t> bin;
    size_t fallback = 0;
    auto align = [](std::vector<uint8_t>& b) { b.resize((b.size() + 3) & ~size_t(3), 0); };
    for (size_t v = 0; v < views.size(); ++v) {
      json& view = views[v];
      const size_t offset = view.value("byteOffset", size_t(0)), length = view.value("byteLength", size_t(0));
      if (view.value("buffer", 0) != 0 || offset > doc.bin.size() || length > doc.bin.size() - offset) {
        return Status::error("bufferView " + std::to_string(v) + " lies outside buffer 0");
      }
      const uint8_t* data = doc.bin.data() + offset;
      auto it = plans.find(v);
      if (it == plans.end() || it->second.conflict) {
        align(bin);
        view["byteOffset"] = bin.size();
        bin.insert(bin.end(), data, data + length);
        continue;
      }
      const ViewPlan& p = it->second;
      std::vector<uint8_t> z;
      if (p.mode == "TRIANGLES") {
        std::vector<uint32_t> idx(p.count);
        for (size_t i = 0; i < p.count; ++i) {
          idx[i] = p.stride == 2 ? uint32_t(data[i * 2] | (data[i * 2 + 1] << 8))
                                 : uint32_t(data[i * 4]) | uint32_t(data[i * 4 + 1]) << 8 |
                                       uint32_t(data[i * 4 + 2]) << 16 | uint32_t(data[i * 4 + 3]) << 24;
        }
        uint32_t vertices = idx.empty() ? 0 : *std::max_element(idx.begin(), idx.end()) + 1;
        z.resize(meshopt_encodeIndexBufferBound(p.count, vertices));
        z.resize(meshopt_encodeIndexBuffer(z.data(), z.size(), idx.data(), p.count));
      } else {
        z.resize(meshopt_encodeVertexBufferBound(p.count, p.stride));
        z.resize(meshopt_encodeVertexBuffer(z.data(), z.size(), data, p.count, p.stride));
      }
      if (z.empty()) return Status::error("internal: meshopt encoding failed");
      align(bin);
      json ext = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", z.size()}, {"byteStride", p.stride},
                  {"count", p.count}, {"mode", p.mode}};
      bin.insert(bin.end(), z.begin(), z.end());
      fallback = (fallback + 3) & ~size_t(3);
      view["buffer"] = 1;
      view["byteOffset"] = fallback;
      view["extensions"][kExtMeshoptCompression] = ext;
      fallback += length;
      ++stats.views;
      stats.bytes_before += length;
      stats.bytes_after += z.size();
    }
    if (stats.views == 0) {
      if (stats_out) *stats_out = stats;
      return Status();
    }
    align(bin);
    doc.bin = std::move(bin);
    doc.json["buffers"] = json::array({{{"byteLength", doc.bin.size()}},
                                       {{"byteLength", fallback},
                                        {"extensions", {{kExtMeshoptCompression, {{"fallback", true}}}}}}});
    addExtensionUsed(doc, kExtMeshoptCompression, true);
  } catch (const json::exception& e) {
    return Status::error(std::string("malformed glTF JSON: ") + e.what());
  }
  if (stats_out) *stats_out = stats;
  return Status();
}

bool usesMeshopt(const GltfDocument& doc) {
  const json used = doc.json.value("extensionsUsed", json::array());
  return std::find(used.begin(), used.end(), kExtMeshoptCompression) != used.end();
}

Status decodeMeshopt(GltfDocument& doc) {
  if (!usesMeshopt(doc)) return Status();
  try {
    json& views = doc.json["bufferViews"];
    if (!views.is_array()) return Status::error("EXT_meshopt_compression: no bufferViews");
    std::vector<uint8_t> out = doc.bin;
    for (size_t v = 0; v < views.size(); ++v) {
      json& view = views[v];
      if (!view.contains("extensions") || !view["extensions"].contains(kExtMeshoptCompression)) {
        if (view.value("buffer", 0) != 0) return Status::error("bufferView " + std::to_string(v) + " uses a buffer other than 0");
        continue;
      }
      const json ext = view["extensions"][kExtMeshoptCompression];
      const std::string where = "EXT_meshopt_compression bufferView " + std::to_string(v) + ": ";
      for (const char* key : {"buffer", "byteLength", "byteStride", "count"}) {
        if (!ext.contains(key) || !isIndex(ext[key])) return Status::error(where + "missing or bad " + key);
      }
      if (ext.value("filter", std::string("NONE")) != "NONE") return Status::error(where + "filters are not supported");
      if (ext["buffer"].get<size_t>() != 0) return Status::error(where + "compressed data outside buffer 0");
      const size_t offset = ext.contains("byteOffset") && isIndex(ext["byteOffset"]) ? ext["byteOffset"].get<size_t>() : 0;
      const size_t length = ext["byteLength"].get<size_t>();
      const size_t stride = ext["byteStride"].get<size_t>(), count = ext["count"].get<size_t>();
      const std::string mode = ext.value("mode", std::string());
      if (offset > doc.bin.size() || length > doc.bin.size() - offset) return Status::error(where + "data past the end of buffer 0");
      // Decoded size: bounded absolutely and relative to the compressed bytes (the codecs do
      // not compress better than about 64:1), so a small file cannot make us allocate much.
      if (stride == 0 || count > (size_t(1) << 30) / stride || count * stride > 128 * length + 65536) {
        return Status::error(where + "decoded size " + std::to_string(count) + " x " + std::to_string(stride) + " is implausible");
      }
      if (view.value("byteLength", size_t(0)) != count * stride) return Status::error(where + "byteLength is not count x byteStride");
      std::vector<uint8_t> decoded(count * stride);
      const uint8_t* src = doc.bin.data() + offset;
      int rc = -1;
      if (mode == "ATTRIBUTES") {
        if (stride % 4 || stride > 256) return Status::error(where + "byteStride must be a multiple of 4 up to 256");
        rc = meshopt_decodeVertexBuffer(decoded.data(), count, stride, src, length);
      } else if (mode == "TRIANGLES") {
        if ((stride != 2 && stride != 4) || count % 3) return Status::error(where + "bad TRIANGLES stride or count");
        rc = meshopt_decodeIndexBuffer(decoded.data(), count, stride, src, length);
      } else if (mode == "INDICES") {
        if (stride != 2 && stride != 4) return Status::error(where + "bad INDICES stride");
        rc = meshopt_decodeIndexSequence(decoded.data(), count, stride, src, length);
      } else {
        return Status::error(where + "unknown mode '" + mode + "'");
      }
      if (rc != 0) return Status::error(where + "corrupt compressed data (meshopt error " + std::to_string(rc) + ")");
      out.resize((out.size() + 3) & ~size_t(3), 0);
      view["buffer"] = 0;
      view["byteOffset"] = out.size();
      out.insert(out.end(), decoded.begin(), decoded.end());
      view["extensions"].erase(kExtMeshoptCompression);
      if (view["extensions"].empty()) view.erase("extensions");
    }
    doc.bin = std::move(out);
    json& buffers = doc.json["buffers"];
    if (buffers.is_array() && buffers.size() > 1) buffers.erase(buffers.begin() + 1, buffers.end());
    removeExtensionUsed(doc, kExtMeshoptCompression);
    compactDocument(doc);
  } catch (const json::exception& e) {
    return Status::error(std::string("EXT_meshopt_compression: malformed glTF JSON: ") + e.what());
  }
  return Status();
}

}  // namespace mepack
