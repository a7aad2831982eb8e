// A second simplification candidate per mesh: meshoptimizer's edge collapse (meshopt_simplify,
// 0.18), run at the same absolute error bound as the paper's simplifier and verified by the same
// dense measurement as the error budget (pipeline/error_budget.h), so the stage can keep
// whichever result stores fewer triangles (pipeline/simplify.cpp; docs/simplification.md).
//
// meshopt_simplify keeps vertices where they are (it only chooses which to drop) and bounds its
// own quadric error, which is not a Hausdorff bound; so every result is measured against the
// input and the target error is lowered until the measurement is within the bound.
#pragma once

#include <cstddef>

#include "pipeline/model.h"

namespace mepack {

struct MeshoptCandidateOptions {
  // Work to this fraction of the bound: the dense measurement samples the surface, so a small
  // margin keeps the error budget's own check (same samples) well within the share.
  double margin = 0.9;
  // Tries with a lower target error when the measured deviation is over the bound.
  int attempts = 3;
  // Dense measurement: 4 area samples per triangle within these limits, plus all vertices (as
  // ErrorBudgetOptions::min_verify_samples / max_verify_samples).
  size_t min_samples = 2000;
  size_t max_samples = 20000;
};

struct MeshoptCandidate {
  bool valid = false;  // a result within the bound with fewer triangles than the input
  Mesh mesh;
  double deviation = 0;  // measured symmetric Hausdorff distance to the input (mesh units)
  int attempts = 0;
};

// Simplifies every primitive of `mesh` with meshopt_simplify at `tolerance` (mesh units, absolute)
// times options.margin, measured against `reference` (the original input; `mesh` may already be
// a simplified version of it). Primitive borders are locked when the mesh has several primitives,
// so that neighbouring parts of different materials keep a common border.
MeshoptCandidate meshoptCandidate(const Mesh& mesh, const Mesh& reference, double tolerance,
                                  const MeshoptCandidateOptions& options = {});

// Symmetric Hausdorff distance between two versions of a mesh (mesh units) by dense area samples
// (4 per triangle of the larger, within [min_samples, max_samples]) plus all vertices;
// infinity when only one of them has area.
double denseMeshDeviation(const Mesh& a, const Mesh& b, size_t min_samples, size_t max_samples);

}  // namespace mepack
