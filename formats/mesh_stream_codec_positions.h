// Position copies of geometry stream version 3 (flag 6, 0x40, MEPACK_mesh_compression): a vertex
// whose quantised position equals an earlier vertex's is sent as a reference to it instead of a
// predicted residual.
//
// Primitives that send their normals keep one vertex per (position, normal) pair, so every
// position on a crease (and on a seam of uvs) is sent once per normal it carries; those vertices
// lie on the traversal's borders, where the prediction is weakest (the previous vertex, no
// parallelogram). Measured on the pipeline's output (docs/codecs.md): 18 % of 2CylinderEngine's
// vertices repeat an earlier position, and their residuals take 18 % of its position bits.
// A copy costs two varints (the gap since the previous copy, the distance back to the vertex
// copied); the encoder copies only where the residuals it saves are long enough to pay for them.
// The byte layout and the decoding steps are in docs/extensions/MEPACK_mesh_compression.md;
// formats/js/mepack_decoder.js implements the same.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/result.h"

namespace mepack {

constexpr uint32_t kNotCopied = ~0u;

// Per vertex the earlier vertex whose codes it copies, or kNotCopied: for each vertex with the
// same codes on every axis as an earlier one, the latest such one, where the residuals of the
// vertex (`residual[axis][v]`, zigzagged) have at least `min_bits` significant bits in all.
std::vector<uint32_t> choosePositionCopies(const std::vector<std::vector<uint32_t>>& codes,
                                           const std::vector<std::vector<uint32_t>>& residual, int min_bits);

// The copy list: per copied vertex v (ascending) the varints v - (previous copied vertex + 1)
// (the first: v) and v - source (>= 1).
std::vector<uint8_t> writePositionCopies(const std::vector<uint32_t>& source, uint32_t& count);

// Reads `count` copies from `size` bytes (which they must use up exactly) for `vertex_count`
// vertices into `source` (per vertex the copied vertex or kNotCopied). Untrusted input.
Status readPositionCopies(const uint8_t* data, size_t size, uint32_t count, uint32_t vertex_count,
                          std::vector<uint32_t>& source);

}  // namespace mepack
