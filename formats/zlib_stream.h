// zlib (RFC 1950) deflate/inflate of byte blocks, with an optional preset dictionary.
//
// Every MEPACK_* stream is one zlib stream, which browsers inflate natively with
// DecompressionStream('deflate'). Inflation is bounded: the caller states the exact size it
// expects (from the glTF JSON) and a stream that inflates to more, or less, is rejected, so a
// decompression bomb costs at most `expected_size` bytes of memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "formats/result.h"

namespace mepack {

// Largest inflated block any decoder accepts (1 GiB): a sane limit for declared sizes.
constexpr size_t kMaxInflatedBytes = size_t(1) << 30;

// Deflates `size` bytes at zlib level 0..9; `dictionary` (may be empty) is a preset dictionary.
std::vector<uint8_t> deflateBytes(const uint8_t* data, size_t size, int level = 9,
                                  const std::string& dictionary = std::string());

// Inflates a zlib stream that must decode to exactly `expected_size` bytes
// (<= kMaxInflatedBytes). `dictionary` must be the encoder's preset dictionary, if it used one.
Result<std::vector<uint8_t>> inflateBytes(const uint8_t* data, size_t size, size_t expected_size,
                                          const std::string& dictionary = std::string());

}  // namespace mepack
