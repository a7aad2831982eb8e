#include "pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <ctime>

#include "pipeline/instance_breakdown.h"
#include "pipeline/instance_geometry.h"

namespace mepack {

using nlohmann::json;

json modelSummary(const Model& model) {
  ByteBreakdown bytes = byteBreakdown(model);
  size_t properties = 0;
  for (const Component& c : model.components) properties += c.properties.size();
  GeometrySharing sharing = measureGeometrySharing(model);
  return json{{"components", model.components.size()},
              // Meshes that differ only in material count once, and equal primitives' triangles
              // once: what the writer stores with WriteOptions::share_geometry (optimize's
              // default; pipeline/instance_geometry.h).
              {"unique_geometries", sharing.geometries},
              {"geometry_triangles", sharing.triangles},
              {"meshes", model.meshes.size()},
              {"materials", model.materials.size()},
              {"triangles", model.triangleCount()},
              {"drawn_triangles", model.instancedTriangleCount()},
              {"vertices", model.vertexCount()},
              {"properties", properties},
              {"bytes",
               {{"positions", bytes.positions},
                {"normals", bytes.normals},
                {"uvs", bytes.uvs},
                {"colors", bytes.colors},
                {"indices", bytes.indices},
                {"properties", bytes.properties},
                {"total", bytes.total()}}}};
}

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

double processCpuSeconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

namespace {

// Runs one stage, timing it and recording the model before and after. `body` returns the
// stage's stats as JSON; it gets the progress callback to hand to the stage's options.
template <class Body>
void runStage(PipelineReport& report, Model& model, const PipelineOptions& options, const char* name, Body&& body) {
  json entry = {{"name", name}, {"before", modelSummary(model)}};
  ProgressCallback progress;
  if (options.progress) progress = [&options, name](double f) { options.progress(name, f); };
  auto start = std::chrono::steady_clock::now();
  const double cpu_start = processCpuSeconds();
  entry["stats"] = body(progress);
  entry["seconds"] = secondsSince(start);
  entry["cpu_seconds"] = processCpuSeconds() - cpu_start;
  entry["after"] = modelSummary(model);
  if (options.progress) options.progress(name, 1.0);
  report.json["stages"].push_back(std::move(entry));
}

json weldStatsJson(const WeldStats& s) {
  return json{{"primitives", s.primitives},
              {"vertices_before", s.vertices_before},
              {"vertices_after", s.vertices_after},
              {"degenerate_triangles_removed", s.degenerate_triangles_removed}};
}

json simplifyStatsJson(const SimplifyStats& s) {
  return json{{"algorithm", s.algorithm},
              {"meshes", s.meshes},
              {"meshes_simplified", s.meshes_simplified},
              {"meshes_skipped", s.meshes_skipped},
              {"meshes_reverted", s.meshes_reverted},
              {"triangles_before", s.triangles_before},
              {"triangles_after", s.triangles_after},
              {"collapses", s.collapses},
              {"rejected", {{"topology", s.rejected_topology}, {"flip", s.rejected_flip}, {"error", s.rejected_error},
                            {"budget", s.rejected_budget}}},
              {"stopped_by_similarity", s.stopped_by_similarity},
              {"meshes_meshopt", s.meshes_meshopt},
              {"lod_meshes_added", s.lod_meshes_added}};
}

json toJson(const NormalStats& s) {
  return json{{"primitives", s.primitives},
              {"regenerated", s.regenerated},
              {"kept_planar", s.kept_planar},
              {"kept_dense", s.kept_dense},
              {"vertices_before", s.vertices_before},
              {"vertices_after", s.vertices_after},
              {"positions", s.positions},
              {"split_positions", s.split_positions},
              {"clusters", s.clusters},
              {"kmeans_rounds", s.kmeans_rounds},
              {"max_clusters_at_position", s.max_clusters_at_position}};
}

}  // namespace

PipelineReport runPipeline(Model& model, const PipelineOptions& options) {
  PipelineReport report;
  report.json = {{"tool", "mepack"}, {"input", modelSummary(model)}, {"stages", json::array()}};
  auto start = std::chrono::steady_clock::now();
  const double cpu_start = processCpuSeconds();

  // Stage order:
  //   weld: merge duplicate vertices so later stages see connected surfaces;
  //   instance: map similar components onto one mesh + rigid transform (paper 4.1, Eq. 1-3);
  //   simplify: reduce complicated components (paper 4.2, Eq. 4-9), LODs;
  //   normals: regenerate display normals by clustering (paper 4.3.2);
  //   encode: quantize / compress attributes and properties for the writer (paper 4.3.1).

  // The error budget's split (pipeline/error_budget.h): the stages below take their bounds from it.
  const ErrorBudgetSplit split =
      splitErrorBudget(options.budget, options.weld.enabled ? double(options.weld.position_epsilon) : 0.0);
  std::vector<double> component_deviation;     // instance deviation per component (metres, world)
  std::vector<double> mesh_simplify_deviation; // measured simplification deviation per mesh (metres, world)
  StoredGeometryInputs stored;                 // for the report's stored_geometry breakdown
  // The meshes as simplification received them, for the measured quantization (empty: unchanged).
  std::vector<Mesh> simplify_input;
  const bool measure_quantization = split.enabled && options.budget.adaptive_quantization && options.budget.measure_quantization;

  if (options.weld.enabled)
    runStage(report, model, options, "weld", [&](const ProgressCallback&) {
      WeldOptions o = options.weld;
      o.threads = options.threads;
      return weldStatsJson(weldVertices(model, o));
    });
  if (options.instance.enabled)
    runStage(report, model, options, "instance", [&](const ProgressCallback& progress) {
      InstanceOptions o = options.instance;
      if (o.threads == 0) o.threads = options.threads;
      o.progress = progress;
      if (split.enabled) o.tolerance = split.instance_tolerance;
      InstanceStats stats = instanceComponents(model, o);
      component_deviation = std::move(stats.component_deviation);
      json j = instanceStatsJson(stats);
      j["tolerance_m"] = o.tolerance;
      return j;
    });
  if (options.simplify.enabled)
    runStage(report, model, options, "simplify", [&](const ProgressCallback&) {
      SimplifyOptions o = options.simplify;
      o.threads = options.threads;
      for (const Mesh& m : model.meshes) stored.triangles_before_simplify.push_back(m.triangleCount());
      if (!split.enabled) return simplifyStatsJson(simplifyModel(model, o));
      // Each mesh gets what its worst instanced component left of the budget.
      const std::vector<double> instance_deviation = meshInstanceDeviation(model, component_deviation);
      std::vector<double> share(model.meshes.size());
      for (size_t m = 0; m < share.size(); ++m) share[m] = simplificationShare(split, options.budget, instance_deviation[m]);
      equalizeSharesOfEqualGeometry(model, share);
      o.mesh_max_error = share;
      stored.instance_deviation = instance_deviation;
      stored.simplify_share = share;
      std::vector<Mesh> before;
      if (options.budget.verify_simplification) before = model.meshes;
      if (measure_quantization) simplify_input = model.meshes;
      json j = simplifyStatsJson(simplifyModel(model, o));
      double smallest = share.empty() ? 0.0 : *std::min_element(share.begin(), share.end());
      double largest = share.empty() ? 0.0 : *std::max_element(share.begin(), share.end());
      j["budget"] = {{"mesh_share_min_m", smallest}, {"mesh_share_max_m", largest}};
      if (options.budget.verify_simplification) {
        SimplifyBudgetCheck check = enforceSimplificationBudget(model, before, share, meshWorldScale(model), o, options.budget, &split,
                                                                options.normals.method != NormalMethod::Keep ? &options.normals : nullptr);
        j["budget"]["meshes_measured"] = check.meshes_measured;
        j["budget"]["meshes_resimplified"] = check.meshes_resimplified;
        j["budget"]["meshes_reverted"] = check.meshes_reverted;
        j["budget"]["triangles_restored"] = check.triangles_restored;
        j["budget"]["largest_deviation_m"] = check.largest_deviation;
        j["budget"]["largest_share_used"] = check.largest_share_used;
        j["budget"]["meshes_relevelled"] = check.meshes_relevelled;
        j["budget"]["estimated_bytes_saved"] = check.estimated_bytes_saved;
        mesh_simplify_deviation = std::move(check.mesh_deviation);
      } else {
        // Not measured: trust each mesh's share as its bound.
        mesh_simplify_deviation = share;
      }
      return j;
    });

  // normals: after simplification (which leaves facets) and before encoding (which quantizes them).
  if (options.normals.method != NormalMethod::Keep)
    runStage(report, model, options, "normals", [&](const ProgressCallback&) {
      NormalOptions o = options.normals;
      if (o.threads == 0) o.threads = options.threads;
      json stats = toJson(regenerateNormals(model, o));
      stats["method"] = normalMethodName(o.method);
      stats["angle_degrees"] = o.angle_degrees;
      return stats;
    });

  // What the budget promises for this output: the largest per-component bound of the
  // composition (weld + instance + simplification + quantization), checked against the budget.
  json budget = errorBudgetSplitJson(split, options.budget);
  if (split.enabled) {
    report.encoder_position_tolerance = encoderPositionTolerance(model, split);
    report.translation_tolerance = split.translation;
    std::vector<double> mesh_tolerance(model.meshes.size(), report.encoder_position_tolerance);
    std::vector<double> measured_deviation;  // per mesh, mesh units; -1 where not measured
    if (options.budget.adaptive_quantization) {
      mesh_tolerance = meshQuantizationTolerance(model, split, component_deviation, mesh_simplify_deviation,
                                                 report.encoder_position_tolerance);
      if (measure_quantization) {
        QuantizationMeasureOptions o = options.quantization_measure;
        if (o.threads == 0) o.threads = options.threads;
        const QuantizationMeasureStats q = widenQuantizationByMeasurement(
            model, simplify_input.empty() ? model.meshes : simplify_input, split, component_deviation, options.budget, o,
            mesh_tolerance);
        measured_deviation = q.mesh_deviation;
        budget["quantization_measured"] = {{"meshes_measured", q.meshes_measured},
                                           {"meshes_widened", q.meshes_widened},
                                           {"meshes_sharing_geometry", q.meshes_shared},
                                           {"largest_deviation", q.largest_deviation}};
      }
      report.gltf_mesh_position_tolerance = gltfMeshValues(model, mesh_tolerance);
    }
    ComponentBound bound = componentBound(model, split, component_deviation, mesh_simplify_deviation, mesh_tolerance,
                                          measured_deviation.empty() ? nullptr : &measured_deviation);
    budget["encoder_position_tolerance"] = report.encoder_position_tolerance;
    budget["adaptive_quantization"] = options.budget.adaptive_quantization;
    if (!mesh_tolerance.empty()) {
      std::vector<double> sorted = mesh_tolerance;
      std::sort(sorted.begin(), sorted.end());
      budget["mesh_position_tolerance_m"] = {
          {"min", sorted.front()}, {"median", sorted[sorted.size() / 2]}, {"max", sorted.back()}};
    }
    budget["simplification_verified"] = options.budget.verify_simplification;
    budget["achieved_m"] = {{"largest_component_bound", bound.largest},
                            {"largest_instance_deviation", bound.largest_instance},
                            {"largest_simplify_deviation", bound.largest_simplify},
                            {"components", bound.components},
                            {"components_over_budget", bound.over_budget}};
  }
  report.json["error_budget"] = std::move(budget);
  // Where the stored triangles are: per stored geometry and per component type.
  if (stored.instance_deviation.empty()) stored.instance_deviation = meshInstanceDeviation(model, component_deviation);
  stored.simplify_deviation = mesh_simplify_deviation;
  report.json["stored_geometry"] = storedGeometryBreakdown(model, stored);
  report.json["output"] = modelSummary(model);
  report.json["seconds"] = secondsSince(start);
  report.json["cpu_seconds"] = processCpuSeconds() - cpu_start;
  return report;
}

}  // namespace mepack
