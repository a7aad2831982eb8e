// Geometric error of a contender's decoded output against the raw baseline, both as world-space
// triangle soups (compare/gltf_decode.h): symmetric Hausdorff and RMS distance and face-normal
// deviation from compare/surface_distance.h, plus the angular error of the stored vertex
// normals (what shading shows), measured here.
#pragma once

#include <string>

#include "pipeline/model.h"

namespace mepack::compare {

struct SurfaceMeasure {
  bool measured = false;
  std::string note;  // why not measured
  double hausdorff_m = 0, rms_m = 0;
  double hausdorff_relative = 0, rms_relative = 0;  // to the reference's bounding-box diagonal
  double diagonal_m = 0;
  double face_normal_mean_deg = 0, face_normal_max_deg = 0;
  // Vertex normals, interpolated at area-uniform samples of the candidate, against the
  // reference's interpolated vertex normals at the closest reference point.
  double normal_mean_deg = 0, normal_p99_deg = 0, normal_max_deg = 0;
};

struct SurfaceMeasureOptions {
  size_t samples = 20000;         // per surface, besides the vertices
  size_t normal_samples = 20000;  // for the vertex-normal error
};

// reference and candidate: world-space primitives with unit normals (same length as positions).
SurfaceMeasure measureSurface(const Primitive& reference, const Primitive& candidate, const SurfaceMeasureOptions& options = {});

// True when compare/surface_distance.h was available at build time.
bool surfaceMetricsAvailable();

}  // namespace mepack::compare
