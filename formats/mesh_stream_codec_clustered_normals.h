// Normals the MEPACK_mesh_compression decoder regenerates by the pipeline's own method (stream
// flag bit 5, "clustered normals"; docs/extensions/MEPACK_mesh_compression.md, section
// "Clustered normals"). IFC inputs carry no normals: the pipeline makes them
// (pipeline/regenerate_normals.h, the paper's section 4.3.2) by clustering the triangles around
// each position. Sending those normals, and the vertices split for them, costs more than the
// positions; the stream instead names the method, its angle and its iteration cap, and the decoder
// runs the pipeline's clustering (the same C++ functions, clusterFanCos and fanClusterNormals) on
// the decoded positions. The JavaScript decoder (formats/js/mepack_decoder.js) ports these steps
// with the same double-precision operations in the same order, so both produce identical floats.
//
// Per position v (a vertex of the stream; the encoder welds equal positions): the non-degenerate
// triangles around v in corner order form v's fan, each with its unit face normal and its corner
// angle at v (the fixed polynomial atan of formats/mesh_stream_codec_normals.h, floored at 1e-12)
// as weight; the fan is clustered; each cluster's normal is the normalised weighted sum. Corners of
// degenerate triangles take v's heaviest cluster (or (0, 0, 1) when v has no other triangle).
// Output vertices are created in corner order, one per (position, cluster).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

// Method codes of the stream (u8).
enum class StreamNormalMethod : uint8_t { KMeans = 0, OnePass = 1, Crease = 2 };
constexpr uint8_t kMaxStreamNormalMethod = 2;
// Lloyd iterations a stream may ask for (the pipeline's default is 32).
constexpr int kMaxStreamKMeansIterations = 64;
// The clustering's work (FanClusterStats::work) a stream may cost: this much per corner plus a
// base. Real fans cost a few dozen units per corner (docs/normals.md); a hostile stream of large
// fans ends in an error instead of minutes of work.
constexpr uint64_t kClusterWorkPerCorner = 1024;
constexpr uint64_t kClusterWorkBase = uint64_t(1) << 20;

struct ClusteredNormalsParams {
  StreamNormalMethod method = StreamNormalMethod::KMeans;
  int max_iterations = 32;  // k-means Lloyd iterations per k, 0..kMaxStreamKMeansIterations
  double cos_beta = 0.5;    // two normals are "less than beta apart" when their dot product is above this
};

// positions: vertex positions (x, y, z floats); indices: triangles into them, each < the vertex
// count. Returns the split primitive (positions, normals, indices; corner c of the input is corner
// c of the output), or an error when a valence exceeds kMaxRegenerationValence or the work exceeds
// kClusterWorkPerCorner per corner plus kClusterWorkBase. work_out (optional) receives the work.
Result<Primitive> regenerateClusteredNormals(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                             const ClusteredNormalsParams& params, uint64_t* work_out = nullptr);

}  // namespace mepack
