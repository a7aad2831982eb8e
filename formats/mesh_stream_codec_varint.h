// The bounded varint reader of geometry stream version 3's varint sections (connectivity operands
// and extras, position copies; MEPACK_mesh_compression): LEB128 of at most 5 bytes whose value
// is below 2^32. Untrusted input: a varint that runs past the end, is longer or overflows sets
// `failed` and reads as 0, so callers check once after a batch of reads.
#pragma once

#include <cstddef>
#include <cstdint>

namespace mepack {

struct VarintReader {
  const uint8_t* data;
  size_t size;
  size_t pos = 0;
  bool failed = false;
  uint32_t next() {
    uint64_t v = 0;
    for (int i = 0; i < 5; ++i) {
      if (pos >= size) break;
      const uint8_t b = data[pos++];
      v |= uint64_t(b & 0x7f) << (7 * i);
      if (!(b & 0x80)) {
        if (v > UINT32_MAX) break;
        return uint32_t(v);
      }
    }
    failed = true;
    return 0;
  }
};

}  // namespace mepack
