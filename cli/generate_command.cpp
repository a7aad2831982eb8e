// mepack generate: a deterministic synthetic MEP model (assets/generator) written as glTF/GLB
// (or any format writeModel knows by the output's extension).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "assets/generator/mep_generator.h"
#include "cli/cli_args.h"
#include "cli/commands.h"

namespace mepack::cli {

int runGenerate(int argc, char** argv) {
  ArgParser args("generate",
                 "Generates a synthetic building-services model, laid out as real systems (pipe runs with\n"
                 "fittings, valves and hangers, ductwork, cable trays, luminaires, pumps), deterministic from\n"
                 "the seed. Presets: tiny (a few dozen components), checkin (~1,400 components, ~210,000\n"
                 "triangles: the paper's check-in island), station (~100,000 components, ~10 million\n"
                 "triangles: the paper's metro station). Every component owns its mesh, as a naive exporter\n"
                 "writes it; the ground truth (distinct part designs) is in the model's MepackGenerator extras.",
                 "<tiny|checkin|station> -o output.glb [options]");
  CommonArgs common;
  std::vector<std::string> preset_names;
  args.positional(&preset_names, "preset", 1);
  args.group("Output");
  args.option("-o,--output", &common.output, "file", "output model (.glb, .gltf; by extension)");
  args.flag("-v,--verbose", &common.verbose, "print counts, ground truth and time to stderr");
  GeneratorOptions options;
  std::string seed_text = "1";
  std::string normals = "none";
  bool welded = false;
  args.group("Model");
  args.option("--seed", &seed_text, "N", "random seed (unsigned 64-bit); the same seed gives the same bytes", "1");
  args.option("--scale", &options.scale, "F", "station: multiply the number of zones (0.1, 0.3, 1, 3, ...)", 0.01, 100);
  args.flag("--share-exact", &options.share_exact_repeats,
            "share byte-identical geometry between components, as IFC mapped items do");
  args.flag("--ground-truth", &options.ground_truth_properties,
            "add MepackGroundTruth.DesignId to every component (for evaluating similarity mapping)");
  args.group("Variation (fractions 0..1; -1 = the preset's default: 0.08, 0.10, 0.25)");
  args.option("--retessellated", &options.retessellated_fraction, "F", "components drawn with other segment counts", -1, 1);
  args.option("--perturbed", &options.perturbed_fraction, "F", "components with 0.1-0.5 mm vertex noise", -1, 1);
  args.option("--baked-rotations", &options.baked_rotation_fraction, "F",
              "rotated components whose rotation is written into their vertices", -1, 1);
  args.group("Geometry");
  args.flag("--welded", &welded, "one vertex per position (default: split at hard edges, as exporters do)");
  args.option("--normals", &normals, "none|smooth|faceted", "vertex normals to write", "none");
  args.option("--threads", &options.threads, "N", "worker threads (0 = all cores); output is the same for any count", 0,
              1024);
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;

  if (preset_names.empty()) {
    std::fprintf(stderr, "mepack generate: missing preset (tiny, checkin or station; see mepack generate --help)\n");
    return kExitUsage;
  }
  if (!parseGeneratorPreset(preset_names[0], options.preset)) {
    std::fprintf(stderr, "mepack generate: unknown preset '%s' (tiny, checkin or station)\n", preset_names[0].c_str());
    return kExitUsage;
  }
  if (int code = requireArg("generate", common.output, "-o output"); code >= 0) return code;
  char* end = nullptr;
  options.seed = std::strtoull(seed_text.c_str(), &end, 10);
  if (seed_text.empty() || *end != '\0' || seed_text[0] == '-') {
    std::fprintf(stderr, "mepack generate: --seed needs an unsigned integer, got '%s'\n", seed_text.c_str());
    return kExitUsage;
  }
  if (normals == "none") options.normals = ShapeNormals::None;
  else if (normals == "smooth") options.normals = ShapeNormals::Smooth;
  else if (normals == "faceted") options.normals = ShapeNormals::Faceted;
  else {
    std::fprintf(stderr, "mepack generate: --normals must be none, smooth or faceted, got '%s'\n", normals.c_str());
    return kExitUsage;
  }
  options.sharing = welded ? VertexSharing::Welded : VertexSharing::SplitAtHardEdges;

  auto start = std::chrono::steady_clock::now();
  GeneratorTruth truth;
  Model model = generateMepModel(options, &truth);
  double generate_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (int code = saveModel(model, common.output); code != kExitOk) return code;
  if (common.verbose) {
    double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr,
                 "mepack: generated %s (seed %llu, scale %g): %zu components, %zu meshes, %zu triangles, %zu vertices\n"
                 "mepack: ground truth: %zu part designs (%.1f%% of components), %zu with their materials, %zu exact"
                 " geometries; %zu retessellated,"
                 " %zu perturbed, %zu baked rotations, %zu arbitrary rotations\n"
                 "mepack: %s: %zu bytes; generation %.2f s, total %.2f s\n",
                 generatorPresetName(options.preset), (unsigned long long)options.seed, options.scale,
                 model.components.size(), model.meshes.size(), model.triangleCount(), model.vertexCount(),
                 truth.part_designs, 100.0 * double(truth.part_designs) / double(std::max<size_t>(1, truth.components)),
                 truth.design_materials, truth.exact_geometries, truth.retessellated, truth.perturbed, truth.baked_rotations,
                 truth.arbitrary_rotations, common.output.c_str(), fileBytes(common.output), generate_seconds, total);
  }
  return kExitOk;
}

}  // namespace mepack::cli
