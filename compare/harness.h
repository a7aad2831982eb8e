// The comparison harness: every contender on every input, measured side by side in one run.
//
// For each input (IFC, glTF, OBJ, or a generator preset) the harness converts once to the raw
// glTF baseline with mepack's reader and writer, runs every contender (compare/contender.h) on
// that same baseline, and measures each output the same way: bytes on disk and after gzip -9,
// ratio to raw, median encode and decode time, surface error against the baseline (Hausdorff,
// RMS, normal angle), stored triangles, unique meshes, nodes, draw calls, and gltf-validator
// errors. A contender that fails is a row with its reason, never a missing row.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/contender.h"

namespace mepack::compare {

struct HarnessOptions {
  std::vector<std::string> inputs;   // model files
  std::string models_dir;            // every .ifc/.gltf/.glb/.obj below it, sorted
  std::vector<std::string> presets;  // generator presets ("tiny", "checkin")
  std::string output_dir;            // report_dir: results, charts, per-model outputs
  int runs = 3;                      // at most this many timing repetitions; medians are reported
  double repeat_budget_seconds = 2.0;  // no repetition once a row's runs took this long in total
  int jobs = 2;                      // contenders measured at once (results do not depend on it)
  std::string source_dir;            // repository root (node_modules, compare/validate_all.mjs)
  std::string mepack_exe;            // the mepack binary, for `mepack generate`
  std::vector<std::string> only;     // run only these contenders (exact names; "draco*" = prefix)
  double timeout_seconds = 300;      // per external tool call
  size_t surface_samples = 20000;    // per surface, for Hausdorff/RMS
  bool validate = true;              // run gltf-validator on every output
  bool keep_outputs = true;          // false: delete contender outputs after measuring
  std::string command_line;          // recorded in the report
  std::function<void(const std::string&)> log;  // progress lines; may be empty
};

// NaN marks a value that could not be measured.
struct ContenderResult {
  std::string name, family, description, command;
  bool is_mepack = false;
  bool ok = false;
  std::string error;               // why it failed
  std::vector<std::string> notes;  // e.g. pipeline stages that ran
  std::string output_path;
  double bytes = NAN, gzip_bytes = NAN;
  double ratio_disk = NAN, ratio_sent = NAN;  // bytes / raw bytes, gzip bytes / raw bytes
  double encode_seconds = NAN, decode_seconds = NAN;
  double encode_runs = NAN;  // timed encode runs behind the median
  std::string decode_error;
  double hausdorff_mm = NAN, rms_mm = NAN, hausdorff_relative = NAN, rms_relative = NAN;
  double face_normal_mean_deg = NAN, normal_mean_deg = NAN, normal_p99_deg = NAN, normal_max_deg = NAN;
  std::string surface_note;
  double stored_triangles = NAN, drawn_triangles = NAN, unique_meshes = NAN, nodes = NAN, draw_calls = NAN;
  double validator_errors = NAN, validator_warnings = NAN;
  std::vector<std::string> validator_messages;
  nlohmann::json stats;  // the contender's own report (mepack: pipeline stages)
};

struct ModelResult {
  std::string name, source;
  bool ok = false;
  std::string error;
  double import_seconds = NAN;
  double components = NAN, meshes = NAN, triangles = NAN, instanced_triangles = NAN;
  double raw_bytes = NAN, diagonal_m = NAN;
  // Meshes wound inside out (negative signed volume; open meshes may count by chance) and their
  // share of the stored area: outputs that fix them read as normal error.
  double inside_out_meshes = NAN, inside_out_area_share = NAN;
  std::vector<ContenderResult> contenders;
};

struct HarnessReport {
  std::string command_line;
  nlohmann::json machine;   // nproc, memory, cpu
  nlohmann::json versions;  // tool versions
  std::vector<ModelResult> models;
  double total_seconds = 0;  // wall time of runComparison
  double cpu_seconds = 0;    // user + system CPU of mepack and the peer tools it ran
  double load_average = NAN; // 1-minute load average at the end of the run (the machine is shared)
  int runs = 0;
  double repeat_budget_seconds = 0;
  int jobs = 1;
  bool surface_metrics = false;
  std::vector<std::string> contender_names;
};

// Inputs named by the options, in report order (files, then models_dir sorted, then presets
// as "preset:<name>").
std::vector<std::string> collectInputs(const HarnessOptions& options);

// Runs everything; never throws on a failing contender or model (they become failed rows).
HarnessReport runComparison(const HarnessOptions& options);

nlohmann::json machineInfo();
nlohmann::json toolVersions(const std::string& source_dir);

}  // namespace mepack::compare
