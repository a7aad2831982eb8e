#include "formats/mepack_extension_meshes.h"

#include <map>
#include <string>
#include <tuple>

#include "formats/gltf_document.h"
#include "formats/mepack_extension.h"

namespace mepack {

using nlohmann::json;

namespace {

constexpr int kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;
// A geometry stream holds fewer than 2^32 vertices and indices.
constexpr uint64_t kCountLimit = uint64_t(1) << 32;

// The index type the encoder gives a primitive of `vertices` vertices (encodeMepack).
int indexTypeFor(uint64_t vertices) { return vertices <= 65535 ? kUnsignedShort : kUnsignedInt; }

bool onlyKeys(const json& object, std::initializer_list<const char*> keys) {
  if (!object.is_object()) return false;
  for (const auto& item : object.items()) {
    bool known = false;
    for (const char* k : keys) known = known || item.key() == k;
    if (!known) return false;
  }
  return true;
}

// The accessor `index` of doc when it is one without data of the given type, else null.
const json* dataless(const json& doc, const json& index, int component_type, const char* type) {
  if (!isIndex(index) || !doc.contains("accessors") || index.get<size_t>() >= doc["accessors"].size()) return nullptr;
  const json& a = doc["accessors"][index.get<size_t>()];
  if (!onlyKeys(a, {"componentType", "count", "type", "min", "max"}) || !isIndex(a.value("count", json())) ||
      a.value("componentType", 0) != component_type || a.value("type", "") != type) {
    return nullptr;
  }
  return &a;
}

}  // namespace

json meshTableOf(const json& doc) {
  if (!doc.contains("meshes") || !doc["meshes"].is_array() || doc["meshes"].empty()) return nullptr;
  for (const char* key : {"skins", "animations", "nodes"}) {
    if (doc.contains(key)) return nullptr;  // other users of accessors or meshes
  }
  const size_t materials = doc.contains("materials") && doc["materials"].is_array() ? doc["materials"].size() : 0;
  json column = json::array();
  for (const json& mesh : doc["meshes"]) {
    if (!onlyKeys(mesh, {"primitives"}) || !mesh.contains("primitives") || !mesh["primitives"].is_array()) return nullptr;
    json rows = json::array();
    for (const json& prim : mesh["primitives"]) {
      if (!onlyKeys(prim, {"attributes", "indices", "material", "extensions"}) || !prim.contains("attributes") ||
          !onlyKeys(prim["attributes"], {"POSITION", "TEXCOORD_0", "COLOR_0"}) || !prim.contains("extensions") ||
          !onlyKeys(prim["extensions"], {kMepackMeshCompression}) || !prim["extensions"].contains(kMepackMeshCompression)) {
        return nullptr;
      }
      const json& ext = prim["extensions"][kMepackMeshCompression];
      if (!onlyKeys(ext, {"stream"}) || (ext.contains("stream") && !isIndex(ext["stream"]))) return nullptr;
      const json& attributes = prim["attributes"];
      const json* position = attributes.contains("POSITION") ? dataless(doc, attributes["POSITION"], kFloat, "VEC3") : nullptr;
      if (!position) return nullptr;
      const uint64_t vertices = (*position)["count"].get<uint64_t>();
      if (vertices >= kCountLimit) return nullptr;
      json row = {{"vertices", vertices}};
      for (const auto& [name, key, type] : {std::tuple{"TEXCOORD_0", "texcoord", "VEC2"}, std::tuple{"COLOR_0", "color", "VEC4"}}) {
        if (!attributes.contains(name)) continue;
        const json* a = dataless(doc, attributes[name], kFloat, type);
        if (!a || (*a)["count"].get<uint64_t>() != vertices) return nullptr;
        row[key] = true;
      }
      if (prim.contains("indices")) {
        const json* a = dataless(doc, prim["indices"], indexTypeFor(vertices), "SCALAR");
        if (!a || a->contains("min") || a->contains("max") || (*a)["count"].get<uint64_t>() >= kCountLimit) return nullptr;
        row["indices"] = (*a)["count"];
      }
      if (prim.contains("material")) {
        if (!isIndex(prim["material"]) || prim["material"].get<size_t>() >= materials) return nullptr;
        row["material"] = prim["material"];
      }
      if (ext.contains("stream")) row["stream"] = ext["stream"];
      rows.push_back(std::move(row));
    }
    column.push_back(std::move(rows));
  }
  return column;
}

Status expandMeshTable(json& doc, const json& column) {
  auto fail = [](const std::string& message) { return Status::error("MEPACK_nodes: " + message); };
  if (!column.is_array()) return fail("\"meshes\" is not an array");
  if (doc.contains("meshes") || doc.contains("accessors")) return fail("the document has meshes or accessors as well");
  const size_t materials = doc.contains("materials") && doc["materials"].is_array() ? doc["materials"].size() : 0;
  auto count = [](const json& v) { return isIndex(v) && v.get<uint64_t>() < kCountLimit; };
  json meshes = json::array(), accessors = json::array();
  // Primitives of one stream (a geometry stored once) share their accessors, as the encoder's do.
  std::map<std::string, json> accessors_of;  // stream and counts -> the primitive's attributes and indices
  uint64_t implicit = 0;                      // the stream table's next stream (rows without "stream")
  for (size_t m = 0; m < column.size(); ++m) {
    const json& rows = column[m];
    const std::string where = "mesh " + std::to_string(m);
    if (!rows.is_array()) return fail(where + " is not an array of primitives");
    json primitives = json::array();
    for (const json& row : rows) {
      if (!onlyKeys(row, {"vertices", "indices", "material", "stream", "texcoord", "color"}) || !row.contains("vertices") ||
          !count(row["vertices"])) {
        return fail(where + ": a primitive without a vertex count below 2^32");
      }
      for (const char* key : {"texcoord", "color"}) {
        if (row.contains(key) && row[key] != true) return fail(where + ": \"" + key + "\" is not true");
      }
      if (row.contains("indices") && !count(row["indices"])) return fail(where + ": index count not below 2^32");
      if (row.contains("material") && (!isIndex(row["material"]) || row["material"].get<size_t>() >= materials)) {
        return fail(where + ": material out of range");
      }
      if (row.contains("stream") && !isIndex(row["stream"])) return fail(where + ": \"stream\" is not an index");
      const uint64_t vertices = row["vertices"].get<uint64_t>();
      const uint64_t stream = row.contains("stream") ? row["stream"].get<uint64_t>() : implicit++;
      const std::string key = std::to_string(stream) + "|" + std::to_string(vertices) + "|" +
                              (row.contains("indices") ? std::to_string(row["indices"].get<uint64_t>()) : "-") + "|" +
                              (row.contains("texcoord") ? "t" : "") + (row.contains("color") ? "c" : "");
      auto shared = accessors_of.find(key);
      if (shared == accessors_of.end()) {
        json members = json::object();
        auto accessor = [&](json a) {
          accessors.push_back(std::move(a));
          return accessors.size() - 1;
        };
        members["attributes"]["POSITION"] = accessor({{"componentType", kFloat}, {"count", vertices}, {"type", "VEC3"}});
        if (row.contains("texcoord")) members["attributes"]["TEXCOORD_0"] = accessor({{"componentType", kFloat}, {"count", vertices}, {"type", "VEC2"}});
        if (row.contains("color")) members["attributes"]["COLOR_0"] = accessor({{"componentType", kFloat}, {"count", vertices}, {"type", "VEC4"}});
        if (row.contains("indices")) {
          members["indices"] = accessor({{"componentType", indexTypeFor(vertices)}, {"count", row["indices"]}, {"type", "SCALAR"}});
        }
        shared = accessors_of.emplace(key, std::move(members)).first;
      }
      json prim = shared->second;
      if (row.contains("material")) prim["material"] = row["material"];
      json ext = json::object();
      if (row.contains("stream")) ext["stream"] = row["stream"];
      prim["extensions"][kMepackMeshCompression] = std::move(ext);
      primitives.push_back(std::move(prim));
    }
    meshes.push_back({{"primitives", std::move(primitives)}});
  }
  if (!meshes.empty()) doc["meshes"] = std::move(meshes);  // glTF: arrays have at least one item
  if (!accessors.empty()) doc["accessors"] = std::move(accessors);
  return Status();
}

}  // namespace mepack
