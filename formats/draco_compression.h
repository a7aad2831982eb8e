// KHR_draco_mesh_compression output through the Draco library (libdraco 1.5.5): every triangle
// primitive with float attributes becomes a Draco mesh in its own bufferView; the accessors
// lose their bufferViews (the extension is required), as the Khronos spec prescribes.
#pragma once

#include "formats/gltf_document.h"
#include "formats/result.h"

namespace mepack {

struct DracoOptions {
  int level = 7;            // Draco compression level 0..10 (speed = 10 - level)
  int position_bits = 14;   // glTF-Transform's and gltfpack's default
  int normal_bits = 10;
  int uv_bits = 12;
  int color_bits = 8;
};

struct DracoStats {
  size_t primitives = 0;
  size_t skipped_primitives = 0;
  size_t bytes = 0;  // Draco buffers
};

// Encodes `doc` in place. Fails on input that already uses a mesh compression extension.
Status encodeDraco(GltfDocument& doc, const DracoOptions& options, DracoStats* stats = nullptr);

// Decodes every KHR_draco_mesh_compression primitive to plain accessors (for benchmarks and
// `mepack decode`). Untrusted input: Draco's decoder checks its stream; counts are checked here.
Status decodeDraco(GltfDocument& doc);

}  // namespace mepack
