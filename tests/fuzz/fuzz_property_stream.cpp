// Fuzz target: the MEPACK_properties token stream decoder (formats/property_dictionary.h),
// after inflate with the declared size taken from the first 4 bytes (as the JSON would give it).
#include <cstddef>
#include <cstdint>

#include "formats/property_dictionary.h"
#include "formats/zlib_stream.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const mepack::PropertyDictionary& dict = mepack::builtinPropertyDictionary();
  // Raw token stream.
  mepack::decodePropertyRecords(data, size, dict);
  // Deflated token stream with a declared size (bounded like the glTF decoder does).
  if (size >= 4) {
    size_t declared = (size_t(data[0]) | size_t(data[1]) << 8 | size_t(data[2]) << 16) & 0xFFFFF;
    auto raw = mepack::inflateBytes(data + 4, size - 4, declared, (data[3] & 1) ? mepack::presetDictionaryText(dict) : "");
    if (raw.ok()) mepack::decodePropertyRecords(raw.value().data(), raw.value().size(), dict);
  }
  return 0;
}
