// Fixed-dictionary compression of component properties (the paper's section 4.3.1, Figure 7).
//
// Both ends hold the same versioned dictionary of frequent strings (IFC property-set and
// quantity names, property names, enumeration values, units, the JSON keys mepack writes). The
// encoder turns a JSON value (a node's `extras`) into tokens: dictionary strings become their
// index, other strings are sent once and then referenced by a local index, numbers and
// structure take one tag each. The token stream is then deflated. The dictionary's id and hash
// travel with the data; a decoder holding a different dictionary refuses clearly instead of
// producing wrong text. Layout: docs/extensions/MEPACK_properties.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/result.h"

namespace mepack {

struct PropertyDictionary {
  std::string id;                     // e.g. "mepack-properties-v2"
  std::vector<std::string> entries;   // token 1 + i is entries[i]
  std::string hash;                   // "crc32:xxxxxxxx" of the entries joined by '\n'
  std::unordered_map<std::string, uint32_t> index;  // entry -> position
};

// Parses a dictionary file: '#' comment lines (one of them "# id: <id>"), then one entry a line.
// Fails on a missing id, an empty or duplicate entry.
Result<PropertyDictionary> parsePropertyDictionary(const std::string& text);

// The dictionary compiled into mepack (assets/dictionary/mepack-properties-v2.txt).
const PropertyDictionary& builtinPropertyDictionary();

// The dictionary's text used as zlib preset dictionary (last 32 KiB of the entries, most frequent last).
std::string presetDictionaryText(const PropertyDictionary& dictionary);

// One target's JSON value (an object, array, string, number, bool or null).
struct PropertyRecord {
  uint32_t target = 0;  // 0: the asset, k + 1: node k
  nlohmann::json value;
};

constexpr uint8_t kPropertyStreamVersion = 8;  // what the encoder writes; the decoder reads 1 to 8

// How version 2 groups a component's property rows (the decoder reads either): runs of equal set
// name (a repeated property set is then a reference), or the whole list as one group (fewer
// layouts and group codes when sets rarely repeat whole, as in some Revit exports).
enum class PropertyGrouping { kSetRuns, kWholeList };

// Property stream of the records (before deflate). Records must be in increasing target order.
// Version 2 (default): typed columns (formats/property_dictionary_columns.h); version 1: the
// session-1 token stream in document order (kept for tests and old files).
std::vector<uint8_t> encodePropertyRecords(const std::vector<PropertyRecord>& records,
                                           const PropertyDictionary& dictionary,
                                           uint8_t version = kPropertyStreamVersion,
                                           PropertyGrouping grouping = PropertyGrouping::kSetRuns);

// The compressed stream as MEPACK_properties sends it: both groupings, each deflated by zlib with
// and without the dictionary text as zlib preset dictionary (only with it when always_preset),
// the smallest kept and then (streams below 1 MiB, zopfli_iterations > 0) deflated once more by
// Zopfli, kept when smaller (ordinary zlib data either way). Streams above 8 MiB are only tried
// with set runs (encode time at station scale). With `lzma` (streams below 1 MiB) both groupings
// are also compressed by LZMA with the dictionary text as preset window, literal context bits
// 0-3, and the smallest of everything is sent (`"compression": "lzma"`): LZMA codes each
// literal under the previous byte and keeps the last four match distances, which suits the
// stream's many short repeats at recurring distances (measured 2-8 % smaller than Zopfli's
// deflate on the real models, docs/codecs.md).
struct CompressedProperties {
  std::vector<uint8_t> deflated;  // the bytes sent (deflate or, with `lzma`, LZMA)
  size_t raw_size = 0;  // the stream before compression (the extension's byteLength)
  bool preset = false;  // compressed with the preset dictionary
  bool zopfli = false;  // Zopfli's deflate was smaller than zlib's
  bool lzma = false;    // LZMA was the smallest ("compression": "lzma")
  size_t tail_size = 0;  // bytes of `tail` compressed after the stream (the extension's "tailLength")
  PropertyGrouping grouping = PropertyGrouping::kSetRuns;
};
// With a non-empty `tail` (MEPACK_nodes' node stream, "compression": "properties"), every
// candidate compresses the stream followed by the tail, and the smallest of those is sent: the
// node names repeat the records' type names and the two share one LZMA model and end marker
// (measured in docs/codecs.md, session 8).
CompressedProperties compressPropertyRecords(const std::vector<PropertyRecord>& records,
                                             const PropertyDictionary& dictionary, int level = 9,
                                             bool always_preset = false, int zopfli_iterations = 15,
                                             bool lzma = true, const std::vector<uint8_t>& tail = {});

// The stream before compression from the bytes MEPACK_properties sends: `compression` is the
// extension's "compression" ("deflate" when absent, or "lzma"; anything else is an error),
// `preset` its "presetDictionary". Exactly `length` bytes (<= 1 GiB) or an error; with
// `tail_length` (the extension's "tailLength"), exactly length + tail_length bytes: the stream and
// then the tail (MEPACK_nodes' node stream).
Result<std::vector<uint8_t>> unpackPropertyBytes(const uint8_t* data, size_t size, size_t length,
                                                 const std::string& compression, bool preset,
                                                 const PropertyDictionary& dictionary, size_t tail_length = 0);

// Decodes a property stream of version 1 to 4. Untrusted input: counts are checked against the
// bytes left, nesting is limited to 64 levels, decoded text to 256 MiB, and a dictionary token
// past the dictionary's end is an error.
Result<std::vector<PropertyRecord>> decodePropertyRecords(const uint8_t* data, size_t size,
                                                          const PropertyDictionary& dictionary);

}  // namespace mepack
