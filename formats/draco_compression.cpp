#include "formats/draco_compression.h"

#include <algorithm>
#include <map>
#include <memory>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

namespace mepack {

using nlohmann::json;

namespace {

constexpr const char* kDraco = "KHR_draco_mesh_compression";

struct Attribute {
  const char* name;
  draco::GeometryAttribute::Type type;
  int width;
};
const Attribute kAttributes[] = {{"POSITION", draco::GeometryAttribute::POSITION, 3},
                                 {"NORMAL", draco::GeometryAttribute::NORMAL, 3},
                                 {"TEXCOORD_0", draco::GeometryAttribute::TEX_COORD, 2},
                                 {"COLOR_0", draco::GeometryAttribute::COLOR, 4}};

// Plain float accessors + indices for a decoded Draco mesh; sets primitive attributes/indices.
void writePlain(GltfDocument& doc, json& prim, const draco::Mesh& mesh, const json& ids) {
  const size_t n = mesh.num_points();
  json attributes = json::object();
  for (const Attribute& a : kAttributes) {
    if (!ids.contains(a.name)) continue;
    const draco::PointAttribute* att = mesh.GetAttributeByUniqueId(ids[a.name].get<uint32_t>());
    if (!att) continue;
    std::vector<float> data(n * size_t(a.width));
    for (draco::PointIndex p(0); p < uint32_t(n); ++p) {
      att->ConvertValue<float>(att->mapped_index(p), a.width, &data[p.value() * size_t(a.width)]);
    }
    json acc = {{"bufferView", appendBufferView(doc, data.data(), data.size() * 4, 34962)},
                {"componentType", 5126}, {"count", n}, {"type", a.width == 2 ? "VEC2" : a.width == 3 ? "VEC3" : "VEC4"}};
    if (a.width == 3 && std::string(a.name) == "POSITION") {
      std::vector<double> lo(3, 0), hi(3, 0);
      for (size_t v = 0; v < n; ++v)
        for (int k = 0; k < 3; ++k) {
          double x = data[v * 3 + k];
          if (v == 0 || x < lo[k]) lo[k] = x;
          if (v == 0 || x > hi[k]) hi[k] = x;
        }
      acc["min"] = lo;
      acc["max"] = hi;
    }
    attributes[a.name] = appendAccessor(doc, acc);
  }
  std::vector<uint32_t> indices;
  indices.reserve(size_t(mesh.num_faces()) * 3);
  for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) indices.push_back(mesh.face(f)[c].value());
  }
  prim["attributes"] = attributes;
  prim["indices"] = appendAccessor(doc, {{"bufferView", appendBufferView(doc, indices.data(), indices.size() * 4, 34963)},
                                         {"componentType", 5125}, {"count", indices.size()}, {"type", "SCALAR"}});
}

}  // namespace

Status encodeDraco(GltfDocument& doc, const DracoOptions& options, DracoStats* stats_out) {
  DracoStats stats;
  try {
    const json used = doc.json.value("extensionsUsed", json::array());
    for (const char* name : {kDraco, "EXT_meshopt_compression", "MEPACK_mesh_compression"}) {
      if (std::find(used.begin(), used.end(), name) != used.end()) return Status::error(std::string("input already uses ") + name);
    }
    if (!doc.json.contains("meshes")) return Status();
    // Primitives that share their accessors (a geometry stored once, formats/gltf_writer.h)
    // share one Draco buffer and its accessors too.
    std::map<std::string, const json*> coded_as;  // attributes + indices -> the coded primitive
    for (json& mesh_json : doc.json["meshes"]) {
      for (json& prim : mesh_json["primitives"]) {
        if (prim.value("mode", 4) != 4 || prim.contains("targets") || prim.contains("extensions") ||
            !prim.contains("attributes") || !prim["attributes"].contains("POSITION")) {
          ++stats.skipped_primitives;
          continue;
        }
        const std::string key = prim["attributes"].dump() + "|" + prim.value("indices", json()).dump();
        if (auto it = coded_as.find(key); it != coded_as.end()) {
          prim["attributes"] = (*it->second)["attributes"];
          prim["indices"] = (*it->second)["indices"];
          prim["extensions"][kDraco] = (*it->second)["extensions"][kDraco];
          ++stats.primitives;
          continue;
        }
        // Read every attribute as float; skip the primitive when one cannot be coded.
        std::vector<std::pair<const Attribute*, AccessorData>> data;
        bool codable = true;
        for (const auto& item : prim["attributes"].items()) {
          const Attribute* a = nullptr;
          for (const Attribute& k : kAttributes) if (item.key() == k.name) a = &k;
          if (!a || !isIndex(item.value())) { codable = false; break; }
          Result<AccessorData> d = readAccessor(doc, item.value().get<size_t>());
          if (!d.ok()) return d.status();
          if (d.value().components != a->width || d.value().component_type != 5126) { codable = false; break; }
          data.emplace_back(a, d.take());
        }
        if (!codable) {
          ++stats.skipped_primitives;
          continue;
        }
        const size_t n = data.front().second.count;
        std::vector<uint32_t> indices;
        if (prim.contains("indices")) {
          Result<AccessorData> d = readAccessor(doc, prim["indices"].get<size_t>());
          if (!d.ok()) return d.status();
          for (double i : d.value().values) indices.push_back(uint32_t(i));
        } else {
          for (size_t i = 0; i < n; ++i) indices.push_back(uint32_t(i));
        }
        if (indices.size() % 3 || indices.empty()) { ++stats.skipped_primitives; continue; }
        draco::Mesh mesh;
        mesh.set_num_points(uint32_t(n));
        json ids = json::object();
        for (auto& [a, d] : data) {
          if (d.count != n) return Status::error("primitive attributes differ in count");
          draco::GeometryAttribute ga;
          ga.Init(a->type, nullptr, uint8_t(a->width), draco::DT_FLOAT32, false, sizeof(float) * a->width, 0);
          int id = mesh.AddAttribute(ga, true, uint32_t(n));
          draco::PointAttribute* att = mesh.attribute(id);
          std::vector<float> values(d.values.begin(), d.values.end());
          for (uint32_t v = 0; v < n; ++v) att->SetAttributeValue(draco::AttributeValueIndex(v), &values[size_t(v) * a->width]);
          ids[a->name] = att->unique_id();
        }
        for (size_t t = 0; t < indices.size() / 3; ++t) {
          if (indices[t * 3] >= n || indices[t * 3 + 1] >= n || indices[t * 3 + 2] >= n) return Status::error("index out of range");
          mesh.AddFace({draco::PointIndex(indices[t * 3]), draco::PointIndex(indices[t * 3 + 1]), draco::PointIndex(indices[t * 3 + 2])});
        }
        draco::Encoder encoder;
        encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.position_bits);
        encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, options.normal_bits);
        encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, options.uv_bits);
        encoder.SetAttributeQuantization(draco::GeometryAttribute::COLOR, options.color_bits);
        int speed = 10 - std::max(0, std::min(10, options.level));
        encoder.SetSpeedOptions(speed, speed);
        draco::EncoderBuffer buffer;
        draco::Status st = encoder.EncodeMeshToBuffer(mesh, &buffer);
        if (!st.ok()) return Status::error(std::string("Draco: ") + st.error_msg());
        // The accessor counts must be what a decoder produces: decode once to learn them.
        draco::DecoderBuffer in;
        in.Init(buffer.data(), buffer.size());
        draco::Decoder decoder;
        auto decoded = decoder.DecodeMeshFromBuffer(&in);
        if (!decoded.ok()) return Status::error(std::string("Draco: own output does not decode: ") + decoded.status().error_msg());
        const draco::Mesh& dm = *decoded.value();
        int view = appendBufferView(doc, buffer.data(), buffer.size());
        stats.bytes += buffer.size();
        json attributes = json::object();
        for (auto& [a, d] : data) {
          json acc = {{"componentType", 5126}, {"count", dm.num_points()}, {"type", a->width == 2 ? "VEC2" : a->width == 3 ? "VEC3" : "VEC4"}};
          if (a->type == draco::GeometryAttribute::POSITION) {
            const draco::PointAttribute* att = dm.GetAttributeByUniqueId(ids[a->name].get<uint32_t>());
            std::vector<double> lo(3, 1e300), hi(3, -1e300);
            float v3[3];
            for (draco::PointIndex p(0); p < dm.num_points(); ++p) {
              att->ConvertValue<float>(att->mapped_index(p), 3, v3);
              for (int k = 0; k < 3; ++k) {
                lo[k] = std::min(lo[k], double(v3[k]));
                hi[k] = std::max(hi[k], double(v3[k]));
              }
            }
            acc["min"] = lo;
            acc["max"] = hi;
          }
          attributes[a->name] = appendAccessor(doc, acc);
        }
        prim["attributes"] = attributes;
        prim["indices"] = appendAccessor(doc, {{"componentType", dm.num_points() <= 65535 ? 5123 : 5125},
                                               {"count", size_t(dm.num_faces()) * 3}, {"type", "SCALAR"}});
        prim["extensions"][kDraco] = {{"bufferView", view}, {"attributes", ids}};
        coded_as.emplace(key, &prim);
        ++stats.primitives;
      }
    }
    if (stats.primitives) addExtensionUsed(doc, kDraco, true);
    compactDocument(doc);
  } catch (const json::exception& e) {
    return Status::error(std::string("malformed glTF JSON: ") + e.what());
  }
  if (stats_out) *stats_out = stats;
  return Status();
}

Status decodeDraco(GltfDocument& doc) {
  try {
    if (!doc.json.contains("meshes")) return Status();
    for (json& mesh_json : doc.json["meshes"]) {
      if (!mesh_json.contains("primitives")) continue;
      for (json& prim : mesh_json["primitives"]) {
        if (!prim.contains("extensions") || !prim["extensions"].contains(kDraco)) continue;
        const json ext = prim["extensions"][kDraco];
        if (!ext.contains("bufferView") || !isIndex(ext["bufferView"]) || !ext.contains("attributes")) {
          return Status::error("KHR_draco_mesh_compression: bad extension object");
        }
        size_t vi = ext["bufferView"].get<size_t>();
        if (vi >= doc.json["bufferViews"].size()) return Status::error("KHR_draco_mesh_compression: bufferView out of range");
        const json& v = doc.json["bufferViews"][vi];
        size_t off = v.value("byteOffset", size_t(0)), len = v.value("byteLength", size_t(0));
        if (off > doc.bin.size() || len > doc.bin.size() - off) return Status::error("KHR_draco_mesh_compression: bufferView past the end");
        draco::DecoderBuffer in;
        in.Init(reinterpret_cast<const char*>(doc.bin.data() + off), len);
        draco::Decoder decoder;
        auto decoded = decoder.DecodeMeshFromBuffer(&in);
        if (!decoded.ok()) return Status::error(std::string("Draco: ") + decoded.status().error_msg());
        writePlain(doc, prim, *decoded.value(), ext["attributes"]);
        prim["extensions"].erase(kDraco);
        if (prim["extensions"].empty()) prim.erase("extensions");
      }
    }
    removeExtensionUsed(doc, kDraco);
    compactDocument(doc);
  } catch (const json::exception& e) {
    return Status::error(std::string("malformed glTF JSON: ") + e.what());
  }
  return Status();
}

}  // namespace mepack
