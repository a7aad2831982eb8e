// Fuzz target: a whole GLB through `mepack decode` (formats/gltf_decode.h, draco_compression.h):
// GLB container, glTF JSON, inflate, geometry and property streams, EXT_meshopt_compression, Draco.
#include <cstddef>
#include <cstdint>

#include "formats/draco_compression.h"
#include "formats/gltf_decode.h"
#include "formats/gltf_document.h"
#include "formats/output_encoding_meshopt.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mepack::Result<mepack::GltfDocument> doc = mepack::parseGlb(data, size);
  if (!doc.ok()) return 0;
  if (!mepack::decodeMepack(doc.value()).ok()) return 0;
  if (mepack::decodeMeshopt(doc.value()).ok()) mepack::decodeDraco(doc.value());
  return 0;
}
