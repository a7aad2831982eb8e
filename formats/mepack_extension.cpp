#include "formats/mepack_extension.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "formats/lzma_stream.h"
#include "formats/zlib_stream.h"

namespace mepack {

using nlohmann::json;

namespace {

constexpr int kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;

struct EncodedPrimitive {
  json* primitive = nullptr;
  size_t block = 0;
  size_t offset = 0;
  size_t length = 0;
  Primitive decoded;
};

// Reads a primitive we know how to code into a Primitive; false when it must stay plain.
bool readCodablePrimitive(const GltfDocument& doc, const json& prim, Primitive& out, std::string& error) {
  if (prim.value("mode", 4) != 4 || prim.contains("targets") || prim.contains("extensions")) return false;
  if (!prim.contains("attributes") || !prim["attributes"].is_object()) return false;
  const json& attributes = prim["attributes"];
  static const std::vector<std::pair<std::string, int>> kCodable = {
      {"POSITION", 3}, {"NORMAL", 3}, {"TEXCOORD_0", 2}, {"COLOR_0", 4}};
  for (const auto& item : attributes.items()) {
    bool known = false;
    for (const auto& c : kCodable) known = known || item.key() == c.first;
    if (!known) return false;
  }
  if (!attributes.contains("POSITION")) return false;
  size_t vertex_count = 0;
  for (const auto& [name, width] : kCodable) {
    if (!attributes.contains(name)) continue;
    if (!isIndex(attributes[name])) return false;
    Result<AccessorData> data = readAccessor(doc, attributes[name].get<size_t>());
    if (!data.ok()) {
      error = data.error();
      return false;
    }
    if (data.value().component_type != kFloat || data.value().components != width) return false;
    if (name == "POSITION") vertex_count = data.value().count;
    if (vertex_count > (size_t(1) << 26)) return false;  // above the stream's vertex limit
    if (data.value().count != vertex_count) return false;
    std::vector<float>* target = name == "POSITION" ? &out.positions
                                 : name == "NORMAL" ? &out.normals
                                 : name == "TEXCOORD_0" ? &out.uvs
                                                        : &out.colors;
    target->assign(data.value().values.begin(), data.value().values.end());
    for (float x : *target) {
      if (!std::isfinite(x)) return false;
    }
  }
  if (prim.contains("indices")) {
    if (!isIndex(prim["indices"])) return false;
    Result<AccessorData> data = readAccessor(doc, prim["indices"].get<size_t>());
    if (!data.ok()) {
      error = data.error();
      return false;
    }
    if (data.value().components != 1 || data.value().component_type == kFloat) return false;
    out.indices.reserve(data.value().count);
    for (double i : data.value().values) {
      if (i >= double(vertex_count)) return false;
      out.indices.push_back(uint32_t(i));
    }
  } else {
    for (size_t i = 0; i < vertex_count; ++i) out.indices.push_back(uint32_t(i));
  }
  return out.indices.size() % 3 == 0 && vertex_count > 0 && !out.indices.empty();
}

json floatAccessor(size_t count, const char* type) {
  return {{"componentType", kFloat}, {"count", count}, {"type", type}};
}

}  // namespace

bool derivedNodeName(const json& record, std::string& name) {
  if (!record.is_object() || !record.contains("mepack") || !record["mepack"].is_object()) return false;
  const json& m = record["mepack"];
  if (!m.contains("class") || !m.contains("id") || !m["class"].is_string() || !m["id"].is_string()) return false;
  name = m["class"].get<std::string>() + " " + m["id"].get<std::string>();
  return true;
}

double shortFloat(double x) {
  const float f = float(x);
  if (!std::isfinite(f)) return x;
  char text[32];
  for (int precision = 1; precision <= 9; ++precision) {
    std::snprintf(text, sizeof text, "%.*g", precision, double(f));
    double d = std::strtod(text, nullptr);
    if (float(d) == f) return d;
  }
  return double(f);
}

Status encodeMepack(GltfDocument& doc, const MepackEncodeOptions& options, MepackEncodeStats* stats_out,
                    const PropertyDictionary& dictionary) {
  MepackEncodeStats stats;
  try {
    for (const char* name : {"KHR_draco_mesh_compression", "EXT_meshopt_compression", kMepackMeshCompression}) {
      const json used = doc.json.value("extensionsUsed", json::array());
      if (std::find(used.begin(), used.end(), name) != used.end()) {
        return Status::error(std::string("input already uses ") + name + "; decode it first");
      }
    }
    std::vector<EncodedPrimitive> encoded;
    std::vector<std::vector<uint8_t>> blocks;
    // Primitives that share their accessors (a geometry stored once, formats/gltf_writer.h)
    // share one stream and its accessors too.
    std::map<std::string, size_t> encoded_as;  // attributes + indices -> index into encoded
    std::vector<std::pair<json*, size_t>> repeats;
    std::map<std::string, std::pair<size_t, size_t>> stored_at;  // stream bytes -> (block, offset)
    if (options.compress_meshes && doc.json.contains("meshes")) {
      for (size_t mesh_index = 0; mesh_index < doc.json["meshes"].size(); ++mesh_index) {
        json& mesh = doc.json["meshes"][mesh_index];
        if (!mesh.contains("primitives")) continue;
        MeshStreamOptions stream_options = options.mesh;
        if (mesh_index < options.mesh_position_tolerance.size() && options.mesh_position_tolerance[mesh_index] > 0)
          stream_options.position_tolerance = options.mesh_position_tolerance[mesh_index];
        for (json& prim : mesh["primitives"]) {
          // The mesh's position tolerance is part of the key: a stream is shared only where it
          // meets every sharing mesh's error budget.
          char tolerance[32];
          std::snprintf(tolerance, sizeof tolerance, "%a", stream_options.position_tolerance);
          const std::string key =
              prim.value("attributes", json()).dump() + "|" + prim.value("indices", json()).dump() + "|" + tolerance;
          if (auto it = encoded_as.find(key); it != encoded_as.end() && !prim.contains("extensions")) {
            repeats.emplace_back(&prim, it->second);
            continue;
          }
          Primitive p;
          std::string error;
          if (!readCodablePrimitive(doc, prim, p, error)) {
            if (!error.empty()) return Status::error(error);
            ++stats.skipped_primitives;
            continue;
          }
          MeshStreamStats ms;
          std::vector<uint8_t> stream = encodeMeshStream(p, stream_options, &ms);
          stats.max_position_error = std::max(stats.max_position_error, ms.max_position_error);
          if (ms.regenerated_normals) ++stats.regenerated_normal_primitives;
          Result<Primitive> decoded = decodeMeshStream(stream.data(), stream.size());
          if (!decoded.ok()) return Status::error("internal: encoded stream does not decode: " + decoded.error());
          EncodedPrimitive e;
          e.primitive = &prim;
          e.length = stream.size();
          e.decoded = decoded.take();
          encoded_as.emplace(key, encoded.size());
          // A stream equal byte for byte to one already in the block (the same geometry in
          // another mesh with its own accessors) is pointed at instead of stored again.
          std::string content(stream.begin(), stream.end());
          if (auto same = stored_at.find(content); same != stored_at.end() && same->second.first + 1 == blocks.size()) {
            e.block = same->second.first;
            e.offset = same->second.second;
          } else {
            if (blocks.empty() || (!blocks.back().empty() && blocks.back().size() + stream.size() > options.block_bytes)) {
              blocks.emplace_back();
            }
            e.block = blocks.size() - 1;
            e.offset = blocks.back().size();
            stored_at[content] = {e.block, e.offset};
            blocks.back().insert(blocks.back().end(), stream.begin(), stream.end());
            stats.mesh_bytes_raw += stream.size();
          }
          encoded.push_back(std::move(e));
        }
      }
    }
    // Deflate each block into a bufferView, or compress every block with LZMA where that is
    // smaller in all (one codec per document, named in the root's extension object).
    std::vector<int> block_views;
    std::vector<std::vector<uint8_t>> zlib_blocks, lzma_blocks;
    size_t zlib_bytes = 0, lzma_bytes = 0;
    for (const std::vector<uint8_t>& block : blocks) {
      zlib_blocks.push_back(deflateBytes(block.data(), block.size(), options.deflate_level));
      zlib_bytes += zlib_blocks.back().size();
      if (options.lzma_blocks && stats.mesh_bytes_raw <= options.lzma_max_bytes) {
        lzma_blocks.push_back(lzmaBytes(block.data(), block.size()));
        lzma_bytes += lzma_blocks.back().empty() ? size_t(1) << 62 : lzma_blocks.back().size();
      }
    }
    const bool lzma = options.lzma_blocks && stats.mesh_bytes_raw <= options.lzma_max_bytes && !blocks.empty() &&
                      lzma_bytes < zlib_bytes;
    for (const std::vector<uint8_t>& z : lzma ? lzma_blocks : zlib_blocks) {
      stats.mesh_bytes += z.size();
      block_views.push_back(appendBufferView(doc, z.data(), z.size()));
    }
    if (lzma) doc.json["extensions"][kMepackMeshCompression] = {{"compression", "lzma"}};
    stats.blocks = blocks.size();
    // New accessors: without data (required mode) or with the decoded geometry (fallback).
    for (EncodedPrimitive& e : encoded) {
      json& prim = *e.primitive;
      const Primitive& d = e.decoded;
      auto dataAccessor = [&](json accessor, const void* data, size_t size, int target) {
        if (options.fallback) accessor["bufferView"] = appendBufferView(doc, data, size, target);
        return appendAccessor(doc, std::move(accessor));
      };
      json attributes = json::object();
      json position = floatAccessor(d.vertexCount(), "VEC3");
      std::vector<double> lo(3, 0), hi(3, 0);
      for (size_t v = 0; v < d.vertexCount(); ++v) {
        for (int a = 0; a < 3; ++a) {
          double x = d.positions[v * 3 + a];
          if (v == 0 || x < lo[a]) lo[a] = x;
          if (v == 0 || x > hi[a]) hi[a] = x;
        }
      }
      if (options.compact_json && !options.fallback) {
        for (int a = 0; a < 3; ++a) {  // decoded floats: their shortest text is exact
          lo[size_t(a)] = shortFloat(lo[size_t(a)]);
          hi[size_t(a)] = shortFloat(hi[size_t(a)]);
        }
      }
      position["min"] = lo;
      position["max"] = hi;
      attributes["POSITION"] = dataAccessor(position, d.positions.data(), d.positions.size() * 4, 34962);
      if (!d.normals.empty()) {
        attributes["NORMAL"] = dataAccessor(floatAccessor(d.vertexCount(), "VEC3"), d.normals.data(), d.normals.size() * 4, 34962);
      }
      if (!d.uvs.empty()) {
        attributes["TEXCOORD_0"] = dataAccessor(floatAccessor(d.vertexCount(), "VEC2"), d.uvs.data(), d.uvs.size() * 4, 34962);
      }
      if (!d.colors.empty()) {
        attributes["COLOR_0"] = dataAccessor(floatAccessor(d.vertexCount(), "VEC4"), d.colors.data(), d.colors.size() * 4, 34962);
      }
      json indices = {{"count", d.indices.size()}, {"type", "SCALAR"}};
      if (d.vertexCount() <= 65535) {
        std::vector<uint16_t> small(d.indices.begin(), d.indices.end());
        indices["componentType"] = kUnsignedShort;
        prim["indices"] = dataAccessor(indices, small.data(), small.size() * 2, 34963);
      } else {
        indices["componentType"] = kUnsignedInt;
        prim["indices"] = dataAccessor(indices, d.indices.data(), d.indices.size() * 4, 34963);
      }
      prim["attributes"] = attributes;
      prim["extensions"][kMepackMeshCompression] = {
          {"bufferView", block_views[e.block]}, {"blockLength", blocks[e.block].size()},
          {"byteOffset", e.offset}, {"byteLength", e.length}};
      ++stats.primitives;
    }
    for (auto& [prim, source] : repeats) {
      const json& coded = *encoded[source].primitive;
      (*prim)["attributes"] = coded["attributes"];
      (*prim)["indices"] = coded["indices"];
      (*prim)["extensions"][kMepackMeshCompression] = coded["extensions"][kMepackMeshCompression];
      ++stats.primitives;
    }
    if (!encoded.empty()) addExtensionUsed(doc, kMepackMeshCompression, !options.fallback);

    // Properties: node extras (target k + 1) and asset extras (target 0).
    if (options.compress_properties) {
      std::vector<PropertyRecord> records;
      if (doc.json.contains("asset") && doc.json["asset"].contains("extras")) {
        records.push_back({0, doc.json["asset"]["extras"]});
        doc.json["asset"].erase("extras");
      }
      if (doc.json.contains("nodes")) {
        for (size_t n = 0; n < doc.json["nodes"].size(); ++n) {
          json& node = doc.json["nodes"][n];
          if (!node.is_object() || !node.contains("extras")) continue;
          records.push_back({uint32_t(n + 1), node["extras"]});
          node.erase("extras");
        }
      }
      // Names the decoder can rebuild from the records ("classId" rule), when no node with a
      // class and id lacks a name (it would get one).
      bool derive_names = options.compact_json && !options.fallback;
      for (const PropertyRecord& r : records) {
        std::string name;
        if (r.target > 0 && derivedNodeName(r.value, name) && !doc.json["nodes"][r.target - 1].contains("name")) {
          derive_names = false;
        }
      }
      if (derive_names) {
        for (const PropertyRecord& r : records) {
          std::string name;
          if (r.target == 0 || !derivedNodeName(r.value, name)) continue;
          json& node = doc.json["nodes"][r.target - 1];
          if (node.contains("name") && node["name"] == name) {
            node.erase("name");
            ++stats.derived_node_names;
          }
        }
      }
      if (!records.empty()) {
        for (const PropertyRecord& r : records) stats.property_json_bytes += r.value.dump().size();
        CompressedProperties c = compressPropertyRecords(records, dictionary, options.deflate_level, options.preset_dictionary);
        int view = appendBufferView(doc, c.deflated.data(), c.deflated.size());
        json ext = {{"bufferView", view}, {"byteLength", c.raw_size}, {"dictionary", dictionary.id},
                    {"dictionaryHash", dictionary.hash}};
        if (c.preset) ext["presetDictionary"] = true;
        if (stats.derived_node_names) ext["nodeNames"] = "classId";
        doc.json["asset"]["extensions"][kMepackProperties] = ext;
        addExtensionUsed(doc, kMepackProperties, false);
        stats.property_records = records.size();
        stats.property_bytes_raw = c.raw_size;
        stats.property_bytes = c.deflated.size();
      }
    }
    // Node transforms as the float32 values a viewer keeps, in their shortest text.
    if (options.compact_json && !options.fallback && doc.json.contains("nodes")) {
      for (json& node : doc.json["nodes"]) {
        for (const char* key : {"matrix", "translation", "rotation", "scale"}) {
          if (!node.is_object() || !node.contains(key) || !node[key].is_array()) continue;
          for (json& v : node[key]) {
            if (v.is_number_float()) v = shortFloat(v.get<double>());
          }
        }
      }
    }
    compactDocument(doc);
  } catch (const json::exception& e) {
    return Status::error(std::string("malformed glTF JSON: ") + e.what());
  }
  if (stats_out) *stats_out = stats;
  return Status();
}

}  // namespace mepack
