// Version 2 of the MEPACK_properties stream: typed columns (docs/extensions/MEPACK_properties.md).
//
// Version 1 (formats/property_dictionary.cpp) tokenises each record's JSON in document order, so
// deflate sees set names, property names, units and values interleaved. Version 2 splits the
// records of mepack's component layout (`{"mepack": {id, class, ..., properties: [...]}}`,
// formats/gltf_metadata.h) into columns that each hold one kind of string:
//   - a table of property definitions (set, name, unit, type) sent once per file, and a table of
//     layouts (the definitions of one run of rows of the same set);
//   - per definition a column of values, so "270" after "270" in the Width column costs a
//     back-reference of one byte and a column of lengths is a run of numbers;
//   - a run of rows repeated with identical values (type properties, "Other", "Phasing") is a
//     reference to its first occurrence;
//   - strings as column back-references, dictionary ids, references to earlier literals, 16-byte
//     IFC GlobalIds, or decimal numbers (sign, scale, magnitude) when the text is exactly the
//     canonical decimal of those, else literal UTF-8.
// Records of any other shape are coded with version 1's value grammar in their own section.
// Every string, number text and key round-trips exactly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/property_dictionary.h"
#include "formats/result.h"

namespace mepack {

// Without magic/version check (done by the caller): `data` starts at the version byte's successor.
// `version` 2, 3 or 4 (version 3: same-record references, noisy decimals, GlobalIds and UUIDs as
// XOR with the column's previous one, literal bytes in their own section; version 4: a layout
// with the definitions of an earlier one as that layout's permutation; version 5: back-references
// by recency rank first, decimal scales in the value column; version 6: dictionary entries as
// distances from the column's previous one).
std::vector<uint8_t> encodePropertyColumns(const std::vector<PropertyRecord>& records,
                                           const PropertyDictionary& dictionary,
                                           PropertyGrouping grouping = PropertyGrouping::kSetRuns,
                                           uint8_t version = kPropertyStreamVersion);
Result<std::vector<PropertyRecord>> decodePropertyColumns(const uint8_t* data, size_t size,
                                                          const PropertyDictionary& dictionary,
                                                          uint8_t version = kPropertyStreamVersion);

// String forms of version 2 (exposed for tests): the 22-character IFC GlobalId as 16 bytes
// (false when `s` is not one), and back.
bool packGlobalId(const std::string& s, uint8_t out[16]);
std::string unpackGlobalId(const uint8_t bytes[16]);
// Canonical decimal text "-?(0|[1-9][0-9]*)(\.[0-9]+)?" with a magnitude below 2^53 (digits
// without the point) as (scale = digits after the point, negative, magnitude); false otherwise
// (and for "-0", "-0.0": no negative zero).
bool parseDecimal(const std::string& s, uint32_t* scale, bool* negative, uint64_t* magnitude);
std::string formatDecimal(uint32_t scale, bool negative, uint64_t magnitude);

}  // namespace mepack
