#include "formats/output_encoding.h"

#include <cstring>
#include <fstream>

#include "formats/gltf_decode.h"
#include "formats/gltf_writer.h"
#include "formats/model_io.h"
#include "pipeline/check_model.h"

namespace mepack {

const char* outputCodecName(OutputCodec codec) {
  switch (codec) {
    case OutputCodec::None: return "none";
    case OutputCodec::Mepack: return "mepack";
    case OutputCodec::Draco: return "draco";
    case OutputCodec::Meshopt: return "meshopt";
    case OutputCodec::Quantize: return "quantize";
  }
  return "none";
}

bool parseOutputCodec(const std::string& name, OutputCodec& out) {
  for (OutputCodec c : {OutputCodec::None, OutputCodec::Mepack, OutputCodec::Draco, OutputCodec::Meshopt, OutputCodec::Quantize}) {
    if (name == outputCodecName(c)) {
      out = c;
      return true;
    }
  }
  return false;
}

Status encodeDocument(GltfDocument& doc, const EncodeOptions& options, nlohmann::json* stats) {
  nlohmann::json s = {{"codec", outputCodecName(options.codec)}};
  switch (options.codec) {
    case OutputCodec::None: break;
    case OutputCodec::Mepack: {
      MepackEncodeStats m;
      MEPACK_RETURN_IF_ERROR(encodeMepack(doc, options.mepack, &m));
      s["primitives"] = m.primitives;
      s["skipped_primitives"] = m.skipped_primitives;
      s["regenerated_normal_primitives"] = m.regenerated_normal_primitives;
      s["blocks"] = m.blocks;
      s["mesh_stream_bytes"] = m.mesh_bytes_raw;
      s["mesh_deflated_bytes"] = m.mesh_bytes;
      s["property_records"] = m.property_records;
      s["property_json_bytes"] = m.property_json_bytes;
      s["property_token_bytes"] = m.property_bytes_raw;
      s["property_deflated_bytes"] = m.property_bytes;
      s["max_position_error_m"] = m.max_position_error;
      s["table_nodes"] = m.table_nodes;
      s["node_stream_bytes"] = m.node_stream_bytes;
      s["node_stream_in_properties"] = m.node_stream_in_properties;  // then in property_deflated_bytes
      s["max_translation_move_m"] = m.max_translation_move;
      s["shared_accessors"] = m.shared_accessors;
      s["normal_codec"] = normalCodecName(options.mepack.mesh.normal_codec);
      s["fallback"] = options.mepack.fallback;
      break;
    }
    case OutputCodec::Draco: {
      DracoStats d;
      MEPACK_RETURN_IF_ERROR(encodeDraco(doc, options.draco, &d));
      s["primitives"] = d.primitives;
      s["skipped_primitives"] = d.skipped_primitives;
      s["draco_bytes"] = d.bytes;
      s["level"] = options.draco.level;
      s["position_bits"] = options.draco.position_bits;
      s["normal_bits"] = options.draco.normal_bits;
      break;
    }
    case OutputCodec::Meshopt:
    case OutputCodec::Quantize: {
      QuantizeStats q;
      MEPACK_RETURN_IF_ERROR(quantizeMeshes(doc, options.quantize, &q));
      s["quantized_meshes"] = q.meshes;
      s["float_meshes"] = q.skipped_meshes;
      s["primitives"] = q.primitives;
      s["max_position_error_m"] = q.max_position_error;
      if (options.codec == OutputCodec::Meshopt) {
        MeshoptStats m;
        MEPACK_RETURN_IF_ERROR(compressMeshopt(doc, &m));
        s["meshopt_views"] = m.views;
        s["meshopt_bytes_before"] = m.bytes_before;
        s["meshopt_bytes"] = m.bytes_after;
      }
      break;
    }
  }
  if (stats) *stats = s;
  return Status();
}

Status writeEncodedModel(const Model& model, const std::string& path, const WriteOptions& options,
                         nlohmann::json* stats) {
  std::string problem = checkModel(model);
  if (!problem.empty()) return Status::error(path + ": refusing to write an inconsistent model: " + problem);
  // The writer's JSON tree is handed over as it is (no print + parse round trip).
  Result<GltfDocument> built = buildGltfDocument(model, options, GltfWriteHooks{}, "", false);
  if (!built.ok()) return Status::error(path + ": " + built.error());
  GltfDocument doc = built.take();
  Status s = encodeDocument(doc, options.encode, stats);
  if (!s.ok()) return Status::error(path + ": " + s.message());
  return writeGltfDocument(doc, path);
}

bool readIfCompressed(const std::string& path, GltfDocument* doc) {
  // Cheap test first: the extension names appear in the JSON text.
  std::ifstream in(path, std::ios::binary);
  std::string head(1 << 20, '\0');
  in.read(&head[0], std::streamsize(head.size()));
  head.resize(size_t(in.gcount()));
  if (head.find("MEPACK_") == std::string::npos && head.find("KHR_draco_mesh_compression") == std::string::npos &&
      head.find(kExtMeshoptCompression) == std::string::npos) {
    return false;
  }
  Result<GltfDocument> parsed = readGltfDocument(path);
  if (!parsed.ok()) return false;  // the plain reader reports the problem
  const nlohmann::json used = parsed.value().json.value("extensionsUsed", nlohmann::json::array());
  bool compressed = false;
  for (const nlohmann::json& name : used) {
    if (name == kMepackMeshCompression || name == kMepackProperties || name == kMepackNodes || name == "KHR_draco_mesh_compression" ||
        name == kExtMeshoptCompression) {
      compressed = true;
    }
  }
  if (compressed && doc) *doc = parsed.take();
  return compressed;
}

Status decodeDocument(GltfDocument& doc) {
  if (usesMepack(doc)) MEPACK_RETURN_IF_ERROR(decodeMepack(doc));
  if (usesMeshopt(doc)) MEPACK_RETURN_IF_ERROR(decodeMeshopt(doc));
  return decodeDraco(doc);
}

}  // namespace mepack
