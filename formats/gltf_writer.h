// glTF 2.0 writer: Model -> .gltf (external or embedded .bin) or .glb.
//
// Layout of what we write (docs/architecture.md has the long form):
//   - one node per component, all roots of the default scene, in component order; the node has
//     the component's name, its transform as `matrix` (omitted when identity) and, when the
//     component has geometry, the glTF mesh of its Model mesh. Components sharing a Model mesh
//     share one glTF mesh (that *is* instancing). A component without geometry is a node
//     without a mesh, so its metadata survives.
//   - with WriteOptions::share_geometry (optimize's default), primitives whose geometry equals
//     an earlier written one's bit for bit (material variants of the instancing stage,
//     pipeline/instance_geometry.h) reference that one's accessors with their own material:
//     each geometry is stored once. The encode_primitive hook is called once per distinct geometry.
//   - the component's metadata in node.extras.mepack (see kMepackExtrasKey below);
//     model-level properties in asset.extras.mepack.properties.
//   - materials as pbrMetallicRoughness; alpha < 1 -> alphaMode BLEND; doubleSided kept.
//   - geometry in buffer 0 (the GLB BIN chunk or the .bin file): by default float32
//     POSITION/NORMAL/TEXCOORD_0/COLOR_0 and uint16/uint32 indices, each attribute kind packed
//     into one shared, 4-byte-aligned bufferView (as gltfpack does), POSITION with min/max.
//
// Why not tinygltf's writer: it copies every buffer twice, always writes a data URI or a file
// itself (no atomic write), and has no way to express a buffer without data (the fallback
// buffer of EXT_meshopt_compression). We build the JSON with nlohmann::json (the library
// tinygltf itself uses) and check every output with the Khronos validator in the tests; the
// reader goes through tinygltf.
//
// Extension points (for the codecs, instance and simplify stages):
//   - GltfWriteHooks::encode_primitive replaces how one primitive's geometry is written
//     (KHR_mesh_quantization, KHR_draco_mesh_compression, MEPACK_mesh_compression). It gets the
//     Primitive, the GltfBuilder (addBufferView / appendToSharedView / addAccessor /
//     addExtensionUsed) and the primitive's JSON object, and must fill "attributes" and
//     "indices" (and "extensions" as it likes). encodePrimitiveDefault() is the plain encoder;
//     a codec can call it and then post-process.
//   - GltfWriteHooks::encode_buffer_view is called once per bufferView while buffer 0 is laid
//     out (EXT_meshopt_compression works at this level): it may replace the view's bytes,
//     add view extensions, or move the view onto a fallback buffer (addBuffer) after putting
//     compressed bytes into buffer 0 with appendToMainBuffer().
//   - GltfWriteHooks::on_node / on_document add node-level and asset-level extensions
//     (MEPACK_properties).
//   - EXT_mesh_gpu_instancing (WriteOptions::gpu_instancing) replaces writeNodes() for groups
//     of components sharing a mesh; see the marked spot in gltf_writer.cpp.
//   - MSFT_lod: Component::lod_meshes are written as extra nodes referenced from the
//     component's node through MSFT_lod, see writeLods() in gltf_writer.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/gltf_document.h"
#include "formats/model_io.h"
#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

// Key of our metadata in node.extras and asset.extras. The node layout is
//   "extras": {"mepack": {"id": "...", "class": "IfcPipeSegment", "predefinedType": "...",
//     "objectType": "...", "typeName": "...", "storey": "...", "systems": ["..."],
//     "properties": [{"set": "Pset_X", "name": "NominalDiameter", "value": "0.05",
//                     "unit": "m", "type": "real"}, ...]}}
// Empty strings and empty lists are omitted; "unit" is omitted when empty and "type" when it is
// "string" (the other types are "real", "integer", "boolean"). Properties keep their order.
constexpr const char* kMepackExtrasKey = "mepack";

// glTF constants used by the writer and its hooks.
namespace gltf {
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;
constexpr int kByte = 5120;
constexpr int kUnsignedByte = 5121;
constexpr int kShort = 5122;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;
}  // namespace gltf

// Accumulates the JSON document and the bytes of buffer 0 while a model is written.
// BufferView bytes are kept apart until finish(), so views can be shared, re-encoded by
// GltfWriteHooks::encode_buffer_view and laid out 4-byte aligned in one pass.
class GltfBuilder {
 public:
  GltfBuilder();

  nlohmann::json& document() { return doc_; }

  // A new bufferView on buffer 0 holding `bytes`; target is gltf::kArrayBuffer,
  // gltf::kElementArrayBuffer or 0 (none); byte_stride 0 means tightly packed / not written.
  int addBufferView(std::vector<uint8_t> bytes, int target, size_t byte_stride = 0);

  // Appends `size` bytes to the shared bufferView named `stream` (created on first use with
  // this target and stride) and returns the byte offset of the appended data inside that view,
  // aligned to `alignment` (a power of two <= 16). *view receives the view's index.
  size_t appendToSharedView(const std::string& stream, const void* data, size_t size, int target,
                            size_t byte_stride, int* view, size_t alignment = 4);

  // An accessor; min/max may be empty (written only when non-empty). Returns its index.
  int addAccessor(int buffer_view, size_t byte_offset, int component_type, size_t count, const std::string& type,
                  bool normalized = false, const std::vector<double>& min = {}, const std::vector<double>& max = {});

  // Declares an extension in extensionsUsed (and extensionsRequired when required).
  void addExtensionUsed(const std::string& name, bool required = false);

  // A buffer without data in this file (e.g. the EXT_meshopt_compression fallback buffer);
  // `json` is the buffer object ({"byteLength": n, "extensions": ...}). Returns its index.
  int addBuffer(nlohmann::json json);

  // For encode_buffer_view hooks: appends bytes to buffer 0 now (4-byte aligned) and returns
  // their offset. Only valid during finish().
  size_t appendToMainBuffer(const void* data, size_t size);

  // Views, for hooks: JSON and pending bytes of view i.
  size_t viewCount() const { return views_.size(); }
  nlohmann::json& viewJson(int view) { return doc_["bufferViews"][size_t(view)]; }
  std::vector<uint8_t>& viewBytes(int view) { return views_[size_t(view)]; }

  // Lays out all views into buffer 0 (calling `encode_view` on each first, when set) and
  // writes buffers[0]. After this, mainBuffer() is the BIN chunk / .bin file content.
  using ViewEncoder = std::function<Status(GltfBuilder&, int view)>;
  Status finish(const ViewEncoder& encode_view);
  const std::vector<uint8_t>& mainBuffer() const { return main_; }
  // Moves the main buffer out (after finish()); the builder's buffer is empty afterwards.
  std::vector<uint8_t> takeMainBuffer() { return std::move(main_); }

 private:
  nlohmann::json doc_;
  std::vector<std::vector<uint8_t>> views_;
  std::vector<std::pair<std::string, int>> shared_;  // stream name -> view (few entries)
  std::vector<uint8_t> main_;
  bool finishing_ = false;
};

// Writes one primitive's geometry the plain way (float32 attributes, uint16 indices when
// every index fits, else uint32) into `primitive_json` ("attributes", "indices"). Normals are
// renormalized (zero normals become +Z) because the glTF spec requires unit normals.
Status encodePrimitiveDefault(const Primitive& primitive, GltfBuilder& builder, nlohmann::json& primitive_json);

struct GltfWriteHooks {
  // Writes a primitive's geometry; encodePrimitiveDefault when empty.
  std::function<Status(const Primitive&, GltfBuilder&, nlohmann::json& primitive_json)> encode_primitive;
  // Re-encodes bufferView `view` while buffer 0 is laid out (EXT_meshopt_compression).
  GltfBuilder::ViewEncoder encode_buffer_view;
  // Called for each component's node after the writer filled it (extras, mesh, matrix).
  std::function<Status(const Model&, size_t component, GltfBuilder&, nlohmann::json& node)> on_node;
  // Called once before buffers are laid out: asset-level extensions (MEPACK_properties).
  std::function<Status(const Model&, GltfBuilder&)> on_document;
};

// What a write produces: the JSON text and the bytes of buffer 0.
struct GltfOutput {
  std::string json;
  std::vector<uint8_t> bin;
};

// Builds the glTF document of `model`. When bin_uri is non-empty buffer 0 gets that uri
// (external .bin); when embed is true buffer 0 becomes a base64 data URI inside the JSON;
// otherwise buffer 0 has no uri (the GLB BIN chunk).
Result<GltfOutput> buildGltf(const Model& model, const WriteOptions& options, const GltfWriteHooks& hooks,
                             const std::string& bin_uri, bool embed);

// The same document as buildGltf, as a JSON tree plus buffer 0, for callers that rewrite it
// (formats/output_encoding.h): they skip printing and re-parsing the JSON, which at station scale
// (100,000 nodes with their properties) took longer than everything else the writer does.
Result<GltfDocument> buildGltfDocument(const Model& model, const WriteOptions& options, const GltfWriteHooks& hooks,
                                       const std::string& bin_uri, bool embed);

// Writes `model` to path: .glb -> binary glTF; .gltf -> JSON with an external <stem>.bin beside
// it (or an embedded buffer when options.embed_buffers). Files are written atomically.
Status writeGltf(const Model& model, const std::string& path, const WriteOptions& options,
                 const GltfWriteHooks& hooks = {});

// The GLB container around a JSON text and a BIN chunk (both padded to 4 bytes).
std::vector<uint8_t> glbHeader(size_t json_size, size_t bin_size);

}  // namespace mepack
