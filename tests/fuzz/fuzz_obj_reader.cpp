// Fuzz target: the Wavefront OBJ reader (formats/obj_reader.h) on text in memory, no .mtl lookup.
// A model it accepts must pass checkModel().
#include <cstddef>
#include <cstdint>

#include "formats/obj_reader.h"
#include "pipeline/check_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mepack::Result<mepack::Model> model = mepack::readObjFromMemory(reinterpret_cast<const char*>(data), size, "");
  if (model.ok() && !mepack::checkModel(model.value()).empty()) __builtin_trap();
  return 0;
}
