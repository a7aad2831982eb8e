// The paper's similarity (section 4.1, Eq. 1-3) between a mesh and its simplified version, for
// the simplifier's stopping rule (section 4.2.3: "before each collapsing operation, the
// similarity between the simplified model and the original model is calculated").
//
// A compact, self-contained implementation so the simplifier does not depend on the instance
// stage; pipeline/similarity.h is the full one (discovery judgement, k-d tree, alignment).
// With SimilaritySampling::Vertices, vertices are the position-welded vertices of all primitives, relative to each mesh's AABB
// centre; normals area-weighted; A_i the adjacent triangle areas; the nearest neighbour under
// Eq. 1 (w1 = 0.8, w2 = 0.2) is exact (grid search bounded by w1 |P - Q|).
#pragma once

#include "pipeline/model.h"

namespace mepack {

// Vertices: Eq. 1-3 over the meshes' vertices, as the paper writes them (for components being
// mapped onto each other, whose vertices correspond). Surface (the default): over the same
// number of area-uniform surface samples on each mesh -- a simplified mesh has far fewer
// vertices, in other places, so the vertex form scores an exactly collapsed flat grid at about
// 0.55 although its surface is unchanged (docs/simplification.md).
enum class SimilaritySampling { Vertices, Surface };
double simplificationSimilarity(const Mesh& original, const Mesh& simplified, SimilaritySampling sampling = SimilaritySampling::Surface);

}  // namespace mepack
