// The standard glTF codecs as the harness applies them to any GLB (the raw baseline, or
// mepack's pipeline output for the "instancing + simplification feeding standard codecs"
// presets): KHR_draco_mesh_compression through libdraco (compare/contender_draco.cpp) and
// EXT_meshopt_compression + KHR_mesh_quantization through libmeshoptimizer
// (compare/contender_meshopt.cpp). Nodes, names, extras and materials are kept as they are.
#pragma once

#include <string>
#include <vector>

#include "compare/gltf_asset.h"
#include "formats/result.h"

namespace mepack::compare {

struct DracoSettings {
  int position_bits = 14, normal_bits = 10, texcoord_bits = 12;
  int level = 7;  // draco_encoder -cl: encode and decode speed = 10 - level
};

// `verify_seconds` accumulates the time of the check decode (which sets accessor counts), so
// callers can subtract it from the encode time.
Result<GltfAsset> encodeDracoAsset(const GltfAsset& input, const DracoSettings& settings, std::vector<std::string>& notes,
                                   double& verify_seconds);
Result<GltfAsset> encodeMeshoptAsset(const GltfAsset& input);

}  // namespace mepack::compare
