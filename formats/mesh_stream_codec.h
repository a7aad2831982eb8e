// Geometry stream of the MEPACK_mesh_compression extension: one indexed triangle primitive as
// a compact byte stream, meant to be deflated (formats/zlib_stream.h) afterwards.
//
// The paper (section 4.3.1, Figure 6) sends meshes as JSON with two-byte spherical normals and
// gzips them. Here the same data become binary: positions quantised per axis inside the mesh
// bounds with as few bits as a stated tolerance allows, normals by formats/normal_codec.h, every
// quantised channel delta-coded along the vertex order and split into byte planes (so deflate
// sees runs of small bytes), and indices as varints relative to the next unseen vertex after a
// vertex-cache and vertex-fetch reordering (meshoptimizer), which makes most codes 0..3.
// The byte layout is specified in docs/extensions/MEPACK_mesh_compression.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "formats/normal_codec.h"
#include "formats/result.h"
#include "pipeline/model.h"
#include "pipeline/regenerate_normals.h"

namespace mepack {

// Triangle order variants of MeshStreamOptions::triangle_order_variant.
constexpr int kTriangleOrderVariants = 6;

struct MeshStreamOptions {
  // Bits per position axis, 1..24; 0 chooses per mesh and axis the fewest bits that keep every
  // decoded position within `position_tolerance` of the input (Euclidean distance).
  int position_bits = 0;
  double position_tolerance = 0.0005;  // metres (0.5 mm: half of the 1 mm surface-error budget)
  // With position_bits 0: also quantise on the widest grid the tolerance allows (step
  // 2 tolerance / sqrt 3 per axis, widened while the measured error stays within the tolerance,
  // the extent an integer number of steps) besides the grid extent / (2^bits - 1), and keep the
  // stream that deflates smaller. Encoding costs about twice as much.
  bool exact_step = true;
  NormalCodec normal_codec = NormalCodec::Oct12;
  bool keep_normals = true;  // false drops normals (the client regenerates them)
  // Drop the normals when the decoder's crease-angle regeneration
  // (formats/mesh_stream_codec_normals.h) reproduces every one within this angle; the positions
  // are then welded (sent once however many normals they carry). Primitives with uvs or colors
  // always send their normals.
  bool regenerate_normals = true;
  double normal_regeneration_tolerance_degrees = 3.0;
  // Normals made by the pipeline (pipeline/regenerate_normals.h) with these options: when
  // made_normals.method is not Keep, a primitive whose normals that method, or Flat (what the
  // pipeline's skip step gives a mesh without normals), reproduces on its own positions within
  // made_normals_match_degrees is sent without normals and flagged "clustered normals": the
  // decoder runs the same method on the decoded positions
  // (formats/mesh_stream_codec_clustered_normals.h), and the decoded primitive, which the writer
  // puts into fallback accessors, carries exactly those normals. Author normals (a glTF input's,
  // kept by the pipeline's skip step) do not match and keep the crease check below.
  NormalOptions made_normals = NormalOptions{NormalMethod::Keep};
  double made_normals_match_degrees = 1.0;
  // Version 3: a vertex that repeats an earlier vertex's quantised position (a crease or seam
  // of a primitive that sends its normals) refers to it instead of sending a residual (stream
  // flag 6, formats/mesh_stream_codec_positions.h); false: every residual is sent.
  bool position_copies = true;
  // Version 3: per axis the parallelogram vertices' predictor with the fewest residual bits
  // (stream flag 7: a + b - c, a gate vertex, or a gate vertex where the gate edge is
  // perpendicular to the axis); false: a + b - c everywhere, as before.
  bool position_modes = true;
  // Encoder only, no format change (docs/codecs.md, session 8): the triangle list is permuted
  // before the traversal - variant k rotates every triangle's corners by k % 3 and starts the
  // list at its (k / 3)-th half - so the traversal starts elsewhere and predicts other vertices
  // from other gates; the surface and its orientation are the same. kTriangleOrderVariants are
  // defined; 0 is the input order.
  int triangle_order_variant = 0;
  // How many variants (from 0) the MEPACK_mesh_compression writer tries per primitive, keeping
  // the one that adds the fewest bytes to the LZMA block (formats/mepack_extension.cpp); 1 keeps
  // the input order.
  int triangle_order_tries = 6;
  bool reorder = true;  // reorder vertices and triangles (false keeps the input order, version 2)
  // 6 (the default, session 8): version 5 without the index count (the connectivity's), with
  // centred axes sending no lower bound and the pipeline's clustered-normal parameters as a
  // one-byte preset; falls back to 3 where version 5 does.
  // 5: version 3 with a smaller header - varint counts and each axis's grid as
  // decimal bounds (formats/mesh_stream_codec_decimal.h), the bounds moved by at most a 16th of
  // a step to a short decimal; falls back to 3 where the traversal or a decimal fails.
  // 4: the contents of version 3, entropy-coded by an adaptive range coder
  // (formats/mesh_stream_codec_entropy.h) instead of byte planes left to the block compressor;
  // smaller stream by stream, but larger in a block (docs/codecs.md: the block compressor finds
  // the repeats between primitives that the range coder hides), so not the default;
  // 3: connectivity as a traversal (formats/mesh_stream_codec_connectivity.h), vertices in its
  // order; 2: varint indices after a vertex-cache reordering. Versions 3 and 4 fall back to 2
  // for primitives the traversal cannot take (work bound) and when `reorder` is false; 4 falls
  // back to 3 where a count would exceed what its payload may declare.
  int stream_version = 6;
};

struct MeshStreamStats {
  size_t vertices = 0;
  size_t triangles = 0;
  int position_bits[3] = {0, 0, 0};
  double max_position_error = 0;  // metres, measured on the encoded data
  size_t bytes = 0;               // stream bytes before deflate
  bool regenerated_normals = false;  // normals left to the decoder (crease or clustered)
  bool clustered_normals = false;    // by the pipeline's method (flag bit 5)
  uint64_t clustered_normal_work = 0;  // the decoder's clustering work (FanClusterStats::work)
  int version = 0;                   // stream version written
};

// Encodes one primitive (positions required; normals, uvs, colors optional). Triangles whose
// indices are out of range are a precondition violation (checkModel rejects them).
std::vector<uint8_t> encodeMeshStream(const Primitive& primitive, const MeshStreamOptions& options,
                                      MeshStreamStats* stats = nullptr);

// Decodes a stream made by encodeMeshStream. Untrusted input: every count and length is
// checked against the stream size before anything is allocated. The material is left at -1.
Result<Primitive> decodeMeshStream(const uint8_t* data, size_t size);

// The parts of a version 5 or 6 stream as its header states them (the header must lie in
// [data, data + size); the other parts are not looked at): header, symbols, operands, extra
// bytes, copy bytes, and the vertex data after them (positions, normals, uvs, colours); what a
// part-major block (formats/mesh_block_layout.h) needs to find its streams. Untrusted input: an
// error for another version or a bad header; the stream is checked when it is decoded.
struct MeshStreamParts {
  uint64_t header = 0, symbols = 0, operands = 0, extras = 0, copies = 0, body = 0;
  uint64_t total() const { return header + symbols + operands + extras + copies + body; }
};
Result<MeshStreamParts> meshStreamParts(const uint8_t* data, size_t size);

// Current stream version (first byte after the magic).
constexpr uint8_t kMeshStreamVersion = 6;  // the default; versions 1 to 5 decode too

}  // namespace mepack
