#include "formats/gltf_decode.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "formats/mepack_extension.h"
#include "formats/mepack_extension_meshes.h"
#include "formats/mepack_extension_nodes.h"
#include "formats/mesh_block_layout.h"
#include "formats/mesh_stream_codec.h"
#include "formats/lzma_stream.h"
#include "formats/zlib_stream.h"

namespace mepack {

using nlohmann::json;

namespace {

constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123, kUnsignedInt = 5125;

// Bytes of bufferView `index` in buffer 0, or an error.
Result<std::pair<const uint8_t*, size_t>> viewBytes(const GltfDocument& doc, const json& index_json) {
  if (!isIndex(index_json)) return Status::error("bufferView is not an index");
  size_t index = index_json.get<size_t>();
  if (!doc.json.contains("bufferViews") || index >= doc.json["bufferViews"].size()) {
    return Status::error("bufferView " + std::to_string(index) + " out of range");
  }
  const json& v = doc.json["bufferViews"][index];
  if (v.value("buffer", size_t(0)) != 0) return Status::error("bufferView " + std::to_string(index) + " not in buffer 0");
  size_t offset = v.value("byteOffset", size_t(0)), length = v.value("byteLength", size_t(0));
  if (offset > doc.bin.size() || length > doc.bin.size() - offset) {
    return Status::error("bufferView " + std::to_string(index) + " past the end of the buffer");
  }
  return std::make_pair(doc.bin.data() + offset, length);
}

size_t getSize(const json& obj, const char* key, const char* what) {
  if (!obj.contains(key) || !isIndex(obj[key])) {
    throw std::runtime_error(std::string(what) + ": missing or bad \"" + key + "\"");
  }
  return obj[key].get<size_t>();
}

// The property stream before compression, with its tail ("tailLength": MEPACK_nodes' node stream
// compressed after it) when it has one: exactly byteLength + tailLength bytes, or an error.
Result<std::vector<uint8_t>> unpackProperties(const GltfDocument& doc, const PropertyDictionary& dictionary) {
  const json& ext = doc.json["asset"]["extensions"][kMepackProperties];
  if (!ext.is_object()) return Status::error("MEPACK_properties: not an object");
  std::string id = ext.value("dictionary", ""), hash = ext.value("dictionaryHash", "");
  if (id != dictionary.id || hash != dictionary.hash) {
    return Status::error("MEPACK_properties: made with dictionary '" + id + "' (" + hash +
                         "), but this decoder has '" + dictionary.id + "' (" + dictionary.hash + ")");
  }
  size_t length = getSize(ext, "byteLength", "MEPACK_properties");
  if (ext.contains("tailLength") && !isIndex(ext["tailLength"])) return Status::error("MEPACK_properties: bad \"tailLength\"");
  size_t tail = ext.contains("tailLength") ? ext["tailLength"].get<size_t>() : 0;
  Result<std::pair<const uint8_t*, size_t>> bytes = viewBytes(doc, ext.value("bufferView", json()));
  if (!bytes.ok()) return Status::error("MEPACK_properties: " + bytes.error());
  if (ext.contains("compression") && !ext["compression"].is_string()) {
    return Status::error("MEPACK_properties: \"compression\" is not a string");
  }
  Result<std::vector<uint8_t>> raw =
      unpackPropertyBytes(bytes.value().first, bytes.value().second, length, ext.value("compression", "deflate"),
                          ext.value("presetDictionary", false), dictionary, tail);
  if (!raw.ok()) return Status::error("MEPACK_properties: " + raw.error());
  return raw;
}

// Inflates and decodes the property stream and removes the extension; the records are put into
// the nodes by restoreProperties after compactDocument, which then does not walk (and remap the
// "bufferView" keys of) hundreds of kilobytes of restored extras. `unpacked`: the stream as
// unpackProperties gave it already (the node stream needed it first), or empty.
Status decodeProperties(GltfDocument& doc, const PropertyDictionary& dictionary, DecodeStats& stats,
                        std::vector<PropertyRecord>& records, bool& derive_names, std::vector<uint8_t> unpacked) {
  json& ext = doc.json["asset"]["extensions"][kMepackProperties];
  if (unpacked.empty()) {
    Result<std::vector<uint8_t>> r = unpackProperties(doc, dictionary);
    if (!r.ok()) return r.status();
    unpacked = r.take();
  }
  const size_t length = getSize(ext, "byteLength", "MEPACK_properties");
  Result<std::vector<PropertyRecord>> decoded = decodePropertyRecords(unpacked.data(), length, dictionary);
  if (!decoded.ok()) return Status::error("MEPACK_properties: " + decoded.error());
  records = decoded.take();
  size_t node_count = doc.json.contains("nodes") ? doc.json["nodes"].size() : 0;
  for (const PropertyRecord& r : records) {
    if (r.target > 0 && r.target - 1 >= node_count) {
      return Status::error("MEPACK_properties: record for node " + std::to_string(r.target - 1) + " of " +
                           std::to_string(node_count));
    }
  }
  derive_names = ext.value("nodeNames", std::string()) == "classId";
  if (!derive_names && ext.contains("nodeNames")) return Status::error("MEPACK_properties: unknown nodeNames rule");
  stats.property_records = records.size();
  doc.json["asset"]["extensions"].erase(kMepackProperties);
  if (doc.json["asset"]["extensions"].empty()) doc.json["asset"].erase("extensions");
  return Status();
}

void restoreProperties(GltfDocument& doc, std::vector<PropertyRecord>& records, bool derive_names) {
  // "nodeNames": "classId": a node without a name whose record has mepack.class and mepack.id
  // was named "<class> <id>" (docs/extensions/MEPACK_properties.md).
  for (PropertyRecord& r : records) {
    if (r.target == 0) {
      doc.json["asset"]["extras"] = std::move(r.value);
      continue;
    }
    json& node = doc.json["nodes"][r.target - 1];
    std::string name;
    if (derive_names && !node.contains("name") && derivedNodeName(r.value, name)) node["name"] = name;
    node["extras"] = std::move(r.value);
  }
}

// MEPACK_nodes (docs/extensions/MEPACK_nodes.md): the node table back into nodes and the scene.
Status expandNodeTable(json& doc) {
  const char* what = "MEPACK_nodes";
  json table = doc["extensions"][kMepackNodes];
  doc["extensions"].erase(kMepackNodes);
  if (doc["extensions"].empty()) doc.erase("extensions");
  auto fail = [&](const std::string& message) { return Status::error(std::string(what) + ": " + message); };
  if (!table.is_object()) return fail("not an object");
  if (doc.contains("nodes") || doc.contains("scenes")) return fail("the document has nodes or scenes as well");
  const size_t n = getSize(table, "count", what);
  if (table.contains("meshes")) MEPACK_RETURN_IF_ERROR(expandMeshTable(doc, table["meshes"]));
  const size_t mesh_count = doc.contains("meshes") && doc["meshes"].is_array() ? doc["meshes"].size() : 0;
  auto column = [&](const json& owner, const char* key, size_t size) -> const json* {
    if (!owner.contains(key) || !owner[key].is_array() || owner[key].size() != size) return nullptr;
    return &owner[key];
  };
  const json* mesh = column(table, "mesh", n);
  const json* basis_index = column(table, "basisIndex", n);
  const json* translation = column(table, "translation", 3);
  if (!mesh || !basis_index || !translation) return fail("\"mesh\", \"basisIndex\" or \"translation\" missing or not " + std::to_string(n) + " long");
  for (const json& axis : *translation) {
    if (!axis.is_array() || axis.size() != n) return fail("\"translation\" is not 3 arrays of " + std::to_string(n));
  }
  const json* name = table.contains("name") ? column(table, "name", n) : nullptr;
  if (table.contains("name") && !name) return fail("\"name\" is not " + std::to_string(n) + " long");
  if (!table.contains("basis") || !table["basis"].is_array()) return fail("\"basis\" missing");
  const json& basis = table["basis"];
  auto finite = [](const json& v) { return v.is_number() && std::isfinite(v.get<double>()); };
  for (const json& b : basis) {
    if (!b.is_array() || b.size() != 9 || !std::all_of(b.begin(), b.end(), finite)) return fail("a basis is not 9 numbers");
  }
  // "meshName" (the node stream's form carries it): the meshes' names.
  if (table.contains("meshName")) {
    const json* mesh_name = column(table, "meshName", mesh_count);
    if (!mesh_name) return fail("\"meshName\" is not " + std::to_string(mesh_count) + " long");
    for (size_t k = 0; k < mesh_count; ++k) {
      const json& v = (*mesh_name)[k];
      if (v.is_null()) continue;
      json& target = doc["meshes"][k];
      if (!v.is_string() || !target.is_object() || target.contains("name")) {
        return fail("mesh " + std::to_string(k) + ": name is not a string or the mesh has one");
      }
      target["name"] = v;
    }
  }
  const json identity = json::array({1, 0, 0, 0, 1, 0, 0, 0, 1});
  json nodes = json::array(), roots = json::array();
  for (size_t i = 0; i < n; ++i) {
    json node = json::object();
    const json& m = (*mesh)[i];
    if (!m.is_number_integer() || m.get<int64_t>() < -1 || m.get<int64_t>() >= int64_t(mesh_count)) {
      return fail("node " + std::to_string(i) + ": mesh out of range");
    }
    if (m.get<int64_t>() >= 0) node["mesh"] = m;
    if (name && !(*name)[i].is_null()) {
      if (!(*name)[i].is_string()) return fail("node " + std::to_string(i) + ": name is not a string");
      node["name"] = (*name)[i];
    }
    const json& bi = (*basis_index)[i];
    if (!isIndex(bi) || bi.get<size_t>() >= basis.size()) return fail("node " + std::to_string(i) + ": basisIndex out of range");
    const json& b = basis[bi.get<size_t>()];
    bool moved = false;
    for (size_t a = 0; a < 3; ++a) {
      if (!finite((*translation)[a][i])) return fail("node " + std::to_string(i) + ": translation is not a number");
      moved = moved || (*translation)[a][i].get<double>() != 0;
    }
    if (moved || b != identity) {
      json matrix = json::array();
      for (size_t c = 0; c < 3; ++c) {
        for (size_t r = 0; r < 3; ++r) matrix.push_back(b[c * 3 + r]);
        matrix.push_back(0);
      }
      for (size_t a = 0; a < 3; ++a) matrix.push_back((*translation)[a][i]);
      matrix.push_back(1);
      node["matrix"] = std::move(matrix);
    }
    nodes.push_back(std::move(node));
    roots.push_back(i);
  }
  doc["nodes"] = std::move(nodes);
  doc["scenes"] = n ? json::array({{{"nodes", std::move(roots)}}}) : json::array({json::object()});
  doc["scene"] = 0;
  return Status();
}

// MEPACK_nodes in its binary form ({"count", "bufferView", "byteLength", "compression"?}): the
// stream back into the JSON table, which expandNodeTable then checks and expands like any other.
// With {"count", "compression": "properties"} the stream is the tail of MEPACK_properties' stream;
// `property_bytes` then receives that whole unpacked stream (decodeProperties reuses it).
Status expandNodeStream(GltfDocument& doc, const PropertyDictionary& dictionary, std::vector<uint8_t>* property_bytes) {
  json& table = doc.json["extensions"][kMepackNodes];
  if (table.is_object() && table.value("compression", json()) == "properties") {
    if (table.contains("bufferView") || table.contains("byteLength")) {
      return Status::error("MEPACK_nodes: a node stream after the properties has no bufferView or byteLength");
    }
    const size_t count = getSize(table, "count", "MEPACK_nodes");
    const json* asset = doc.json.contains("asset") && doc.json["asset"].is_object() ? &doc.json["asset"] : nullptr;
    if (!asset || !asset->contains("extensions") || !(*asset)["extensions"].is_object() ||
        !(*asset)["extensions"].contains(kMepackProperties)) {
      return Status::error("MEPACK_nodes: node stream after the properties, but no MEPACK_properties");
    }
    const json& ext = (*asset)["extensions"][kMepackProperties];
    if (!ext.is_object() || !ext.contains("tailLength")) return Status::error("MEPACK_nodes: MEPACK_properties has no tailLength");
    Result<std::vector<uint8_t>> unpacked = unpackProperties(doc, dictionary);
    if (!unpacked.ok()) return Status::error("MEPACK_nodes: " + unpacked.error());
    const size_t length = getSize(ext, "byteLength", "MEPACK_properties");
    Result<json> decoded = decodeNodeStream(unpacked.value().data() + length, unpacked.value().size() - length, count);
    if (!decoded.ok()) return decoded.status();
    table = decoded.take();
    if (property_bytes) *property_bytes = unpacked.take();
    return Status();
  }
  if (!table.is_object() || !table.contains("bufferView")) return Status();
  const char* what = "MEPACK_nodes";
  const size_t count = getSize(table, "count", what), length = getSize(table, "byteLength", what);
  if (length > kMaxInflatedBytes) return Status::error("MEPACK_nodes: node stream above 1 GiB");
  const json compression = table.value("compression", json("none"));
  if (compression != "none" && compression != "zlib" && compression != "lzma") {
    return Status::error("MEPACK_nodes: unknown compression");
  }
  Result<std::pair<const uint8_t*, size_t>> bytes = viewBytes(doc, table["bufferView"]);
  if (!bytes.ok()) return Status::error("MEPACK_nodes: " + bytes.error());
  const uint8_t* data = bytes.value().first;
  size_t size = bytes.value().second;
  std::vector<uint8_t> raw;
  if (compression != "none") {
    Result<std::vector<uint8_t>> r = compression == "lzma" ? unlzmaBytes(data, size, length) : inflateBytes(data, size, length);
    if (!r.ok()) return Status::error("MEPACK_nodes: " + r.error());
    raw = r.take();
    data = raw.data();
    size = raw.size();
  } else if (size != length) {
    return Status::error("MEPACK_nodes: byteLength is not the bufferView's length");
  }
  Result<json> decoded = decodeNodeStream(data, size, count);
  if (!decoded.ok()) return decoded.status();
  table = decoded.take();
  return Status();
}

// The stream table of MEPACK_mesh_compression (root extensions object): every primitive's
// extension object gets its location (bufferView, blockLength, byteOffset, byteLength) back.
Status expandStreamTable(json& doc) {
  const char* what = "MEPACK_mesh_compression";
  // The table's members ("blocks", "streams") are taken out of the root object; its other
  // members (the block "compression") stay for the block decoder.
  const json* table = nullptr;
  json root_table;
  if (doc.contains("extensions") && doc["extensions"].is_object() && doc["extensions"].contains(kMepackMeshCompression)) {
    json& root = doc["extensions"][kMepackMeshCompression];
    if (!root.is_object()) return Status::error(std::string(what) + ": root object is not an object");
    if (root.contains("blocks") || root.contains("streams")) {
      root_table = json::object();
      for (const char* key : {"blocks", "streams"}) {
        if (root.contains(key)) root_table[key] = std::move(root[key]);
        root.erase(key);
      }
      table = &root_table;
      if (root.empty()) {
        doc["extensions"].erase(kMepackMeshCompression);
        if (doc["extensions"].empty()) doc.erase("extensions");
      }
    }
  }
  struct Location {
    size_t view, block_length, offset, length;
  };
  std::vector<Location> streams;
  // Part-major blocks (no stream lengths): per block its view, length, stream count and first
  // stream; a primitive's stream is found in its block when that is decoded (decodePrimitive).
  // Kept per block, not per stream, so that memory stays bounded by the JSON.
  struct PartMajorBlock {
    size_t view, block_length, count, first;
  };
  std::vector<PartMajorBlock> part_major;
  size_t stream_count = 0;
  if (table) {
    // Without "streams" (session 8) every block states its length and its streams state theirs.
    const bool self_delimited = table->is_object() && !table->contains("streams");
    if (!table->is_object() || !table->contains("blocks") || !(*table)["blocks"].is_array() ||
        (!self_delimited && !(*table)["streams"].is_array())) {
      return Status::error(std::string(what) + ": stream table without \"blocks\" and \"streams\"");
    }
    const json lengths = self_delimited ? json::array() : (*table)["streams"];
    size_t next = 0;
    for (const json& block : (*table)["blocks"]) {
      if (!block.is_object()) return Status::error(std::string(what) + ": a block is not an object");
      size_t view = getSize(block, "bufferView", what), count = getSize(block, "streams", what);
      if (self_delimited) {
        if (!block.contains("byteLength")) return Status::error(std::string(what) + ": a block without \"byteLength\" and no stream lengths");
        const size_t length = getSize(block, "byteLength", what);
        if (length > kMaxInflatedBytes) return Status::error(std::string(what) + ": stream length bad or block above 1 GiB");
        if (count > length) return Status::error(std::string(what) + ": more streams than bytes in a block");
        part_major.push_back({view, length, count, stream_count});
        stream_count += count;
        continue;
      }
      if (block.contains("byteLength")) return Status::error(std::string(what) + ": a block length besides the stream lengths");
      if (count > lengths.size() - next) return Status::error(std::string(what) + ": blocks hold more streams than the table");
      size_t total = 0;
      for (size_t k = next; k < next + count; ++k) {
        if (!isIndex(lengths[k]) || lengths[k].get<size_t>() > kMaxInflatedBytes - total) {
          return Status::error(std::string(what) + ": stream length bad or block above 1 GiB");
        }
        total += lengths[k].get<size_t>();
      }
      for (size_t k = next, offset = 0; k < next + count; ++k) {
        streams.push_back({view, total, offset, lengths[k].get<size_t>()});
        offset += lengths[k].get<size_t>();
      }
      next += count;
    }
    if (next != lengths.size()) return Status::error(std::string(what) + ": streams outside every block");
    if (!self_delimited) stream_count = streams.size();
  }
  size_t implicit = 0;
  if (!doc.contains("meshes")) return Status();
  for (json& mesh : doc["meshes"]) {
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
    for (json& prim : mesh["primitives"]) {
      if (!prim.is_object() || !prim.contains("extensions") || !prim["extensions"].is_object() ||
          !prim["extensions"].contains(kMepackMeshCompression)) {
        continue;
      }
      json& ext = prim["extensions"][kMepackMeshCompression];
      if (!ext.is_object()) return Status::error(std::string(what) + ": extension is not an object");
      if (ext.contains("bufferView")) continue;  // the location is in the primitive (older files, fallback mode)
      if (!table) return Status::error(std::string(what) + ": primitive without a stream and no stream table");
      size_t k = ext.contains("stream") ? getSize(ext, "stream", what) : implicit++;
      if (k >= stream_count) return Status::error(std::string(what) + ": stream " + std::to_string(k) + " not in the table");
      if (!part_major.empty()) {
        const PartMajorBlock* b = &part_major.front();
        while (k >= b->first + b->count) ++b;  // k < stream_count: some block holds it
        ext = {{"bufferView", b->view}, {"blockLength", b->block_length}, {"blockStreams", b->count}, {"blockStream", k - b->first}};
        continue;
      }
      const Location& l = streams[k];
      ext = {{"bufferView", l.view}, {"blockLength", l.block_length}, {"byteOffset", l.offset}, {"byteLength", l.length}};
    }
  }
  return Status();
}

// lzma: the document's blocks are LZMA (formats/lzma_stream.h), else zlib.
// walked: per bufferView, the stream locations found in a block without stream lengths.
Status decodePrimitive(GltfDocument& doc, json& prim, std::map<size_t, std::vector<uint8_t>>& blocks,
                       std::map<size_t, std::vector<std::pair<size_t, size_t>>>& walked, bool lzma) {
  const json ext = prim["extensions"][kMepackMeshCompression];
  const char* what = "MEPACK_mesh_compression";
  size_t view = getSize(ext, "bufferView", what);
  size_t block_length = getSize(ext, "blockLength", what);
  // Without stream lengths (expandStreamTable): the stream's index among the block's streams.
  const bool in_block = ext.contains("blockStream");
  size_t offset = in_block ? 0 : getSize(ext, "byteOffset", what), length = in_block ? 0 : getSize(ext, "byteLength", what);
  auto it = blocks.find(view);
  if (it == blocks.end()) {
    Result<std::pair<const uint8_t*, size_t>> bytes = viewBytes(doc, ext["bufferView"]);
    if (!bytes.ok()) return Status::error(std::string(what) + ": " + bytes.error());
    Result<std::vector<uint8_t>> block = lzma
                                             ? unlzmaBytes(bytes.value().first, bytes.value().second, block_length)
                                             : inflateBytes(bytes.value().first, bytes.value().second, block_length);
    if (!block.ok()) return Status::error(std::string(what) + ": " + block.error());
    it = blocks.emplace(view, block.take()).first;
  }
  const std::vector<uint8_t>& block = it->second;
  if (block.size() != block_length) return Status::error(std::string(what) + ": primitives disagree on blockLength");
  if (in_block) {
    const size_t count = getSize(ext, "blockStreams", what), k = getSize(ext, "blockStream", what);
    auto w = walked.find(view);
    if (w == walked.end()) {
      // A part-major block (formats/mesh_block_layout.h): its streams put back together once.
      std::vector<uint8_t> streams;
      std::vector<std::pair<size_t, size_t>> locations;
      if (Status st = streamsOfPartMajorBlock(block.data(), block.size(), count, streams, locations); !st.ok()) {
        return Status::error(std::string(what) + ": " + st.message());
      }
      it->second.swap(streams);
      w = walked.emplace(view, std::move(locations)).first;
    }
    if (k >= w->second.size() || w->second.size() != count) return Status::error(std::string(what) + ": blocks disagree on their streams");
    offset = w->second[k].first;
    length = w->second[k].second;
  }
  if (offset > block.size() || length > block.size() - offset) {
    return Status::error(std::string(what) + ": stream past the end of its block");
  }
  Result<Primitive> decoded = decodeMeshStream(block.data() + offset, length);
  if (!decoded.ok()) return Status::error(std::string(what) + ": " + decoded.error());
  const Primitive& d = decoded.value();

  // The primitive's accessors must describe exactly what the stream holds.
  json& attributes = prim["attributes"];
  if (!attributes.is_object()) return Status::error(std::string(what) + ": primitive without attributes");
  auto checkAttribute = [&](const char* name, bool present, const char* type) -> Status {
    if (!present) {
      return attributes.contains(name) ? Status::error(std::string(what) + ": " + name + " not in the stream") : Status();
    }
    // Required mode leaves out the NORMAL accessor of a stream with normals: the decoder adds it.
    if (std::string(name) == "NORMAL" && !attributes.contains(name)) return Status();
    if (!attributes.contains(name) || !isIndex(attributes[name])) {
      return Status::error(std::string(what) + ": stream has " + name + " but the primitive does not");
    }
    size_t a = attributes[name].get<size_t>();
    if (!doc.json.contains("accessors") || a >= doc.json["accessors"].size()) return Status::error(std::string(what) + ": accessor out of range");
    const json& acc = doc.json["accessors"][a];
    if (acc.value("count", size_t(0)) != d.vertexCount() || acc.value("type", "") != type ||
        acc.value("componentType", 0) != kFloat) {
      return Status::error(std::string(what) + ": accessor of " + name + " does not match the stream");
    }
    return Status();
  };
  MEPACK_RETURN_IF_ERROR(checkAttribute("POSITION", true, "VEC3"));
  MEPACK_RETURN_IF_ERROR(checkAttribute("NORMAL", !d.normals.empty(), "VEC3"));
  MEPACK_RETURN_IF_ERROR(checkAttribute("TEXCOORD_0", !d.uvs.empty(), "VEC2"));
  MEPACK_RETURN_IF_ERROR(checkAttribute("COLOR_0", !d.colors.empty(), "VEC4"));
  for (const auto& item : attributes.items()) {
    const std::string& k = item.key();
    if (k != "POSITION" && k != "NORMAL" && k != "TEXCOORD_0" && k != "COLOR_0") {
      return Status::error(std::string(what) + ": attribute " + k + " cannot come from the stream");
    }
  }
  int index_type = kUnsignedInt;
  if (prim.contains("indices")) {
    size_t a = getSize(prim, "indices", what);
    if (!doc.json.contains("accessors") || a >= doc.json["accessors"].size()) return Status::error(std::string(what) + ": accessor out of range");
    const json& acc = doc.json["accessors"][a];
    if (acc.value("count", size_t(0)) != d.indices.size()) return Status::error(std::string(what) + ": index count does not match the stream");
    index_type = acc.value("componentType", kUnsignedInt);
    if (index_type != kUnsignedByte && index_type != kUnsignedShort && index_type != kUnsignedInt) index_type = kUnsignedInt;
    if (index_type == kUnsignedByte && d.vertexCount() > 255) index_type = kUnsignedInt;
    if (index_type == kUnsignedShort && d.vertexCount() > 65535) index_type = kUnsignedInt;
  } else if (d.indices.size() != d.vertexCount()) {
    return Status::error(std::string(what) + ": non-indexed primitive but the stream is indexed");
  }

  // Plain data in new views and accessors; the old ones are dropped by compactDocument.
  auto addFloat = [&](const std::vector<float>& data, const char* type, bool bounds) {
    json acc = {{"bufferView", appendBufferView(doc, data.data(), data.size() * 4, 34962)},
                {"componentType", kFloat}, {"count", d.vertexCount()}, {"type", type}};
    if (bounds) {
      std::vector<double> lo(3, 0), hi(3, 0);
      for (size_t v = 0; v < d.vertexCount(); ++v) {
        for (int a = 0; a < 3; ++a) {
          double x = data[v * 3 + a];
          if (v == 0 || x < lo[a]) lo[a] = x;
          if (v == 0 || x > hi[a]) hi[a] = x;
        }
      }
      acc["min"] = lo;
      acc["max"] = hi;
    }
    return appendAccessor(doc, std::move(acc));
  };
  attributes["POSITION"] = addFloat(d.positions, "VEC3", true);
  if (!d.normals.empty()) attributes["NORMAL"] = addFloat(d.normals, "VEC3", false);
  if (!d.uvs.empty()) attributes["TEXCOORD_0"] = addFloat(d.uvs, "VEC2", false);
  if (!d.colors.empty()) attributes["COLOR_0"] = addFloat(d.colors, "VEC4", false);
  if (prim.contains("indices")) {
    int view_index;
    if (index_type == kUnsignedInt) {
      view_index = appendBufferView(doc, d.indices.data(), d.indices.size() * 4, 34963);
    } else if (index_type == kUnsignedShort) {
      std::vector<uint16_t> small(d.indices.begin(), d.indices.end());
      view_index = appendBufferView(doc, small.data(), small.size() * 2, 34963);
    } else {
      std::vector<uint8_t> small(d.indices.begin(), d.indices.end());
      view_index = appendBufferView(doc, small.data(), small.size(), 34963);
    }
    prim["indices"] = appendAccessor(doc, {{"bufferView", view_index}, {"componentType", index_type},
                                           {"count", d.indices.size()}, {"type", "SCALAR"}});
  }
  prim["extensions"].erase(kMepackMeshCompression);
  if (prim["extensions"].empty()) prim.erase("extensions");
  return Status();
}

}  // namespace

namespace {

Status expandTables(GltfDocument& doc, const PropertyDictionary& dictionary, std::vector<uint8_t>* property_bytes) {
  if (doc.json.contains("extensions") && doc.json["extensions"].is_object() &&
      doc.json["extensions"].contains(kMepackNodes)) {
    MEPACK_RETURN_IF_ERROR(expandNodeStream(doc, dictionary, property_bytes));
    MEPACK_RETURN_IF_ERROR(expandNodeTable(doc.json));
    removeExtensionUsed(doc, kMepackNodes);
  }
  return expandStreamTable(doc.json);
}

}  // namespace

Status expandMepackTables(GltfDocument& doc, const PropertyDictionary& dictionary) {
  try {
    return expandTables(doc, dictionary, nullptr);
  } catch (const std::exception& e) {
    return Status::error(std::string("malformed glTF: ") + e.what());
  }
}

bool usesMepack(const GltfDocument& doc) {
  const json used = doc.json.value("extensionsUsed", json::array());
  for (const json& name : used) {
    if (name == kMepackMeshCompression || name == kMepackProperties || name == kMepackNodes) return true;
  }
  return false;
}

Status decodeMepack(GltfDocument& doc, DecodeStats* stats_out, const PropertyDictionary& dictionary) {
  DecodeStats stats;
  try {
    // The document-level tables first: property records refer to the nodes.
    std::vector<uint8_t> property_bytes;
    MEPACK_RETURN_IF_ERROR(expandTables(doc, dictionary, &property_bytes));
    std::vector<PropertyRecord> records;
    bool derive_names = false;
    if (doc.json.contains("asset") && doc.json["asset"].is_object() && doc.json["asset"].contains("extensions") &&
        doc.json["asset"]["extensions"].contains(kMepackProperties)) {
      MEPACK_RETURN_IF_ERROR(decodeProperties(doc, dictionary, stats, records, derive_names, std::move(property_bytes)));
    }
    std::map<size_t, std::vector<uint8_t>> blocks;
    std::map<size_t, std::vector<std::pair<size_t, size_t>>> walked;
    // The root's MEPACK_mesh_compression object names the block compression of the document:
    // "compression": "lzma", else zlib.
    bool lzma = false;
    if (doc.json.contains("extensions") && doc.json["extensions"].is_object() &&
        doc.json["extensions"].contains(kMepackMeshCompression)) {
      const json& root = doc.json["extensions"][kMepackMeshCompression];
      const json compression = root.is_object() ? root.value("compression", json("zlib")) : json();
      if (compression != "zlib" && compression != "lzma") {
        return Status::error("MEPACK_mesh_compression: unknown block compression");
      }
      lzma = compression == "lzma";
      doc.json["extensions"].erase(kMepackMeshCompression);
      if (doc.json["extensions"].empty()) doc.json.erase("extensions");
    }
    if (doc.json.contains("meshes")) {
      for (json& mesh : doc.json["meshes"]) {
        if (!mesh.is_object() || !mesh.contains("primitives")) continue;
        for (json& prim : mesh["primitives"]) {
          if (!prim.is_object() || !prim.contains("extensions") || !prim["extensions"].contains(kMepackMeshCompression)) continue;
          MEPACK_RETURN_IF_ERROR(decodePrimitive(doc, prim, blocks, walked, lzma));
          ++stats.primitives;
        }
      }
    }
    removeExtensionUsed(doc, kMepackMeshCompression);
    removeExtensionUsed(doc, kMepackProperties);
    removeExtensionUsed(doc, kMepackNodes);
    compactDocument(doc);
    restoreProperties(doc, records, derive_names);
  } catch (const std::exception& e) {
    return Status::error(std::string("malformed glTF: ") + e.what());
  }
  if (stats_out) *stats_out = stats;
  return Status();
}

Status decodeFile(const std::string& path, const std::string& out_path, DecodeStats* stats) {
  Result<GltfDocument> doc = readGltfDocument(path);
  if (!doc.ok()) return doc.status();
  Status s = decodeMepack(doc.value(), stats);
  if (!s.ok()) return Status::error(path + ": " + s.message());
  return writeGltfDocument(doc.value(), out_path);
}

}  // namespace mepack
