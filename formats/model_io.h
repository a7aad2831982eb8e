// Reading and writing models by file extension: .gltf, .glb, .obj, .ifc.
#pragma once

#include <string>
#include <vector>

#include "formats/output_encoding.h"
#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

struct ReadOptions {
  bool include_spaces = false;  // IFC: also import IfcSpace volumes
  int threads = 0;              // glTF: threads for node metadata (0 = all cores); same model for any count
};

struct WriteOptions {
  bool binary = true;           // unused by writeModel, where the extension decides: .glb binary, .gltf JSON + .bin
  bool gpu_instancing = false;  // -mi: EXT_mesh_gpu_instancing for groups of at least min_instances
  int min_instances = 8;
  // Primitives whose geometry equals an earlier one's bit for bit (material variants of the
  // instancing stage, pipeline/instance_geometry.h) reference its accessors: geometry stored
  // once. Off by default so that convert writes what it reads; optimize turns it on.
  bool share_geometry = false;
  bool pretty_json = false;     // indent the JSON of a .gltf
  bool embed_buffers = false;   // .gltf: buffer as a base64 data URI instead of an external .bin
  EncodeOptions encode;         // transmission codec (formats/output_encoding.h); plain by default
};

// Reads any supported format; the error names the file and what is wrong with it.
Result<Model> readModel(const std::string& path, const ReadOptions& options = {});

// Writes by extension (.glb/.gltf). The file is written to a temporary name and renamed,
// so a failure never leaves a half-written output.
Status writeModel(const Model& model, const std::string& path, const WriteOptions& options = {});

// Writes bytes to path atomically (temporary file in the same folder, then rename). Missing
// parent folders are created. On any failure the temporary file is removed and path is left
// as it was.
Status writeFileAtomically(const std::string& path, const void* data, size_t size);

// The same for a file made of several parts written one after the other (GLB header, JSON, BIN).
struct ByteSpan {
  const void* data;
  size_t size;
};
Status writeFileAtomically(const std::string& path, const std::vector<ByteSpan>& parts);

// Lower-case extension of path including the dot (".glb"), "" when there is none.
std::string fileExtension(const std::string& path);

}  // namespace mepack
