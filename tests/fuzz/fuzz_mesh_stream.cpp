// Fuzz target: the MEPACK_mesh_compression geometry stream decoder (formats/mesh_stream_codec.h).
#include <cstddef>
#include <cstdint>

#include "formats/mesh_stream_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mepack::Result<mepack::Primitive> p = mepack::decodeMeshStream(data, size);
  if (p.ok()) {
    for (uint32_t i : p.value().indices) {
      if (i >= p.value().vertexCount()) __builtin_trap();  // the decoder promised valid indices
    }
  }
  return 0;
}
