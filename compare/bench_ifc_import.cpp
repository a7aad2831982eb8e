// Benchmark: IFC import time and peak memory (readIfc on IFC++), one child process per file so
// that each peak resident set size is that file's own (wait4's ru_maxrss of the child).
//
// Usage: bench_ifc_import [--repeat N] [--json] [--chunk-above MiB] [--chunk-mib MiB] [--threads N]
//                         [file.ifc | folder]...
//   default input: $MEPACK_MODELS or ../shared/models (every *.ifc below it).
//   --chunk-above / --chunk-mib / --threads set IfcReadOptions' chunked import (formats/ifc_chunk.h):
//   files above the first size are imported in chunks of about the second (0: never chunk).
// Prints, per file: size, products, products with geometry, distinct meshes, drawn triangles,
// the best import time of N runs, the child's CPU time and peak RSS, and a digest of the model
// (to check that chunked and single-pass imports, and 1 and 2 threads, give the same model),
// then the command line.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "formats/ifc_reader.h"

using namespace mepack;
namespace fs = std::filesystem;

namespace {

struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  void text(const std::string& s) { bytes(s.data(), s.size() + 1); }
  template <class T>
  void vec(const std::vector<T>& v) {
    size_t n = v.size();
    bytes(&n, sizeof(n));
    if (n) bytes(v.data(), n * sizeof(T));
  }
};

uint64_t modelDigest(const Model& m) {
  Fnv f;
  for (const auto& c : m.components) {
    for (const std::string* s : {&c.id, &c.name, &c.ifc_class, &c.predefined_type, &c.object_type, &c.type_name, &c.storey})
      f.text(*s);
    for (const auto& s : c.systems) f.text(s);
    for (const auto& p : c.properties) {
      f.text(p.set), f.text(p.name), f.text(p.value), f.text(p.unit);
      f.bytes(&p.type, sizeof(p.type));
    }
    f.bytes(c.transform.data(), sizeof(c.transform));
    f.bytes(&c.mesh, sizeof(c.mesh));
  }
  for (const auto& mesh : m.meshes) {
    f.text(mesh.name);
    for (const auto& prim : mesh.primitives) {
      f.vec(prim.positions), f.vec(prim.indices);
      f.bytes(&prim.material, sizeof(prim.material));
    }
  }
  for (const auto& mat : m.materials) {
    f.text(mat.name);
    f.bytes(mat.base_color.data(), sizeof(mat.base_color));
  }
  return f.h;
}

struct ChildReport {
  double seconds = 0;
  double cpu_seconds = 0;  // user + system of the best run's child (whole child, all runs)
  size_t components = 0, with_mesh = 0, meshes = 0, triangles = 0, warnings = 0;
  uint64_t digest = 0;  // FNV-1a over the model (components, meshes, materials): equal models, equal digests
  int ok = 0;
};

// Runs readIfc `repeat` times in a child; returns the best time and the counts, and the child's
// peak RSS in KiB through `peak_kib`.
bool measure(const std::string& path, int repeat, const IfcReadOptions& options, ChildReport& report,
             long& peak_kib) {
  int fds[2];
  std::fflush(stdout);  // the child must not write our buffered output a second time
  if (pipe(fds) != 0) return false;
  pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fds[0]);
    ChildReport r;
    r.seconds = 1e30;
    for (int i = 0; i < repeat; ++i) {
      auto t0 = std::chrono::steady_clock::now();
      auto model = readIfc(path, options);
      double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      r.seconds = std::min(r.seconds, s);
      if (!model.ok()) break;
      r.ok = 1;
      const Model& m = model.value();
      r.components = m.components.size();
      r.with_mesh = 0;
      for (const auto& c : m.components) r.with_mesh += c.mesh >= 0;
      r.meshes = m.meshes.size();
      r.triangles = m.instancedTriangleCount();
      r.warnings = m.warnings.size();
      r.digest = modelDigest(m);
    }
    ssize_t n = write(fds[1], &r, sizeof(r));
    _exit(n == static_cast<ssize_t>(sizeof(r)) ? 0 : 1);
  }
  close(fds[1]);
  ssize_t got = read(fds[0], &report, sizeof(report));
  close(fds[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  peak_kib = usage.ru_maxrss;
  report.cpu_seconds = (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
  return got == static_cast<ssize_t>(sizeof(report)) && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void collect(const fs::path& p, std::vector<std::string>& out) {
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) {
    out.push_back(p.string());
    return;
  }
  if (!fs::is_directory(p, ec)) return;
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(p, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (e.is_regular_file() && ext == ".ifc") found.push_back(e.path().string());
  }
  std::sort(found.begin(), found.end());
  out.insert(out.end(), found.begin(), found.end());
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 3;
  bool json = false;
  IfcReadOptions options;
  std::vector<std::string> files;
  std::string command = argv[0];
  for (int i = 1; i < argc; ++i) {
    command += " ";
    command += argv[i];  // option values are appended where they are read
    if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
      command += " " + std::string(argv[i]);
    } else if (!std::strcmp(argv[i], "--chunk-above") && i + 1 < argc) {
      options.chunk_above_bytes = static_cast<uint64_t>(std::atof(argv[++i]) * 1048576.0);
      command += " " + std::string(argv[i]);
    } else if (!std::strcmp(argv[i], "--chunk-mib") && i + 1 < argc) {
      options.chunk_bytes = std::max<uint64_t>(1, static_cast<uint64_t>(std::atof(argv[++i]) * 1048576.0));
      command += " " + std::string(argv[i]);
    } else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      options.threads = std::max(1, std::atoi(argv[++i]));
      command += " " + std::string(argv[i]);
    } else if (!std::strcmp(argv[i], "--json")) {
      json = true;
    } else {
      collect(argv[i], files);
    }
  }
  if (files.empty()) {
    const char* env = std::getenv("MEPACK_MODELS");
    collect(env && *env ? env : MEPACK_DEFAULT_MODELS_DIR, files);
  }
  if (files.empty()) {
    std::fprintf(stderr, "bench_ifc_import: no IFC files found\n");
    return 1;
  }
  if (json) std::printf("[\n");
  else
    std::printf("%-44s %10s %8s %8s %7s %10s %9s %9s %9s %16s\n", "file", "bytes", "products", "w/geom", "meshes",
                "triangles", "time s", "CPU s", "peak MiB", "model digest");
  for (size_t i = 0; i < files.size(); ++i) {
    ChildReport r;
    long peak_kib = 0;
    bool ok = measure(files[i], repeat, options, r, peak_kib) && r.ok;
    size_t bytes = fs::file_size(files[i]);
    std::string name = fs::path(files[i]).filename().string();
    if (json) {
      std::printf("  {\"file\": \"%s\", \"ok\": %s, \"bytes\": %zu, \"products\": %zu, \"with_geometry\": %zu, "
                  "\"meshes\": %zu, \"triangles\": %zu, \"seconds\": %.4f, \"cpu_seconds\": %.2f, \"peak_rss_kib\": %ld, \"digest\": \"%016llx\"}%s\n",
                  name.c_str(), ok ? "true" : "false", bytes, r.components, r.with_mesh, r.meshes, r.triangles,
                  r.seconds, r.cpu_seconds, peak_kib, static_cast<unsigned long long>(r.digest), i + 1 < files.size() ? "," : "");
    } else {
      std::printf("%-44s %10zu %8zu %8zu %7zu %10zu %9.3f %9.2f %9.1f %016llx%s\n", name.c_str(), bytes, r.components,
                  r.with_mesh, r.meshes, r.triangles, r.seconds, r.cpu_seconds, peak_kib / 1024.0,
                  static_cast<unsigned long long>(r.digest), ok ? "" : "  FAILED");
    }
  }
  if (json) std::printf("]\n");
  std::fprintf(stderr, "command: %s (best of %d runs per file, one child process per file)\n", command.c_str(), repeat);
  return 0;
}
