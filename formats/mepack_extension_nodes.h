// The binary form of the MEPACK_nodes table (docs/extensions/MEPACK_nodes.md, "Node stream"):
// the columns of the JSON table (names, meshes, basis indices, bases, translations) as one byte
// stream that the document stores in a bufferView, compressed, instead of as JSON arrays.
//
// Why: the JSON table was most of the JSON chunk of required mode (Elektro: 9.3 of 15 kB), and
// its numbers are decimal text that gzip codes byte by byte. The stream keeps every number
// exactly (as a decimal mantissa and exponent, the shortest that parses back to the same double,
// or its 64 bits), the names once each in a string table, the indices as varints; LZMA or
// deflate then codes it (docs/codecs.md has the measured sizes).
//
// The stream is an encoding of the JSON table: encodeNodeStream takes the JSON table that
// writeNodeTable makes and decodeNodeStream gives it back, value for value, so everything
// downstream (the checks of expandNodeTable, the nodes it makes) is shared by both forms.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/result.h"

namespace mepack {

// The stream of a JSON node table ({"count", "mesh", "name"?, "meshName"?, "basis", "basisIndex",
// "translation"}), or empty when the table has a value the stream cannot carry exactly (the
// caller then keeps the JSON table). The result decodes to a table equal to `table` (checked).
// `version` 2 (default): names as text and a numeric suffix delta-coded along the string table,
// name codes with "the next new string" as one code; version 1 (session 5-6 files, for tests).
std::vector<uint8_t> encodeNodeStream(const nlohmann::json& table, uint8_t version = 2);

// The JSON node table of a stream made by encodeNodeStream; `count` is the document's
// MEPACK_nodes "count". Untrusted bytes: every length is checked against the bytes left before
// anything is allocated, so memory stays within a small multiple of `size`; errors are one line.
Result<nlohmann::json> decodeNodeStream(const uint8_t* data, size_t size, size_t count);

}  // namespace mepack
