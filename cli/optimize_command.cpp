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
  args.group("Weld (pipeline/weld.h)");
  bool no_weld = false;
  args.flag("--no-weld", &no_weld, "keep vertices split as read (welding merges equal position + attributes)");
  double weld_epsilon = pipeline.weld.position_epsilon;
  args.option("--weld-epsilon", &weld_epsilon, "M", "positions closer than this weld, metres", 0, 1);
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
  args.group("Simplification (pipeline/simplify.h, docs/simplification.md)");
  bool no_simplify = false;
  args.flag("--no-simplify", &no_simplify, "skip simplification");
  args.option("-si", &pipeline.simplify.target_ratio, "R",
              "target triangle ratio per mesh, 0..1 (0 = as far as the error bound allows, 1 = off)", 0, 1);
  args.option("--simplify-error", &pipeline.simplify.max_error, "M",
              "maximum deviation from the original surface, metres", 0, 1e6);
  args.option("--simplify-error-relative", &pipeline.simplify.max_error_relative, "F",
              "maximum deviation as a fraction of the mesh's bounding-box diagonal (smaller bound wins; 0 = off)", 0, 1);
  std::string algorithm = "paper";
  args.option("--simplify-algorithm", &algorithm, "paper|classic",
              "paper: the paper's improved QEM; classic: Garland-Heckbert baseline (may open seams)", "paper");
  args.option("--feature-angle", &pipeline.simplify.feature_angle_degrees, "DEG",
              "dihedral angle above which an edge is a feature edge", 0, 180);
  args.option("--simplify-similarity", &pipeline.simplify.similarity_threshold, "S",
              "stop before the similarity to the original (paper Eq. 3) falls below S (0 = off)", 0, 1);
  int min_triangles = int(pipeline.simplify.min_triangles);
  args.option("--simplify-min-triangles", &min_triangles, "N",
              "leave meshes with fewer triangles alone", 0, 1 << 30);
  args.option("--lod", &pipeline.simplify.lod_levels, "N", "also write N coarser levels of detail (MSFT_lod)", 0, 8);
  args.group("Normals (paper section 4.3.2)");
  std::string normals_method = normalMethodName(pipeline.normals.method);
  args.option("--normals", &normals_method, "METHOD",
              "display normals: kmeans (the paper's clustering), onepass (agglomerative, no search over k), "
              "crease (crease-angle smoothing), flat (face normals) or keep");
  args.option("--normal-angle", &pipeline.normals.angle_degrees, "BETA",
              "degrees: largest angle between two normals of one cluster (crease: between neighbours)", 0.0, 180.0);
  bool normals_all = false;
  args.flag("--normals-all", &normals_all,
            "also regenerate meshes that are mostly planar or finely tessellated (the paper keeps their normals)");
  // Transmission encoding (issue 6, paper section 4.3.1): formats/output_encoding.h.
  args.group("Encoding (transmission codecs, paper section 4.3.1)");
  std::string codec_name = "mepack", normal_codec_name = normalCodecName(write.encode.mepack.mesh.normal_codec);
  bool use_mepack = false, use_draco = false, use_meshopt = false, use_meshopt2 = false, no_compress = false;
  int position_bits = 0, normal_bits = 0;
  args.option("--codec", &codec_name, "none|mepack|draco|meshopt", "geometry/property codec of the output");
  args.flag("--mepack", &use_mepack, "= --codec mepack: MEPACK_mesh_compression + MEPACK_properties (default)");
  args.flag("--draco", &use_draco, "= --codec draco: KHR_draco_mesh_compression (libdraco)");
  args.flag("-c", &use_meshopt, "= --codec meshopt: EXT_meshopt_compression (libmeshoptimizer)");
  args.flag("-cc", &use_meshopt2, "meshopt with higher compression");
  args.flag("--no-compress", &no_compress, "= --codec none: plain float glTF");
  args.option("-vp", &position_bits, "N", "position bits per axis (0: mepack picks per mesh from --vp-tolerance; draco: 14)", 0, 24);
  args.option("--vp-tolerance", &write.encode.mepack.mesh.position_tolerance, "M",
              "mepack: largest position error in metres when -vp is 0", 1e-7, 1.0);
  args.option("-vn", &normal_bits, "N", "normal bits (mepack: 8 -> oct8, 12 -> oct12; draco: default 10)", 0, 16);
  args.option("--normal-codec", &normal_codec_name, "spherical|oct8|oct12", "mepack normal mapping (spherical is the paper's)");
  args.flag("--fallback", &write.encode.mepack.fallback, "mepack: keep plain geometry for viewers without the extension");
  args.flag("--preset-dictionary", &write.encode.mepack.preset_dictionary, "mepack: also use the dictionary as zlib preset");
  args.option("--draco-level", &write.encode.draco.level, "N", "Draco compression level", 0, 10);
  args.group("Output");
  args.flag("--pretty", &write.pretty_json, "indent the JSON of a .gltf");
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;
  if (use_mepack) codec_name = "mepack";
  if (use_draco) codec_name = "draco";
  if (use_meshopt || use_meshopt2) codec_name = "meshopt";
  if (no_compress) codec_name = "none";
  if (use_meshopt2) write.encode.meshopt_level = 3;
  if (!parseOutputCodec(codec_name, write.encode.codec)) {
    std::fprintf(stderr, "mepack optimize: --codec must be none, mepack, draco or meshopt, not '%s'\n", codec_name.c_str());
    return kExitUsage;
  }
  if (normal_bits == 8) normal_codec_name = "oct8";
  if (normal_bits == 12) normal_codec_name = "oct12";
  if (!parseNormalCodec(normal_codec_name.c_str(), write.encode.mepack.mesh.normal_codec)) {
    std::fprintf(stderr, "mepack optimize: --normal-codec must be spherical, oct8 or oct12, not '%s'\n", normal_codec_name.c_str());
    return kExitUsage;
  }
  write.encode.mepack.mesh.position_bits = position_bits;
  if (position_bits) write.encode.draco.position_bits = position_bits;
  if (normal_bits) write.encode.draco.normal_bits = normal_bits;
  pipeline.instance.enabled = !no_instance;
  pipeline.instance.compare_types = !no_type_check;
  if (!parseInstanceMode(instance_mode, &pipeline.instance.mode)) {
    std::fprintf(stderr, "mepack optimize: --instance-mode must be paper or full, not '%s'\n", instance_mode.c_str());
    return kExitUsage;
  }
  if (!parseNormalMethod(normals_method, pipeline.normals.method)) {
    std::fprintf(stderr, "mepack optimize: --normals: unknown method '%s' (kmeans, onepass, crease, flat, keep)\n",
                 normals_method.c_str());
    return kExitUsage;
  }
  pipeline.normals.skip_accurate_meshes = !normals_all;
  if (int code = requireArg("optimize", common.input, "-i input"); code >= 0) return code;
  pipeline.weld.enabled = !no_weld;
  pipeline.weld.position_epsilon = float(weld_epsilon);
  pipeline.simplify.enabled = !no_simplify && pipeline.simplify.target_ratio < 1;
  pipeline.simplify.min_triangles = size_t(min_triangles);
  if (algorithm == "paper") pipeline.simplify.algorithm = SimplifyAlgorithm::Paper;
  else if (algorithm == "classic") pipeline.simplify.algorithm = SimplifyAlgorithm::Classic;
  else {
    printError("optimize: --simplify-algorithm must be paper or classic, not '" + algorithm + "'");
    return kExitUsage;
  }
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
  nlohmann::json encode_stats;
  if (write.encode.codec == OutputCodec::None) {
    if (int code = saveModel(model, common.output, write); code != kExitOk) return code;
  } else {
    Status status = writeEncodedModel(model, common.output, write, &encode_stats);
    if (!status.ok()) {
      printError(status.message());
      return kExitBadInput;
    }
  }
  double write_seconds = seconds(write_start);
  report.json["encode"] = encode_stats.is_null() ? nlohmann::json{{"codec", "none"}} : encode_stats;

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
