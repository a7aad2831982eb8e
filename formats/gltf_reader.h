// glTF 2.0 reader: .gltf / .glb -> Model, through tinygltf, safe on untrusted input.
//
// - The node hierarchy of the default scene (else scene 0, else every root node) is flattened:
//   each node with a mesh becomes one component whose transform is the node's world matrix
//   (TRS or matrix), named like the node. Nodes sharing a glTF mesh share one Model mesh.
// - Primitives: TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN become indexed triangle lists;
//   POINTS and LINES are skipped with a warning. POSITION, NORMAL, TEXCOORD_0 and COLOR_0 are
//   read from float or (normalized) integer accessors, any byte stride, sparse or not, so
//   KHR_mesh_quantization files load as well.
// - node.extras.mepack (the writer's layout, gltf_writer.h) is read back exactly; other extras
//   keys become properties with set "". A node without a mesh but with extras.mepack is a
//   component without geometry. Components without our metadata get id "node-<index>".
// - Every index, offset, length and count is checked against the bytes that hold it; the
//   result is run through checkModel(). Errors are one line, without the file name
//   (readModel() adds it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "formats/model_io.h"
#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

// Facts about the file itself, beyond what the Model keeps.
struct GltfReadInfo {
  size_t nodes = 0;       // nodes in the file
  size_t meshes = 0;      // meshes in the file
  size_t primitives = 0;  // primitives in the file
  bool binary = false;    // GLB container
};

// Largest input accepted, in bytes (GLB itself stops at 4 GiB).
constexpr uint64_t kMaxGltfFileBytes = (uint64_t(4) << 30) - 1;

Result<Model> readGltf(const std::string& path, const ReadOptions& options = {}, GltfReadInfo* info = nullptr);

// The same from bytes in memory; external buffers are resolved against base_dir
// ("" disallows external files).
Result<Model> readGltfFromMemory(const uint8_t* data, size_t size, const std::string& base_dir,
                                 const ReadOptions& options = {}, GltfReadInfo* info = nullptr);

}  // namespace mepack
