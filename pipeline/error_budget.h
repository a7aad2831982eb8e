// One geometric error budget for the whole optimize pipeline, split between the stages that
// move surfaces, so that every component of the output stays within it of its input.
//
// Each stage bounds its own step as a Hausdorff distance (a metric), so the steps compose by the
// triangle inequality. For a component c drawn with mesh m:
//
//   d(input_c, output_c) <= weld + dev_instance(c) + dev_simplify(m) * s_c + quantization + translation
//
// where weld is the largest move of a welded vertex (sqrt(3) x the per-axis epsilon), dev_instance
// the verified deviation of the representative placed for c from c's own geometry
// (pipeline/instance.h), dev_simplify the deviation of the simplified representative from
// itself, s_c the largest stretch of c's transform, and quantization the Euclidean bound the
// encoder is given (formats/mesh_stream_codec.h position_tolerance), translation the largest
// rigid move of c by the encoder's rounding of its node translation (a fixed share). Normals, property coding
// and the draw-order work of the writer do not move positions. Levels of detail (--lod) are
// coarser on purpose and not part of the budget.
//
// The split (docs/error-budget.md has the measurements behind the defaults):
//   - quantization: a small fixed share. Halving the quantization step costs one bit per axis
//     per stored vertex, a few per cent of the output, while the budget it frees is worth far
//     more to simplification and instancing.
//   - instancing: budget - weld - quantization - a floor kept for simplification; matches up to
//     that deviation are accepted.
//   - simplification: per mesh, what its worst instanced component left:
//     budget - weld - quantization - max over c of dev_instance(c). A mesh whose group mapped
//     exactly (the common case: copies) keeps nearly the whole budget; the worst group still
//     gets the floor.
// The simplification guard samples the surface, so after the stage every simplified mesh is
// measured densely against its input; one that exceeds its share is simplified again with a
// tighter bound, and kept as it was if that fails too. The largest per-component bound that
// results is reported (errorBudgetJson), so the guarantee is checked on every run.
#pragma once

#include <cstddef>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/model.h"
#include "pipeline/regenerate_normals.h"
#include "pipeline/simplify.h"

namespace mepack {

struct ErrorBudgetOptions {
  // Largest deviation of any component's output surface from its input, metres (world).
  // <= 0 turns the budget off: each stage then uses its own bound (InstanceOptions::tolerance,
  // SimplifyOptions::max_error, the encoder's position tolerance), as before the budget existed.
  double max_error = 1e-3;
  // Share of the budget for position quantization by the encoder (fraction of max_error).
  // 0.15 from the measurements in docs/error-budget.md: on the real models the bytes fall as
  // the share grows (+10 % over the session-2 output at 0.05, +4 % at 0.15) while simplification
  // loses triangles (median stored/raw 57.1 % at 0.05, 58.9 % at 0.15, 61.7 % at 0.3, over the
  // issue's 60 %); on checkin the share also comes off the instancing tolerance, and 0.1-0.15
  // send the fewest bytes.
  double quantization_share = 0.15;
  // Share reserved for simplifying the worst-matched instance group (fraction of max_error):
  // the instancing tolerance is what is left after weld, quantization and this floor. 0 by
  // default: a near copy mapped at the tolerance saves more as an instance than its separate
  // mesh would by simplification (checkin: 203.1 kB sent at 0, 207.0 kB at 0.05, 211.0 kB at 0.1).
  double simplify_floor_share = 0.0;
  // Share for the encoder's rounding of node translations to short decimals (fraction of
  // max_error; MepackEncodeOptions::translation_tolerance, docs/extensions/MEPACK_nodes.md): a
  // component moves rigidly by at most this much. Most translations are float32 noise like
  // 1.9326997 (1.9327 within 3 um). Measured with --budget-translation on the 11 real models
  // (compare/peer_check.sh, whole file gzip -9): 0.005 (5 um) sent the fewest bytes on 7 of them
  // (Elektro_080729 9768 -> 9331, AC11 26140 -> 25727 bytes against 0), 0.01 and 0.03 no fewer
  // (what they take from the other stages costs as much as the shorter decimals save).
  double translation_share = 0.005;
  // Explicit stage bounds in metres, each used instead of its share when > 0 (the CLI's
  // --vp-tolerance, --instance-tolerance, --simplify-error). simplify_cap bounds every mesh's
  // simplification share from above.
  double quantization = 0;
  double instance_tolerance = 0;
  double simplify_cap = 0;
  // Give each mesh's quantization what the other stages left for it (meshQuantizationTolerance)
  // instead of the fixed share alone. Only MEPACK_* takes per-mesh tolerances; the other codecs
  // get the fixed share.
  bool adaptive_quantization = true;
  // Measure every simplified mesh against its input after the stage (dense sampling) and
  // re-simplify or revert the ones over their share. Off: the guard's sampled bound is trusted.
  bool verify_simplification = true;
  // Area samples per surface for that measurement: 4 per triangle, within these limits.
  size_t min_verify_samples = 2000;
  size_t max_verify_samples = 20000;
  // After the check, choose per simplified mesh among a few simplification levels (the stage's
  // result, the paper's simplifier and meshopt at lower bounds, the input) the one whose geometry
  // stream is estimated smallest (pipeline/error_budget_levels.h): a triangle less is not worth
  // every bit of position precision it takes from the quantization that comes after. Needs the
  // split (enforceSimplificationBudget's `split`); off: the stage's result is kept.
  bool choose_by_bytes = true;
  // Let a mesh's quantization take more than its bound-based tolerance where the measured
  // deviation of the decoded mesh from the stage input allows it (pipeline/error_budget_quantization.h):
  // the composition adds worst cases (every vertex moved by the full Euclidean bound, at the
  // place where simplification deviated most), which the surface rarely meets. Only MEPACK_*
  // takes per-mesh tolerances (adaptive_quantization).
  bool measure_quantization = true;
};

// The budget in metres, stage by stage.
struct ErrorBudgetSplit {
  bool enabled = false;
  double budget = 0;              // max_error
  double weld = 0;                // largest move of a welded vertex
  double translation = 0;         // largest move of a node translation by the encoder (Euclidean)
  double quantization = 0;        // Euclidean position error allowed to the encoder (world)
  double instance_tolerance = 0;  // largest accepted instance deviation
  double simplify_floor = 0;      // share left for a mesh whose group used the whole instance tolerance
  double simplify_max = 0;        // share of a mesh that instancing did not move
};

// Splits options.max_error. weld_epsilon: the weld stage's per-axis epsilon (0 when it is off).
// Shares are clamped so that no stage gets a negative bound; a budget smaller than weld plus
// the explicit bounds leaves simplification nothing (it is then skipped, never overdrawn).
ErrorBudgetSplit splitErrorBudget(const ErrorBudgetOptions& options, double weld_epsilon);

// Simplification share of a mesh whose components deviate at most instance_deviation after
// instancing: simplify_max - instance_deviation, capped by options.simplify_cap, >= 0.
double simplificationShare(const ErrorBudgetSplit& split, const ErrorBudgetOptions& options, double instance_deviation);

// Meshes with the same geometry (positions and indices of every primitive, materials aside:
// the instance stage's material variants, pipeline/instance.h share_geometry) get the smallest
// share among them, so that they simplify alike and the writer can still store them once.
void equalizeSharesOfEqualGeometry(const Model& model, std::vector<double>& share);

// Largest stretch of the transforms of the components drawing each mesh (1 for meshes no
// component draws), so that world-space shares become bounds in each mesh's own units.
std::vector<double> meshWorldScale(const Model& model);

// Per mesh: the largest instance deviation of the components drawing it (component_deviation
// from InstanceStats, indexed like model.components; may be empty).
std::vector<double> meshInstanceDeviation(const Model& model, const std::vector<double>& component_deviation);

// Symmetric Hausdorff distance between two versions of a mesh in its own units, by dense
// area-uniform sampling of both plus their vertices (compare/surface_distance.h), with the
// sample counts of `options` (min/max_verify_samples). Infinity when it cannot be measured.
double meshDeviation(const Mesh& a, const Mesh& b, const ErrorBudgetOptions& options);

// What the dense check after simplification found and did.
struct SimplifyBudgetCheck {
  size_t meshes_measured = 0;     // simplified meshes measured against their input
  size_t meshes_resimplified = 0; // over their share, simplified again with a tighter bound (and then within)
  size_t meshes_reverted = 0;     // still over after that: the input mesh was kept
  size_t triangles_restored = 0;  // triangles the re-simplifications and reverts gave back
  double largest_deviation = 0;   // metres, world: largest measured simplification deviation kept
  double largest_share_used = 0;  // largest deviation / share over the kept meshes (<= 1)
  size_t meshes_relevelled = 0;   // choose_by_bytes kept another level than the stage's result
  size_t estimated_bytes_saved = 0;  // by those choices, as estimated (geometry stream, deflated)
  std::vector<double> mesh_deviation;  // per mesh of `before`: measured deviation kept (world, 0 when unchanged)
};

// The dense check: `before` are the meshes as the simplification stage got them (same indices
// as model.meshes; meshes appended by the stage, the LODs, are not checked); `share` the
// per-mesh budget (metres, world); `world_scale` from meshWorldScale. With `split` and
// options.choose_by_bytes, each simplified mesh then gets the level with the smallest estimated
// geometry stream (normals as `normals` will make them: the pipeline's normal options, or null
// when that stage does not run). Meshes are measured in parallel and the result does not depend on the thread count.
SimplifyBudgetCheck enforceSimplificationBudget(Model& model, const std::vector<Mesh>& before,
                                                const std::vector<double>& share, const std::vector<double>& world_scale,
                                                const SimplifyOptions& simplify, const ErrorBudgetOptions& options,
                                                const ErrorBudgetSplit* split = nullptr, const NormalOptions* normals = nullptr);

// Per component: the bound on its output's deviation the composition gives (the formula at the
// top of this file). Reported as its maximum and checked against the budget.
struct ComponentBound {
  double largest = 0;         // metres
  size_t components = 0;      // components with geometry
  size_t over_budget = 0;     // components whose bound exceeds the budget (0 unless an explicit stage bound overdrew it)
  double largest_instance = 0;
  double largest_simplify = 0;  // world, stretch applied
};
// mesh_position_tolerance: the encoder's tolerance per mesh (mesh units). mesh_measured_deviation
// (optional, mesh units): where a value is >= 0, the measured deviation of the decoded mesh from
// its stage input (pipeline/error_budget_quantization.h) replaces simplification + quantization.
ComponentBound componentBound(const Model& model, const ErrorBudgetSplit& split, const std::vector<double>& component_deviation,
                              const std::vector<double>& mesh_simplify_deviation,
                              const std::vector<double>& mesh_position_tolerance,
                              const std::vector<double>* mesh_measured_deviation = nullptr);

// The position tolerance to hand the encoder, in mesh units: split.quantization divided by the
// largest stretch of any component transform (quantization works in each mesh's own frame).
double encoderPositionTolerance(const Model& model, const ErrorBudgetSplit& split);

// Per mesh, in its own units: the quantization tolerance it can take, i.e. what weld, instancing
// and simplification left of the budget for the components drawing it,
//   min over c of (budget - weld - dev_instance(c) - dev_simplify(m) * s_c) / s_c,
// never less than `floor_tolerance` (the fixed share, encoderPositionTolerance). A mesh nobody
// draws (LODs) gets the floor. Meshes that share a primitive's geometry get the smallest value
// among them, since the encoder stores such a primitive once.
std::vector<double> meshQuantizationTolerance(const Model& model, const ErrorBudgetSplit& split,
                                              const std::vector<double>& component_deviation,
                                              const std::vector<double>& mesh_simplify_deviation, double floor_tolerance);

// The per-mesh values re-indexed by glTF mesh, as formats/gltf_writer.cpp numbers the meshes it
// writes (meshes some component or LOD uses, with at least one non-empty primitive, in order);
// for MepackEncodeOptions::mesh_position_tolerance.
std::vector<double> gltfMeshValues(const Model& model, const std::vector<double>& per_mesh);

// The split as the report's "error_budget" object (metres).
nlohmann::json errorBudgetSplitJson(const ErrorBudgetSplit& split, const ErrorBudgetOptions& options);

}  // namespace mepack
