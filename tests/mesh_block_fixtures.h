// A geometry block (several encoded mesh streams back to back) for the block-compression tests:
// the LZMA wrapper (lzma_stream_test.cpp) and our own LZMA decoder (lzma_decoder_test.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "formats/mesh_stream_codec.h"
#include "primitive_fixtures.h"

namespace mepack::test {

// Six open tubes of growing radius, length and segment count, each encoded with default options.
inline std::vector<uint8_t> tubeBlock() {
  std::vector<uint8_t> block;
  for (int k = 0; k < 6; ++k) {
    Primitive p = openTube(0.02f + 0.01f * float(k), 1.0f + float(k), 12 + 4 * k);
    std::vector<uint8_t> s = encodeMeshStream(p, {});
    block.insert(block.end(), s.begin(), s.end());
  }
  return block;
}

}  // namespace mepack::test
