// Normals the MEPACK_mesh_compression decoder regenerates instead of reading them (stream
// version 2, flag "regenerate normals"; docs/extensions/MEPACK_mesh_compression.md, section
// "Regenerated normals"). The encoder drops a primitive's normals only when this function,
// run on the decoded positions, reproduces every sent normal within a stated angle, so a viewer
// sees the same shading; the bytes of the normals and of the vertices split only for them are
// saved. The JavaScript decoder (formats/js/mepack_decoder.js) implements the same steps with
// the same double-precision operations in the same order, so both produce identical floats.
//
// Crease-angle smoothing per corner: the normal at corner (t, v) is the angle-weighted sum
// (Thürmer and Wüthrich, as pipeline/regenerate_normals.h) of the unit normals of the triangles
// around v whose unit normal is within the crease angle of t's (dot >= crease_cos), t itself
// always included; the corner angles come from a fixed polynomial atan. Corners of one position with equal normals
// share an output vertex; the others split it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

// A position used by more triangle corners than this cannot carry regenerated normals (the
// work per corner is proportional to the valence; the bound keeps hostile streams cheap).
constexpr uint32_t kMaxRegenerationValence = 512;

// positions: welded vertex positions (x, y, z floats); indices: triangles into them, each < the
// vertex count. Returns the split primitive (positions, normals, indices; corner c of the input
// is corner c of the output) or an error when a valence exceeds kMaxRegenerationValence.
Result<Primitive> regenerateStreamNormals(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                          float crease_cos);

// Unit face normal of every triangle (three doubles, zero for a degenerate triangle) and the
// angle at every corner (fixed polynomial atan), in double precision from the float positions;
// shared by the regenerations and the normal prediction.
void streamFacesAndCornerAngles(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                std::vector<double>& unit, std::vector<double>& corner_angle);

// Normal prediction of stream version 3 (flag "normals predicted"): for every vertex the
// angle-weighted sum of the unit normals of the triangles that use it (the same face normals and
// corner angles as regenerateStreamNormals, summed in corner order; no crease, no split), which
// is what the pipeline's clustered normals are (one vertex per cluster), then its octahedral
// code on `bits` bits by rounding the projection (+Y for a vertex without triangles). The stream
// sends the sent code minus this prediction, mostly 0 or +-1.
void predictNormalCodes(const std::vector<float>& positions, const std::vector<uint32_t>& indices, int bits,
                        std::vector<uint32_t>& u, std::vector<uint32_t>& v);

}  // namespace mepack
