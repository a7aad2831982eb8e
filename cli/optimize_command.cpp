// mepack optimize: read, run the pipeline (pipeline/pipeline.h), write, report.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>

#include <nlohmann/json.hpp>

#include "cli/cli_args.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "pipeline/parallel.h"
#include "pipeline/pipeline.h"

namespace mepack::cli {

namespace {

namespace fs = std::filesystem;

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// One input -> one output, the whole job of `mepack optimize -i in -o out -r report`.
struct OptimizeJob {
  std::string input, output, report;
};

// What batch mode puts in its summary for one job.
struct JobOutcome {
  int exit_code = kExitOk;
  std::string error;      // one line, as printed
  nlohmann::json report;  // the job's report (empty when reading failed)
};

// IFC++ has not been audited for concurrent use, and one station-scale IFC import alone takes
// about 11 GiB: batch jobs read IFC files one at a time (everything else runs concurrently).
std::mutex& ifcReadMutex() {
  static std::mutex mutex;
  return mutex;
}

// True when argv names the option (as "--name value" or "--name=value").
bool optionGiven(int argc, char** argv, const std::string& name) {
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == name || arg.rfind(name + "=", 0) == 0) return true;
  }
  return false;
}

bool isIfcPath(const std::string& path) {
  std::string ext = fileExtension(path);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".ifc";
}

// Reads, runs the pipeline, writes the output and (when job.report is set) the JSON report.
// `progress` shows the stage bar (single-file mode only: concurrent jobs would garble it).
JobOutcome optimizeFile(const OptimizeJob& job, PipelineOptions pipeline, const WriteOptions& write, bool verbose,
                        bool progress) {
  JobOutcome outcome;
  auto fail = [&outcome](int code, const std::string& message) {
    printError(message);
    outcome.exit_code = code;
    outcome.error = message;
    return outcome;
  };
  ProgressBar bar(progress);
  if (progress) pipeline.progress = [&bar](const std::string& stage, double f) { bar.update(stage, f); };

  auto start = std::chrono::steady_clock::now();
  const double cpu_start = processCpuSeconds();
  Model model;
  {
    std::unique_lock<std::mutex> ifc_lock(ifcReadMutex(), std::defer_lock);
    if (isIfcPath(job.input)) ifc_lock.lock();
    ReadOptions read_options;
    read_options.threads = pipeline.threads;
    Result<Model> read = readModel(job.input, read_options);
    if (!read.ok()) return fail(kExitBadInput, read.error());
    model = read.take();
  }
  if (verbose)
    for (const std::string& w : model.warnings) std::fprintf(stderr, "mepack: %s: warning: %s\n", job.input.c_str(), w.c_str());
  double read_seconds = secondsSince(start);
  double read_cpu_seconds = processCpuSeconds() - cpu_start;

  PipelineReport report = runPipeline(model, pipeline);
  if (progress) bar.clear();
  // The error budget's quantization share (pipeline/error_budget.h) reaches the encoder here.
  WriteOptions write_budgeted = write;
  // Normals the pipeline made are left to the decoder, which makes them again by the same method
  // (MeshStreamOptions::made_normals).
  if (pipeline.normals.method != NormalMethod::Keep) write_budgeted.encode.mepack.mesh.made_normals = pipeline.normals;
  if (report.encoder_position_tolerance > 0) {
    write_budgeted.encode.mepack.mesh.position_tolerance = report.encoder_position_tolerance;
    write_budgeted.encode.quantize.position_tolerance = report.encoder_position_tolerance;
    write_budgeted.encode.mepack.mesh_position_tolerance = report.gltf_mesh_position_tolerance;
  }
  write_budgeted.encode.mepack.translation_tolerance = report.translation_tolerance;

  auto write_start = std::chrono::steady_clock::now();
  const double write_cpu_start = processCpuSeconds();
  nlohmann::json encode_stats;
  {
    Status status = write.encode.codec == OutputCodec::None ? writeModel(model, job.output, write_budgeted)
                                                             : writeEncodedModel(model, job.output, write_budgeted, &encode_stats);
    if (!status.ok()) return fail(kExitBadInput, status.message());
  }
  double write_seconds = secondsSince(write_start);
  double write_cpu_seconds = processCpuSeconds() - write_cpu_start;
  report.json["encode"] = encode_stats.is_null() ? nlohmann::json{{"codec", "none"}} : encode_stats;
  if (report.encoder_position_tolerance > 0) {
    // Fixed bit counts (-vp N, Draco's 14) do not follow the budget's quantization share.
    const OutputCodec codec = write.encode.codec;
    const bool follows = codec == OutputCodec::None ||
                         (codec == OutputCodec::Mepack && write.encode.mepack.mesh.position_bits == 0) ||
                         ((codec == OutputCodec::Meshopt || codec == OutputCodec::Quantize) &&
                          write.encode.quantize.position_bits == 0);
    report.json["error_budget"]["encoder_follows_budget"] = follows;
    if (!follows && verbose)
      std::fprintf(stderr, "mepack: %s: warning: the codec's fixed position bits are not bounded by --max-error\n",
                   job.input.c_str());
  }

  nlohmann::json& r = report.json;
  r["input"]["file"] = job.input;
  r["input"]["file_bytes"] = fileBytes(job.input);
  r["input"]["read_seconds"] = read_seconds;
  r["input"]["read_cpu_seconds"] = read_cpu_seconds;
  r["input"]["warnings"] = model.warnings;
  r["output"]["file"] = job.output;
  r["output"]["file_bytes"] = fileBytes(job.output);
  r["output"]["write_seconds"] = write_seconds;
  r["output"]["write_cpu_seconds"] = write_cpu_seconds;
  r["total_seconds"] = secondsSince(start);
  // Process CPU time (user + system, all threads); in batch mode it includes concurrent jobs.
  r["total_cpu_seconds"] = processCpuSeconds() - cpu_start;
  if (!job.report.empty()) {
    std::string text = r.dump(2) + "\n";
    Status status = writeFileAtomically(job.report, text.data(), text.size());
    if (!status.ok()) return fail(kExitBadInput, job.report + ": " + status.message());
  }
  if (verbose)
    std::fprintf(stderr, "mepack: %s (%zu bytes) -> %s (%zu bytes) in %.2f s\n", job.input.c_str(),
                 r["input"]["file_bytes"].get<size_t>(), job.output.c_str(), r["output"]["file_bytes"].get<size_t>(),
                 r["total_seconds"].get<double>());
  outcome.report = std::move(r);
  return outcome;
}

// Model files batch mode picks up from a directory (not recursive), by extension.
bool isModelFile(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".glb" || ext == ".gltf" || ext == ".ifc" || ext == ".obj";
}

// Expands directories into their model files (sorted by name, so the job list and the summary
// do not depend on the directory's order); files are kept as given.
Status expandInputs(const std::vector<std::string>& given, std::vector<std::string>& inputs) {
  for (const std::string& item : given) {
    std::error_code ec;
    if (fs::is_directory(item, ec)) {
      std::vector<std::string> found;
      for (const fs::directory_entry& entry : fs::directory_iterator(item, ec))
        if (entry.is_regular_file(ec) && isModelFile(entry.path())) found.push_back(entry.path().string());
      if (ec) return Status::error(item + ": cannot list directory (" + ec.message() + ")");
      std::sort(found.begin(), found.end());
      if (found.empty()) return Status::error(item + ": no .glb, .gltf, .ifc or .obj files in this directory");
      inputs.insert(inputs.end(), found.begin(), found.end());
    } else {
      inputs.push_back(item);
    }
  }
  return Status();
}

// Batch mode: every input to <output_dir>/<stem>.glb (+ <stem>.report.json), `jobs` at a time,
// then one summary JSON. Returns the exit code (kExitBadInput when any job failed).
int runBatch(const std::vector<std::string>& inputs, const std::string& output_dir, const std::string& summary_path,
             int jobs, const PipelineOptions& pipeline, const WriteOptions& write, bool verbose) {
  std::error_code ec;
  fs::create_directories(output_dir, ec);
  if (ec || !fs::is_directory(output_dir)) {
    printError(output_dir + ": cannot create output directory" + (ec ? " (" + ec.message() + ")" : ""));
    return kExitBadInput;
  }
  std::vector<OptimizeJob> list;
  std::set<std::string> outputs;
  for (const std::string& input : inputs) {
    OptimizeJob job;
    job.input = input;
    const std::string stem = fs::path(input).stem().string();
    job.output = (fs::path(output_dir) / (stem + ".glb")).string();
    job.report = (fs::path(output_dir) / (stem + ".report.json")).string();
    if (!outputs.insert(fs::weakly_canonical(job.output, ec).string()).second) {
      printError("optimize: two inputs would both write " + job.output + " (rename one, or run them separately)");
      return kExitUsage;
    }
    if (fs::weakly_canonical(job.output, ec) == fs::weakly_canonical(input, ec)) {
      printError("optimize: " + input + " would be overwritten by its own output; choose another -o directory");
      return kExitUsage;
    }
    list.push_back(std::move(job));
  }

  // Threads: --threads (0 = all cores) shared among the concurrent jobs; output bytes do not
  // depend on the thread count, so this only moves time around.
  const unsigned job_count = std::max(1u, std::min<unsigned>(resolveThreadCount(jobs), unsigned(list.size())));
  PipelineOptions per_job = pipeline;
  per_job.threads = int(std::max(1u, resolveThreadCount(pipeline.threads) / job_count));

  auto start = std::chrono::steady_clock::now();
  const double cpu_start = processCpuSeconds();
  std::vector<JobOutcome> outcomes(list.size());
  std::vector<double> job_seconds(list.size(), 0.0);
  std::mutex print_mutex;
  size_t finished = 0;
  parallelFor(list.size(), job_count, [&](size_t i) {
    auto job_start = std::chrono::steady_clock::now();
    outcomes[i] = optimizeFile(list[i], per_job, write, false, false);
    job_seconds[i] = secondsSince(job_start);
    std::lock_guard<std::mutex> lock(print_mutex);
    ++finished;
    if (verbose || outcomes[i].exit_code != kExitOk)
      std::fprintf(stderr, "mepack: [%zu/%zu] %s -> %s: %s, %.2f s\n", finished, list.size(), list[i].input.c_str(),
                   list[i].output.c_str(), outcomes[i].exit_code == kExitOk ? "ok" : "FAILED", job_seconds[i]);
  });

  nlohmann::json files = nlohmann::json::array();
  size_t failed = 0, bytes_in = 0, bytes_out = 0;
  for (size_t i = 0; i < list.size(); ++i) {
    const JobOutcome& o = outcomes[i];
    nlohmann::json entry = {{"input", list[i].input}, {"ok", o.exit_code == kExitOk}, {"exit_code", o.exit_code},
                            {"seconds", job_seconds[i]}};
    if (o.exit_code == kExitOk) {
      const nlohmann::json& r = o.report;
      entry["output"] = list[i].output;
      entry["report"] = list[i].report;
      entry["input_bytes"] = r["input"]["file_bytes"];
      entry["output_bytes"] = r["output"]["file_bytes"];
      entry["input_triangles"] = r["input"]["triangles"];
      entry["output_triangles"] = r["output"]["triangles"];
      entry["components"] = r["output"]["components"];
      entry["meshes"] = r["output"]["meshes"];
      bytes_in += r["input"]["file_bytes"].get<size_t>();
      bytes_out += r["output"]["file_bytes"].get<size_t>();
    } else {
      entry["error"] = o.error;
      ++failed;
    }
    files.push_back(std::move(entry));
  }
  nlohmann::json summary = {{"tool", "mepack"},
                            {"command", "optimize (batch)"},
                            {"jobs", job_count},
                            {"threads_per_job", per_job.threads},
                            {"files", list.size()},
                            {"succeeded", list.size() - failed},
                            {"failed", failed},
                            {"input_bytes", bytes_in},
                            {"output_bytes", bytes_out},
                            {"seconds", secondsSince(start)},
                            {"cpu_seconds", processCpuSeconds() - cpu_start},
                            {"results", std::move(files)}};
  std::string text = summary.dump(2) + "\n";
  Status status = writeFileAtomically(summary_path, text.data(), text.size());
  if (!status.ok()) {
    printError(summary_path + ": " + status.message());
    return kExitBadInput;
  }
  if (verbose)
    std::fprintf(stderr, "mepack: %zu of %zu files optimized in %.2f s; summary: %s\n", list.size() - failed,
                 list.size(), summary["seconds"].get<double>(), summary_path.c_str());
  return failed ? kExitBadInput : kExitOk;
}

}  // namespace

int runOptimize(int argc, char** argv) {
  ArgParser args("optimize", "Runs the optimization pipeline on a model and writes glTF 2.0. Stages run in\n"
                             "order; each has its own group of options below.",
                 "-i input -o output.glb [-r report.json] [options]\n"
                 "       mepack optimize -i dir|file [more inputs...] -o output-dir/ [-j N] [-r summary.json] [options]");
  CommonArgs common;
  addCommonArgs(args, common);
  PipelineOptions pipeline;
  WriteOptions write;
  args.group("General");
  args.option("--threads", &pipeline.threads, "N", "worker threads (0 = all cores)", 0, 1024);
  args.group("Batch (several inputs or a directory; docs/cli.md)");
  std::vector<std::string> more_inputs;
  args.positional(&more_inputs, "input", 1 << 20);
  int jobs = 1;
  args.option("-j,--jobs", &jobs, "N", "batch: files optimized at the same time (0 = one per core); --threads is shared among them", 0, 1024);
  args.group("Error budget (pipeline/error_budget.h, docs/error-budget.md)");
  args.option("--max-error", &pipeline.budget.max_error, "M",
              "every component within M metres of its input: split between instancing, simplification and "
              "quantization (0 = off: each stage uses its own bound below)", 0, 1e6);
  args.option("--budget-quantization", &pipeline.budget.quantization_share, "F",
              "share of --max-error for position quantization", 0, 1);
  args.option("--budget-simplify-floor", &pipeline.budget.simplify_floor_share, "F",
              "share of --max-error kept for simplifying the worst-matched instance group", 0, 1);
  args.option("--budget-translation", &pipeline.budget.translation_share, "F",
              "share of --max-error by which mepack may round node translations to shorter decimals (0: exact)", 0, 1);
  bool no_budget_verify = false;
  args.flag("--no-budget-verify", &no_budget_verify,
            "trust the simplification guard instead of measuring every simplified mesh against its input");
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
              "reject a match whose rebuilt geometry deviates more than M metres (used with --max-error 0; "
              "otherwise the budget sets it, and giving it takes that part of the budget)", 0.0, 1e6);
  args.flag("--merge-materials", &pipeline.instance.merge_materials, "let meshes of different materials map");
  bool no_instance_stretch = false;
  args.flag("--no-instance-stretch", &no_instance_stretch,
            "do not map straight segments that differ only in length through a scale along their axis "
            "(default: mapped, beyond the paper)");
  args.flag("--share-parts", &pipeline.instance.share_parts,
            "store a part that recurs at the same place in several meshes once, as a shared primitive (beyond the paper)");
  bool no_share_geometry = false;
  args.flag("--no-share-geometry", &no_share_geometry,
            "do not share geometry between meshes that differ only in material (default: shared, materials kept)");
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
              "maximum deviation from the original surface, metres (with --max-error: an upper limit on "
              "every mesh's share of the budget)", 0, 1e6);
  args.option("--simplify-error-relative", &pipeline.simplify.max_error_relative, "F",
              "maximum deviation as a fraction of the mesh's bounding-box diagonal (smaller bound wins; 0 = off)", 0, 1);
  bool no_simplify_meshopt = false;
  args.flag("--no-simplify-meshopt", &no_simplify_meshopt,
            "do not try meshopt_simplify as a second candidate per mesh (default: tried, fewest triangles kept)");
  bool no_budget_levels = false;
  args.flag("--no-budget-levels", &no_budget_levels,
            "keep the stage's simplification of each mesh instead of the level with the smallest estimated "
            "geometry stream (docs/error-budget.md)");
  std::string algorithm = "paper";
  args.option("--simplify-algorithm", &algorithm, "paper|paper-as-written|classic",
              "paper: the paper's improved QEM with our improvements; paper-as-written: without them; classic: "
              "Garland-Heckbert baseline (may open seams)", "paper");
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
  args.option("--codec", &codec_name, "none|mepack|draco|meshopt|quantize", "geometry/property codec of the output");
  args.flag("--mepack", &use_mepack, "= --codec mepack: MEPACK_mesh_compression + MEPACK_properties (default)");
  args.flag("--draco", &use_draco, "= --codec draco: KHR_draco_mesh_compression (libdraco)");
  args.flag("-c", &use_meshopt, "= --codec meshopt: EXT_meshopt_compression (libmeshoptimizer)");
  args.flag("-cc", &use_meshopt2, "meshopt with higher compression");
  args.flag("--no-compress", &no_compress, "= --codec none: plain float glTF");
  args.option("-vp", &position_bits, "N", "position bits per axis (0: mepack picks per mesh from --vp-tolerance; draco: 14)", 0, 24);
  args.option("--vp-tolerance", &write.encode.mepack.mesh.position_tolerance, "M",
              "mepack: largest position error in metres when -vp is 0 (used with --max-error 0; otherwise "
              "the budget sets it, and giving it takes that part of the budget)", 1e-7, 1.0);
  args.option("--triangle-orders", &write.encode.mepack.mesh.triangle_order_tries, "N",
              "mepack: triangle orders tried per primitive, keeping the one that adds the fewest bytes to the "
              "LZMA block (1: the input order, the fastest encode)", 1, kTriangleOrderVariants);
  args.option("-vn", &normal_bits, "N", "normal bits (mepack: 8 -> oct8, 12 -> oct12; draco: default 10)", 0, 16);
  args.option("--normal-codec", &normal_codec_name, "spherical|oct8|oct12", "mepack normal mapping (spherical is the paper's)");
  args.flag("--fallback", &write.encode.mepack.fallback, "mepack: keep plain geometry for viewers without the extension");
  args.flag("--preset-dictionary", &write.encode.mepack.preset_dictionary,
            "mepack: always deflate the properties with the dictionary as zlib preset (off: used only when smaller)");
  args.option("--draco-level", &write.encode.draco.level, "N", "Draco compression level", 0, 10);
  args.group("Output");
  args.flag("--pretty", &write.pretty_json, "indent the JSON of a .gltf");
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;
  // Stage bounds given explicitly take that stage's part of the budget; the others share the rest.
  pipeline.budget.verify_simplification = !no_budget_verify;
  pipeline.simplify.meshopt_candidate = !no_simplify_meshopt;
  pipeline.budget.choose_by_bytes = !no_budget_levels;
  if (pipeline.budget.max_error > 0) {
    if (optionGiven(argc, argv, "--vp-tolerance")) pipeline.budget.quantization = write.encode.mepack.mesh.position_tolerance;
    if (optionGiven(argc, argv, "--instance-tolerance")) pipeline.budget.instance_tolerance = pipeline.instance.tolerance;
    if (optionGiven(argc, argv, "--simplify-error")) pipeline.budget.simplify_cap = pipeline.simplify.max_error;
  }
  if (use_mepack) codec_name = "mepack";
  if (use_draco) codec_name = "draco";
  if (use_meshopt || use_meshopt2) codec_name = "meshopt";
  if (no_compress) codec_name = "none";
  if (use_meshopt2) write.encode.meshopt_level = 3;
  if (!parseOutputCodec(codec_name, write.encode.codec)) {
    std::fprintf(stderr, "mepack optimize: --codec must be none, mepack, draco, meshopt or quantize, not '%s'\n", codec_name.c_str());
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
  write.encode.quantize.position_bits = std::min(position_bits, 16);  // KHR_mesh_quantization, meshopt
  write.encode.quantize.position_tolerance = write.encode.mepack.mesh.position_tolerance;
  if (normal_bits) write.encode.draco.normal_bits = normal_bits;
  pipeline.instance.enabled = !no_instance;
  pipeline.instance.compare_types = !no_type_check;
  if (no_share_geometry) pipeline.instance.share_geometry = false;
  if (no_instance_stretch) pipeline.instance.stretch_segments = false;
  write.share_geometry = pipeline.instance.enabled && pipeline.instance.share_geometry;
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
  else if (algorithm == "paper-as-written") {  // without the improved mode (docs/simplification.md)
    pipeline.simplify.algorithm = SimplifyAlgorithm::Paper;
    pipeline.simplify.improved = false;
  } else if (algorithm == "classic") pipeline.simplify.algorithm = SimplifyAlgorithm::Classic;
  else {
    printError("optimize: --simplify-algorithm must be paper, paper-as-written or classic, not '" + algorithm + "'");
    return kExitUsage;
  }
  if (int code = requireArg("optimize", common.output, "-o output"); code >= 0) return code;

  // Batch mode: more than one input, or a directory. -o is then the output directory and -r
  // the summary (default <output-dir>/summary.json).
  std::error_code ec;
  if (!more_inputs.empty() || fs::is_directory(common.input, ec)) {
    std::vector<std::string> given = {common.input};
    given.insert(given.end(), more_inputs.begin(), more_inputs.end());
    std::vector<std::string> inputs;
    if (Status status = expandInputs(given, inputs); !status.ok()) {
      printError(status.message());
      return kExitBadInput;
    }
    if (fs::exists(common.output, ec) && !fs::is_directory(common.output, ec)) {
      printError("optimize: with several inputs, -o must be a directory, and " + common.output + " is a file");
      return kExitUsage;
    }
    std::string summary = common.report.empty() ? (fs::path(common.output) / "summary.json").string() : common.report;
    return runBatch(inputs, common.output, summary, jobs, pipeline, write, common.verbose);
  }

  JobOutcome outcome = optimizeFile({common.input, common.output, common.report}, pipeline, write, common.verbose, true);
  return outcome.exit_code;
}

}  // namespace mepack::cli
