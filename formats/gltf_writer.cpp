#include "formats/gltf_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "formats/gltf_gpu_instancing.h"
#include "formats/gltf_metadata.h"
#include "pipeline/instance_geometry.h"

namespace mepack {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// GltfBuilder

GltfBuilder::GltfBuilder() {
  doc_ = json::object();
  doc_["asset"] = {{"version", "2.0"}, {"generator", "mepack"}};
}

int GltfBuilder::addBufferView(std::vector<uint8_t> bytes, int target, size_t byte_stride) {
  json view = {{"buffer", 0}, {"byteOffset", 0}, {"byteLength", bytes.size()}};
  if (byte_stride) view["byteStride"] = byte_stride;
  if (target) view["target"] = target;
  doc_["bufferViews"].push_back(std::move(view));
  views_.push_back(std::move(bytes));
  return int(views_.size() - 1);
}

size_t GltfBuilder::appendToSharedView(const std::string& stream, const void* data, size_t size, int target,
                                       size_t byte_stride, int* view, size_t alignment) {
  int index = -1;
  for (const auto& entry : shared_)
    if (entry.first == stream) index = entry.second;
  if (index < 0) {
    index = addBufferView({}, target, byte_stride);
    shared_.emplace_back(stream, index);
  }
  std::vector<uint8_t>& bytes = views_[size_t(index)];
  size_t offset = (bytes.size() + alignment - 1) & ~(alignment - 1);
  bytes.resize(offset + size);
  if (size) std::memcpy(bytes.data() + offset, data, size);
  doc_["bufferViews"][size_t(index)]["byteLength"] = bytes.size();
  if (view) *view = index;
  return offset;
}

int GltfBuilder::addAccessor(int buffer_view, size_t byte_offset, int component_type, size_t count,
                             const std::string& type, bool normalized, const std::vector<double>& min,
                             const std::vector<double>& max) {
  json accessor = {{"componentType", component_type}, {"count", count}, {"type", type}};
  if (buffer_view >= 0) accessor["bufferView"] = buffer_view;
  if (byte_offset) accessor["byteOffset"] = byte_offset;
  if (normalized) accessor["normalized"] = true;
  if (!min.empty()) accessor["min"] = min;
  if (!max.empty()) accessor["max"] = max;
  doc_["accessors"].push_back(std::move(accessor));
  return int(doc_["accessors"].size() - 1);
}

void GltfBuilder::addExtensionUsed(const std::string& name, bool required) {
  auto add = [&](const char* key) {
    json& list = doc_[key];
    if (std::find(list.begin(), list.end(), name) == list.end()) list.push_back(name);
  };
  add("extensionsUsed");
  if (required) add("extensionsRequired");
}

int GltfBuilder::addBuffer(json buffer) {
  // Buffer 0 is ours (the main buffer); make sure it exists before others.
  if (!doc_.contains("buffers")) doc_["buffers"] = json::array({json::object()});
  doc_["buffers"].push_back(std::move(buffer));
  return int(doc_["buffers"].size() - 1);
}

size_t GltfBuilder::appendToMainBuffer(const void* data, size_t size) {
  size_t offset = (main_.size() + 3) & ~size_t(3);
  main_.resize(offset + size);
  if (size) std::memcpy(main_.data() + offset, data, size);
  return offset;
}

Status GltfBuilder::finish(const ViewEncoder& encode_view) {
  finishing_ = true;
  if (!doc_.contains("buffers")) doc_["buffers"] = json::array({json::object()});
  for (size_t i = 0; i < views_.size(); ++i) {
    if (encode_view) MEPACK_RETURN_IF_ERROR(encode_view(*this, int(i)));
    json& view = doc_["bufferViews"][i];
    if (view.value("buffer", 0) != 0) continue;  // moved to another buffer by the hook
    view["byteOffset"] = appendToMainBuffer(views_[i].data(), views_[i].size());
    view["byteLength"] = views_[i].size();
    if (view["byteOffset"] == 0) view.erase("byteOffset");
    std::vector<uint8_t>().swap(views_[i]);  // free as we go: the main buffer holds the bytes now
  }
  main_.resize((main_.size() + 3) & ~size_t(3));
  doc_["buffers"][0]["byteLength"] = main_.size();
  finishing_ = false;
  return Status();
}

// ---------------------------------------------------------------------------------------------
// Default primitive encoder

template <class T>
static const uint8_t* bytesOf(const std::vector<T>& v) {
  return reinterpret_cast<const uint8_t*>(v.data());
}

Status encodePrimitiveDefault(const Primitive& p, GltfBuilder& builder, json& out) {
  const size_t n = p.vertexCount();
  json& attributes = out["attributes"];
  int view = -1;

  Bounds bounds = computeBounds(p);
  size_t offset = builder.appendToSharedView("POSITION", p.positions.data(), p.positions.size() * 4,
                                             gltf::kArrayBuffer, 12, &view);
  attributes["POSITION"] = builder.addAccessor(
      view, offset, gltf::kFloat, n, "VEC3", false, {bounds.min[0], bounds.min[1], bounds.min[2]},
      {bounds.max[0], bounds.max[1], bounds.max[2]});

  if (!p.normals.empty()) {
    // glTF requires unit normals; inputs are not always careful about it.
    std::vector<float> normals(p.normals);
    for (size_t v = 0; v < n; ++v) {
      float* q = &normals[v * 3];
      double len = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2]);
      if (!(len > 1e-12)) {
        q[0] = 0, q[1] = 0, q[2] = 1;
      } else if (std::fabs(len - 1.0) > 1e-6) {
        for (int k = 0; k < 3; ++k) q[k] = float(q[k] / len);
      }
    }
    offset = builder.appendToSharedView("NORMAL", normals.data(), normals.size() * 4, gltf::kArrayBuffer, 12, &view);
    attributes["NORMAL"] = builder.addAccessor(view, offset, gltf::kFloat, n, "VEC3");
  }
  if (!p.uvs.empty()) {
    offset = builder.appendToSharedView("TEXCOORD_0", p.uvs.data(), p.uvs.size() * 4, gltf::kArrayBuffer, 8, &view);
    attributes["TEXCOORD_0"] = builder.addAccessor(view, offset, gltf::kFloat, n, "VEC2");
  }
  if (!p.colors.empty()) {
    // Colours outside 0..1 are invalid glTF; clamp rather than fail.
    std::vector<float> colors(p.colors);
    for (float& c : colors) c = std::min(1.f, std::max(0.f, c));
    offset = builder.appendToSharedView("COLOR_0", colors.data(), colors.size() * 4, gltf::kArrayBuffer, 16, &view);
    attributes["COLOR_0"] = builder.addAccessor(view, offset, gltf::kFloat, n, "VEC4");
  }

  // uint16 indices when they fit; 65535 is the primitive-restart value and not allowed.
  if (n <= 65535) {
    std::vector<uint16_t> small(p.indices.begin(), p.indices.end());
    offset = builder.appendToSharedView("indices", small.data(), small.size() * 2, gltf::kElementArrayBuffer, 0, &view);
    out["indices"] = builder.addAccessor(view, offset, gltf::kUnsignedShort, small.size(), "SCALAR");
  } else {
    offset = builder.appendToSharedView("indices", p.indices.data(), p.indices.size() * 4, gltf::kElementArrayBuffer,
                                        0, &view);
    out["indices"] = builder.addAccessor(view, offset, gltf::kUnsignedInt, p.indices.size(), "SCALAR");
  }
  return Status();
}

// ---------------------------------------------------------------------------------------------
// Document

namespace {

struct Writer {
  const Model& model;
  const WriteOptions& options;
  const GltfWriteHooks& hooks;
  GltfBuilder builder;
  std::vector<int> gltf_mesh;  // Model mesh -> glTF mesh, -1 when not written (unused or empty)

  Writer(const Model& m, const WriteOptions& o, const GltfWriteHooks& h) : model(m), options(o), hooks(h) {}

  void writeMaterials() {
    json& doc = builder.document();
    for (const Material& m : model.materials) {
      json pbr = {{"baseColorFactor", {m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3]}},
                  {"metallicFactor", m.metallic},
                  {"roughnessFactor", m.roughness}};
      json material = {{"pbrMetallicRoughness", std::move(pbr)}};
      if (!m.name.empty()) material["name"] = m.name;
      if (m.base_color[3] < 1.f) material["alphaMode"] = "BLEND";
      if (m.double_sided) material["doubleSided"] = true;
      doc["materials"].push_back(std::move(material));
    }
  }

  // Only meshes that some component (or LOD) uses are written; an unused glTF mesh is a
  // validator warning and dead weight. A primitive with the geometry of one written before (a
  // material variant, pipeline/instance_geometry.h) reuses that one's accessors (and whatever
  // extensions its encoder added) with its own material: the geometry is stored once.
  Status writeMeshes() {
    std::vector<char> used(model.meshes.size(), 0);
    for (const Component& c : model.components) {
      if (c.mesh >= 0 && size_t(c.mesh) < used.size()) used[size_t(c.mesh)] = 1;
      for (int32_t lod : c.lod_meshes)
        if (lod >= 0 && size_t(lod) < used.size()) used[size_t(lod)] = 1;
    }
    gltf_mesh.assign(model.meshes.size(), -1);
    json& doc = builder.document();
    GeometryIndex written;
    std::vector<json> encoded;  // per distinct geometry: the primitive JSON without material and mode
    for (size_t m = 0; m < model.meshes.size(); ++m) {
      if (!used[m]) continue;
      json primitives = json::array();
      for (const Primitive& p : model.meshes[m].primitives) {
        if (p.vertexCount() == 0 || p.indices.empty()) continue;  // glTF accessors need count >= 1
        json primitive = json::object();
        int64_t shared = options.share_geometry ? written.find(p) : -1;
        if (shared >= 0) {
          primitive = encoded[size_t(shared)];
        } else {
          if (hooks.encode_primitive)
            MEPACK_RETURN_IF_ERROR(hooks.encode_primitive(p, builder, primitive));
          else
            MEPACK_RETURN_IF_ERROR(encodePrimitiveDefault(p, builder, primitive));
          if (options.share_geometry) {
            written.add(p, int64_t(encoded.size()));
            encoded.push_back(primitive);
          }
        }
        if (p.material >= 0) primitive["material"] = p.material;
        primitive["mode"] = 4;
        primitives.push_back(std::move(primitive));
      }
      if (primitives.empty()) continue;
      json mesh = {{"primitives", std::move(primitives)}};
      if (!model.meshes[m].name.empty()) mesh["name"] = model.meshes[m].name;
      gltf_mesh[m] = int(doc["meshes"].size());
      doc["meshes"].push_back(std::move(mesh));
    }
    return Status();
  }

  static void setMatrix(json& node, const Transform& t) {
    if (!isIdentity(t, 0.0)) node["matrix"] = t;
  }

  // One node per component, in component order.
  // EXT_mesh_gpu_instancing (-mi, formats/gltf_gpu_instancing.h): components sharing a mesh in
  // groups of at least options.min_instances become one node carrying the extension's
  // TRANSLATION/ROTATION/SCALE accessors, with the group's metadata in that node's extras (one
  // entry per instance). The rest keeps this one-node-per-component path.
  Status writeNodes(std::vector<int>& roots, std::vector<int>& component_nodes) {
    json& doc = builder.document();
    GpuInstanceGroups instancing = planGpuInstancing(model, options);  // empty unless -mi
    component_nodes.assign(model.components.size(), -1);
    for (size_t c = 0; c < model.components.size(); ++c) {
      const Component& comp = model.components[c];
      if (int32_t g = instancing.group_of[c]; g >= 0 && gltf_mesh[size_t(comp.mesh)] >= 0) {
        const std::vector<uint32_t>& group = instancing.groups[size_t(g)];
        if (group.front() != c) continue;  // written with the group's first component
        json node = json::object();
        MEPACK_RETURN_IF_ERROR(writeGpuInstancedNode(model, group, gltf_mesh[size_t(comp.mesh)], builder, node));
        roots.push_back(int(doc["nodes"].size()));
        doc["nodes"].push_back(std::move(node));
        continue;
      }
      json node = json::object();
      if (!comp.name.empty()) node["name"] = comp.name;
      setMatrix(node, comp.transform);
      int mesh = comp.mesh >= 0 && size_t(comp.mesh) < gltf_mesh.size() ? gltf_mesh[size_t(comp.mesh)] : -1;
      if (mesh >= 0) node["mesh"] = mesh;
      json extras = componentExtras(comp);
      if (!extras.empty()) node["extras"][kMepackExtrasKey] = std::move(extras);
      if (hooks.on_node) MEPACK_RETURN_IF_ERROR(hooks.on_node(model, c, builder, node));
      component_nodes[c] = int(doc["nodes"].size());
      roots.push_back(int(doc["nodes"].size()));
      doc["nodes"].push_back(std::move(node));
    }
    return Status();
  }

  // MSFT_lod: each component with lod_meshes gets extra nodes (same transform, coarser mesh)
  // that are not scene roots; the component's node lists them, finest first.
  void writeLods(const std::vector<int>& component_nodes) {
    json& doc = builder.document();
    bool any = false;
    for (size_t c = 0; c < model.components.size(); ++c) {
      const Component& comp = model.components[c];
      if (comp.lod_meshes.empty()) continue;
      json ids = json::array();
      for (int32_t lod : comp.lod_meshes) {
        int mesh = lod >= 0 && size_t(lod) < gltf_mesh.size() ? gltf_mesh[size_t(lod)] : -1;
        if (mesh < 0) continue;
        json node = {{"mesh", mesh}};
        if (!comp.name.empty()) node["name"] = comp.name + " LOD" + std::to_string(ids.size() + 1);
        setMatrix(node, comp.transform);
        ids.push_back(doc["nodes"].size());
        doc["nodes"].push_back(std::move(node));
      }
      if (ids.empty()) continue;
      doc["nodes"][size_t(component_nodes[c])]["extensions"]["MSFT_lod"] = {{"ids", std::move(ids)}};
      any = true;
    }
    if (any) builder.addExtensionUsed("MSFT_lod");
  }

  Status run() {
    json& doc = builder.document();
    writeMaterials();
    MEPACK_RETURN_IF_ERROR(writeMeshes());
    std::vector<int> roots, component_nodes;
    MEPACK_RETURN_IF_ERROR(writeNodes(roots, component_nodes));
    writeLods(component_nodes);
    doc["scene"] = 0;
    // glTF forbids empty arrays: an empty model gets a scene without a "nodes" member.
    doc["scenes"] = roots.empty() ? json::array({json::object()}) : json::array({json{{"nodes", roots}}});
    if (!model.properties.empty()) doc["asset"]["extras"][kMepackExtrasKey]["properties"] = propertiesToJson(model.properties);
    if (hooks.on_document) MEPACK_RETURN_IF_ERROR(hooks.on_document(model, builder));
    return builder.finish(hooks.encode_buffer_view);
  }
};

std::string base64(const std::vector<uint8_t>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    uint32_t v = uint32_t(bytes[i]) << 16 | uint32_t(bytes[i + 1]) << 8 | bytes[i + 2];
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (k * 6)) & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace

Result<GltfDocument> buildGltfDocument(const Model& model, const WriteOptions& options, const GltfWriteHooks& hooks,
                                       const std::string& bin_uri, bool embed) {
  Writer writer(model, options, hooks);
  MEPACK_RETURN_IF_ERROR(writer.run());
  GltfDocument out;
  out.json = std::move(writer.builder.document());
  out.bin = writer.builder.takeMainBuffer();
  json& doc = out.json;
  json& buffer0 = doc["buffers"][0];
  if (out.bin.empty() && doc["buffers"].size() == 1) {
    doc.erase("buffers");  // nothing to store: a buffer must have byteLength >= 1
  } else if (embed) {
    buffer0["uri"] = "data:application/octet-stream;base64," + base64(out.bin);
    std::vector<uint8_t>().swap(out.bin);
  } else if (!bin_uri.empty()) {
    buffer0["uri"] = bin_uri;
  }
  if (doc.contains("bufferViews") && doc["bufferViews"].empty()) doc.erase("bufferViews");
  return out;
}

Result<GltfOutput> buildGltf(const Model& model, const WriteOptions& options, const GltfWriteHooks& hooks,
                             const std::string& bin_uri, bool embed) {
  Result<GltfDocument> built = buildGltfDocument(model, options, hooks, bin_uri, embed);
  if (!built.ok()) return built.status();
  GltfDocument& document = built.value();
  GltfOutput out;
  out.json = document.json.dump(options.pretty_json ? 2 : -1);
  json().swap(document.json);  // free the tree before the caller writes the file
  out.bin = std::move(document.bin);
  return out;
}

std::vector<uint8_t> glbHeader(size_t json_size, size_t bin_size) {
  auto put32 = [](std::vector<uint8_t>& v, uint32_t x) {
    for (int k = 0; k < 4; ++k) v.push_back(uint8_t(x >> (8 * k)));
  };
  size_t json_padded = (json_size + 3) & ~size_t(3);
  size_t bin_padded = (bin_size + 3) & ~size_t(3);
  std::vector<uint8_t> header;
  put32(header, 0x46546C67);  // "glTF"
  put32(header, 2);
  put32(header, uint32_t(12 + 8 + json_padded + (bin_size ? 8 + bin_padded : 0)));
  put32(header, uint32_t(json_padded));
  put32(header, 0x4E4F534A);  // "JSON"
  return header;
}

Status writeGltf(const Model& model, const std::string& path, const WriteOptions& options,
                 const GltfWriteHooks& hooks) {
  const std::string ext = fileExtension(path);
  if (ext == ".glb") {
    Result<GltfOutput> built = buildGltf(model, options, hooks, "", false);
    if (!built.ok()) return built.status();
    const GltfOutput& out = built.value();
    size_t json_padded = (out.json.size() + 3) & ~size_t(3);
    size_t bin_padded = (out.bin.size() + 3) & ~size_t(3);
    if (12 + 8 + json_padded + 8 + bin_padded > 0xFFFFFFFFull)
      return Status::error("model too large for GLB (4 GiB limit); write .gltf instead");
    std::vector<uint8_t> header = glbHeader(out.json.size(), out.bin.size());
    static const char kSpaces[4] = {' ', ' ', ' ', ' '};
    static const uint8_t kZeros[4] = {0, 0, 0, 0};
    std::vector<uint8_t> bin_header;
    for (uint32_t x : {uint32_t(bin_padded), uint32_t(0x004E4942)})  // "BIN\0"
      for (int k = 0; k < 4; ++k) bin_header.push_back(uint8_t(x >> (8 * k)));
    std::vector<ByteSpan> parts = {{header.data(), header.size()},
                                   {out.json.data(), out.json.size()},
                                   {kSpaces, json_padded - out.json.size()}};
    if (!out.bin.empty()) {
      parts.push_back({bin_header.data(), bin_header.size()});
      parts.push_back({out.bin.data(), out.bin.size()});
      parts.push_back({kZeros, bin_padded - out.bin.size()});
    }
    return writeFileAtomically(path, parts);
  }
  if (ext == ".gltf") {
    std::filesystem::path p(path);
    std::string bin_name = p.stem().string() + ".bin";
    Result<GltfOutput> built = buildGltf(model, options, hooks, bin_name, options.embed_buffers);
    if (!built.ok()) return built.status();
    const GltfOutput& out = built.value();
    if (!options.embed_buffers && !out.bin.empty()) {
      std::string bin_path = (p.parent_path() / bin_name).string();
      MEPACK_RETURN_IF_ERROR(writeFileAtomically(bin_path, out.bin.data(), out.bin.size()));
    }
    return writeFileAtomically(path, out.json.data(), out.json.size());
  }
  return Status::error("cannot write '" + ext + "' files as glTF (use .gltf or .glb)");
}

}  // namespace mepack
