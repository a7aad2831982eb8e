// A glTF 2.0 asset as JSON plus its binary buffers, for the comparison harness.
//
// The harness must read what every contender writes (gltfpack, glTF-Transform, Draco, meshopt,
// mepack) without depending on any one of them, and must be able to rewrite the raw baseline's
// geometry (the Draco and meshopt adapters replace accessors in place so that nodes, names and
// extras stay byte-identical to the baseline). So this is a thin layer over the glTF JSON, not
// a converter to mepack's Model: parse (.glb or .gltf with external or data: URIs), read any
// accessor as floats or integers (strides, normalized integers, sparse), and write a GLB.
//
// Outputs of the contenders are files we did not write: everything is bounds-checked and
// failures come back as a one-line Status.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/result.h"

namespace mepack::compare {

struct GltfAsset {
  nlohmann::json json;
  // One entry per json["buffers"]; empty for buffers without data (meshopt fallback buffers).
  std::vector<std::vector<uint8_t>> buffers;
};

Result<GltfAsset> readGltfAsset(const std::string& path);
Result<GltfAsset> parseGlb(const std::vector<uint8_t>& bytes);

// GLB with one BIN chunk holding buffer 0; the other buffers must be empty (fallback buffers).
std::vector<uint8_t> encodeGlb(const GltfAsset& asset);
Status writeGlb(const GltfAsset& asset, const std::string& path);

// The bytes a bufferView covers (after meshopt decoding when `decoded` holds that view).
struct BufferViewBytes {
  const uint8_t* data = nullptr;
  size_t size = 0;
  size_t stride = 0;  // 0 when tightly packed
};

// Reads accessor `index` as floats (normalized integers mapped to -1..1 / 0..1 per the glTF
// spec; unnormalized integers converted as they are). `out` gets count * components values.
// `view_override` maps bufferView index to replacement bytes (decoded meshopt views); it may be
// null. Sparse accessors are applied.
class AccessorReader {
 public:
  explicit AccessorReader(const GltfAsset& asset) : asset_(asset) {}
  // Replacement contents for bufferView `view` (e.g. meshopt-decoded); the data must outlive us.
  void overrideView(size_t view, std::vector<uint8_t> bytes);

  Status readFloats(size_t accessor, std::vector<float>& out, int& components) const;
  Status readIndices(size_t accessor, std::vector<uint32_t>& out) const;
  Result<BufferViewBytes> view(size_t view) const;

 private:
  const GltfAsset& asset_;
  std::vector<std::pair<size_t, std::vector<uint8_t>>> overrides_;
};

// The member `key` of a JSON object by reference, or a shared empty array when it is absent
// (or `object` is not an object). nlohmann's value(key, default) returns a copy: on the
// accessors or bufferViews array, read once per accessor, that copy made decoding quadratic.
const nlohmann::json& arrayMember(const nlohmann::json& object, const char* key);

// Number of components of an accessor type ("VEC3" -> 3), 0 when unknown.
int accessorComponents(const std::string& type);
// Bytes of a componentType (5120..5126), 0 when unknown.
int componentBytes(int component_type);

// Column-major local matrix of a node (matrix, or T * R * S).
std::array<double, 16> nodeLocalMatrix(const nlohmann::json& node);

}  // namespace mepack::compare
