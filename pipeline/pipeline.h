// The optimize pipeline: every stage in order, in one visible place (runPipeline), like
// gltfpack's process(). Each stage has its own options struct here and returns stats that
// end up in the JSON report.
//
// Adding a stage (weld, instance, simplify, normals, encode, ...):
//   1. add `XOptions x;` to PipelineOptions (with `bool enabled` or similar in XOptions),
//   2. add one runStage(...) call in runPipeline() at its place in the order,
//   3. add the CLI flags in cli/optimize_command.cpp (help group = the stage).
// Stages never print and never do I/O; progress goes through the stage's own options
// (a std::function<void(double)>), which runPipeline wires to PipelineOptions::progress.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/error_budget.h"
#include "pipeline/error_budget_quantization.h"
#include "pipeline/instance.h"
#include "pipeline/model.h"
#include "pipeline/regenerate_normals.h"
#include "pipeline/simplify.h"
#include "pipeline/weld.h"

namespace mepack {

// Progress of one stage: fraction 0..1. Called from the thread that runs the pipeline.
using ProgressCallback = std::function<void(double fraction)>;

struct PipelineOptions {
  // One options struct per stage, in pipeline order (later issues add theirs here):
  //   WeldOptions weld;  InstanceOptions instance;  SimplifyOptions simplify;
  //   NormalsOptions normals;  EncodeOptions encode;
  // One error budget for every stage that moves surfaces (pipeline/error_budget.h, --max-error):
  // when on (the default, 1 mm), it sets the instancing tolerance, each mesh's simplification
  // bound and the encoder's position tolerance (PipelineReport::encoder_position_tolerance).
  ErrorBudgetOptions budget;
  WeldOptions weld;          // pipeline/weld.h
  // Similarity mapping / instancing (issue 4): --similarity, --instance-*. The pipeline also maps
  // straight segments that differ only in length (beyond the paper's rigid mapping, verified like
  // every match; pipeline/instance_stretch.h): on the checkin preset it takes stored triangles
  // from 0.287 to 0.234 of the input and bytes down 12 % (docs/similarity.md).
  InstanceOptions instance = [] {
    InstanceOptions o;
    o.stretch_segments = true;
    return o;
  }();
  SimplifyOptions simplify;  // pipeline/simplify.h
  NormalOptions normals;  // display normals, after simplification (paper section 4.3.2)
  // The measured quantization (budget.measure_quantization, pipeline/error_budget_quantization.h);
  // its `stream` must be the MEPACK writer's mesh-stream options, since they decide the grids.
  QuantizationMeasureOptions quantization_measure;
  int threads = 0;  // worker threads for stages that use parallelFor; 0 = all cores
  // Reports progress per stage ("weld", 0.5); may be empty.
  std::function<void(const std::string& stage, double fraction)> progress;
};

// Counts that every report carries before and after each stage.
nlohmann::json modelSummary(const Model& model);

// CPU time of the whole process so far (user + system, all threads), seconds. Beside wall
// time in the report: on a shared machine wall time mostly measures the other jobs.
double processCpuSeconds();

// The JSON report: {"stages": [{"name", "seconds", "cpu_seconds", "before", "after", "stats"}...],
// "input": summary, "output": summary, "seconds", "cpu_seconds"}. The CLI adds file names and sizes.
struct PipelineReport {
  nlohmann::json json;
  // With the error budget on: the Euclidean position tolerance the encoder must keep, in mesh
  // units (MeshStreamOptions / QuantizeOptions position_tolerance); 0 when the budget is off.
  double encoder_position_tolerance = 0;
  // With the budget's adaptive quantization: MEPACK_*'s tolerance per glTF mesh of the written
  // output (MepackEncodeOptions::mesh_position_tolerance; error_budget.h gltfMeshValues), each at
  // least encoder_position_tolerance. Empty otherwise.
  std::vector<double> gltf_mesh_position_tolerance;
  // With the budget on: how far (Euclidean, metres) the encoder may move a node translation to a
  // shorter decimal (MepackEncodeOptions::translation_tolerance); 0 otherwise.
  double translation_tolerance = 0;
};

// Runs every enabled stage on model in order; the model is changed in place.
PipelineReport runPipeline(Model& model, const PipelineOptions& options);

}  // namespace mepack
