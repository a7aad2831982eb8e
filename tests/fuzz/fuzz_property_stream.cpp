// Fuzz target: the MEPACK_properties token stream decoder (formats/property_dictionary.h),
// after inflate or LZMA ("compression": "lzma", preset window) with the declared size taken from the first 4 bytes (as the JSON would give it).
#include <cstddef>
#include <cstdint>

#include "formats/property_dictionary.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const mepack::PropertyDictionary& dict = mepack::builtinPropertyDictionary();
  // Raw token stream.
  mepack::decodePropertyRecords(data, size, dict);
  // Deflated token stream with a declared size (bounded like the glTF decoder does).
  if (size >= 4) {
    size_t declared = (size_t(data[0]) | size_t(data[1]) << 8 | size_t(data[2]) << 16) & 0xFFFFF;
    // Byte 3: bit 0 preset dictionary, bit 1 "compression": "lzma" (else deflate).
    auto raw = mepack::unpackPropertyBytes(data + 4, size - 4, declared, (data[3] & 2) ? "lzma" : "deflate",
                                           (data[3] & 1) != 0, dict);
    if (raw.ok()) mepack::decodePropertyRecords(raw.value().data(), raw.value().size(), dict);
  }
  return 0;
}
