// Which simplification level of a mesh sends the fewest bytes under the error budget.
//
// Simplification and position quantization draw on the same per-component budget
// (pipeline/error_budget.h): whatever deviation the simplified mesh keeps is taken from the
// quantization of its vertices. Removing triangles up to the whole share is therefore not always
// smallest: on meshes whose last collapses gain few triangles, the bits of precision the
// quantization loses cost more. So the budget's check after the stage compares a few levels per
// mesh by the size of their geometry stream at the quantization each would leave, and keeps the
// smallest (enforceSimplificationBudget, ErrorBudgetOptions::choose_by_bytes).
#pragma once

#include <cstddef>

#include "pipeline/model.h"
#include "pipeline/regenerate_normals.h"

namespace mepack {

// Estimated bytes of a version of model.meshes[mesh_index]: its normals rebuilt as the normals
// stage will (`normals`, with the components of `model` that draw the mesh; none when null or
// method Keep: then the input's normals, if any), each primitive encoded as a MEPACK mesh stream
// (formats/mesh_stream_codec.h, default options with made_normals = `normals`, as mepack optimize
// encodes: normals dropped where the decoder rebuilds them)
// with positions within `position_tolerance` (mesh units), deflated at level 9, summed.
size_t estimatedGeometryBytes(const Mesh& mesh, double position_tolerance, const Model& model, size_t mesh_index,
                              const NormalOptions* normals);

}  // namespace mepack
