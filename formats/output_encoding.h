// Choosing the transmission encoding of a written glTF: plain, our MEPACK_* extensions, or the
// standard KHR_draco_mesh_compression / EXT_meshopt_compression / KHR_mesh_quantization.
// The writer (formats/gltf_writer.h) builds the plain document; the chosen codec then
// rewrites it (formats/gltf_document.h), so every codec combines with instancing, LODs and
// whatever else the writer emits.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "formats/draco_compression.h"
#include "formats/gltf_document.h"
#include "formats/mepack_extension.h"
#include "formats/output_encoding_meshopt.h"
#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {
struct WriteOptions;
}

namespace mepack {

enum class OutputCodec { None, Mepack, Draco, Meshopt, Quantize };

const char* outputCodecName(OutputCodec codec);  // "none", "mepack", "draco", "meshopt", "quantize"
bool parseOutputCodec(const std::string& name, OutputCodec& out);

struct EncodeOptions {
  OutputCodec codec = OutputCodec::None;
  MepackEncodeOptions mepack;  // --mepack: -vp (0 = from the tolerance), --normal-codec, --fallback
  DracoOptions draco;          // --draco: level, -vp, -vn
  int meshopt_level = 2;       // -c / -cc (both write the same: no filters yet)
  QuantizeOptions quantize;    // --codec quantize and meshopt: KHR_mesh_quantization positions (-vp up to 16)
};

// Rewrites a plain document with the chosen codec. `stats` (may be null) receives a JSON object
// of the codec's counts for the report.
Status encodeDocument(GltfDocument& doc, const EncodeOptions& options, nlohmann::json* stats = nullptr);

// Writes `model` as .glb/.gltf encoded with options.encode (the writer builds the plain document
// with the other write options, then the codec rewrites it). `stats` as for encodeDocument.
Status writeEncodedModel(const Model& model, const std::string& path, const WriteOptions& options,
                         nlohmann::json* stats = nullptr);

// True when the glTF/GLB at path uses an extension that decodeDocument must undo before a
// plain glTF reader sees it. *doc receives the parsed document then.
bool readIfCompressed(const std::string& path, GltfDocument* doc);

// Decodes every compression extension we know (MEPACK_*, KHR_draco_mesh_compression,
// EXT_meshopt_compression) into plain glTF (KHR_mesh_quantization stays). Documents without them are left as they are.
Status decodeDocument(GltfDocument& doc);

}  // namespace mepack
