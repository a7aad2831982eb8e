// The paper's similarity (section 4.1, Eq. 1-3) between a mesh and its simplified version, for
// the simplifier's stopping rule (section 4.2.3: "before each collapsing operation, the
// similarity between the simplified model and the original model is calculated").
//
// A compact, self-contained implementation so the simplifier does not depend on the instance
// stage; pipeline/similarity.h is the full one (discovery judgement, k-d tree, alignment).
// Vertices are the position-welded vertices of all primitives, relative to each mesh's AABB
// centre; normals area-weighted; A_i the adjacent triangle areas; the nearest neighbour under
// Eq. 1 (w1 = 0.8, w2 = 0.2) is exact (grid search bounded by w1 |P - Q|).
#pragma once

#include "pipeline/model.h"

namespace mepack {

double simplificationSimilarity(const Mesh& original, const Mesh& simplified);

}  // namespace mepack
