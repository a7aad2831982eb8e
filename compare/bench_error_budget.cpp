// Benchmark of the error budget (docs/error-budget.md): the default pipeline under several
// splits of one budget, measured the way `mepack compare` measures the mepack-best preset.
//
//   bench_error_budget [--setting S]... [--samples N] [--no-components] [--threads N] input...
//     input: model files, or folders (every .ifc/.glb/.gltf/.obj below them, sorted).
//     S: "off:Q"          the pipeline without the budget (each stage its own bound, as in
//                         session 2) and the encoder at position tolerance Q metres;
//        "budget:E:Q:F"   the budget E metres with quantization share Q and simplification
//                         floor share F (pipeline/error_budget.h); each mesh quantized with
//                         what the other stages left for it (adaptive, the default);
//        "budget:E:Q:F:fixed"  the same with every mesh quantized at the fixed share.
//     Default settings: off:0.0005 and budget:0.001:0.1:0.2.
//
// Per input and setting one row: unique meshes, stored triangles (and their ratio to the raw
// model), the simplification stage's triangle ratio, MEPACK_* bytes and gzip bytes, the
// Hausdorff distance of the decoded output from the raw baseline (as compare/harness.cpp: raw
// GLB written by mepack, both flattened to world triangles, compare/surface_metrics.h), the
// largest per-component deviation measured directly (each component of the decoded output
// against its input, dense sampling; components keep their order through the writer and reader)
// and the pipeline's own largest per-component bound (report "error_budget").
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "compare/gltf_decode.h"
#include "compare/io_util.h"
#include "compare/surface_distance.h"
#include "compare/surface_metrics.h"
#include "formats/gltf_decode.h"
#include "formats/gltf_document.h"
#include "formats/mepack_extension.h"
#include "formats/model_io.h"
#include "pipeline/parallel.h"
#include "pipeline/pipeline.h"

using namespace mepack;
namespace fs = std::filesystem;

namespace {

struct Setting {
  std::string label;
  bool budget = false;
  double max_error = 1e-3, quantization_share = 0.1, floor_share = 0.2;
  double off_tolerance = 5e-4;
  bool adaptive = true;  // ":fixed" suffix: quantization at the fixed share only
};

bool parseSetting(const std::string& text, Setting& s) {
  s = Setting{};
  s.label = text;
  if (text.rfind("off:", 0) == 0) {
    s.budget = false;
    s.off_tolerance = std::atof(text.c_str() + 4);
    return s.off_tolerance > 0;
  }
  if (text.rfind("budget:", 0) == 0) {
    s.budget = true;
    s.adaptive = text.find(":fixed") == std::string::npos;
    return std::sscanf(text.c_str() + 7, "%lf:%lf:%lf", &s.max_error, &s.quantization_share, &s.floor_share) == 3;
  }
  return false;
}

std::vector<std::string> expand(const std::vector<std::string>& given) {
  std::vector<std::string> out;
  for (const std::string& g : given) {
    if (!fs::is_directory(g)) {
      out.push_back(g);
      continue;
    }
    std::vector<std::string> found;
    for (const auto& e : fs::recursive_directory_iterator(g)) {
      if (!e.is_regular_file()) continue;
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
      if (ext == ".ifc" || ext == ".gltf" || ext == ".glb" || ext == ".obj") found.push_back(e.path().string());
    }
    std::sort(found.begin(), found.end());
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

// Largest deviation of any component's geometry after the pipeline from its geometry before,
// in world space (symmetric Hausdorff by dense sampling, compare/surface_distance.h).
double largestComponentDeviation(const Model& before, const Model& after, unsigned threads) {
  const size_t n = std::min(before.components.size(), after.components.size());
  std::vector<double> deviation(n, 0.0);
  parallelFor(n, threads, [&](size_t i) {
    const Component& a = before.components[i];
    const Component& b = after.components[i];
    if (a.mesh < 0 || b.mesh < 0) return;
    const Mesh& ma = before.meshes[size_t(a.mesh)];
    const Mesh& mb = after.meshes[size_t(b.mesh)];
    SurfaceDistanceOptions o;
    o.samples = std::clamp<size_t>(4 * std::max(ma.triangleCount(), mb.triangleCount()), 2000, 20000);
    SurfaceDistance d = surfaceDistance(soupFromMesh(ma, a.transform), soupFromMesh(mb, b.transform), o);
    deviation[i] = d.valid ? d.hausdorff : 0.0;
  });
  if (deviation.empty()) return 0.0;
  const size_t worst = size_t(std::max_element(deviation.begin(), deviation.end()) - deviation.begin());
  // The worst component on stderr, to find which stage moved it.
  std::fprintf(stderr, "bench_error_budget: worst component %zu '%s' (mesh %d -> %d, %zu -> %zu triangles): %.4f mm\n", worst,
               before.components[worst].name.c_str(), before.components[worst].mesh, after.components[worst].mesh,
               before.components[worst].mesh >= 0 ? before.meshes[size_t(before.components[worst].mesh)].triangleCount() : 0,
               after.components[worst].mesh >= 0 ? after.meshes[size_t(after.components[worst].mesh)].triangleCount() : 0,
               deviation[worst] * 1000);
  return deviation[worst];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Setting> settings;
  std::vector<std::string> given;
  size_t samples = 20000;
  bool components = true;
  int threads = 0;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--setting" && i + 1 < argc) {
      Setting s;
      if (!parseSetting(argv[++i], s)) {
        std::fprintf(stderr, "bench_error_budget: bad --setting '%s' (off:Q or budget:E:Q:F)\n", argv[i]);
        return 2;
      }
      settings.push_back(s);
    } else if (a == "--samples" && i + 1 < argc) {
      samples = size_t(std::atol(argv[++i]));
    } else if (a == "--threads" && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (a == "--no-components") {
      components = false;
    } else if (a == "-h" || a == "--help") {
      std::printf("usage: bench_error_budget [--setting off:Q|budget:E:Q:F]... [--samples N] [--no-components] "
                  "[--threads N] input...\n");
      return 0;
    } else {
      given.push_back(a);
    }
  }
  if (settings.empty()) {
    Setting s;
    parseSetting("off:0.0005", s);
    settings.push_back(s);
    parseSetting("budget:0.001:0.1:0.2", s);
    settings.push_back(s);
  }
  std::string command = "bench_error_budget";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  std::printf("# %s\n", command.c_str());
  std::printf("| model | setting | inst tol mm | q mm | meshes | stored tris | stored/raw | simplify ratio | bytes | gzip bytes | "
              "Hausdorff mm | component max mm | bound mm | seconds |\n");
  std::printf("|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n");
  std::fflush(stdout);

  const fs::path work = fs::temp_directory_path() / ("bench_error_budget-" + std::to_string(::getpid()));
  fs::create_directories(work);
  for (const std::string& input : expand(given)) {
    Result<Model> read = readModel(input);
    if (!read.ok()) {
      std::printf("| %s | failed: %s |\n", input.c_str(), read.error().c_str());
      continue;
    }
    const Model model = read.take();
    const std::string name = fs::path(input).stem().string();
    // The raw baseline, as the harness makes it.
    const std::string raw = (work / "raw.glb").string();
    if (Status s = writeModel(model, raw); !s.ok()) {
      std::printf("| %s | failed: %s |\n", name.c_str(), s.message().c_str());
      continue;
    }
    auto reference_soup = compare::decodeFileToWorld(raw);
    if (!reference_soup.ok()) continue;
    compare::SurfaceMeasureOptions so;
    so.samples = samples;
    compare::ReferenceSurface reference(reference_soup.value().soup, so);
    const double raw_triangles = double(model.triangleCount());

    for (const Setting& setting : settings) {
      double start = compare::nowSeconds();
      Model out = model;
      PipelineOptions options;
      options.threads = threads;
      if (setting.budget) {
        options.budget.max_error = setting.max_error;
        options.budget.quantization_share = setting.quantization_share;
        options.budget.simplify_floor_share = setting.floor_share;
        options.budget.adaptive_quantization = setting.adaptive;
      } else {
        options.budget.max_error = 0;
      }
      PipelineReport report = runPipeline(out, options);
      MepackEncodeOptions encode;
      encode.mesh.position_tolerance =
          report.encoder_position_tolerance > 0 ? report.encoder_position_tolerance : setting.off_tolerance;
      encode.mesh_position_tolerance = report.gltf_mesh_position_tolerance;
      const std::string plain = (work / "plain.glb").string(), coded = (work / "coded.glb").string(),
                        decoded = (work / "decoded.glb").string();
      Status status = writeModel(out, plain);
      Result<GltfDocument> doc = status.ok() ? readGltfDocument(plain) : Result<GltfDocument>(status);
      if (doc.ok()) status = encodeMepack(doc.value(), encode);
      if (doc.ok() && status.ok()) status = writeGltfDocument(doc.value(), coded);
      if (status.ok() && !doc.ok()) status = doc.status();
      if (status.ok()) status = decodeFile(coded, decoded);
      auto soup = status.ok() ? compare::decodeFileToWorld(decoded) : Result<compare::WorldSoup>(status);
      if (!soup.ok()) {
        std::printf("| %s | %s | failed: %s |\n", name.c_str(), setting.label.c_str(), soup.error().c_str());
        continue;
      }
      compare::SurfaceMeasure m = reference.measure(soup.value().soup);
      auto bytes = compare::readFile(coded);
      const double gzip = bytes.ok() ? double(compare::gzipBytes(bytes.value()).size()) : NAN;
      double simplify_ratio = 1.0, instance_tolerance = options.instance.tolerance;
      for (const auto& st : report.json["stages"]) {
        if (st["name"] == "simplify") {
          double b = st["stats"].value("triangles_before", 0.0);
          simplify_ratio = b > 0 ? st["after"]["triangles"].get<double>() / b : 1.0;
        }
        if (st["name"] == "instance" && st["stats"].contains("tolerance_m")) instance_tolerance = st["stats"]["tolerance_m"];
      }
      // Every component of the decoded output against its input (after quantization).
      double component = NAN;
      if (components) {
        Result<Model> back = readModel(coded);
        if (back.ok()) component = largestComponentDeviation(model, back.value(), resolveThreadCount(threads));
      }
      const nlohmann::json& budget = report.json["error_budget"];
      const double bound = budget.contains("achieved_m") ? budget["achieved_m"]["largest_component_bound"].get<double>() : NAN;
      std::printf("| %s | %s | %.3f | %.3f | %zu | %zu | %.1f%% | %.1f%% | %zu | %.0f | %.3f | %.3f | %.3f | %.1f |\n",
                  name.c_str(), setting.label.c_str(), instance_tolerance * 1000, encode.mesh.position_tolerance * 1000,
                  soup.value().counts.unique_meshes, soup.value().counts.stored_triangles,
                  100.0 * double(soup.value().counts.stored_triangles) / raw_triangles, 100.0 * simplify_ratio,
                  compare::fileSize(coded), gzip, m.measured ? m.hausdorff_m * 1000 : NAN, component * 1000, bound * 1000,
                  compare::nowSeconds() - start);
      std::fflush(stdout);
    }
  }
  std::error_code ec;
  fs::remove_all(work, ec);
  return 0;
}
