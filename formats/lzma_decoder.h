// Our own decoder of the raw LZMA1 data of formats/lzma_stream.h, for the WebAssembly decoder
// (formats/wasm/), where liblzma is not available. A port of formats/js/mepack_lzma.js (itself
// after the LZMA SDK's reference decoder LzmaSpec.cpp), so the two refuse the same streams; the
// native build keeps liblzma and tests/lzma_decoder_test.cpp checks this one against it.
//
// Untrusted input: the output is allocated once at the declared size (at most kMaxInflatedBytes),
// every match distance is checked against the bytes made so far, reading past the input is an
// error, and the stream must end with the end-of-payload marker exactly at the declared size.
// The work is linear in the output size and the input size (no loop without progress).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/result.h"

namespace mepack {

// The header checks made before any decoding, shared with liblzma's wrapper (formats/lzma_stream.cpp)
// so that both refuse the same blocks with the same words: the declared size against
// kMaxInflatedBytes, then the properties byte (lc + 9 lp + 45 pb with lc + lp <= 4; with a preset
// window lc alone, lp = pb = 0).
struct LzmaProperties {
  uint32_t lc = 0, lp = 0, pb = 0;
};
Result<LzmaProperties> checkLzmaBlockHeader(const uint8_t* data, size_t size, size_t expected_size);
Result<LzmaProperties> checkLzmaPresetHeader(const uint8_t* data, size_t size, size_t expected_size,
                                             size_t preset_size);

// A block of lzmaBytes / lzmaBytesWith: the properties byte, then the raw data; it must decode to
// exactly `expected_size` bytes. Accepts and refuses what unlzmaBytes does.
Result<std::vector<uint8_t>> lzmaDecodeBlock(const uint8_t* data, size_t size, size_t expected_size);
// The same into out[0, expected_size) (the WebAssembly decoder's own allocation).
Status lzmaDecodeBlockInto(const uint8_t* data, size_t size, uint8_t* out, size_t expected_size);

// A stream of lzmaBytesWithPreset: the window starts holding `preset` (properties byte lc only).
Result<std::vector<uint8_t>> lzmaDecodeWithPreset(const uint8_t* data, size_t size, size_t expected_size,
                                                  const uint8_t* preset, size_t preset_size);
// The same in place (the WebAssembly decoder): window[0, preset_size) holds the preset, the
// output goes to window[preset_size, preset_size + expected_size).
Status lzmaDecodeWithPresetInto(const uint8_t* data, size_t size, uint8_t* window, size_t preset_size,
                                size_t expected_size);

}  // namespace mepack
