// Measured quantization: a mesh's position tolerance may grow past what the budget's composition
// leaves it (meshQuantizationTolerance) as long as the decoded mesh, measured against the stage
// input, stays within the budget.
//
// The composition in pipeline/error_budget.h adds worst cases: the simplification's largest
// deviation, wherever it is, plus the quantization's Euclidean bound, as if every vertex moved by
// it at that very place and straight off the surface. A vertex on an axis-aligned face moves off
// the surface by one axis's rounding only (sqrt 3 less than the bound), moves along the surface
// cost nothing, and the simplification's worst spot rarely meets the worst rounding. So for each
// mesh this step tries a few larger tolerances, decodes the mesh on every grid the encoder may
// choose at that tolerance (formats/mesh_stream_codec.h decodedOnEveryGrid), measures the
// symmetric Hausdorff distance to the stage input as the simplification check does
// (meshDeviation), and keeps the largest tolerance whose deviation, with weld, translation and
// each component's instance deviation, stays within the budget (times a margin for sampling).
#pragma once

#include <cstddef>
#include <vector>

#include "formats/mesh_stream_codec.h"
#include "pipeline/error_budget.h"
#include "pipeline/model.h"

namespace mepack {

struct QuantizationMeasureOptions {
  // Tolerance factors tried per mesh, largest first; the first that fits is kept, after
  // refine_steps bisections between it and the factor before it, which did not fit. Measured on
  // five real models (docs/error-budget.md): three steps took 1.2_Boiler from 12731 to 12611
  // gzip bytes and UseCase1_1 from 11843 to 11736; Elektro went from 8677 to 8732.
  std::vector<double> factors = {3.0, 2.5, 2.0, 1.7, 1.45, 1.25, 1.1};
  int refine_steps = 3;
  // The measured deviation may use this share of what the budget leaves the mesh: the dense
  // sampling can miss the very largest distance by a little.
  double margin = 0.95;
  // The writer's stream options (only what decides the grid matters: position_bits must be 0,
  // exact_step, stream_version). Each candidate's tolerance replaces position_tolerance.
  MeshStreamOptions stream;
  int threads = 0;  // 0 = all cores
};

struct QuantizationMeasureStats {
  size_t meshes_measured = 0;   // meshes tried
  size_t meshes_widened = 0;    // meshes that kept a larger tolerance
  size_t meshes_shared = 0;     // skipped: a primitive's geometry is in another mesh too (stored once)
  double largest_deviation = 0; // mesh units: largest measured deviation kept
  // Per mesh, mesh units: the measured deviation of the decoded mesh at the kept tolerance, or -1
  // where the mesh kept its bound-based tolerance (componentBound's mesh_measured_deviation).
  std::vector<double> mesh_deviation;
};

// tolerance: per mesh, the bound-based tolerances (meshQuantizationTolerance), widened in place.
// stage_input: per mesh, the mesh as the simplification stage received it (model.meshes when
// nothing was simplified). component_deviation: instance deviation per component (world).
QuantizationMeasureStats widenQuantizationByMeasurement(const Model& model, const std::vector<Mesh>& stage_input,
                                                        const ErrorBudgetSplit& split,
                                                        const std::vector<double>& component_deviation,
                                                        const ErrorBudgetOptions& budget,
                                                        const QuantizationMeasureOptions& options,
                                                        std::vector<double>& tolerance);

}  // namespace mepack
