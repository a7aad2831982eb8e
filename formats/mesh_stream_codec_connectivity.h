// Connectivity of geometry stream version 3 (MEPACK_mesh_compression): an Edgebreaker-style
// traversal (Rossignac's CLERS, forward decoding with explicit split offsets) instead of one
// varint per index. The encoder welds nothing itself; on the triangles it is given it
//  - sets apart triangles with a repeated vertex ("extra" triangles, sent as explicit indices),
//  - pairs each directed edge with its reverse when both are unique (other edges become
//    borders), and splits every vertex whose corners form more than one fan, so that the rest
//    is a manifold with borders,
//  - closes every border loop with a fan around a "dummy" vertex (Rossignac's hole filling; the
//    decoder drops the dummy vertex and its triangles), so every component is closed,
//  - walks the triangles: each one is reached through a gate edge of the current border loop
//    and written as one symbol (C new vertex, D new dummy vertex, L / R / E closing against the
//    loop, S split of the loop, M merge with a stacked loop at a handle, N a new component).
// Vertices are numbered in creation order, which is the order the positions are sent in; each
// one created by C comes with a parallelogram predictor (the triangle across its gate edge).
// The byte layout and the decoding steps are in docs/extensions/MEPACK_mesh_compression.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/result.h"

namespace mepack {

// Symbol codes (one byte per triangle in the stream).
enum ConnectivitySymbol : uint8_t {
  kSymbolC = 0,  // new vertex
  kSymbolR = 1,  // third vertex follows the gate on the loop
  kSymbolL = 2,  // third vertex precedes the gate on the loop
  kSymbolE = 3,  // the loop is this triangle
  kSymbolS = 4,  // third vertex elsewhere on the loop (operand: signed offset)
  kSymbolM = 5,  // third vertex on a stacked loop (operands: depth, signed offset)
  kSymbolD = 6,  // new dummy vertex (a filled border loop)
  kSymbolN = 7,  // new component: a triangle of three new vertices
  // The same with vertices that already have an id (a vertex split into several fans for the
  // traversal, e.g. where two parts touch at a point): no new id, no position sent.
  kSymbolNCopy = 8,  // operands: a mask of the copied corners (1..7), then per copied corner d
  kSymbolCCopy = 9,  // operand: d; the vertex is id (vertices so far - d), 1 <= d
};

// Position predictor of a decoded vertex: kind 0 predicts 0, kind 1 vertex a, kind 2 the
// parallelogram a + b - c.
struct VertexPredictor {
  uint8_t kind = 0;
  uint32_t a = 0, b = 0, c = 0;
};

struct DecodedConnectivity {
  std::vector<uint32_t> indices;  // real triangles in symbol order, then the extra triangles
  std::vector<VertexPredictor> predictors;  // per vertex, referring only to lower ids
};

struct ConnectivityStreams {
  std::vector<uint8_t> symbols;
  std::vector<uint8_t> operands;  // varints
  std::vector<uint8_t> extras;    // varints, 3 per extra triangle
  uint32_t extra_triangles = 0;
};

struct EncodedConnectivity {
  ConnectivityStreams streams;
  DecodedConnectivity decoded;         // what the decoder will make of `streams`
  std::vector<uint32_t> vertex_source;  // decoded vertex -> input vertex
  std::vector<uint32_t> corner_source;  // decoded corner -> input corner (index into indices)
};

// Encodes triangles `indices` (each < vertex_count, size a multiple of 3). Returns false when
// the traversal would exceed the decoder's work bound (the caller then writes version 2).
bool encodeConnectivity(const std::vector<uint32_t>& indices, size_t vertex_count, EncodedConnectivity& out);

// Decodes the connectivity; `vertex_count` and `index_count` are the stream header's, which the
// result must match (with known_index_count false, version 6, index_count is ignored and the
// connectivity says how many indices there are, below 2^32). Untrusted input: every operand is
// checked, the work is bounded by kConnectivityWorkPerSymbol per symbol, memory by the stream sizes.
Status decodeConnectivity(const uint8_t* symbols, size_t symbol_count, const uint8_t* operands, size_t operand_bytes,
                          const uint8_t* extras, size_t extra_bytes, uint32_t extra_triangles, uint32_t vertex_count,
                          uint32_t index_count, DecodedConnectivity& out, bool known_index_count = true);

// Loop steps the decoder may walk for S and M offsets: this many per symbol plus
// kConnectivityWorkSlack in all.
constexpr uint64_t kConnectivityWorkPerSymbol = 64;
constexpr uint64_t kConnectivityWorkSlack = uint64_t(1) << 20;

}  // namespace mepack
