// The standard engine codecs beside our own (issue 6, item 6): KHR_mesh_quantization and
// EXT_meshopt_compression, written the way gltfpack writes them, through libmeshoptimizer.
//
// quantizeMeshes (KHR_mesh_quantization): positions become unsigned 16-bit integers inside the
// mesh's bounds with one uniform step per mesh (the fewest bits that keep every position within
// the tolerance, at most 16), normals signed normalised bytes. The dequantisation (offset and
// uniform scale) moves into the transform of every node that shows the mesh; for a node with
// EXT_mesh_gpu_instancing into every instance's TRANSLATION and SCALE instead (the instance
// transform applies before the node's), so instancing keeps working. Meshes shown by a node
// with children, or with morph targets, stay float.
//
// compressMeshopt (EXT_meshopt_compression, after quantizeMeshes): every vertex-attribute and
// instance view becomes meshopt_encodeVertexBuffer data (mode ATTRIBUTES), every triangle index
// view meshopt_encodeIndexBuffer data (mode TRIANGLES); the views point at a fallback buffer
// without data, so the extension is required. decodeMeshopt undoes it (libmeshoptimizer's
// decoders, bounds-checked: untrusted input).
#pragma once

#include <cstddef>

#include "formats/gltf_document.h"
#include "formats/result.h"

namespace mepack {

constexpr const char* kKhrMeshQuantization = "KHR_mesh_quantization";
constexpr const char* kExtMeshoptCompression = "EXT_meshopt_compression";

struct QuantizeOptions {
  int position_bits = 0;               // 1..16; 0: from the tolerance
  double position_tolerance = 0.0005;  // metres (Euclidean), as the MEPACK stream's default
};

struct QuantizeStats {
  size_t meshes = 0;          // meshes quantised
  size_t skipped_meshes = 0;  // left float (targets, non-float positions, nodes with children)
  size_t primitives = 0;
  double max_position_error = 0;  // metres in mesh space, over all quantised positions
};

Status quantizeMeshes(GltfDocument& doc, const QuantizeOptions& options, QuantizeStats* stats = nullptr);

struct MeshoptStats {
  size_t views = 0;         // views compressed
  size_t bytes_before = 0;  // their bytes uncompressed
  size_t bytes_after = 0;   // compressed
};

Status compressMeshopt(GltfDocument& doc, MeshoptStats* stats = nullptr);

// True when the document uses EXT_meshopt_compression.
bool usesMeshopt(const GltfDocument& doc);

// Decompresses every EXT_meshopt_compression view into buffer 0 (the result is plain glTF, with
// KHR_mesh_quantization if the file had it).
Status decodeMeshopt(GltfDocument& doc);

}  // namespace mepack
