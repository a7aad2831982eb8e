// LZMA (raw LZMA1, Pavlov's LZ77 + range coder) compression of geometry blocks, the
// MEPACK_mesh_compression block codec `"compression": "lzma"` (docs/extensions/).
//
// Deflate codes a geometry block's literals with one Huffman table per deflate block; LZMA
// codes every literal bit under the previous byte's high bits and keeps the distances of the last
// four matches, which suits streams of byte planes where the same structure recurs between
// similar primitives (measured: 10-22 % smaller blocks on the real models, docs/codecs.md). The
// browser has no native LZMA, so the JS decoder formats/js/mepack_lzma.js decodes it; it is
// bit-exact by construction (lossless).
//
// Layout of a compressed block: one properties byte (lc + 9 lp + 45 pb, as in the .lzma header),
// then the raw LZMA1 data ending with the end-of-payload marker. The dictionary is the whole
// block (the decoder knows its size). Decoding is bounded like inflation: the caller states the
// exact size, and a stream that decodes to more or less (or lacks the end marker) is rejected.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "formats/result.h"

namespace mepack {

// Compresses with liblzma's strongest settings (preset 9e), literal context bits 2, no position
// bits (the planes have no 2- or 4-byte structure).
std::vector<uint8_t> lzmaBytes(const uint8_t* data, size_t size);

// The same with the given literal context bits, literal position bits and position bits
// (lc + lp <= 4, pb <= 4); the properties byte names them, so any decoder reads the result.
std::vector<uint8_t> lzmaBytesWith(const uint8_t* data, size_t size, uint32_t lc, uint32_t lp, uint32_t pb);

// Decodes a block made by lzmaBytes that must decode to exactly `expected_size` bytes
// (<= kMaxInflatedBytes of formats/zlib_stream.h).
Result<std::vector<uint8_t>> unlzmaBytes(const uint8_t* data, size_t size, size_t expected_size);

// With a preset dictionary (MEPACK_properties "compression": "lzma", added by props): the window
// starts holding `preset`, so the stream's first bytes may already match it, as with zlib's preset
// dictionary. The properties byte is lc alone (0-4): lp = pb = 0, so no position depends on how a
// decoder counts the preset's bytes. Decoding is bounded as for blocks.
std::vector<uint8_t> lzmaBytesWithPreset(const uint8_t* data, size_t size, const std::string& preset,
                                         uint32_t literal_context_bits);
Result<std::vector<uint8_t>> unlzmaBytesWithPreset(const uint8_t* data, size_t size, size_t expected_size,
                                                   const std::string& preset);

}  // namespace mepack
