// Geometric error of a contender's decoded output against the raw baseline, both as world-space
// triangle soups (compare/gltf_decode.h).
//
// Built on compare/surface_distance.h (its BVH, closest-point query and deterministic
// area-uniform sampler) with the same definitions: symmetric Hausdorff distance = max over both
// directions of the farthest query point; RMS over the area samples of both directions;
// relative values divide by the reference's bounding-box diagonal. Two changes for a harness
// that measures ~20 outputs per model: the reference's BVH and sample points are built once per
// model (ReferenceSurface), and the vertex queries use each surface's distinct vertex positions
// (capped, deterministic stride) instead of every triangle corner, which repeats each vertex
// about six times. Normal error (shading): at each area sample of the output, the angle between
// its interpolated vertex normal and the reference's interpolated vertex normal at the nearest
// reference point; where several reference points are about as near (within
// normal_match_slack_m = 1 mm of the nearest distance: the far side of a thin wall, a coincident
// back face of double-sided IFC geometry, overlapping parts), the smallest of their angles.
// A flipped or wrong normal still reads large unless a matching reference surface lies within
// that slack. Reported as mean, 99th percentile and maximum over the output's samples. The
// face-normal deviation (samples of both surfaces, the same matching) is reported as well.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pipeline/model.h"

namespace mepack::compare {

struct SurfaceMeasure {
  bool measured = false;
  std::string note;  // why not measured
  double hausdorff_m = 0, rms_m = 0;
  double hausdorff_relative = 0, rms_relative = 0;  // to the reference's bounding-box diagonal
  double diagonal_m = 0;
  double face_normal_mean_deg = 0, face_normal_max_deg = 0;
  double normal_mean_deg = 0, normal_p99_deg = 0, normal_max_deg = 0;
};

struct SurfaceMeasureOptions {
  size_t samples = 20000;         // area-uniform samples per surface
  size_t max_vertices = 100000;   // distinct vertex positions queried per surface (deterministic stride beyond)
  unsigned threads = 0;           // 0 = all cores
  // Normal error: reference points up to this much farther than the nearest one are candidates
  // for the match (the smallest angle counts); see the header comment.
  double normal_match_slack_m = 0.001;
};

// True when compare/surface_distance.h was available at build time.
bool surfaceMetricsAvailable();

// The raw baseline's surface, prepared once per model.
class ReferenceSurface {
 public:
  // reference: world-space primitive with unit normals (same length as positions).
  ReferenceSurface(const Primitive& reference, const SurfaceMeasureOptions& options = {});
  ~ReferenceSurface();
  SurfaceMeasure measure(const Primitive& candidate) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mepack::compare
