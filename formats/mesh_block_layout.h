// Part-major geometry blocks (docs/extensions/MEPACK_mesh_compression.md, "Stream table",
// blocks without stream lengths; session 8).
//
// A block used to hold its streams back to back, each header, connectivity and vertex data in
// turn. Stored part by part instead - every stream's header, then every stream's symbols,
// operands, extra bytes and copy bytes, then each stream's vertex data - LZMA sees the alike
// parts of all primitives next to each other (the traversal symbols of one part type predict
// another's), which made the blocks of the real models 0.7-4 % smaller (docs/codecs.md,
// session 8), and the headers, which state every part's length (versions 5 and 6), make the
// stream-length list of the JSON unnecessary.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "formats/result.h"

namespace mepack {

// The block of streams with these lengths (back to back, each of version 5 or 6) in part-major
// order; an error when some stream's header does not state its length.
Result<std::vector<uint8_t>> partMajorBlock(const std::vector<uint8_t>& block, const std::vector<size_t>& lengths);

// The inverse, for a part-major block of `count` streams: the streams back to back in `streams`
// and the (offset, length) of each there. Untrusted input: every header is parsed within the
// block, and the parts must add up to the block's size exactly.
Status streamsOfPartMajorBlock(const uint8_t* block, size_t size, size_t count, std::vector<uint8_t>& streams,
                               std::vector<std::pair<size_t, size_t>>& locations);

}  // namespace mepack
