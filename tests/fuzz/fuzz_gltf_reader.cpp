// Fuzz target: the glTF 2.0 / GLB reader (formats/gltf_reader.h, tinygltf underneath) on bytes in
// memory, external files disallowed. A model it accepts must pass checkModel(): the reader
// promises indices in range, finite positions and consistent attribute arrays.
#include <cstddef>
#include <cstdint>

#include "formats/gltf_reader.h"
#include "pipeline/check_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mepack::Result<mepack::Model> model = mepack::readGltfFromMemory(data, size, "");
  if (model.ok() && !mepack::checkModel(model.value()).empty()) __builtin_trap();
  return 0;
}
