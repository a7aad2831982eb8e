// mepack optimize: read, run the pipeline (pipeline/pipeline.h), write, report.
#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/cli_args.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "pipeline/pipeline.h"

namespace mepack::cli {

int runOptimize(int argc, char** argv) {
  ArgParser args("optimize", "Runs the optimization pipeline on a model and writes glTF 2.0. Stages run in\n"
                             "order; each has its own group of options below.",
                 "-i input -o output.glb [-r report.json] [options]");
  CommonArgs common;
  addCommonArgs(args, common);
  PipelineOptions pipeline;
  WriteOptions write;
  args.group("General");
  args.option("--threads", &pipeline.threads, "N", "worker threads (0 = all cores)", 0, 1024);
  // Stage options go here, one group per stage, in pipeline order (weld, instance, simplify,
  // normals, encode), e.g. args.group("Instancing"); args.flag("-mi", &write.gpu_instancing, ...).
  args.group("Instancing (similarity mapping, paper section 4.1)");
  bool no_instance = false;
  std::string instance_mode = instanceModeName(pipeline.instance.mode);
  args.flag("--no-instance", &no_instance, "keep every mesh as it is (no similarity mapping)");
  args.option("--instance-mode", &instance_mode, "paper|full",
              "paper: translation only (the paper's Figure 2); full: also rotations");
  args.option("--similarity", &pipeline.instance.similarity_threshold, "D", "map when Eq. 3 similarity >= D", 0.0, 1.0);
  args.option("--instance-tolerance", &pipeline.instance.tolerance, "M",
              "reject a match whose rebuilt geometry deviates more than M metres", 0.0, 1e6);
  args.flag("--merge-materials", &pipeline.instance.merge_materials, "let meshes of different materials map");
  bool no_type_check = false;
  args.flag("--no-type-check", &no_type_check, "map across IFC classes (skips discovery step 1)");
  args.flag("-mi", &write.gpu_instancing, "also write EXT_mesh_gpu_instancing for large groups");
  args.option("--mi-min", &write.min_instances, "N", "smallest group written with EXT_mesh_gpu_instancing", 2, 1 << 30);
  args.group("Output");
  args.flag("--pretty", &write.pretty_json, "indent the JSON of a .gltf");
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;
  pipeline.instance.enabled = !no_instance;
  pipeline.instance.compare_types = !no_type_check;
  if (!parseInstanceMode(instance_mode, &pipeline.instance.mode)) {
    std::fprintf(stderr, "mepack optimize: --instance-mode must be paper or full, not '%s'\n", instance_mode.c_str());
    return kExitUsage;
  }
  if (int code = requireArg("optimize", common.input, "-i input"); code >= 0) return code;
  if (int code = requireArg("optimize", common.output, "-o output"); code >= 0) return code;

  auto seconds = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  ProgressBar bar;
  pipeline.progress = [&bar](const std::string& stage, double f) { bar.update(stage, f); };

  auto start = std::chrono::steady_clock::now();
  Model model;
  if (int code = loadModel(common.input, common.verbose, model); code != kExitOk) return code;
  double read_seconds = seconds(start);

  PipelineReport report = runPipeline(model, pipeline);
  bar.clear();

  auto write_start = std::chrono::steady_clock::now();
  if (int code = saveModel(model, common.output, write); code != kExitOk) return code;
  double write_seconds = seconds(write_start);

  nlohmann::json& r = report.json;
  r["input"]["file"] = common.input;
  r["input"]["file_bytes"] = fileBytes(common.input);
  r["input"]["read_seconds"] = read_seconds;
  r["input"]["warnings"] = model.warnings;
  r["output"]["file"] = common.output;
  r["output"]["file_bytes"] = fileBytes(common.output);
  r["output"]["write_seconds"] = write_seconds;
  r["total_seconds"] = seconds(start);
  if (!common.report.empty()) {
    std::string text = r.dump(2) + "\n";
    Status status = writeFileAtomically(common.report, text.data(), text.size());
    if (!status.ok()) {
      printError(common.report + ": " + status.message());
      return kExitBadInput;
    }
  }
  if (common.verbose)
    std::fprintf(stderr, "mepack: %s (%zu bytes) -> %s (%zu bytes) in %.2f s\n", common.input.c_str(),
                 r["input"]["file_bytes"].get<size_t>(), common.output.c_str(), r["output"]["file_bytes"].get<size_t>(),
                 r["total_seconds"].get<double>());
  return kExitOk;
}

}  // namespace mepack::cli
