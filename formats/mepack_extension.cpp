#include "formats/mepack_extension.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "formats/lzma_stream.h"
#include "formats/mepack_extension_meshes.h"
#include "formats/mepack_extension_nodes.h"
#include "formats/mesh_block_layout.h"
#include "formats/zlib_stream.h"

namespace mepack {

using nlohmann::json;

namespace {

// The last bytes of the block that a candidate stream is compressed after, to judge what it adds
// to the LZMA block (32 KiB: the whole block of most building models).
constexpr size_t kTriangleOrderContext = 32 * 1024;

// Encoder only (docs/codecs.md, session 8): the traversal's start decides which gate predicts
// which vertex, and on the pipeline's simplified, irregular meshes some starts predict better and
// repeat earlier streams' residuals more. Tries options.triangle_order_tries triangle order
// variants (MeshStreamOptions::triangle_order_variant) and keeps the one whose LZMA after the
// current block's last kTriangleOrderContext bytes is shortest (ties: the lower variant); a
// candidate equal to a stream already in the current block is taken at once (it costs nothing).
// Without LZMA blocks, or with one try, the input order.
std::vector<uint8_t> encodeBestTriangleOrder(const Primitive& p, MeshStreamOptions options, bool lzma_blocks,
                                             const std::vector<std::vector<uint8_t>>& blocks,
                                             const std::map<std::string, std::pair<size_t, size_t>>& stored_at,
                                             MeshStreamStats* stats) {
  const int tries = std::max(1, std::min(kTriangleOrderVariants, options.triangle_order_tries));
  options.triangle_order_variant = 0;
  std::vector<uint8_t> best = encodeMeshStream(p, options, stats);
  if (!lzma_blocks || tries == 1 || p.indices.size() < 6) return best;
  auto inCurrentBlock = [&](const std::vector<uint8_t>& s) {
    auto it = stored_at.find(std::string(s.begin(), s.end()));
    return it != stored_at.end() && it->second.first + 1 == blocks.size();
  };
  if (inCurrentBlock(best)) return best;
  std::vector<uint8_t> context;
  if (!blocks.empty()) {
    const std::vector<uint8_t>& block = blocks.back();
    context.assign(block.end() - std::ptrdiff_t(std::min(block.size(), kTriangleOrderContext)), block.end());
  }
  const size_t context_size = context.size();
  auto cost = [&](const std::vector<uint8_t>& s) {
    context.resize(context_size);
    context.insert(context.end(), s.begin(), s.end());
    return lzmaBytes(context.data(), context.size()).size();
  };
  size_t best_cost = cost(best);
  for (int k = 1; k < tries; ++k) {
    options.triangle_order_variant = k;
    MeshStreamStats candidate_stats;
    std::vector<uint8_t> candidate = encodeMeshStream(p, options, &candidate_stats);
    const bool free = inCurrentBlock(candidate);
    const size_t c = free ? 0 : cost(candidate);
    if (c < best_cost) {
      best_cost = c;
      best.swap(candidate);
      if (stats) *stats = candidate_stats;
    }
    if (free) break;
  }
  return best;
}

constexpr int kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;

struct EncodedPrimitive {
  json* primitive = nullptr;
  size_t block = 0;
  size_t offset = 0;
  size_t length = 0;
  size_t stored = 0;  // index of its stream among the streams stored in the blocks (stream table)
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

// The JSON number of a compact value: integral values as integers ("1", not "1.0").
json compactNumber(double x) {
  if (std::isfinite(x) && x == std::floor(x) && std::fabs(x) < 9007199254740992.0) return json(int64_t(x));
  return json(x);
}

double snapUnit(double x) {
  for (double target : {0.0, 1.0, -1.0}) {
    if (std::fabs(x - target) <= kTransformSnap) return target;
  }
  return x;
}

// A node transform member in compact form: float32 values in their shortest text, entries near
// 0 or +-1 snapped (translations only towards 0).
void compactTransform(json& node, const char* key) {
  if (!node.is_object() || !node.contains(key) || !node[key].is_array()) return;
  json& values = node[key];
  const bool matrix = std::string(key) == "matrix", translation = std::string(key) == "translation";
  for (size_t i = 0; i < values.size(); ++i) {
    if (!values[i].is_number()) continue;
    double x = shortFloat(values[i].get<double>());
    const bool offset = translation || (matrix && i >= 12 && i < 15);
    x = offset ? (std::fabs(x) <= kTransformSnap ? 0.0 : x) : snapUnit(x);
    values[i] = compactNumber(x);
  }
}

// The node table (docs/extensions/MEPACK_nodes.md): possible when every node is an object with
// only a string name, a mesh index and a 16-number matrix whose last row is 0 0 0 1, the single
// scene lists exactly the nodes 0..N-1 in order, and nothing else refers to nodes.
// The shortest decimal within delta of x (delta 0: x itself): fewer digits for the node stream
// and the JSON. x itself is the float32 shortest text already (compactTransform).
double shortDecimalWithin(double x, double delta) {
  if (!(delta > 0) || !std::isfinite(x)) return x;
  char text[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(text, sizeof text, "%.*e", precision - 1, x);
    const double d = std::strtod(text, nullptr);
    if (std::fabs(d - x) <= delta) return d == 0 ? 0.0 : d;  // never -0
  }
  return x;
}

bool writeNodeTable(json& doc, double translation_delta, double* max_move) {
  if (!doc.contains("nodes") || !doc["nodes"].is_array() || doc["nodes"].empty()) return false;
  for (const char* key : {"skins", "animations", "cameras"}) {
    if (doc.contains(key)) return false;
  }
  if (doc.contains("extensions") && doc["extensions"].contains(kMepackNodes)) return false;
  const json& nodes = doc["nodes"];
  const size_t n = nodes.size();
  if (!doc.contains("scenes") || !doc["scenes"].is_array() || doc["scenes"].size() != 1) return false;
  const json& scene = doc["scenes"][0];
  if (!scene.is_object() || scene.size() != 1 || !scene.contains("nodes") || !scene["nodes"].is_array() ||
      scene["nodes"].size() != n) {
    return false;
  }
  for (size_t i = 0; i < n; ++i) {
    if (!scene["nodes"][i].is_number_integer() || scene["nodes"][i].get<int64_t>() != int64_t(i)) return false;
  }
  if (doc.contains("scene") && !(doc["scene"].is_number_integer() && doc["scene"].get<int64_t>() == 0)) return false;
  for (const json& node : nodes) {
    if (!node.is_object()) return false;
    for (const auto& item : node.items()) {
      const std::string& k = item.key();
      const json& v = item.value();
      if (k == "name" && v.is_string()) continue;
      if (k == "mesh" && isIndex(v)) continue;
      if (k == "matrix" && v.is_array() && v.size() == 16) {
        for (const json& x : v)
          if (!x.is_number() || !std::isfinite(x.get<double>())) return false;
        if (v[3].get<double>() != 0 || v[7].get<double>() != 0 || v[11].get<double>() != 0 || v[15].get<double>() != 1)
          return false;
        continue;
      }
      return false;
    }
  }
  json mesh = json::array(), name = json::array(), basis = json::array(), basis_index = json::array();
  json translation = json::array({json::array(), json::array(), json::array()});
  std::map<std::string, size_t> basis_of;  // the basis' JSON text -> index (first-use order)
  bool any_name = false;
  for (const json& node : nodes) {
    mesh.push_back(node.contains("mesh") ? json(node["mesh"]) : json(-1));
    name.push_back(node.contains("name") ? json(node["name"]) : json(nullptr));
    any_name = any_name || node.contains("name");
    json b = json::array({1, 0, 0, 0, 1, 0, 0, 0, 1});
    json t = json::array({0, 0, 0});
    if (node.contains("matrix")) {
      const json& m = node["matrix"];
      double moved = 0;
      for (size_t c = 0; c < 3; ++c) {
        for (size_t r = 0; r < 3; ++r) b[c * 3 + r] = m[c * 4 + r];
        const double x = m[12 + c].get<double>(), y = shortDecimalWithin(x, translation_delta);
        t[c] = y == x ? m[12 + c] : compactNumber(y);
        moved += (y - x) * (y - x);
      }
      *max_move = std::max(*max_move, std::sqrt(moved));
    }
    auto [it, added] = basis_of.emplace(b.dump(), basis.size());
    if (added) basis.push_back(std::move(b));
    basis_index.push_back(it->second);
    for (size_t a = 0; a < 3; ++a) translation[a].push_back(t[a]);
  }
  json table = {{"count", n}, {"mesh", std::move(mesh)}, {"basis", std::move(basis)},
                {"basisIndex", std::move(basis_index)}, {"translation", std::move(translation)}};
  if (any_name) table["name"] = std::move(name);
  doc["extensions"][kMepackNodes] = std::move(table);
  doc.erase("nodes");
  doc.erase("scenes");
  doc.erase("scene");
  return true;
}

// The node table's binary form (formats/mepack_extension_nodes.h): the stream and its smallest
// form of its own (stored as it is, deflated or LZMA-compressed). The document loses the mesh
// names (and, with the mesh table, its meshes and accessors), which the stream carries; the caller
// stores the stream (storeNodeStream, or after the property stream). Empty stream: the JSON
// table stays.
struct NodeStream {
  std::vector<uint8_t> raw;
  std::vector<uint8_t> stored;  // the smallest form alone
  const char* compression = nullptr;  // of `stored`: nullptr (as it is), "zlib" or "lzma"
};
NodeStream makeNodeStream(GltfDocument& doc, int deflate_level, bool lzma, bool mesh_table) {
  json& table = doc.json["extensions"][kMepackNodes];
  // The meshes' names join the string table (they repeat the node names and each other): the
  // "meshName" column, one entry per mesh, and the meshes lose their "name".
  bool mesh_names = false;
  if (doc.json.contains("meshes") && doc.json["meshes"].is_array()) {
    json column = json::array();
    bool all_objects = true;
    for (const json& mesh : doc.json["meshes"]) {
      all_objects = all_objects && mesh.is_object();
      const bool named = mesh.is_object() && mesh.contains("name") && mesh["name"].is_string();
      mesh_names = mesh_names || named;
      column.push_back(named ? mesh["name"] : json(nullptr));
    }
    mesh_names = mesh_names && all_objects;
    if (mesh_names) table["meshName"] = std::move(column);
  }
  // The meshes and their accessors as the "meshes" column (formats/mepack_extension_meshes.h),
  // judged without their names, which the meshName column carries.
  json meshes = nullptr;
  if (mesh_table) {
    json unnamed = doc.json;
    unnamed.erase("extensions");  // the node table itself, not needed to judge the meshes
    if (mesh_names) {
      for (json& mesh : unnamed["meshes"]) mesh.erase("name");
    }
    meshes = meshTableOf(unnamed);
    if (!meshes.is_null()) table["meshes"] = meshes;
  }
  NodeStream out;
  std::vector<uint8_t> stream = encodeNodeStream(table);
  if (stream.empty() && !meshes.is_null()) {  // without the mesh table, as before
    table.erase("meshes");
    meshes = nullptr;
    stream = encodeNodeStream(table);
  }
  if (stream.empty()) {
    table.erase("meshName");
    return out;
  }
  if (mesh_names) {
    for (json& mesh : doc.json["meshes"]) mesh.erase("name");
  }
  if (!meshes.is_null()) {
    doc.json.erase("meshes");
    doc.json.erase("accessors");
  }
  out.stored = stream;
  std::vector<uint8_t> z = deflateBytes(stream.data(), stream.size(), deflate_level);
  if (!z.empty() && z.size() < out.stored.size()) {
    out.stored = std::move(z);
    out.compression = "zlib";
  }
  if (lzma) {
    std::vector<uint8_t> l = lzmaBytes(stream.data(), stream.size());
    if (!l.empty() && l.size() < out.stored.size()) {
      out.stored = std::move(l);
      out.compression = "lzma";
    }
  }
  out.raw = std::move(stream);
  return out;
}

// The node stream in a bufferView of its own; the JSON table keeps only its count and the
// stream's location. Returns the bytes stored.
size_t storeNodeStream(GltfDocument& doc, const NodeStream& stream) {
  json& table = doc.json["extensions"][kMepackNodes];
  const size_t count = table["count"].get<size_t>();
  table = {{"count", count}, {"bufferView", appendBufferView(doc, stream.stored.data(), stream.stored.size())},
           {"byteLength", stream.raw.size()}};
  if (stream.compression) table["compression"] = stream.compression;
  return stream.stored.size();
}

// About what a bufferView of its own costs in the gzipped JSON ({"buffer":0,"byteLength":..,
// "byteOffset":..} and the node table's "bufferView", "byteLength", "compression"), in bytes: the
// joint form is chosen when it is smaller than the two streams apart plus this.
constexpr size_t kOwnViewJsonBytes = 24;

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
    for (const char* name : {"KHR_draco_mesh_compression", "EXT_meshopt_compression", kMepackMeshCompression,
                             kMepackProperties, kMepackNodes}) {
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
    std::map<std::string, size_t> stored_index;  // stream bytes -> index among the stored streams
    std::vector<std::pair<size_t, size_t>> stored;  // the stored streams in order: (block, length)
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
          std::vector<uint8_t> stream =
              encodeBestTriangleOrder(p, stream_options, options.lzma_blocks, blocks, stored_at, &ms);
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
            e.stored = stored_index[content];
          } else {
            if (blocks.empty() || (!blocks.back().empty() && blocks.back().size() + stream.size() > options.block_bytes)) {
              blocks.emplace_back();
            }
            e.block = blocks.size() - 1;
            e.offset = blocks.back().size();
            stored_at[content] = {e.block, e.offset};
            e.stored = stored_index[content] = stored.size();
            stored.emplace_back(e.block, stream.size());
            blocks.back().insert(blocks.back().end(), stream.begin(), stream.end());
            stats.mesh_bytes_raw += stream.size();
          }
          encoded.push_back(std::move(e));
        }
      }
    }
    // Required mode with the stream table: where every stored stream is of version 5 or 6 (whose
    // headers state their parts' lengths), the blocks are stored part-major
    // (formats/mesh_block_layout.h) and the table lists no stream lengths.
    bool part_major = options.compact_json && !options.fallback && options.self_delimited_streams && !blocks.empty();
    std::vector<std::vector<uint8_t>> part_major_blocks;
    for (size_t b = 0, k = 0; part_major && b < blocks.size(); ++b) {
      std::vector<size_t> lengths;
      for (; k < stored.size() && stored[k].first == b; ++k) lengths.push_back(stored[k].second);
      Result<std::vector<uint8_t>> rearranged = partMajorBlock(blocks[b], lengths);
      part_major = rearranged.ok();
      if (part_major) part_major_blocks.push_back(rearranged.take());
    }
    if (part_major) blocks.swap(part_major_blocks);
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
    if (lzma) doc.json["extensions"][kMepackMeshCompression]["compression"] = "lzma";
    stats.blocks = blocks.size();
    // Required mode, compact JSON: the document-level stream table instead of one location
    // object per primitive, equal accessors shared, no NORMAL accessors (the decoder adds them).
    const bool compact = options.compact_json && !options.fallback;
    std::map<std::string, int> accessor_of;  // accessor JSON text -> index (compact mode)
    // New accessors: without data (required mode) or with the decoded geometry (fallback).
    size_t implicit_streams = 0;  // stream table: streams taken by primitives without "stream"
    for (EncodedPrimitive& e : encoded) {
      json& prim = *e.primitive;
      const Primitive& d = e.decoded;
      auto dataAccessor = [&](json accessor, const void* data, size_t size, int target) {
        if (options.fallback) accessor["bufferView"] = appendBufferView(doc, data, size, target);
        if (compact) {
          auto [it, added] = accessor_of.emplace(accessor.dump(), 0);
          if (!added) {
            ++stats.shared_accessors;
            return it->second;
          }
          it->second = appendAccessor(doc, std::move(accessor));
          return it->second;
        }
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
      if (compact) {
        json lo_json = json::array(), hi_json = json::array();
        for (int a = 0; a < 3; ++a) {  // decoded floats: their shortest text is exact
          lo_json.push_back(compactNumber(shortFloat(lo[size_t(a)])));
          hi_json.push_back(compactNumber(shortFloat(hi[size_t(a)])));
        }
        position["min"] = std::move(lo_json);
        position["max"] = std::move(hi_json);
      } else {
        position["min"] = lo;
        position["max"] = hi;
      }
      attributes["POSITION"] = dataAccessor(position, d.positions.data(), d.positions.size() * 4, 34962);
      if (!d.normals.empty() && !compact) {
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
      if (compact) {
        // Stream k of the table is taken by the k-th primitive (in document order) whose
        // extension object has no "stream": the first user of each stored stream; a primitive
        // whose stream was stored before (the same bytes) names it.
        if (e.stored == implicit_streams) {
          prim["extensions"][kMepackMeshCompression] = json::object();
          ++implicit_streams;
        } else {
          prim["extensions"][kMepackMeshCompression] = {{"stream", e.stored}};
        }
        if (prim.value("mode", 4) == 4) prim.erase("mode");
      } else {
        prim["extensions"][kMepackMeshCompression] = {
            {"bufferView", block_views[e.block]}, {"blockLength", blocks[e.block].size()},
            {"byteOffset", e.offset}, {"byteLength", e.length}};
      }
      ++stats.primitives;
    }
    for (auto& [prim, source] : repeats) {
      const json& coded = *encoded[source].primitive;
      (*prim)["attributes"] = coded["attributes"];
      (*prim)["indices"] = coded["indices"];
      if (compact) {
        (*prim)["extensions"][kMepackMeshCompression] = {{"stream", encoded[source].stored}};
        if (prim->value("mode", 4) == 4) prim->erase("mode");
      } else {
        (*prim)["extensions"][kMepackMeshCompression] = coded["extensions"][kMepackMeshCompression];
      }
      ++stats.primitives;
    }
    if (compact && !encoded.empty()) {
      // The stored streams lie back to back in their blocks, in order (offsets follow).
      json table_blocks = json::array(), lengths = json::array();
      std::vector<size_t> per_block(blocks.size(), 0);
      for (const auto& [block, length] : stored) {
        lengths.push_back(length);
        ++per_block[block];
      }
      // Part-major blocks: their headers give the streams' lengths; the block's is listed instead.
      for (size_t b = 0; b < blocks.size(); ++b) {
        table_blocks.push_back({{"bufferView", block_views[b]}, {"streams", per_block[b]}});
        if (part_major) table_blocks.back()["byteLength"] = blocks[b].size();
      }
      json& root = doc.json["extensions"][kMepackMeshCompression];
      root["blocks"] = std::move(table_blocks);
      if (!part_major) root["streams"] = std::move(lengths);
    }
    if (!encoded.empty()) addExtensionUsed(doc, kMepackMeshCompression, !options.fallback);

    // Properties: node extras (target k + 1) and asset extras (target 0).
    std::vector<PropertyRecord> property_records;
    NodeStream node_stream;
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
      for (const PropertyRecord& r : records) stats.property_json_bytes += r.value.dump().size();
      property_records = std::move(records);  // compressed below, after the node stream
    }
    // Material factors: float32 values in their shortest text (the model holds float32), glTF
    // defaults left out.
    if (options.compact_json && !options.fallback && doc.json.contains("materials") && doc.json["materials"].is_array()) {
      for (json& material : doc.json["materials"]) {
        if (!material.is_object() || !material.contains("pbrMetallicRoughness")) continue;
        json& pbr = material["pbrMetallicRoughness"];
        if (!pbr.is_object()) continue;
        if (pbr.contains("baseColorFactor") && pbr["baseColorFactor"].is_array()) {
          for (json& v : pbr["baseColorFactor"]) {
            if (v.is_number()) v = compactNumber(shortFloat(v.get<double>()));
          }
          if (pbr["baseColorFactor"] == json::array({1, 1, 1, 1})) pbr.erase("baseColorFactor");
        }
        for (const char* key : {"metallicFactor", "roughnessFactor"}) {
          if (!pbr.contains(key) || !pbr[key].is_number()) continue;
          pbr[key] = compactNumber(shortFloat(pbr[key].get<double>()));
          if (pbr[key] == 1) pbr.erase(key);
        }
      }
    }
    // Node transforms as the float32 values a viewer keeps, in their shortest text, snapped.
    if (options.compact_json && !options.fallback && doc.json.contains("nodes")) {
      for (json& node : doc.json["nodes"]) {
        for (const char* key : {"matrix", "translation", "rotation", "scale"}) compactTransform(node, key);
        // A matrix that became the identity is the default.
        if (node.is_object() && node.contains("matrix") &&
            node["matrix"] == json::array({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1})) {
          node.erase("matrix");
        }
      }
      // The per-axis bound of the translations' rounding; a little under tolerance / sqrt(3) so
      // that the rounding of the Euclidean sum cannot take a move over the tolerance.
      const double delta = options.translation_tolerance > 0 ? options.translation_tolerance / std::sqrt(3.0) * (1 - 1e-9) : 0;
      if (options.node_table && writeNodeTable(doc.json, delta, &stats.max_translation_move)) {
        stats.table_nodes = doc.json["extensions"][kMepackNodes]["count"].get<size_t>();
        addExtensionUsed(doc, kMepackNodes, true);
        if (options.node_stream) node_stream = makeNodeStream(doc, options.deflate_level, options.lzma_blocks, options.mesh_table);
      }
    }
    // The property stream, and the node stream either after it (the smaller in all) or alone.
    bool joined = false;
    if (!property_records.empty()) {
      CompressedProperties c = compressPropertyRecords(property_records, dictionary, options.deflate_level,
                                                       options.preset_dictionary, 15, options.lzma_properties);
      if (options.node_stream_in_properties && !node_stream.raw.empty()) {
        CompressedProperties j = compressPropertyRecords(property_records, dictionary, options.deflate_level,
                                                         options.preset_dictionary, 15, options.lzma_properties, node_stream.raw);
        if (j.deflated.size() < c.deflated.size() + node_stream.stored.size() + kOwnViewJsonBytes) {
          c = std::move(j);
          joined = true;
        }
      }
      int view = appendBufferView(doc, c.deflated.data(), c.deflated.size());
      json ext = {{"bufferView", view}, {"byteLength", c.raw_size}, {"dictionary", dictionary.id},
                  {"dictionaryHash", dictionary.hash}};
      if (c.preset) ext["presetDictionary"] = true;
      if (c.lzma) ext["compression"] = "lzma";
      if (joined) ext["tailLength"] = c.tail_size;
      if (stats.derived_node_names) ext["nodeNames"] = "classId";
      doc.json["asset"]["extensions"][kMepackProperties] = ext;
      addExtensionUsed(doc, kMepackProperties, false);
      stats.property_records = property_records.size();
      stats.property_bytes_raw = c.raw_size;
      stats.property_bytes = c.deflated.size();
    }
    if (joined) {
      // MEPACK_nodes: the stream is the tail of the property stream.
      json& table = doc.json["extensions"][kMepackNodes];
      table = {{"count", table["count"].get<size_t>()}, {"compression", "properties"}};
      stats.node_stream_in_properties = true;
    } else if (!node_stream.raw.empty()) {
      stats.node_stream_bytes = storeNodeStream(doc, node_stream);
    }
    compactDocument(doc);
  } catch (const json::exception& e) {
    return Status::error(std::string("malformed glTF JSON: ") + e.what());
  }
  if (stats_out) *stats_out = stats;
  return Status();
}

}  // namespace mepack
