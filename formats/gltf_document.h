// A glTF document held as JSON plus the bytes of buffer 0, and the helpers the codecs use to
// rewrite one: reading accessors with bounds checks, appending views, dropping what is no
// longer referenced, GLB (de)serialisation. The codecs (MEPACK_*, Draco, meshopt) and
// `mepack decode` transform documents, so they work on any glTF, whoever wrote it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/result.h"

namespace mepack {

// True for a JSON number usable as an index or count (a non-negative integer).
inline bool isIndex(const nlohmann::json& v) {
  return v.is_number_unsigned() || (v.is_number_integer() && v.get<int64_t>() >= 0);
}

struct GltfDocument {
  nlohmann::json json;       // the glTF JSON
  std::vector<uint8_t> bin;  // buffer 0 (the GLB BIN chunk or the .bin file)
};

// Parses a GLB container. Untrusted input: chunk lengths are checked against the file size.
Result<GltfDocument> parseGlb(const uint8_t* data, size_t size);
// Reads .glb, or .gltf with buffer 0 in an external file beside it or a base64 data URI.
Result<GltfDocument> readGltfDocument(const std::string& path);
// GLB bytes of a document (buffers[0].byteLength is set to bin.size()).
std::vector<uint8_t> serializeGlb(GltfDocument& doc);
// Writes .glb, or .gltf + <stem>.bin, atomically.
Status writeGltfDocument(GltfDocument& doc, const std::string& path);

// One accessor read as doubles (component-wise, normalised integers mapped to -1..1 / 0..1).
struct AccessorData {
  size_t count = 0;
  int components = 0;
  int component_type = 0;
  std::vector<double> values;  // count * components
};
Result<AccessorData> readAccessor(const GltfDocument& doc, size_t accessor);

// Appends bytes to buffer 0 (4-byte aligned) as a new bufferView; returns its index.
int appendBufferView(GltfDocument& doc, const void* data, size_t size, int target = 0);
// Adds an accessor object, returns its index.
int appendAccessor(GltfDocument& doc, nlohmann::json accessor);

// Removes accessors and bufferViews nothing refers to any more and repacks buffer 0 (only when
// buffer 0 is the sole buffer). References are looked for in meshes (attributes, indices,
// targets), skins, animations, images, EXT_mesh_gpu_instancing, and every "bufferView" key in
// extensions; "extras" (application data, whatever keys it uses) are never read or changed.
void compactDocument(GltfDocument& doc);

// extensionsUsed / extensionsRequired maintenance.
void addExtensionUsed(GltfDocument& doc, const std::string& name, bool required);
void removeExtensionUsed(GltfDocument& doc, const std::string& name);

}  // namespace mepack
