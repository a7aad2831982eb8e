// Benchmark (not a test): generation time and peak memory of the synthetic MEP presets, and the
// time to write the result as GLB.
//
//   build/bench_generate [tiny|checkin|station] [--scale F] [--seed N] [--threads N] [-o out.glb]
//
// Prints the command, counts (components, meshes, triangles, ground truth), a table by class,
// generation time, peak resident memory (getrusage ru_maxrss) after generation and after writing.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "assets/generator/mep_generator.h"
#include "formats/model_io.h"

using namespace mepack;

static double peakMegabytes() {
  struct rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in kilobytes on Linux
}

int main(int argc, char** argv) {
  GeneratorOptions options;
  options.preset = GeneratorPreset::Station;
  options.ground_truth_properties = true;  // for the designs-by-class column
  std::string output;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--scale" && i + 1 < argc) options.scale = std::atof(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) options.seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--threads" && i + 1 < argc) options.threads = std::atoi(argv[++i]);
    else if (a == "-o" && i + 1 < argc) output = argv[++i];
    else if (!parseGeneratorPreset(a, options.preset)) {
      std::fprintf(stderr, "usage: bench_generate [tiny|checkin|station] [--scale F] [--seed N] [--threads N] [-o out.glb]\n");
      return 2;
    }
  }
  std::printf("command: ");
  for (int i = 0; i < argc; ++i) std::printf("%s ", argv[i]);
  std::printf("\n");

  auto start = std::chrono::steady_clock::now();
  GeneratorTruth truth;
  Model model = generateMepModel(options, &truth);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double peak_generate = peakMegabytes();

  struct ClassRow {
    size_t components = 0, triangles = 0;
    std::set<std::string> designs;
  };
  std::map<std::string, ClassRow> by_class;
  for (const Component& c : model.components) {
    ClassRow& row = by_class[c.ifc_class];
    ++row.components;
    row.triangles += model.meshes[c.mesh].triangleCount();
    for (const Property& p : c.properties)
      if (p.set == "MepackGroundTruth" && p.name == "DesignId") row.designs.insert(p.value);
  }
  std::printf("preset %s, seed %llu, scale %g\n", generatorPresetName(options.preset), (unsigned long long)options.seed,
              options.scale);
  std::printf("components %zu, meshes %zu, stored triangles %zu, stored vertices %zu\n", model.components.size(),
              model.meshes.size(), model.triangleCount(), model.vertexCount());
  std::printf("ground truth: part designs %zu (%.1f%% of components), design-material pairs %zu, exact geometries %zu, "
              "retessellated %zu, perturbed %zu, baked rotations %zu, arbitrary rotations %zu\n",
              truth.part_designs, 100.0 * double(truth.part_designs) / double(truth.components), truth.design_materials,
              truth.exact_geometries,
              truth.retessellated, truth.perturbed, truth.baked_rotations, truth.arbitrary_rotations);
  std::printf("%-28s %10s %8s %12s\n", "class", "components", "designs", "triangles");
  for (const auto& [cls, row] : by_class)
    std::printf("%-28s %10zu %8zu %12zu\n", cls.c_str(), row.components, row.designs.size(), row.triangles);
  std::printf("generation: %.3f s, peak memory %.0f MB\n", seconds, peak_generate);

  if (!output.empty()) {
    start = std::chrono::steady_clock::now();
    Status status = writeModel(model, output);
    double write_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!status.ok()) {
      std::fprintf(stderr, "bench_generate: %s\n", status.message().c_str());
      return 1;
    }
    std::printf("GLB write: %.3f s, %.1f MB, peak memory %.0f MB\n", write_seconds,
                double(std::filesystem::file_size(output)) / 1e6, peakMegabytes());
  }
  return 0;
}
