// Decodes any contender's glTF output back to geometry the harness can measure.
//
// The path, chosen so that no contender's own reader judges its own output:
//   1. parse the GLB/.gltf (compare/gltf_asset.h);
//   2. decode EXT_meshopt_compression bufferViews with libmeshoptimizer 0.18
//      (meshopt_decodeVertexBuffer / IndexBuffer / IndexSequence, then the OCTAHEDRAL,
//      QUATERNION and EXPONENTIAL filters) and KHR_draco_mesh_compression primitives with
//      libdraco 1.5.5 (draco::Decoder);
//   3. read every primitive's POSITION, NORMAL and indices as floats (KHR_mesh_quantization's
//      normalized integers are mapped per the glTF spec);
//   4. walk the default scene's node hierarchy, expanding EXT_mesh_gpu_instancing, and emit
//      one world-space triangle soup.
// Steps 1-3 are what a viewer does before upload and are what "decode time" measures.
// Extensions this cannot decode (MEPACK_*) make it fail with a message naming them; the mepack
// adapter first decodes those with mepack's own decoder.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "compare/gltf_asset.h"
#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack::compare {

// Decoded geometry of one glTF primitive in its mesh's local frame.
struct LocalPrimitive {
  std::vector<float> positions;
  std::vector<float> normals;  // empty when the primitive has none
  std::vector<uint32_t> indices;
};

struct DecodedGeometry {
  // primitives[mesh][primitive]
  std::vector<std::vector<LocalPrimitive>> meshes;
  // EXT_mesh_gpu_instancing matrices per node index (read with the same meshopt-decoded views,
  // once per file rather than once per instanced node).
  std::map<size_t, std::vector<std::array<double, 16>>> node_instances;
  std::vector<std::string> warnings;
};

// Steps 2-3: decompress and read every mesh. Fails on unsupported required extensions.
Result<DecodedGeometry> decodeGeometry(const GltfAsset& asset);

struct SceneCounts {
  size_t nodes = 0;             // all nodes in the file
  size_t unique_meshes = 0;     // meshes referenced from the scene
  size_t draw_calls = 0;        // primitives drawn: per mesh node, or once per instanced node
  size_t stored_triangles = 0;  // triangles of the referenced meshes, each mesh once
  size_t drawn_triangles = 0;   // triangles in the world (instances expanded)
  size_t instanced_nodes = 0;   // nodes with EXT_mesh_gpu_instancing
};

struct WorldSoup {
  // World-space positions (metres), unit normals, indices. A primitive without NORMAL is
  // emitted with flat normals (unshared corners), as glTF requires clients to draw it.
  Primitive soup;
  SceneCounts counts;
  bool had_normals = true;  // false when some primitive had no NORMAL (flat normals then)
};

// Triangles the file stores: the primitives of the meshes nodes reference, each geometry once.
// Primitives that reference the same POSITION and index accessors (meshes that differ only in
// material, with mepack's geometry sharing) count once; SceneCounts::stored_triangles counts
// each mesh. From the accessors' counts, so it also reads files it cannot decode (MEPACK_*).
size_t storedTriangles(const GltfAsset& asset);

// Step 4.
Result<WorldSoup> flattenToWorld(const GltfAsset& asset, const DecodedGeometry& geometry);

// Convenience: read file, decode, flatten; `decode_seconds` gets steps 1-3 (may be null).
Result<WorldSoup> decodeFileToWorld(const std::string& path, double* decode_seconds = nullptr);

// Steps 1-3 only, on bytes already in memory, for timing.
Status decodeBytesForTiming(const std::vector<uint8_t>& bytes);

// World-space soup of a mepack Model (components expanded, transforms applied).
WorldSoup modelToWorld(const Model& model);

}  // namespace mepack::compare
