// Fuzz target: our own LZMA decoder (formats/lzma_decoder.h, the WebAssembly decoder's), checked
// against liblzma (formats/lzma_stream.h) on the same input. Input layout: 3 bytes of the declared
// output size (little endian, the low 20 bits: at most 1 MiB, so that each input allocates little
// and the fuzzer stays fast; the size bounds themselves are unit-tested), 1 byte choosing the plain or the preset-window
// decoder, then the block. The two must accept the same blocks and make the same bytes: our decoder
// says it refuses what unlzmaBytes refuses, and a decoder that accepted more would read a stream
// the native decoder calls corrupt.
#include <cstddef>
#include <cstdint>
#include <string>

#include "formats/lzma_decoder.h"
#include "formats/lzma_stream.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const size_t expected = size_t(data[0]) | size_t(data[1]) << 8 | size_t(data[2] & 0x0f) << 16;
  const bool with_preset = data[3] & 1;
  const uint8_t* block = data + 4;
  const size_t block_size = size - 4;
  // A short preset standing in for the property dictionary's window (make_seeds.cpp writes its
  // preset-window seeds with the same text).
  static const std::string kPreset = "IfcPipeSegment Pset_PipeSegmentTypeCommon NominalDiameter Length";
  if (with_preset) {
    auto ours = mepack::lzmaDecodeWithPreset(block, block_size, expected,
                                             reinterpret_cast<const uint8_t*>(kPreset.data()), kPreset.size());
    auto theirs = mepack::unlzmaBytesWithPreset(block, block_size, expected, kPreset);
    if (ours.ok() != theirs.ok()) __builtin_trap();
    if (ours.ok() && ours.value() != theirs.value()) __builtin_trap();
  } else {
    auto ours = mepack::lzmaDecodeBlock(block, block_size, expected);
    auto theirs = mepack::unlzmaBytes(block, block_size, expected);
    if (ours.ok() != theirs.ok()) __builtin_trap();
    if (ours.ok() && ours.value() != theirs.value()) __builtin_trap();
  }
  return 0;
}
