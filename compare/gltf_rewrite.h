// Editing a GltfAsset in place: append bufferViews and accessors, then drop what is no longer
// referenced and compact buffer 0. Used by the Draco and meshopt adapters, which replace the
// raw baseline's geometry accessors while keeping its nodes, names and extras untouched.
#pragma once

#include <cstdint>
#include <vector>

#include "compare/gltf_asset.h"

namespace mepack::compare {

// Appends `bytes` to buffer 0 (4-byte aligned) as a new bufferView; returns its index.
// target: 34962 (ARRAY_BUFFER), 34963 (ELEMENT_ARRAY_BUFFER) or 0 for none.
size_t appendBufferView(GltfAsset& asset, const std::vector<uint8_t>& bytes, int target = 0, size_t stride = 0);
size_t appendAccessor(GltfAsset& asset, nlohmann::json accessor);

// Removes accessors and bufferViews nothing references any more (renumbering references) and
// rewrites buffer 0 to hold only the referenced views.
void pruneAndCompact(GltfAsset& asset);

void addExtensionUsed(GltfAsset& asset, const std::string& name, bool required);

}  // namespace mepack::compare
