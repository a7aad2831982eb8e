// Decoding of compressed glTF into plain glTF 2.0: MEPACK_mesh_compression, MEPACK_properties
// (`mepack decode in.glb -o plain.glb`). Untrusted input: every length, offset and count is
// checked, inflation is capped by the declared sizes, and every failure is a one-line error.
#pragma once

#include <string>

#include "formats/gltf_document.h"
#include "formats/property_dictionary.h"
#include "formats/result.h"

namespace mepack {

struct DecodeStats {
  size_t primitives = 0;        // MEPACK primitives decoded
  size_t property_records = 0;  // extras restored
};

// Decodes every MEPACK_* extension of `doc` in place; the result uses no MEPACK extension.
Status decodeMepack(GltfDocument& doc, DecodeStats* stats = nullptr,
                    const PropertyDictionary& dictionary = builtinPropertyDictionary());

// Only the document-level tables of required mode: MEPACK_nodes back into nodes and the scene,
// the stream table of MEPACK_mesh_compression back into a location in every primitive (the
// layout of older files and of fallback mode). decodeMepack does this first; tools that inspect
// an encoded file's primitives or nodes can call it alone. A node stream compressed after the
// property stream (`"compression": "properties"`) needs the property dictionary.
Status expandMepackTables(GltfDocument& doc, const PropertyDictionary& dictionary = builtinPropertyDictionary());

// True when the document uses any MEPACK_* extension.
bool usesMepack(const GltfDocument& doc);

// Reads path, decodes, writes plain glTF to out_path (.glb or .gltf).
Status decodeFile(const std::string& path, const std::string& out_path, DecodeStats* stats = nullptr);

}  // namespace mepack
