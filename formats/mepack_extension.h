// The MEPACK_mesh_compression (primitives) and MEPACK_properties (asset) glTF extensions:
// the paper's transmission codecs (section 4.3.1, Figures 6, 7, 15) as a documented custom
// extension. Specs: docs/extensions/MEPACK_mesh_compression.md, docs/extensions/MEPACK_properties.md.
//
// Encoding rewrites a glTF document: every triangle primitive with float POSITION (and
// optionally NORMAL, TEXCOORD_0, COLOR_0 as VEC4 float) becomes a geometry stream
// (formats/mesh_stream_codec.h); the streams are concatenated into blocks, each block deflated
// into one bufferView. Node and asset `extras` become one dictionary-coded, deflated property
// stream (formats/property_dictionary.h). Two modes:
//   - required (default, smallest): the extension is in extensionsRequired and the primitive's
//     accessors have no bufferView, as KHR_draco_mesh_compression does;
//   - fallback: the accessors also hold the decoded geometry as plain floats, so viewers
//     without the extension show the same model (properties are then only in the extension too).
// Decoding (formats/gltf_decode.h) turns either back into plain glTF.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "formats/gltf_document.h"
#include "formats/mesh_stream_codec.h"
#include "formats/property_dictionary.h"
#include "formats/result.h"

namespace mepack {

constexpr const char* kMepackMeshCompression = "MEPACK_mesh_compression";
constexpr const char* kMepackProperties = "MEPACK_properties";
// The document-level tables of required mode (docs/extensions/MEPACK_nodes.md): the nodes as
// columns in the root extensions.MEPACK_nodes object.
constexpr const char* kMepackNodes = "MEPACK_nodes";

struct MepackEncodeOptions {
  MeshStreamOptions mesh;           // bits, tolerance, normal codec
  // Per glTF mesh index: replaces mesh.position_tolerance for that mesh's primitives when > 0
  // (the error budget's per-mesh quantization share, pipeline/error_budget.h).
  std::vector<double> mesh_position_tolerance;
  bool compress_meshes = true;
  bool compress_properties = true;  // node and asset extras -> MEPACK_properties
  bool fallback = false;            // keep plain (decoded) geometry for viewers without the extension
  // The property stream is deflated with and without the dictionary text as zlib preset
  // dictionary and the smaller kept (compressPropertyRecords); true: always with it.
  bool preset_dictionary = false;
  // The property stream is also compressed by LZMA with the dictionary as preset window and that
  // is sent when smaller (`"compression": "lzma"` in MEPACK_properties); false: deflate only.
  bool lzma_properties = true;
  // Required mode only: node names equal to "<class> <id>" of their record are dropped (the
  // decoder rebuilds them), node transforms and POSITION min/max are written as the shortest
  // text of their float32 values (what a viewer keeps; at most 2^-24 relative change).
  // Also (required mode, compact_json): transform entries within kTransformSnap of 0 or +-1
  // (translations within kTransformSnap metres of 0) become exactly that, integral numbers are
  // written without ".0", primitives drop "mode": 4 and their NORMAL accessor (the decoder adds
  // it from the stream), accessors without data that are equal are shared, and the stream
  // locations move from each primitive into one table in the root
  // extensions.MEPACK_mesh_compression object.
  bool compact_json = true;
  // ... and, when every stored stream is version 5 or 6 (their headers state their parts'
  // lengths), the blocks part-major (formats/mesh_block_layout.h) with each block's length in
  // the table instead of every stream's ("Stream table" in the mesh spec; session 8); false:
  // the streams back to back and their lengths listed.
  bool self_delimited_streams = true;
  // Required mode, compact_json: when every node is a plain scene root (only name, mesh,
  // matrix), the nodes and the scene become one column table, MEPACK_nodes, that the decoder
  // turns back into the same nodes (docs/extensions/MEPACK_nodes.md).
  bool node_table = true;
  // ... and the table's columns as one binary stream in a bufferView (stored, deflated or LZMA,
  // whichever is smallest), the JSON table keeping only its count and the stream's location
  // (docs/extensions/MEPACK_nodes.md "Node stream"); false: the columns stay JSON arrays.
  bool node_stream = true;
  // ... and with it the meshes and their accessors as the table's "meshes" column, when every
  // primitive is a geometry stream (docs/extensions/MEPACK_nodes.md "Mesh table"): the JSON then
  // has no meshes and no accessors; false: they stay JSON.
  bool mesh_table = true;
  // ... and the node stream compressed after the property stream, in MEPACK_properties' bufferView
  // (`"compression": "properties"`, docs/extensions/MEPACK_nodes.md), when that is smaller than
  // the two apart: the names repeat the records' type names, and one LZMA model and end marker
  // serve both; false: the node stream has a bufferView of its own.
  bool node_stream_in_properties = true;
  // Node table only (every node a scene root, so a translation moves its component rigidly in
  // world space): each translation entry becomes the shortest decimal within
  // translation_tolerance / sqrt(3) of its value, so the node moves at most translation_tolerance
  // (metres, Euclidean; the error budget's translation share, pipeline/error_budget.h). 0: exact.
  double translation_tolerance = 0;
  size_t block_bytes = size_t(4) << 20;  // geometry streams per deflate block (before deflate)
  int deflate_level = 9;
  // Geometry blocks: also compress with LZMA (formats/lzma_stream.h) and use it for the
  // document where it is smaller in all (`"compression": "lzma"` on the root); false: zlib only.
  bool lzma_blocks = true;
  // ... but only while the document's geometry streams total at most this many bytes: LZMA
  // decodes at tens of MB/s against inflate's hundreds (2CylinderEngine's 490 kB of session 4:
  // about 30 ms more, which took our decode to Draco's), so large documents keep zlib
  // (docs/codecs.md). Session 5: with the normals left to the decoder 2CylinderEngine's
  // streams are 328 kB and LZMA costs about 10 ms of CPU there, still below Draco's decode of
  // the peer file (docs/codecs.md), so the bound is 512 KiB.
  size_t lzma_max_bytes = size_t(512) << 10;
};

// The name a node gets from its property record under the "classId" rule: "<class> <id>" of the
// record's "mepack" object; false when the record has no string class and id.
bool derivedNodeName(const nlohmann::json& record, std::string& name);

// Snapping bound of compact transforms: well below a float32 step at 1 (1.19e-7), so a viewer
// that keeps float32 could not tell; a point 100 m from its node's origin moves by at most 10 um.
constexpr double kTransformSnap = 1e-7;

// Rounds to the float32 nearest x and returns the double whose shortest decimal form is that
// float's shortest form (what a viewer keeps of a JSON number; the JSON text gets short).
double shortFloat(double x);

struct MepackEncodeStats {
  size_t primitives = 0;       // primitives encoded
  size_t skipped_primitives = 0;  // left plain (non-triangle mode or attributes we do not code)
  size_t regenerated_normal_primitives = 0;  // primitives whose normals the decoder rebuilds
  size_t blocks = 0;
  size_t mesh_bytes_raw = 0;   // geometry streams before deflate
  size_t mesh_bytes = 0;       // after deflate
  size_t property_records = 0;
  size_t property_json_bytes = 0;  // the extras as compact JSON text
  size_t property_bytes_raw = 0;   // token stream before deflate
  size_t property_bytes = 0;       // after deflate
  double max_position_error = 0;   // metres, over all encoded primitives
  size_t derived_node_names = 0;   // names left to the decoder (compact_json)
  size_t table_nodes = 0;          // nodes written as the MEPACK_nodes table (0: nodes stay JSON)
  size_t node_stream_bytes = 0;    // the table's binary form as stored (0: the table is JSON)
  bool node_stream_in_properties = false;  // ... compressed after the property stream (property_bytes has both)
  double max_translation_move = 0; // metres, Euclidean: largest move of a node by translation_tolerance
  size_t shared_accessors = 0;     // accessor objects reused by another primitive (compact_json)
};

// Encodes `doc` in place. Fails (leaving doc unusable) on a broken document.
Status encodeMepack(GltfDocument& doc, const MepackEncodeOptions& options, MepackEncodeStats* stats = nullptr,
                    const PropertyDictionary& dictionary = builtinPropertyDictionary());

}  // namespace mepack
