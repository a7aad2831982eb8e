// Benchmark of simplification (docs/simplification.md): accuracy, holes and time of the paper's
// improved QEM (ours) against the classic Garland-Heckbert QEM, meshopt_simplify 0.18 with and
// without meshopt_SimplifyLockBorder, and glTF-Transform `simplify` (meshoptimizer 1.x via npm),
// at matched triangle counts; the paper's Figure 11 reduction rates at our default error; the
// storage of the default pipeline on the real models with the per-component deviation; and the
// time and memory of simplifying a station-scale model.
//
// Matched counts: ours runs with its defaults (improved mode, max error 1 mm / 1 % of the
// diagonal, error limited); every other method is then asked for the triangle count ours
// reached, with its own error bound lifted. The paper as written (improved = false) is printed
// beside it at its own default result. Distances are world-space, symmetric, by dense sampling
// (compare/surface_distance.h); "new boundary edges" are counted on the position-welded mesh.
//
// Usage: bench_simplify [--section table|rates|storage|station|distinct|diag|all] [--models DIR] [--no-js] [--only NAME] [--similarity S]
//                       [--station-components N] [--station-scale S]
// Ablations by environment (docs/simplification.md): ABL_IMPROVED=0 (the paper as written),
// ABL_BUDGET=S (budget_scale), ABL_MEASURED=1, ABL_HISTORY=0, ABL_FLIP=DEG; diag: DIAG_STEPS,
// DIAG_FROM, DIAG_TO (triangle counts of the curve), DIAG_CLASSIC_TOL=1.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "assets/generator/mep_generator.h"
#include "assets/generator/shapes.h"
#include "compare/surface_distance.h"
#include "formats/model_io.h"
#include "pipeline/parallel.h"
#include "pipeline/pipeline.h"
#include "pipeline/simplify.h"
#include "pipeline/simplify_similarity.h"
#include "pipeline/surface_division.h"
#include "pipeline/vertex_classification.h"
#include "pipeline/weld.h"

using namespace mepack;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Case {
  std::string name;
  std::string kind;  // "complicated" or "simple" (Figure 11 grouping)
  Mesh mesh;         // welded, local frame
  Transform transform = kIdentityTransform;
};

struct Outcome {
  bool ok = false;
  size_t triangles = 0;
  double hausdorff = 0, rms = 0;  // metres
  long new_boundary = 0;
  double seconds = 0;
  std::string note;
};

Outcome measure(const Case& c, const Mesh& simplified, double seconds) {
  Outcome o;
  o.ok = true;
  o.triangles = simplified.triangleCount();
  o.seconds = seconds;
  SurfaceDistanceOptions so;
  so.samples = 100000;
  SurfaceDistance d = surfaceDistance(soupFromMesh(c.mesh, c.transform), soupFromMesh(simplified, c.transform), so);
  o.hausdorff = d.hausdorff;
  o.rms = d.rms;
  o.new_boundary = long(countEdges(simplified).boundary_edges) - long(countEdges(c.mesh).boundary_edges);
  return o;
}

Outcome runOurs(const Case& c, SimplifyAlgorithm algorithm, size_t target, double tolerance, bool improved = true) {
  SimplifyOptions o;
  o.improved = improved;
  if (const char* e = std::getenv("ABL_MEASURED")) o.measured_order = std::atoi(e) != 0;
  if (const char* e = std::getenv("ABL_HISTORY")) o.history_in_cost = std::atoi(e) != 0;
  if (const char* e = std::getenv("ABL_BUDGET")) o.budget_scale = std::atof(e);
  if (const char* e = std::getenv("ABL_IMPROVED"); e && improved) o.improved = std::atoi(e) != 0;
  if (const char* e = std::getenv("ABL_FLIP"); e && algorithm == SimplifyAlgorithm::Paper) o.max_normal_change_degrees = std::atof(e);
  o.algorithm = algorithm;
  o.verify_topology = false;  // measure the algorithm, not the safety net
  o.min_triangles = 0;
  if (target > 0) o.target_ratio = double(target) / double(c.mesh.triangleCount());
  double t0 = now();
  MeshSimplifyResult r = simplifyMesh(c.mesh, o, tolerance);
  return measure(c, r.mesh, now() - t0);
}

Outcome runMeshopt(const Case& c, size_t target, bool lock_border) {
  Mesh out = c.mesh;
  double t0 = now();
  const double ratio = double(target) / double(c.mesh.triangleCount());
  for (Primitive& p : out.primitives) {
    size_t want = std::max<size_t>(1, size_t(std::llround(ratio * double(p.triangleCount())))) * 3;
    std::vector<unsigned int> dst(p.indices.size());
    float err = 0;
    size_t n = meshopt_simplify(dst.data(), p.indices.data(), p.indices.size(), p.positions.data(), p.vertexCount(),
                                sizeof(float) * 3, want, 1.0f, lock_border ? meshopt_SimplifyLockBorder : 0, &err);
    dst.resize(n);
    p.indices.assign(dst.begin(), dst.end());
  }
  return measure(c, out, now() - t0);
}

std::string shellQuote(const std::string& s) { return "'" + s + "'"; }

Outcome runGltfTransform(const Case& c, size_t target, const std::string& tmp) {
  Outcome o;
  Model m;
  m.meshes.push_back(c.mesh);
  Component comp;
  comp.name = c.name;
  comp.mesh = 0;
  m.components.push_back(comp);
  for (const Primitive& p : c.mesh.primitives)
    if (p.material >= 0) m.materials.resize(std::max<size_t>(m.materials.size(), size_t(p.material) + 1));
  std::string in = tmp + "/gt_in.glb", out = tmp + "/gt_out.glb";
  if (!writeModel(m, in).ok()) {
    o.note = "write failed";
    return o;
  }
  char ratio[64];
  std::snprintf(ratio, sizeof(ratio), "%.6f", double(target) / double(c.mesh.triangleCount()));
  std::string cmd = std::string(MEPACK_SOURCE_DIR) + "/node_modules/.bin/gltf-transform simplify " + shellQuote(in) + " " +
                    shellQuote(out) + " --ratio " + ratio + " --error 1 > /dev/null 2>&1";
  double t0 = now();
  int status = std::system(cmd.c_str());
  double seconds = now() - t0;
  if (status != 0) {
    o.note = "gltf-transform failed";
    return o;
  }
  auto r = readModel(out);
  if (!r.ok() || r.value().meshes.empty()) {
    o.note = "read failed";
    return o;
  }
  return measure(c, r.value().meshes[0], seconds);
}

double defaultTolerance(const Mesh& mesh) {
  SimplifyOptions o;
  Bounds b = computeBounds(mesh);
  double d = std::sqrt(std::pow(b.max[0] - b.min[0], 2) + std::pow(b.max[1] - b.min[1], 2) + std::pow(b.max[2] - b.min[2], 2));
  return std::min(o.max_error, o.max_error_relative * d);
}

Mesh meshOf(Primitive p) {
  Mesh m;
  m.primitives.push_back(std::move(p));
  weldPrimitive(m.primitives[0]);
  return m;
}

std::vector<Case> generatedCases() {
  std::vector<Case> cases;
  ShapeOptions dense;
  dense.segments_around = 48;
  dense.segments_bend = 24;
  dense.normals = ShapeNormals::Smooth;
  ShapeOptions ifc_like;  // what exporters typically write for DN50-DN150 parts
  ifc_like.segments_around = 24;
  ifc_like.segments_bend = 12;
  ifc_like.normals = ShapeNormals::Smooth;
  cases.push_back({"generated elbow DN100 (48x24)", "complicated", meshOf(makeElbow({0.057, 0.1525, 90, 0.0525}, dense))});
  cases.push_back({"generated elbow DN50 (24x12)", "complicated", meshOf(makeElbow({0.03, 0.076, 90, 0.027}, ifc_like))});
  cases.push_back({"generated tee DN100 (48)", "complicated", meshOf(makeTee({0.057, 0.3, 0.057, 0.15}, dense))});
  cases.push_back({"generated tee DN50 (24)", "complicated", meshOf(makeTee({0.03, 0.18, 0.03, 0.09}, ifc_like))});
  cases.push_back({"generated gate valve (48)", "complicated", meshOf(makeValve({}, dense))});
  cases.push_back({"generated pump (48)", "complicated", meshOf(makePump({}, dense))});
  {
    ShapeOptions pipe = ifc_like;
    pipe.segments_along = 4;
    cases.push_back({"generated pipe segment (24x4)", "simple", meshOf(makePipe({0.03, 2.0, 0.027}, pipe))});
    pipe.segments_around = 48;
    pipe.segments_along = 1;
    cases.push_back({"generated pipe segment (48x1)", "simple", meshOf(makePipe({0.057, 2.0, 0.0525}, pipe))});
  }
  return cases;
}

bool interesting(const std::string& ifc_class, const std::string& name) {
  static const char* kWanted[] = {"Pump", "Boiler", "Fitting", "Valve", "FlowMovingDevice", "EnergyConversion",
                                  "FlowController", "Tank", "HeatExchanger", "Radiator", "SpaceHeater", "FlowTerminal",
                                  "FlowStorage", "Chiller", "AirTerminal", "UnitaryEquipment", "BuildingElementProxy"};
  for (const char* w : kWanted)
    if (ifc_class.find(w) != std::string::npos) return true;
  return name.find("Pump") != std::string::npos || name.find("Kessel") != std::string::npos;
}

// The largest distinct meshes of interesting classes in a real model.
std::vector<Case> realCases(const std::string& path, const std::string& label, size_t count) {
  std::vector<Case> cases;
  auto r = readModel(path);
  if (!r.ok()) {
    std::fprintf(stderr, "bench_simplify: %s\n", r.error().c_str());
    return cases;
  }
  Model m = r.take();
  weldVertices(m, {});
  std::vector<std::pair<size_t, size_t>> order;  // (triangles, component)
  std::vector<uint8_t> seen(m.meshes.size(), 0);
  for (size_t i = 0; i < m.components.size(); ++i) {
    const Component& c = m.components[i];
    if (c.mesh < 0 || seen[c.mesh] || !interesting(c.ifc_class, c.name)) continue;
    seen[c.mesh] = 1;
    order.push_back({m.meshes[c.mesh].triangleCount(), i});
  }
  std::sort(order.begin(), order.end(), [](auto& a, auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  for (size_t k = 0; k < std::min(count, order.size()); ++k) {
    const Component& c = m.components[order[k].second];
    if (order[k].first < 64) break;
    std::string name = label + " " + c.ifc_class + " '" + c.name.substr(0, 40) + "'";
    cases.push_back({name, "complicated", m.meshes[c.mesh], c.transform});
  }
  return cases;
}

void printRow(const char* method, const Outcome& o) {
  if (!o.ok) {
    std::printf("| | %s | - | - | - | - | - (%s) |\n", method, o.note.c_str());
    return;
  }
  std::printf("| | %s | %zu | %.3f | %.3f | %ld | %.1f |\n", method, o.triangles, o.hausdorff * 1e3, o.rms * 1e3, o.new_boundary,
              o.seconds * 1e3);
}

void sectionTable(const std::vector<Case>& cases, bool js, const std::string& tmp) {
  std::printf("\n## Matched triangle counts (ours at default error; others asked for ours' count)\n\n");
  std::printf("| case (input triangles) | method | triangles | Hausdorff mm | RMS mm | new boundary edges | ms |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    double tol = defaultTolerance(c.mesh);
    Outcome ours = runOurs(c, SimplifyAlgorithm::Paper, 0, tol);
    std::printf("| %s (%zu) | | | | | | |\n", c.name.c_str(), c.mesh.triangleCount());
    printRow("ours (improved, default)", ours);
    {
      // The paper as written (SimplifyOptions::improved = false), at its own default error: its
      // own triangle count, not matched.
      Outcome paper = runOurs(c, SimplifyAlgorithm::Paper, 0, tol, false);
      printRow("ours, paper as written (own count)", paper);
    }
    size_t target = ours.triangles;
    if (target >= c.mesh.triangleCount()) continue;
    printRow("classic QEM", runOurs(c, SimplifyAlgorithm::Classic, target, 0));
    printRow("meshopt 0.18", runMeshopt(c, target, false));
    printRow("meshopt 0.18 LockBorder", runMeshopt(c, target, true));
    if (js) printRow("glTF-Transform simplify", runGltfTransform(c, target, tmp));
    std::fflush(stdout);
  }
}

// Diagnosis of one case: ours' counters and classes, and the error curve of every method at
// the same triangle counts along the way.
void sectionDiag(const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    double tol = defaultTolerance(c.mesh);
    SimplifyOptions o;
    if (const char* e = std::getenv("ABL_MEASURED")) o.measured_order = std::atoi(e) != 0;
    if (const char* e = std::getenv("ABL_HISTORY")) o.history_in_cost = std::atoi(e) != 0;
    if (const char* e = std::getenv("ABL_FLIP")) o.max_normal_change_degrees = std::atof(e);
    if (const char* e = std::getenv("ABL_BUDGET")) o.budget_scale = std::atof(e);
    if (const char* e = std::getenv("ABL_IMPROVED")) o.improved = std::atoi(e) != 0;
    o.verify_topology = false;
    o.min_triangles = 0;
    MeshSimplifyResult r = simplifyMesh(c.mesh, o, tol);
    std::printf("\n## %s (%zu triangles, tolerance %.3f mm)\n", c.name.c_str(), c.mesh.triangleCount(), tol * 1e3);
    std::printf("surfaces %zu, positions reducible %zu lagging %zu irreducible %zu; collapses %zu, rejected topology %zu flip %zu error %zu budget %zu -> %zu triangles\n",
                r.surfaces, r.reducible_positions, r.lagging_positions, r.irreducible_positions, r.collapses, r.rejected_topology,
                r.rejected_flip, r.rejected_error, r.rejected_budget, r.mesh.triangleCount());
    {
      SurfaceDivision d = divideSurfaces(c.mesh, true, o.weld_epsilon);
      std::vector<Vec3> pts;
      for (const Primitive& p : c.mesh.primitives)
        for (size_t v = 0; v < p.vertexCount(); ++v) pts.push_back(vertexPosition(p, v));
      VertexClassification vc = classifyVertices(d, pts, o.feature_angle_degrees);
      size_t types[5] = {0, 0, 0, 0, 0};
      for (VertexType t : vc.vertex_type) ++types[int(t)];
      {
        // Duplicate triangles (same three positions) and edges of more than two triangles.
        std::map<std::array<uint32_t, 3>, int> faces;
        std::map<std::pair<uint32_t, uint32_t>, int> edge_use;
        for (size_t t = 0; t < d.triangle_surface.size(); ++t) {
          std::array<uint32_t, 3> f = {d.vertex_position[d.triangles[t * 3]], d.vertex_position[d.triangles[t * 3 + 1]], d.vertex_position[d.triangles[t * 3 + 2]]};
          for (int k = 0; k < 3; ++k) ++edge_use[{std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])}];
          std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());  // same orientation only
          ++faces[f];
        }
        size_t duplicates = 0, over2 = 0;
        for (auto& [f, n] : faces) duplicates += size_t(n - 1);
        for (auto& [e, n] : edge_use) over2 += n > 2;
        std::printf("positions %u, duplicate triangles %zu, edges %zu of which over two triangles %zu\n", d.position_count, duplicates, edge_use.size(), over2);
      }
      std::printf("vertices: ordinary %zu inner-edge %zu poignant %zu complex %zu boundary %zu; feature edges %zu\n", types[0], types[1],
                  types[2], types[3], types[4], vc.feature_edges);
    }
    {
      // Where the largest deviations are, both directions.
      TriangleSoup a = soupFromMesh(c.mesh, c.transform), b = soupFromMesh(r.mesh, c.transform);
      for (int dir = 0; dir < 2; ++dir) {
        const TriangleSoup& from = dir == 0 ? a : b;
        TriangleBvh bvh(dir == 0 ? b : a);
        std::vector<SurfacePointSample> samples = sampleSurface(from, 100000, true);
        std::vector<std::pair<double, size_t>> worst;
        for (size_t i = 0; i < samples.size(); ++i) worst.push_back({bvh.closest(samples[i].point).distance, i});
        std::sort(worst.rbegin(), worst.rend());
        std::printf("%s: ", dir == 0 ? "original->ours" : "ours->original");
        for (size_t k = 0; k < 4 && k < worst.size(); ++k) {
          const Vec3& p = samples[worst[k].second].point;
          std::printf("%.3f mm at (%.4f %.4f %.4f) tri %u; ", worst[k].first * 1e3, p[0], p[1], p[2], samples[worst[k].second].triangle);
        }
        const SurfacePointSample& w = samples[worst[0].second];
        std::printf("\n  worst triangle edges mm: %.2f %.2f %.2f\n", length(sub(from.corners[w.triangle * 3], from.corners[w.triangle * 3 + 1])) * 1e3,
                    length(sub(from.corners[w.triangle * 3 + 1], from.corners[w.triangle * 3 + 2])) * 1e3,
                    length(sub(from.corners[w.triangle * 3 + 2], from.corners[w.triangle * 3])) * 1e3);
      }
    }
    const size_t n = c.mesh.triangleCount();
    const size_t end = std::getenv("DIAG_TO") ? size_t(std::atol(std::getenv("DIAG_TO"))) : r.mesh.triangleCount();
    std::printf("| triangles | ours | classic | meshopt | meshopt LockBorder |\n|---|---|---|---|---|\n");
    const int steps = std::getenv("DIAG_STEPS") ? std::atoi(std::getenv("DIAG_STEPS")) : 5;
    const size_t from = std::getenv("DIAG_FROM") ? size_t(std::atol(std::getenv("DIAG_FROM"))) : n;
    for (int step = 1; step <= steps; ++step) {
      size_t target = from - (from - end) * step / steps;
      Outcome ours = runOurs(c, SimplifyAlgorithm::Paper, target, tol);
      Outcome classic = runOurs(c, SimplifyAlgorithm::Classic, target, std::getenv("DIAG_CLASSIC_TOL") ? tol : 0);
      Outcome mo = runMeshopt(c, target, false), ml = runMeshopt(c, target, true);
      std::printf("| %zu | %zu: %.3f | %zu: %.3f (%ld) | %zu: %.3f | %zu: %.3f |\n", target, ours.triangles, ours.hausdorff * 1e3,
                  classic.triangles, classic.hausdorff * 1e3, classic.new_boundary, mo.triangles, mo.hausdorff * 1e3,
                  ml.triangles, ml.hausdorff * 1e3);
    }
    std::fflush(stdout);
  }
}

void sectionRates(const std::vector<Case>& cases) {
  std::printf("\n## Figure 11: reduction rate at our default error (1 mm, at most 1 %% of the diagonal)\n\n");
  std::printf("Eq. 3 similarity of the result to the original, on vertices (the paper's form) and on surface samples (ours)\n\n");
  std::printf("| component | group | triangles | after | reduction | paper (Figure 11) | Hausdorff mm | Eq. 3 vertices | Eq. 3 surface |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    SimplifyOptions o;
    o.verify_topology = false;
    o.min_triangles = 0;
    if (const char* e = std::getenv("ABL_BUDGET")) o.budget_scale = std::atof(e);
    if (const char* e = std::getenv("ABL_IMPROVED")) o.improved = std::atoi(e) != 0;
    MeshSimplifyResult r = simplifyMesh(c.mesh, o, defaultTolerance(c.mesh));
    Outcome m = measure(c, r.mesh, 0);
    double rate = 1.0 - double(m.triangles) / double(c.mesh.triangleCount());
    std::printf("| %s | %s | %zu | %zu | %.0f %% | %s | %.3f | %.3f | %.3f |\n", c.name.c_str(), c.kind.c_str(), c.mesh.triangleCount(),
                m.triangles, rate * 100, c.kind == "simple" ? "40-50 %" : "70-80 %", m.hausdorff * 1e3,
                simplificationSimilarity(c.mesh, r.mesh, SimilaritySampling::Vertices),
                simplificationSimilarity(c.mesh, r.mesh, SimilaritySampling::Surface));
    std::fflush(stdout);
  }
}

// Raw conversion vs the default pipeline, and simplify-only deviation per component.
void sectionStorage(const std::vector<std::string>& models) {
  std::printf("\n## Real models: stored triangles of the default pipeline vs the raw conversion\n\n");
  std::printf("| model | raw triangles | default pipeline | ratio | simplify-only | components | max deviation mm (simplify-only) | over 1 mm | seconds |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> ratios;
  for (const std::string& path : models) {
    auto r = readModel(path);
    if (!r.ok()) continue;
    Model raw = r.take();
    Model full = raw;
    double t0 = now();
    PipelineOptions po;
    runPipeline(full, po);
    double seconds = now() - t0;
    // Simplify-only (weld + simplify, no instancing): components keep their meshes, so each
    // can be compared with its raw mesh under the same transform.
    Model simp = raw;
    weldVertices(simp, {});
    SimplifyOptions so0;
    if (const char* e = std::getenv("ABL_BUDGET")) so0.budget_scale = std::atof(e);
    if (const char* e = std::getenv("ABL_IMPROVED")) so0.improved = std::atoi(e) != 0;
    if (const char* e = std::getenv("ABL_FLIP")) so0.max_normal_change_degrees = std::atof(e);
    simplifyModel(simp, so0);
    double worst = 0;
    size_t over = 0, compared = 0;
    SurfaceDistanceOptions so;
    so.samples = 4000;
    for (size_t i = 0; i < raw.components.size(); ++i) {
      const Component& c = raw.components[i];
      if (c.mesh < 0 || raw.meshes[c.mesh].triangleCount() == simp.meshes[c.mesh].triangleCount()) continue;
      SurfaceDistance d = surfaceDistance(soupFromMesh(raw.meshes[c.mesh], c.transform), soupFromMesh(simp.meshes[c.mesh], c.transform), so);
      ++compared;
      worst = std::max(worst, d.hausdorff);
      if (d.hausdorff > 1e-3) ++over;
    }
    double ratio = double(full.triangleCount()) / double(std::max<size_t>(1, raw.triangleCount()));
    ratios.push_back(ratio);
    std::printf("| %s | %zu | %zu | %.0f %% | %zu | %zu simplified | %.3f | %zu | %.1f |\n",
                std::filesystem::path(path).filename().c_str(), raw.triangleCount(), full.triangleCount(), ratio * 100,
                simp.triangleCount(), compared, worst * 1e3, over, seconds);
    std::fflush(stdout);
  }
  if (!ratios.empty()) {
    std::sort(ratios.begin(), ratios.end());
    double median = ratios.size() % 2 ? ratios[ratios.size() / 2] : 0.5 * (ratios[ratios.size() / 2 - 1] + ratios[ratios.size() / 2]);
    std::printf("\nmedian stored/raw triangles over %zu models: %.1f %% (target <= 60 %%)\n", ratios.size(), median * 100);
  }
}

double peakRssMb() {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;
}

// The generator's station preset end to end through the default pipeline (weld, instance,
// simplify), with the time of each stage and the peak memory.
void sectionStationPreset(double scale) {
  std::printf("\n## Station preset (scale %.2f) through the default pipeline\n\n", scale);
  GeneratorOptions g;
  g.preset = GeneratorPreset::Station;
  g.scale = scale;
  double t0 = now();
  Model m = generateMepModel(g);
  double generated = now() - t0;
  std::printf("generated %zu components, %zu meshes, %zu triangles in %.1f s (peak RSS %.0f MB)\n", m.components.size(),
              m.meshes.size(), m.triangleCount(), generated, peakRssMb());
  PipelineOptions po;
  PipelineReport report = runPipeline(m, po);
  for (const auto& stage : report.json["stages"])
    std::printf("  %-9s %7.1f s  triangles %zu -> %zu, meshes %zu -> %zu\n", stage["name"].get<std::string>().c_str(),
                stage["seconds"].get<double>(), stage["before"]["triangles"].get<size_t>(), stage["after"]["triangles"].get<size_t>(),
                stage["before"]["meshes"].get<size_t>(), stage["after"]["meshes"].get<size_t>());
  std::printf("pipeline %.1f s on %u threads, peak RSS %.0f MB\n", report.json["seconds"].get<double>(), resolveThreadCount(0),
              peakRssMb());
}

void sectionStation(size_t components, double similarity) {
  // A station-scale synthetic model: many distinct, densely tessellated fittings, valves and pumps.
  std::printf("\n## Station scale: simplifyModel on %zu distinct component meshes\n\n", components);
  Model m;
  for (size_t i = 0; i < components; ++i) {
    ShapeOptions so;
    so.segments_around = 24 + int(i % 5) * 8;
    so.segments_bend = 12 + int(i % 3) * 4;
    so.normals = ShapeNormals::Smooth;
    double s = 1.0 + 0.01 * double(i % 17);
    Primitive p;
    switch (i % 5) {
      case 0: p = makeElbow({0.03 * s, 0.08 * s, 90, 0.027 * s}, so); break;
      case 1: p = makeTee({0.03 * s, 0.18 * s, 0.03 * s, 0.09 * s}, so); break;
      case 2: p = makeValve({}, so); break;
      case 3: p = makePump({}, so); break;
      default: p = makeReducer({}, so); break;
    }
    Mesh mesh;
    mesh.primitives.push_back(std::move(p));
    m.meshes.push_back(std::move(mesh));
    Component c;
    c.mesh = int32_t(i);
    c.transform = translation(double(i % 100), double(i / 100), 0);
    m.components.push_back(c);
  }
  weldVertices(m, {});
  size_t before = m.triangleCount();
  struct rusage ru0;
  getrusage(RUSAGE_SELF, &ru0);
  double t0 = now();
  SimplifyOptions so;
  if (similarity >= 0) so.similarity_threshold = similarity;
  if (const char* e = std::getenv("ABL_BUDGET")) so.budget_scale = std::atof(e);
  if (const char* e = std::getenv("ABL_IMPROVED")) so.improved = std::atoi(e) != 0;
  SimplifyStats s = simplifyModel(m, so);
  double seconds = now() - t0;
  struct rusage ru1;
  getrusage(RUSAGE_SELF, &ru1);
  std::printf("triangles %zu -> %zu (%.0f %%), %zu collapses, %.2f s on %u threads, peak RSS %.0f MB\n", before, m.triangleCount(),
              100.0 * double(m.triangleCount()) / double(before), s.collapses, seconds, resolveThreadCount(0),
              double(ru1.ru_maxrss) / 1024.0);
}

}  // namespace

int main(int argc, char** argv) {
  std::string section = "all";
  std::string models = MEPACK_DEFAULT_MODELS_DIR;
  if (const char* env = std::getenv("MEPACK_MODELS"); env && *env) models = env;
  bool js = true;
  std::string only;
  double similarity = -1;
  size_t station = 300;
  double station_scale = 1.0;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--section" && i + 1 < argc) section = argv[++i];
    else if (a == "--models" && i + 1 < argc) models = argv[++i];
    else if (a == "--no-js") js = false;
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--similarity" && i + 1 < argc) similarity = std::atof(argv[++i]);
    else if (a == "--station-components" && i + 1 < argc) station = size_t(std::atol(argv[++i]));
    else if (a == "--station-scale" && i + 1 < argc) station_scale = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: bench_simplify [--section table|rates|storage|station|distinct|diag|all] [--models DIR] [--no-js] [--only NAME] [--similarity S] [--station-components N] [--station-scale S]\n");
      return 2;
    }
  }
  std::printf("# bench_simplify\n\ncommand:");
  for (int i = 0; i < argc; ++i) std::printf(" %s", argv[i]);
  std::printf("\nmodels: %s\n", models.c_str());
  std::string tmp = (std::filesystem::temp_directory_path() / "mepack-bench-simplify").string();
  std::filesystem::create_directories(tmp);

  std::vector<Case> cases = generatedCases();
  const bool per_case = section == "table" || section == "rates" || section == "diag" || section == "all";
  if (per_case) {
    struct Source {
      const char* path;
      const char* label;
      size_t count;
    };
    const Source sources[] = {{"bimserver-testfiles/PART02_Wilfer_200302_20070209_IFC.ifc", "Wilfer", 3},
                              {"eneff-bim/1.2_BoilerGasRadiatorDomesticHotWater.ifc", "EnEff 1.2", 3},
                              {"eneff-bim/UseCase1_1_BoilerGasRadiator_IFC2x3.ifc", "EnEff UC1.1", 2},
                              {"eneff-bim/2.2_HeatPumpFloorHeating.ifc", "EnEff 2.2", 2},
                              {"eneff-bim/4.1_AHUheating_VDI6020.ifc", "EnEff 4.1", 2},
                              {"bim2sim/hvac_heating.ifc", "bim2sim", 3}};
    for (const Source& s : sources) {
      std::string p = models + "/" + s.path;
      if (std::filesystem::exists(p))
        for (Case& c : realCases(p, s.label, s.count)) cases.push_back(std::move(c));
    }
  }
  if (!only.empty())
    cases.erase(std::remove_if(cases.begin(), cases.end(), [&](const Case& c) { return c.name.find(only) == std::string::npos; }), cases.end());
  if (section == "table" || section == "all") sectionTable(cases, js, tmp);
  if (section == "diag") sectionDiag(cases);
  if (section == "rates" || section == "all") sectionRates(cases);
  if (section == "storage" || section == "all") {
    std::vector<std::string> files;
    for (const char* f : {"bim2sim/hvac_heating.ifc", "bim2sim/Elektro_080729.ifc", "bimserver-testfiles/PART02_Wilfer_200302_20070209_IFC.ifc",
                          "bimserver-testfiles/AC11-Institute-Var-2-IFC.ifc", "buildingsmart-duplex/Duplex_Electrical_20121207.ifc",
                          "eneff-bim/1.2_BoilerGasRadiatorDomesticHotWater.ifc", "eneff-bim/2.2_HeatPumpFloorHeating.ifc",
                          "eneff-bim/4.1_AHUheating_VDI6020.ifc", "eneff-bim/UseCase1_1_BoilerGasRadiator_IFC2x3.ifc",
                          "web-ifc/AC20-FZK-Haus.ifc", "gltf-2cylinderengine/2CylinderEngine.gltf"}) {
      std::string p = models + "/" + f;
      if (std::filesystem::exists(p)) files.push_back(p);
    }
    sectionStorage(files);
  }
  if (section == "station" || section == "all") sectionStationPreset(station_scale);
  if (section == "station" || section == "distinct" || section == "all") sectionStation(station, similarity);
  return 0;
}
