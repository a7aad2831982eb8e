// The mesh table of MEPACK_nodes (docs/extensions/MEPACK_nodes.md, "Mesh table"): in required
// mode every primitive is a geometry stream, and its accessors hold nothing a decoder needs
// that the stream does not hold too (count, type, and POSITION min/max, which both decoders
// compute from the decoded floats anyway). The "meshes" column keeps per primitive only what
// the stream cannot tell: its stream, material, and the counts the accessors check; the JSON
// then has no meshes and no accessors (Elektro_080729: 0.9 of its 1.2 kB of JSON after gzip).
#pragma once

#include <nlohmann/json.hpp>

#include "formats/result.h"

namespace mepack {

// The "meshes" column of the document's meshes (one array of primitive rows per mesh), or null
// when some mesh or primitive holds more than the column can carry (a name, a plain primitive,
// an accessor with data, an index type other than the encoder's rule); the document is unchanged.
nlohmann::json meshTableOf(const nlohmann::json& doc);

// The meshes and accessors of a "meshes" column, into a document that has neither. Untrusted:
// every row is checked (counts below 2^32, material in range); errors are one line.
Status expandMeshTable(nlohmann::json& doc, const nlohmann::json& column);

}  // namespace mepack
