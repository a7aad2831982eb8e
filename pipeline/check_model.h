// Consistency checks on a model, used by every reader before handing a model on.
#pragma once

#include <string>

#include "pipeline/model.h"

namespace mepack {

// Returns "" when the model is consistent, else a one-line description of the first problem:
// non-finite positions or normals, indices out of range, attribute arrays of the wrong size,
// component references to missing meshes or materials, non-finite transforms.
std::string checkModel(const Model& model);

// Returns "" when a component transform can be written to glTF and drawn, else why not:
// non-finite or beyond kMaxTransformMagnitude (it would overflow glTF's 32-bit floats), not
// affine, or singular (a zero scale: glTF requires a matrix that decomposes into TRS).
constexpr double kMaxTransformMagnitude = 1e18;
std::string transformProblem(const Transform& transform);

}  // namespace mepack
