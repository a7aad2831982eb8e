#include "pipeline/simplify.h"

#include <algorithm>
#include <cmath>

#include "compare/surface_distance.h"
#include "pipeline/edge_collapse.h"
#include "pipeline/parallel.h"
#include "pipeline/simplify_meshopt.h"
#include "pipeline/simplify_policies.h"
#include "pipeline/simplify_similarity.h"
#include "pipeline/surface_division.h"

namespace mepack {
namespace {

constexpr double kGuardMargin = 0.8;
constexpr double kImprovedFlipDegrees = 90.0;
constexpr double kImprovedFacingDegrees = 85.0;

double boundsDiagonal(const Mesh& mesh) {
  Bounds b = computeBounds(mesh);
  if (b.empty) return 0;
  double dx = b.max[0] - b.min[0], dy = b.max[1] - b.min[1], dz = b.max[2] - b.min[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Largest scale factor a component applies to its mesh (column norms of the 3x3 part).
double transformScale(const Transform& t) {
  double s = 0;
  for (int c = 0; c < 3; ++c) s = std::max(s, std::sqrt(t[c * 4] * t[c * 4] + t[c * 4 + 1] * t[c * 4 + 1] + t[c * 4 + 2] * t[c * 4 + 2]));
  return s;
}

// The absolute bound in the mesh's own units: the smaller of the absolute and relative bounds,
// divided by the largest scale any component applies to the mesh.
double meshTolerance(const Mesh& mesh, double world_scale, double max_error, double max_error_relative) {
  double tol = max_error > 0 ? max_error / std::max(world_scale, 1e-12) : 0;
  double relative = max_error_relative > 0 ? max_error_relative * boundsDiagonal(mesh) : 0;
  if (tol <= 0) return relative;
  if (relative <= 0) return tol;
  return std::min(tol, relative);
}

}  // namespace

namespace {

// One run of the collapse loop; with `checkpoints`, Eq. 3 is evaluated every
// similarity_check_fraction of the triangles and the run stops at the last state that met it.
MeshSimplifyResult simplifyOnce(const Mesh& mesh, const SimplifyOptions& options, double tolerance, bool checkpoints) {
  MeshSimplifyResult result;
  const bool paper = options.algorithm == SimplifyAlgorithm::Paper;
  CollapseMesh work(mesh, divideSurfaces(mesh, paper, options.weld_epsilon));
  result.surfaces = work.division().surface_count;
  const size_t start = work.aliveTriangles();
  // The topology check compares with the input as the engine sees it: without its degenerate
  // and duplicate triangles (dropping a duplicate can turn a doubled edge into a boundary).
  EdgeCounts& before = result.before;
  if (options.verify_topology) before = countEdges(start < mesh.triangleCount() ? work.extract(mesh) : mesh, options.weld_epsilon);

  PaperPolicyReport report;
  std::unique_ptr<CollapsePolicy> policy;
  if (paper) {
    PaperPolicyOptions po;
    po.feature_angle_degrees = options.feature_angle_degrees;
    po.tolerance = tolerance;
    po.budget_scale = options.budget_scale;
    po.measured_order = options.measured_order;
    po.history_in_cost = options.history_in_cost;
    po.feature_slides = options.improved;
    po.endpoint_lines = options.improved;
    policy = makePaperPolicy(po, &report);
  } else {
    policy = makeClassicPolicy();
  }

  CollapseSettings settings;
  settings.target_triangles = size_t(std::floor(std::max(0.0, options.target_ratio) * double(start)));
  // The guard checks the deviation at sample points (vertices, edge midpoints, centres, and on
  // new triangles seven points each); between them a dense measurement finds up to ~10 % more
  // on real parts, so the guard works to a fraction of the bound and the bound holds.
  settings.max_error = tolerance * kGuardMargin;
  settings.max_normal_change_degrees = options.max_normal_change_degrees;
  // The improved mode lets triangles turn by up to 90 degrees (a true flip) and the guard match
  // original points with simplified triangles facing within 85 degrees: on coarse faceted parts
  // 60 degrees blocks most collapses that sliver triangles of a few segments, while the
  // deviation guard bounds the error anyway. (At 88-90 degrees the guard's samples let a
  // thermostatic valve reach 1.0 mm between them; docs/simplification.md.)
  if (paper && options.improved) {
    settings.max_normal_change_degrees = std::max(options.max_normal_change_degrees, kImprovedFlipDegrees);
    settings.max_facing_change_degrees = std::max(options.max_normal_change_degrees, kImprovedFacingDegrees);
  }
  // Similarity (Eq. 3) at checkpoints: cheaper than before every collapse and, since the bound
  // is checked after each step, the result is the last state that still met the threshold.
  Mesh last_good = mesh;
  bool have_snapshot = false;
  if (checkpoints && options.similarity_threshold > 0 && options.similarity_check_fraction > 0) {
    for (double f = 1 - options.similarity_check_fraction; f > 0; f -= options.similarity_check_fraction)
      settings.checkpoints.push_back(size_t(f * double(start)));
    settings.on_checkpoint = [&](size_t) {
      Mesh snapshot = work.extract(mesh);
      if (simplificationSimilarity(mesh, snapshot) < options.similarity_threshold) return false;
      last_good = std::move(snapshot);
      have_snapshot = true;
      return true;
    };
  }
  CollapseCounters counters = work.simplify(*policy, settings);
  result.collapses = counters.collapses;
  result.rejected_topology = counters.rejected_topology;
  result.rejected_flip = counters.rejected_flip;
  result.rejected_error = counters.rejected_error;
  result.rejected_budget = counters.rejected_policy;
  result.reducible_positions = report.reducible;
  result.lagging_positions = report.lagging;
  result.irreducible_positions = report.irreducible;
  if (counters.stopped_by_checkpoint) {
    result.stopped_by_similarity = true;
    result.mesh = have_snapshot ? std::move(last_good) : mesh;
  } else {
    result.mesh = work.extract(mesh);
    if (settings.on_checkpoint && simplificationSimilarity(mesh, result.mesh) < options.similarity_threshold) {
      result.stopped_by_similarity = true;
      result.mesh = have_snapshot ? std::move(last_good) : mesh;
    }
  }
  return result;
}

}  // namespace

MeshSimplifyResult simplifyMesh(const Mesh& mesh, const SimplifyOptions& options, double tolerance) {
  // Eq. 3 stop. The error bound usually keeps the result far above the threshold, so the
  // similarity is first checked once, on the final result; only if that fails does the run
  // repeat with checkpoints (same collapses in the same order, so the same states).
  MeshSimplifyResult result = simplifyOnce(mesh, options, tolerance, false);
  if (options.similarity_threshold > 0 && options.similarity_check_fraction > 0 &&
      simplificationSimilarity(mesh, result.mesh) < options.similarity_threshold)
    result = simplifyOnce(mesh, options, tolerance, true);
  const EdgeCounts before = result.before;
  if (options.verify_topology) {
    EdgeCounts after = countEdges(result.mesh, options.weld_epsilon);
    if (after.boundary_edges > before.boundary_edges || after.non_manifold_edges > before.non_manifold_edges) {
      result.reverted = true;
      result.mesh = mesh;
    }
  }
  if (options.meshopt_candidate && options.improved && options.algorithm == SimplifyAlgorithm::Paper && tolerance > 0) {
    // Candidates: meshopt on the input, and meshopt continuing from our result; each measured
    // against the input. Kept when it has fewer triangles (or as many and fewer vertices) and
    // does not open the surface more than the input was.
    auto consider = [&](MeshoptCandidate&& c) {
      if (!c.valid) return;
      const size_t t = c.mesh.triangleCount(), have = result.mesh.triangleCount();
      if (t > have || (t == have && c.mesh.vertexCount() >= result.mesh.vertexCount())) return;
      if (options.verify_topology) {
        EdgeCounts after = countEdges(c.mesh, options.weld_epsilon);
        if (after.boundary_edges > before.boundary_edges || after.non_manifold_edges > before.non_manifold_edges) return;
      }
      result.mesh = std::move(c.mesh);
      result.meshopt = true;
      result.reverted = false;
    };
    consider(meshoptCandidate(mesh, mesh, tolerance));
    if (result.mesh.triangleCount() < mesh.triangleCount()) {
      const Mesh from = result.mesh;
      consider(meshoptCandidate(from, mesh, tolerance));
    }
  }
  return result;
}

SimplifyStats simplifyModel(Model& model, const SimplifyOptions& options) {
  SimplifyStats stats;
  stats.algorithm = options.algorithm == SimplifyAlgorithm::Paper ? "paper" : "classic";
  const size_t mesh_count = model.meshes.size();
  stats.meshes = mesh_count;
  std::vector<double> world_scale(mesh_count, 0.0);
  for (const Component& c : model.components)
    if (c.mesh >= 0 && size_t(c.mesh) < mesh_count) world_scale[c.mesh] = std::max(world_scale[c.mesh], transformScale(c.transform));
  for (double& s : world_scale)
    if (!(s > 0)) s = 1.0;

  struct Slot {
    bool skipped = false;
    MeshSimplifyResult result;
    std::vector<Mesh> lods;
  };
  std::vector<Slot> slots(mesh_count);
  parallelFor(mesh_count, resolveThreadCount(options.threads), [&](size_t m) {
    const Mesh& mesh = model.meshes[m];
    Slot& slot = slots[m];
    const double max_error = m < options.mesh_max_error.size() ? options.mesh_max_error[m] : options.max_error;
    if (mesh.triangleCount() < options.min_triangles || (m < options.mesh_max_error.size() && !(max_error > 0))) {
      slot.skipped = true;
      return;
    }
    double tol = meshTolerance(mesh, world_scale[m], max_error, options.max_error_relative);
    slot.result = simplifyMesh(mesh, options, tol);
    // Coarser levels, each from the previous one with a looser bound.
    const Mesh* previous = &slot.result.mesh;
    for (int level = 0; level < options.lod_levels; ++level) {
      tol *= options.lod_error_factor;
      MeshSimplifyResult lod = simplifyMesh(*previous, options, tol);
      if (lod.mesh.triangleCount() >= previous->triangleCount()) break;  // nothing gained
      slot.lods.push_back(std::move(lod.mesh));
      previous = &slot.lods.back();
    }
  });

  std::vector<std::vector<int32_t>> lod_index(mesh_count);
  for (size_t m = 0; m < mesh_count; ++m) {
    Slot& slot = slots[m];
    stats.triangles_before += model.meshes[m].triangleCount();
    if (slot.skipped) {
      ++stats.meshes_skipped;
      stats.triangles_after += model.meshes[m].triangleCount();
      continue;
    }
    MeshSimplifyResult& r = slot.result;
    stats.collapses += r.collapses;
    stats.rejected_topology += r.rejected_topology;
    stats.rejected_flip += r.rejected_flip;
    stats.rejected_error += r.rejected_error;
    stats.rejected_budget += r.rejected_budget;
    stats.stopped_by_similarity += r.stopped_by_similarity ? 1 : 0;
    stats.meshes_reverted += r.reverted ? 1 : 0;
    stats.meshes_meshopt += r.meshopt ? 1 : 0;
    if (r.mesh.triangleCount() < model.meshes[m].triangleCount()) ++stats.meshes_simplified;
    stats.triangles_after += r.mesh.triangleCount();
    model.meshes[m] = std::move(r.mesh);
  }
  // LOD meshes are appended after all others, in mesh order, so indices are deterministic.
  for (size_t m = 0; m < mesh_count; ++m)
    for (Mesh& lod : slots[m].lods) {
      lod_index[m].push_back(int32_t(model.meshes.size()));
      model.meshes.push_back(std::move(lod));
      ++stats.lod_meshes_added;
    }
  for (Component& c : model.components)
    if (c.mesh >= 0 && size_t(c.mesh) < mesh_count && !lod_index[c.mesh].empty()) c.lod_meshes = lod_index[c.mesh];
  return stats;
}

}  // namespace mepack
