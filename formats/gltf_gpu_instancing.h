// EXT_mesh_gpu_instancing output (-mi, WriteOptions::gpu_instancing) for the glTF writer.
//
// Components that reference one mesh, in groups of at least WriteOptions::min_instances, are
// written as a single node carrying the extension's per-instance TRANSLATION / ROTATION / SCALE
// accessors instead of one node each (one draw call with GPU instancing in engines that
// support it). Per-instance metadata is kept in the instanced node's extras as an array aligned
// with the instance order:
//   "extras": {"mepack": {"instances": [
//       {"name": "...", "id": "...", "class": "IfcPipeFitting", ..., "properties": [...]},  // instance 0
//       ...]}}
// each entry being exactly the object a one-node-per-component write puts in node.extras.mepack
// (formats/gltf_metadata.h componentExtras) plus the component's "name". Instance i of the node
// is the component whose entry is i; accessor element i is its transform.
//
// A component joins a group only when its transform is translation x rotation x positive
// scale (no shear, no mirror: the extension stores TRS) and it has no levels of detail (MSFT_lod
// is per node). The extension is declared required: a viewer without it would draw one
// instance at the origin, which is worse than refusing the file.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/gltf_writer.h"
#include "formats/result.h"
#include "formats/model_io.h"
#include "pipeline/model.h"

namespace mepack {

struct GpuInstanceGroups {
  std::vector<std::vector<uint32_t>> groups;  // component indices in component order
  std::vector<int32_t> group_of;              // per component: its group, or -1 (a node of its own)
};

// The groups to write; empty when options.gpu_instancing is off.
GpuInstanceGroups planGpuInstancing(const Model& model, const WriteOptions& options);

// Translation, rotation (unit quaternion x, y, z, w) and scale of an affine transform; false
// when it has shear, a mirror, a zero scale or a projective row.
bool decomposeTrs(const Transform& t, std::array<double, 3>& translation, std::array<double, 4>& rotation,
                  std::array<double, 3>& scale);

// Fills `node` for one group: mesh, the extension with its accessors, the extras array.
Status writeGpuInstancedNode(const Model& model, const std::vector<uint32_t>& group, int gltf_mesh,
                             GltfBuilder& builder, nlohmann::json& node);

// Reading (formats/gltf_reader.cpp): the components of one instanced node. `translations`,
// `rotations` and `scales` hold 3, 4 and 3 floats per instance (empty: the defaults), `extras`
// is the node's extras object (may be null), `world` the node's world transform and `base` the
// component the reader made of the node (name, mesh, metadata: used where an instance has no
// entry of its own). Instance i gets transform world x T_i x R_i x S_i.
Status expandGpuInstances(const std::vector<float>& translations, const std::vector<float>& rotations,
                          const std::vector<float>& scales, const nlohmann::json& extras, const Transform& world,
                          const Component& base, std::vector<Component>& out);

}  // namespace mepack
