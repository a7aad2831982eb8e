// mepack compare: the comparison harness (compare/harness.h) from the command line.
//   mepack compare [inputs...] [--models DIR] [--preset checkin] -o report_dir [--runs N]
// Writes report_dir/{results.csv,results.json,report.md,index.html,charts/*.svg} and, with
// --docs DIR, DIR/benchmarks.md with its charts in DIR/benchmarks/.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "cli/cli_args.h"
#include "compare/harness.h"
#include "compare/report_writer.h"

namespace mepack::cli {
namespace {

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    size_t comma = s.find(',', start);
    std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string selfPath(const char* argv0) {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(argv0) : p.string();
}

}  // namespace

int runCompare(int argc, char** argv) {
  ArgParser args("compare",
                 "Runs every contender (raw, raw+gzip, Draco, meshopt, gltfpack, glTF-Transform, mepack presets)\n"
                 "on each input's raw glTF baseline and measures bytes, gzip bytes, encode/decode time, surface\n"
                 "error, normal error, triangles, meshes, nodes, draw calls and gltf-validator errors.",
                 "[inputs...] [--models DIR] [--preset NAME] -o report_dir [options]");
  compare::HarnessOptions o;
  std::vector<std::string> inputs;
  std::string models, presets, only, docs, source_dir;
  bool verbose = false, quiet = false, no_validate = false;
  args.group("Input/output");
  args.positional(&inputs, "inputs", 1000);
  args.option("--models", &models, "DIR", "also every .ifc/.gltf/.glb/.obj below DIR (e.g. ../shared/models)", "none");
  args.option("--preset", &presets, "NAMES", "also generator presets, comma-separated (tiny, checkin, station)", "none");
  args.option("-o", &o.output_dir, "DIR", "report folder: results.csv/json, report.md, index.html, charts/");
  args.option("--docs", &docs, "DIR", "also write DIR/benchmarks.md and DIR/benchmarks/*.svg", "none");
  args.group("Measurement");
  args.option("--runs", &o.runs, "N", "at most N timing repetitions per contender; medians are reported", 1, 100);
  args.option("--repeat-budget", &o.repeat_budget_seconds, "SECONDS",
              "no further repetition once a contender's timed runs took this long in total", 0, 36000);
  args.option("--jobs", &o.jobs, "N", "contenders measured at once (the report does not depend on it)", 1, 64);
  args.option("--only", &only, "NAMES", "only these contenders, comma-separated exact names; a trailing * matches a prefix (draco*)", "all");
  int samples = int(o.surface_samples);
  args.option("--samples", &samples, "N", "surface samples per mesh for Hausdorff/RMS and normal error", 100, 10000000);
  args.flag("--no-validate", &no_validate, "skip gltf-validator");
  args.option("--timeout", &o.timeout_seconds, "SECONDS", "limit per external tool call", 1, 36000);
  args.option("--source-dir", &source_dir, "DIR", "repository root with node_modules/ and compare/*.mjs", "current folder");
  args.flag("-v", &verbose, "print one line per contender");
  args.flag("-q", &quiet, "print nothing but errors");
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;
  if (o.output_dir.empty()) {
    std::fprintf(stderr, "mepack compare: missing -o report_dir\n");
    return kExitUsage;
  }
  o.surface_samples = size_t(samples);
  o.inputs = inputs;
  o.models_dir = models;
  o.presets = splitList(presets);
  o.only = splitList(only);
  o.validate = !no_validate;
  o.source_dir = source_dir.empty() ? std::filesystem::current_path().string() : source_dir;
  o.mepack_exe = selfPath(argv[0]);
  if (o.inputs.empty() && o.models_dir.empty() && o.presets.empty()) {
    std::fprintf(stderr, "mepack compare: no inputs (give files, --models DIR or --preset NAME)\n");
    return kExitUsage;
  }
  if (!o.models_dir.empty() && !std::filesystem::is_directory(o.models_dir)) {
    std::fprintf(stderr, "mepack compare: %s: not a folder\n", o.models_dir.c_str());
    return kExitBadInput;
  }
  for (int i = 0; i < argc; ++i) o.command_line += (i ? " " : "") + std::string(i == 0 ? "mepack" : argv[i]);
  if (!quiet) o.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  (void)verbose;
  compare::HarnessReport report = compare::runComparison(o);
  Status s = compare::writeReport(report, o.output_dir);
  if (s.ok() && !docs.empty()) s = compare::writeBenchmarksDoc(report, docs);
  if (!s.ok()) {
    std::fprintf(stderr, "mepack compare: %s\n", s.message().c_str());
    return kExitBadInput;
  }
  size_t failed = 0, rows = 0;
  for (const auto& m : report.models)
    for (const auto& c : m.contenders) {
      ++rows;
      failed += c.ok ? 0 : 1;
    }
  if (!quiet)
    std::fprintf(stderr, "mepack compare: %zu models, %zu rows (%zu failed) in %.1f s -> %s/index.html\n", report.models.size(), rows,
                 failed, report.total_seconds, o.output_dir.c_str());
  return kExitOk;
}

}  // namespace mepack::cli
