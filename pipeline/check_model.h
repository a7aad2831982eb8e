// Consistency checks on a model, used by every reader before handing a model on.
#pragma once

#include <string>

#include "pipeline/model.h"

namespace mepack {

// Returns "" when the model is consistent, else a one-line description of the first problem:
// non-finite positions or normals, indices out of range, attribute arrays of the wrong size,
// component references to missing meshes or materials, non-finite transforms.
std::string checkModel(const Model& model);

}  // namespace mepack
