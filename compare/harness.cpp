#include "compare/harness.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <mutex>
#include <thread>

#include <draco/core/draco_version.h>
#include <meshoptimizer.h>
#include <sys/resource.h>
#include <zlib.h>

#include "compare/gltf_decode.h"
#include "compare/io_util.h"
#include "compare/surface_metrics.h"
#include "formats/model_io.h"
#include "pipeline/mesh_geometry.h"
#include "pipeline/parallel.h"

namespace mepack::compare {
namespace fs = std::filesystem;
using nlohmann::json;

ContenderList makeAllContenders() {
  ContenderList all;
  for (ContenderList (*factory)() : {makeRawContenders, makeDracoContenders, makeMeshoptContenders, makeGltfpackContenders,
                                     makeGltfTransformContenders, makeMepackContenders}) {
    for (auto& c : factory()) all.push_back(std::move(c));
  }
  return all;
}

namespace {

void say(const HarnessOptions& o, const std::string& line) {
  static std::mutex mutex;  // contenders log from worker threads
  std::lock_guard<std::mutex> lock(mutex);
  if (o.log) o.log(line);
}

std::string safeName(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  return s;
}

bool selected(const HarnessOptions& o, const std::string& name) {
  if (o.only.empty()) return true;
  for (const std::string& s : o.only) {
    if (name == s) return true;
    if (!s.empty() && s.back() == '*' && name.compare(0, s.size() - 1, s, 0, s.size() - 1) == 0) return true;
  }
  return false;
}

// Decoded world soup of any output; .gz files are gunzipped first.
Result<WorldSoup> decodeOutput(const std::string& path) {
  if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
    auto bytes = readFile(path);
    if (!bytes.ok()) return bytes.status();
    auto raw = gunzipBytes(bytes.value());
    if (!raw.ok()) return raw.status();
    auto asset = parseGlb(raw.value());
    if (!asset.ok()) return asset.status();
    auto geometry = decodeGeometry(asset.value());
    if (!geometry.ok()) return geometry.status();
    return flattenToWorld(asset.value(), geometry.value());
  }
  return decodeFileToWorld(path);
}

// Median time of reading the output into GPU-ready arrays (gunzip first for .gz), from bytes
// in memory: the client's work after download.
Result<double> timeDecode(const std::string& path, const ContenderInput& in) {
  auto bytes = readFile(path);
  if (!bytes.ok()) return bytes.status();
  bool gz = path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  std::vector<double> times;
  while (anotherRun(in, times)) {
    double t = nowSeconds();
    Status s;
    if (gz) {
      auto raw = gunzipBytes(bytes.value());
      s = raw.ok() ? decodeBytesForTiming(raw.value()) : raw.status();
    } else {
      s = decodeBytesForTiming(bytes.value());
    }
    times.push_back(nowSeconds() - t);
    if (!s.ok()) return s;
  }
  return median(times);
}

std::string firstLine(const std::string& s) {
  std::string out = s.substr(0, s.find('\n'));
  return out.size() > 400 ? out.substr(0, 400) + "..." : out;
}

void measureOutput(const ContenderInput& in, const ContenderRun& run, const ReferenceSurface& reference, double raw_bytes,
                   ContenderResult& r) {
  r.output_path = run.output_path;
  r.bytes = double(fileSize(run.output_path));
  if (r.bytes == 0) {
    r.ok = false;
    r.error = "no output file written";
    return;
  }
  auto bytes = readFile(run.output_path);
  bool gz = run.output_path.size() > 3 && run.output_path.compare(run.output_path.size() - 3, 3, ".gz") == 0;
  r.gzip_bytes = gz ? r.bytes : double(gzipBytes(bytes.value(), 9).size());
  r.ratio_disk = r.bytes / raw_bytes;
  r.ratio_sent = r.gzip_bytes / raw_bytes;
  r.encode_seconds = median(run.encode_seconds);
  std::string measured_path = run.decoded_path.empty() ? run.output_path : run.decoded_path;
  if (!run.decode_seconds.empty()) {
    r.decode_seconds = median(run.decode_seconds);
  } else {
    auto t = timeDecode(run.output_path, in);
    if (t.ok()) r.decode_seconds = t.value();
    else r.decode_error = firstLine(t.error());
  }
  auto soup = decodeOutput(measured_path);
  if (!soup.ok()) {
    r.decode_error = firstLine(soup.error());
    r.surface_note = "not measured: output could not be decoded";
    return;
  }
  const SceneCounts& c = soup.value().counts;
  r.stored_triangles = double(c.stored_triangles);
  // Stored triangles as the sent file stores them: each shared geometry once. Counted on the
  // output, not on a decoded copy (mepack's decoder writes shared geometry out per mesh again).
  if (auto sent = readGltfAsset(run.output_path); sent.ok()) r.stored_triangles = double(storedTriangles(sent.value()));
  r.drawn_triangles = double(c.drawn_triangles);
  r.unique_meshes = double(c.unique_meshes);
  r.nodes = double(c.nodes);
  r.draw_calls = double(c.draw_calls);
  SurfaceMeasure m = reference.measure(soup.value().soup);
  if (!m.measured) {
    r.surface_note = "not measured: " + m.note;
    return;
  }
  r.hausdorff_mm = m.hausdorff_m * 1000;
  r.rms_mm = m.rms_m * 1000;
  r.hausdorff_relative = m.hausdorff_relative;
  r.rms_relative = m.rms_relative;
  r.face_normal_mean_deg = m.face_normal_mean_deg;
  r.normal_mean_deg = m.normal_mean_deg;
  r.normal_p99_deg = m.normal_p99_deg;
  r.normal_max_deg = m.normal_max_deg;
  if (!soup.value().had_normals) r.notes.push_back("output has no normals: drawn and measured with flat normals, as glTF requires");
}

// One node process validates every output (starting node per file would cost minutes).
void validateAll(const HarnessOptions& o, HarnessReport& report) {
  std::vector<std::string> files;
  for (const ModelResult& m : report.models)
    for (const ContenderResult& c : m.contenders)
      if (c.ok && !c.output_path.empty()) files.push_back(c.output_path);
  if (files.empty()) return;
  fs::path list = fs::path(o.output_dir) / "validator_inputs.json";
  fs::path out = fs::path(o.output_dir) / "validator_results.json";
  std::ofstream(list) << json(files).dump();
  std::string script = (fs::path(o.source_dir) / "compare/validate_all.mjs").string();
  say(o, "validating " + std::to_string(files.size()) + " outputs with gltf-validator");
  CommandResult c = runCommand({"node", script, list.string(), out.string()}, 1800, o.source_dir);
  json results;
  if (c.exit_code == 0) {
    std::ifstream in(out);
    results = json::parse(in, nullptr, false);
  }
  for (ModelResult& m : report.models)
    for (ContenderResult& r : m.contenders) {
      if (!r.ok || r.output_path.empty()) continue;
      if (!results.is_object() || !results.contains(r.output_path)) {
        r.validator_messages = {"validator did not run: " + firstLine(c.output)};
        continue;
      }
      const json& v = results[r.output_path];
      r.validator_errors = v.value("errors", -1);
      r.validator_warnings = v.value("warnings", 0);
      for (const json& msg : v.value("messages", json::array())) r.validator_messages.push_back(msg.get<std::string>());
    }
}

std::string readFirstLine(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return line;
  return "";
}

// User + system CPU time of this process and its finished children (the peer tools).
double cpuSeconds() {
  double total = 0;
  for (int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage u{};
    if (getrusage(who, &u) == 0)
      total += double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + double(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
  }
  return total;
}

void countInsideOut(const Model& model, ModelResult& mr) {
  double inside_out = 0, area_out = 0, area = 0;
  for (const Mesh& mesh : model.meshes) {
    double volume = 0, mesh_area = 0;
    for (const Primitive& p : mesh.primitives)
      for (size_t t = 0; t < p.triangleCount(); ++t) {
        Vec3 a = vertexPosition(p, p.indices[t * 3]), b = vertexPosition(p, p.indices[t * 3 + 1]), c = vertexPosition(p, p.indices[t * 3 + 2]);
        volume += dot(a, cross(b, c)) / 6;
        mesh_area += length(cross(sub(b, a), sub(c, a))) / 2;
      }
    area += mesh_area;
    if (volume < 0) {
      ++inside_out;
      area_out += mesh_area;
    }
  }
  mr.inside_out_meshes = inside_out;
  mr.inside_out_area_share = area > 0 ? area_out / area : 0;
}

// Rough relative cost of a contender, for scheduling only (results do not depend on it).
int expectedCost(const Contender& c) {
  if (c.family() == "gltf-transform") return 3;  // node start-up, several seconds per call
  if (c.isMepack()) return 2;
  return c.family() == "raw" ? 0 : 1;
}

// Runs one contender on the model's baseline and measures its output; never throws.
ContenderResult runContender(const HarnessOptions& o, const Contender& c, const ModelResult& mr, const std::string& failure,
                             const Model& model, const std::string& raw_glb, const fs::path& dir, const ReferenceSurface* surface) {
  ContenderResult r;
  r.name = c.name();
  r.family = c.family();
  r.description = c.description();
  r.is_mepack = c.isMepack();
  if (!mr.ok) {
    r.error = "input failed: " + failure;
    return r;
  }
  ContenderInput in;
  in.model_name = mr.name;
  in.raw_glb = raw_glb;
  in.model = &model;
  in.work_dir = (dir / safeName(c.name())).string();
  in.source_dir = o.source_dir;
  in.runs = std::max(1, o.runs);
  in.repeat_budget_seconds = o.repeat_budget_seconds;
  in.timeout_seconds = o.timeout_seconds;
  std::error_code ec;
  fs::create_directories(in.work_dir, ec);
  double t = nowSeconds();
  ContenderRun run;
  try {
    run = c.run(in);
  } catch (const std::exception& e) {
    run.status = Status::error(std::string("exception: ") + e.what());
  }
  r.command = run.command;
  r.notes = run.notes;
  r.stats = run.stats;
  if (!run.status.ok()) {
    r.error = firstLine(run.status.message());
    say(o, "  " + r.name + ": FAILED: " + r.error);
    return r;
  }
  r.ok = true;
  r.encode_runs = double(run.encode_seconds.size());
  double measure_start = nowSeconds();
  try {
    measureOutput(in, run, *surface, mr.raw_bytes, r);
  } catch (const std::exception& e) {
    r.decode_error = std::string("exception while measuring: ") + e.what();
    r.surface_note = "not measured: " + r.decode_error;
  }
  double measure_seconds = nowSeconds() - measure_start;
  char line[256];
  std::snprintf(line, sizeof line, "  %-30s %10.0f B  gzip %10.0f B  Hausdorff %9.3f mm  (run %.1f s, measure %.1f s)",
                r.name.c_str(), r.bytes, r.gzip_bytes, r.hausdorff_mm, measure_start - t, measure_seconds);
  say(o, line);
  return r;
}

}  // namespace

json machineInfo() {
  json m;
  m["nproc"] = std::thread::hardware_concurrency();
  std::string mem = readFirstLine("/proc/meminfo", "MemTotal:");
  std::istringstream ms(mem.size() > 9 ? mem.substr(9) : "0");
  double kb = 0;
  ms >> kb;
  m["memory_gib"] = std::round(kb / 1024.0 / 1024.0 * 10) / 10;
  std::string cpu = readFirstLine("/proc/cpuinfo", "model name");
  size_t colon = cpu.find(':');
  m["cpu"] = colon == std::string::npos ? "unknown" : cpu.substr(colon + 2);
  std::string os = readFirstLine("/etc/os-release", "PRETTY_NAME=");
  m["os"] = os.size() > 12 ? os.substr(12) : "unknown";
  return m;
}

json toolVersions(const std::string& source_dir) {
  json v;
  v["libdraco"] = draco::kDracoVersion;
  v["libmeshoptimizer"] = std::to_string(MESHOPTIMIZER_VERSION / 1000) + "." + std::to_string(MESHOPTIMIZER_VERSION % 1000 / 10);
  v["zlib"] = zlibVersion();
  CommandResult g = runCommand({"gltfpack", "-h"}, 30);
  v["gltfpack"] = g.output.empty() ? "not found" : firstLine(g.output);
  // From the packages' package.json: starting node for `--version` cost seconds per report.
  auto packageVersion = [&](const std::string& package) {
    std::ifstream in(fs::path(source_dir) / "node_modules" / package / "package.json");
    json pj = json::parse(in, nullptr, false);
    return pj.is_object() ? pj.value("version", std::string("unknown")) : std::string("not found");
  };
  v["gltf-transform"] = packageVersion("@gltf-transform/cli");
  v["gltf-validator"] = packageVersion("gltf-validator");
  CommandResult n = runCommand({"node", "--version"}, 30);
  v["node"] = n.exit_code == 0 ? firstLine(n.output) : "not found";
#ifdef __VERSION__
  v["compiler"] = __VERSION__;
#endif
  return v;
}

std::vector<std::string> collectInputs(const HarnessOptions& options) {
  std::vector<std::string> inputs = options.inputs;
  if (!options.models_dir.empty() && fs::is_directory(options.models_dir)) {
    std::vector<std::string> found;
    for (const auto& e : fs::recursive_directory_iterator(options.models_dir)) {
      if (!e.is_regular_file()) continue;
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
      if (ext == ".ifc" || ext == ".gltf" || ext == ".glb" || ext == ".obj") found.push_back(e.path().string());
    }
    std::sort(found.begin(), found.end());
    inputs.insert(inputs.end(), found.begin(), found.end());
  }
  for (const std::string& p : options.presets) inputs.push_back("preset:" + p);
  return inputs;
}

HarnessReport runComparison(const HarnessOptions& o) {
  double start = nowSeconds();
  double cpu_start = cpuSeconds();
  HarnessReport report;
  report.command_line = o.command_line;
  report.runs = o.runs;
  report.repeat_budget_seconds = o.repeat_budget_seconds;
  report.jobs = o.jobs;
  report.machine = machineInfo();
  report.versions = toolVersions(o.source_dir);
  report.surface_metrics = surfaceMetricsAvailable();
  ContenderList contenders = makeAllContenders();
  for (const auto& c : contenders)
    if (selected(o, c->name())) report.contender_names.push_back(c->name());
  fs::create_directories(o.output_dir);
  std::set<std::string> used_names;

  for (const std::string& input : collectInputs(o)) {
    ModelResult mr;
    mr.source = input;
    bool preset = input.rfind("preset:", 0) == 0;
    std::string base = preset ? input.substr(7) : fs::path(input).stem().string();
    std::string name = safeName(base);
    while (used_names.count(name)) name += "_";
    used_names.insert(name);
    mr.name = name;
    fs::path dir = fs::path(o.output_dir) / "models" / name;
    fs::create_directories(dir / "raw");
    say(o, "model " + name + " (" + input + ")");

    // Convert once to the raw baseline; when that fails, every contender is a failed row.
    std::string model_path = input;
    Model model;
    std::string failure;
    if (preset) {
      model_path = (dir / (name + ".glb")).string();
      CommandResult g = runCommand({o.mepack_exe, "generate", base, "-o", model_path}, 900);
      if (g.exit_code != 0) failure = "mepack generate " + base + " failed: " + firstLine(g.output);
    }
    std::string raw_glb = (dir / "raw" / "raw.glb").string();
    if (failure.empty()) {
      double t = nowSeconds();
      auto read = readModel(model_path);
      mr.import_seconds = nowSeconds() - t;
      if (!read.ok()) failure = "cannot read input: " + read.error();
      else model = read.take();
    }
    if (failure.empty()) {
      Status s = writeModel(model, raw_glb);
      if (!s.ok()) failure = "cannot write raw baseline: " + s.message();
    }
    WorldSoup reference;
    if (failure.empty()) {
      auto ref = decodeFileToWorld(raw_glb);
      if (!ref.ok()) failure = "cannot decode raw baseline: " + ref.error();
      else reference = ref.take();
    }
    if (failure.empty() && reference.soup.indices.empty()) failure = "model has no triangles";
    SurfaceMeasureOptions so;
    so.samples = o.surface_samples;
    std::unique_ptr<ReferenceSurface> surface;
    if (failure.empty()) surface = std::make_unique<ReferenceSurface>(reference.soup, so);
    if (failure.empty()) {
      mr.ok = true;
      mr.components = double(model.components.size());
      mr.meshes = double(model.meshes.size());
      mr.triangles = double(model.triangleCount());
      mr.instanced_triangles = double(model.instancedTriangleCount());
      mr.raw_bytes = double(fileSize(raw_glb));
      countInsideOut(model, mr);
      Primitive& p = reference.soup;
      std::array<double, 3> lo = {1e300, 1e300, 1e300}, hi = {-1e300, -1e300, -1e300};
      for (size_t i = 0; i + 2 < p.positions.size(); i += 3)
        for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], double(p.positions[i + k])); hi[k] = std::max(hi[k], double(p.positions[i + k])); }
      mr.diagonal_m = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    } else {
      mr.error = failure;
      say(o, "  failed: " + failure);
    }

    // The contenders of a model run on `jobs` threads at once (independent: each writes only
    // its own folder and result slot, so the report is the same for any job count), the
    // slowest families first so that the last task to finish is a short one.
    std::vector<const Contender*> chosen;
    for (const auto& c : contenders)
      if (selected(o, c->name())) chosen.push_back(c.get());
    std::vector<ContenderResult> results(chosen.size());
    std::vector<size_t> order(chosen.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return expectedCost(*chosen[a]) > expectedCost(*chosen[b]);
    });
    parallelFor(order.size(), unsigned(std::max(1, o.jobs)), [&](size_t k) {
      size_t index = order[k];
      results[index] = runContender(o, *chosen[index], mr, failure, model, raw_glb, dir, surface.get());
    });
    for (ContenderResult& r : results) mr.contenders.push_back(std::move(r));
    report.models.push_back(std::move(mr));
  }
  if (o.validate) validateAll(o, report);
  if (!o.keep_outputs) {
    std::error_code ec;
    fs::remove_all(fs::path(o.output_dir) / "models", ec);
  }
  report.total_seconds = nowSeconds() - start;
  report.cpu_seconds = cpuSeconds() - cpu_start;
  std::ifstream loadavg("/proc/loadavg");
  double load = NAN;
  if (loadavg >> load) report.load_average = load;
  return report;
}

}  // namespace mepack::compare
