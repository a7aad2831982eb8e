// Simplification stage: the paper's improved QEM (section 4.2, Eq. 4-9, Figures 3-5) or the
// classic Garland-Heckbert QEM as an ablation baseline, per mesh, in parallel, deterministic.
//
// Pieces (one file each): surface division and association (pipeline/surface_division.cpp),
// vertex classification (pipeline/vertex_classification.cpp), volume and plane quadrics with the
// optimal position (pipeline/volume_quadric.cpp), the collapse engine with the guarantees
// (pipeline/edge_collapse.cpp), the paper's policy (pipeline/simplify_paper.cpp), the classic
// policy (pipeline/simplify_classic.cpp), and this driver (pipeline/simplify.cpp): which meshes
// are worth simplifying, tolerances in each mesh's units, similarity checkpoints (Eq. 3), LODs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "compare/surface_distance.h"
#include "pipeline/model.h"

namespace mepack {

enum class SimplifyAlgorithm : uint8_t { Paper, Classic };

struct SimplifyOptions {
  bool enabled = true;  // pipeline switch (--no-simplify, or -si 1)
  SimplifyAlgorithm algorithm = SimplifyAlgorithm::Paper;
  // Stop when a mesh has at most this fraction of its triangles (0: as far as the error allows).
  double target_ratio = 0.0;
  // Absolute bound on the deviation from the original surface, metres in world space (both
  // directions, checked at vertices, triangle centres and edge midpoints). 1 mm by default: the
  // issue's acceptance bound for real models.
  double max_error = 1e-3;
  // Relative bound: fraction of the mesh's bounding-box diagonal; the smaller bound applies, so a
  // small part (a 3 cm valve handle) is not flattened by the absolute millimetre.
  double max_error_relative = 0.01;
  // Per mesh (index into model.meshes), replacing max_error when the vector is long enough:
  // the error budget (pipeline/error_budget.h) gives each mesh what instancing left of the
  // budget. Metres, world; a mesh whose entry is <= 0 is left alone.
  std::vector<double> mesh_max_error;
  // Dihedral angle above which an edge is a feature edge (section 4.2.2), degrees.
  double feature_angle_degrees = 30.0;
  // Stop before the similarity to the original (Eq. 3, on surface samples:
  // pipeline/simplify_similarity.h) falls below this; the paper's 0.95. Checked on the final
  // result, and only if that fails at checkpoints every `similarity_check_fraction` of the
  // triangles (the result is then the last checkpoint that met it). 0 disables.
  double similarity_threshold = 0.95;
  double similarity_check_fraction = 0.1;
  // Per-surface error budget (step g): a surface takes no more collapses once its accumulated
  // Delta exceeds budget_scale times the volume error of moving the whole surface by the
  // tolerance, sum over its triangles of (S_p t / 3)^2. The paper gives no value; 2 since
  // session 3 (1 before: the budget, not the error bound, ended smooth parts such as the gate
  // valve at 70 %; docs/simplification.md).
  double budget_scale = 2.0;
  // Beyond the paper (docs/simplification.md): order collapses by their deviation from the
  // original surface as measured by the guard, in metres, instead of by the volume error alone;
  // Eq. 7 still places the vertex and the volume error still charges the budgets.
  bool measured_order = false;
  // Beyond the paper (docs/simplification.md, "Improved mode"), on by default; false runs the
  // paper's algorithm as written (with the engine's guarantees). With it: an irreducible
  // position (poignant-angular or boundary corner, not complex) may collapse onto a neighbour
  // along one of its feature edges (not where a surface boundary meets it); a lagging-reducible
  // end slides to the other end of its edge (the paper's point in between only as a last resort
  // when both ends fail the checks); and triangles may turn by up to 90 degrees
  // (max(max_normal_change_degrees, 90)), the deviation guard bounding the error.
  bool improved = true;
  // Eq. 8: the historical errors h(v1) + h(v2) are part of the cost.
  bool history_in_cost = true;
  // Collapses that turn a surviving triangle's normal by more than this are rejected, degrees.
  double max_normal_change_degrees = 60.0;
  // Policy: meshes with fewer triangles are left alone (the paper: simple components gain little).
  size_t min_triangles = 64;
  // After simplifying, count boundary edges on the position-welded mesh; if the simplified mesh
  // has more than the input, keep the input (never happens with the paper's algorithm; the
  // classic baseline can open seams).
  bool verify_topology = true;
  float weld_epsilon = 1e-5f;  // positions this close are associated (metres)
  // Levels of detail: this many coarser levels per simplified mesh, each with the error bound
  // multiplied by lod_error_factor (written as MSFT_lod). 0: none.
  int lod_levels = 0;
  double lod_error_factor = 4.0;
  // Beyond the paper (docs/simplification.md, "Second candidate"): also simplify each mesh with
  // meshoptimizer's meshopt_simplify at the same absolute bound (and our result further with it),
  // measure every candidate densely against the input (pipeline/simplify_meshopt.h), and keep
  // the one with the fewest triangles that is within the bound. Part of the improved mode of the
  // paper's algorithm (not of the paper as written, nor of the classic baseline).
  bool meshopt_candidate = true;
  int threads = 0;  // 0: hardware concurrency
};

struct SimplifyStats {
  size_t meshes = 0;
  size_t meshes_simplified = 0;   // changed by the stage
  size_t meshes_skipped = 0;      // below min_triangles (the policy)
  size_t meshes_reverted = 0;     // topology check failed: input kept
  size_t triangles_before = 0;    // over the meshes of the model, each once
  size_t triangles_after = 0;
  size_t collapses = 0;
  size_t rejected_topology = 0, rejected_flip = 0, rejected_error = 0, rejected_budget = 0;
  size_t stopped_by_similarity = 0;  // meshes where the Eq. 3 checkpoint ended simplification
  size_t meshes_meshopt = 0;         // meshes whose kept result came from the meshopt candidate
  size_t lod_meshes_added = 0;
  std::string algorithm;
};

struct MeshSimplifyResult {
  Mesh mesh;
  size_t collapses = 0;
  size_t rejected_topology = 0, rejected_flip = 0, rejected_error = 0, rejected_budget = 0;
  bool stopped_by_similarity = false;
  bool reverted = false;
  bool meshopt = false;  // the kept result is a meshopt candidate (options.meshopt_candidate)
  size_t surfaces = 0;
  size_t irreducible_positions = 0, lagging_positions = 0, reducible_positions = 0;
  EdgeCounts before;  // of the input as the engine saw it (for verify_topology)
};

// Simplifies one mesh. `tolerance` is the absolute error bound in the mesh's own units (metres);
// <= 0 leaves only target_ratio and the similarity to stop it.
MeshSimplifyResult simplifyMesh(const Mesh& mesh, const SimplifyOptions& options, double tolerance);

// The stage: every mesh of the model with at least min_triangles triangles, in parallel.
SimplifyStats simplifyModel(Model& model, const SimplifyOptions& options = {});

}  // namespace mepack
