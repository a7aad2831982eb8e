// Benchmark of the similarity mapping (docs/similarity.md).
//
//   bench_instance figure10
//     The paper's Figure 10a/10b on generated shapes (assets/generator/shapes.h): an elbow against
//     itself simplified to about 31% and 10% of its vertices (meshopt_simplify from meshoptimizer
//     0.18), and against an equal tee, a concentric reducer and a straight tube of similar size.
//     Prints our Eq. 3 values beside the paper's.
//   bench_instance models [stage options] [--webifc webifc.json] file...
//     Runs the stage on each model (any format formats/model_io.h reads) and prints components,
//     unique meshes, stored triangles, geometry bytes before/after, time, peak memory, the
//     largest deviation the stage reports and the one measured independently on every component
//     (world geometry after against before), one row per model, and the medians. With --webifc
//     (the JSON of compare/bench_instance_webifc.mjs) also the ratios against the sharing web-ifc
//     sees in the IFC source.
//   bench_instance generated [--preset checkin|station] [--seed N] [--scale F] [stage options] [--diagnose]
//     Generates a preset with its ground truth (assets/generator/mep_generator.h), welds it as
//     `mepack optimize` does, runs the stage: generation, weld and stage time, peak memory, and
//     the (design, material) groups left in more than one mesh; --diagnose compares each such
//     pair with the stage's own comparison and prints why it stayed apart.
//   stage options: --mode paper|full --similarity D --tolerance M --threads N --merge-materials --no-share-geometry
//     --no-verify --vertex-similarity --max-comparisons N --stretch (InstanceOptions::stretch_segments)
//     --share-parts (InstanceOptions::share_parts)
//   bench_instance orientation [stage options] file...
//     Face orientation, component by component: runs the stage with its orientation check and
//     without it (orientation_tolerance 1) and lists every component whose rebuilt faces point
//     against its original ones (pipeline/instance.h flippedAreaFraction above 1%), with the
//     signed volume of its source geometry (negative: inside-out in the source) and of the
//     component whose mesh it was mapped onto.
//   bench_instance count file...
//     Unique meshes, stored and drawn triangles and nodes of a glTF (to count a peer's output).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include "assets/generator/mep_generator.h"
#include "assets/generator/shapes.h"
#include "formats/model_io.h"
#include "pipeline/instance.h"
#include "pipeline/similarity.h"
#include "pipeline/simplify.h"
#include "pipeline/simplify_similarity.h"
#include "pipeline/weld.h"

using namespace mepack;

namespace {

double peakMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

// Options shared by the modes that run the stage.
bool parseStageOption(int argc, char** argv, int& i, InstanceOptions& options) {
  std::string a = argv[i];
  if (a == "--mode" && i + 1 < argc) return parseInstanceMode(argv[++i], &options.mode);
  if (a == "--similarity" && i + 1 < argc) return options.similarity_threshold = std::atof(argv[++i]), true;
  if (a == "--tolerance" && i + 1 < argc) return options.tolerance = std::atof(argv[++i]), true;
  if (a == "--threads" && i + 1 < argc) return options.threads = std::atoi(argv[++i]), true;
  if (a == "--merge-materials") return options.merge_materials = true, true;
  if (a == "--no-share-geometry") return options.share_geometry = false, true;
  if (a == "--no-verify") return options.verify = false, true;
  if (a == "--vertex-similarity") return options.surface_similarity = false, true;
  if (a == "--stretch") return options.stretch_segments = true, true;
  if (a == "--share-parts") return options.share_parts = true, true;
  if (a == "--max-comparisons" && i + 1 < argc) return options.max_comparisons = size_t(std::atoi(argv[++i])), true;
  return false;
}

std::string describeOptions(const InstanceOptions& o) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "--mode %s --similarity %g --tolerance %g%s%s%s%s%s", instanceModeName(o.mode),
                o.similarity_threshold, o.tolerance, o.merge_materials ? " --merge-materials" : "",
                o.share_geometry || o.merge_materials ? "" : " --no-share-geometry", o.verify ? "" : " --no-verify",
                o.stretch_segments ? " --stretch" : "", o.share_parts ? " --share-parts" : "");
  return buf;
}

Mesh meshOf(Primitive p, const char* name) {
  Mesh m;
  m.name = name;
  m.primitives.push_back(std::move(p));
  return m;
}

size_t weldedVertexCount(const Mesh& mesh) { return sampleMeshSurface(mesh).points.size(); }

// Simplifies to about `target_vertices` welded vertices with meshopt_simplify (binary search on
// the target index count; meshopt keeps a subset of the original vertices).
Mesh simplifiedTo(const Mesh& welded, size_t target_vertices) {
  const Primitive& p = welded.primitives[0];
  size_t lo = 3, hi = p.indices.size();
  Mesh best = welded;
  size_t best_gap = SIZE_MAX;
  for (int it = 0; it < 40 && lo <= hi; ++it) {
    size_t target = (lo + hi) / 2 / 3 * 3;
    std::vector<uint32_t> out(p.indices.size());
    size_t n = meshopt_simplify(out.data(), p.indices.data(), p.indices.size(), p.positions.data(), p.vertexCount(),
                                12, target, 1.0f, 0, nullptr);
    out.resize(n);
    Mesh m = welded;
    m.primitives[0].indices = out;
    // Drop unreferenced vertices so counts are the mesh's own.
    std::vector<uint32_t> remap(p.vertexCount());
    size_t unique = meshopt_optimizeVertexFetchRemap(remap.data(), out.data(), out.size(), p.vertexCount());
    std::vector<float> positions(unique * 3);
    meshopt_remapVertexBuffer(positions.data(), p.positions.data(), p.vertexCount(), 12, remap.data());
    meshopt_remapIndexBuffer(m.primitives[0].indices.data(), out.data(), out.size(), remap.data());
    m.primitives[0].positions = positions;
    m.primitives[0].normals.clear();
    size_t v = weldedVertexCount(m);
    size_t gap = v > target_vertices ? v - target_vertices : target_vertices - v;
    if (gap < best_gap) best_gap = gap, best = m;
    if (v == target_vertices) break;
    if (v > target_vertices)
      hi = target - 3;
    else
      lo = target + 3;
  }
  return best;
}

// The simplify stage's paper algorithm (section 4.2) driven to about `target_vertices`: the
// triangle target ratio is searched, the error bounds are opened so the ratio decides.
Mesh paperSimplifiedTo(const Mesh& mesh, size_t target_vertices) {
  SimplifyOptions options;
  options.max_error = 1e9;
  options.max_error_relative = 1e9;
  options.budget_scale = 1e9;
  options.min_triangles = 0;
  options.max_normal_change_degrees = 180;
  double lo = 0.0, hi = 1.0;
  Mesh best = mesh;
  size_t best_gap = SIZE_MAX;
  for (int it = 0; it < 24; ++it) {
    options.target_ratio = 0.5 * (lo + hi);
    Mesh m = simplifyMesh(mesh, options, 1e9).mesh;
    size_t v = weldedVertexCount(m);
    size_t gap = v > target_vertices ? v - target_vertices : target_vertices - v;
    if (gap < best_gap) best_gap = gap, best = m;
    if (v == target_vertices) break;
    if (v > target_vertices)
      hi = options.target_ratio;
    else
      lo = options.target_ratio;
  }
  return best;
}

int figure10() {
  ShapeOptions options;
  options.segments_around = 24;
  options.segments_bend = 18;
  options.sharing = VertexSharing::Welded;
  ElbowShape elbow_shape;  // 50 mm outer radius, 75 mm bend radius, 90 degrees
  Mesh elbow = meshOf(makeElbow(elbow_shape, options), "elbow");
  size_t n0 = weldedVertexCount(elbow);
  Mesh mid = simplifiedTo(elbow, size_t(std::lround(n0 * 142.0 / 456.0)));
  Mesh low = simplifiedTo(elbow, size_t(std::lround(n0 * 47.0 / 456.0)));
  Mesh mid_paper = paperSimplifiedTo(elbow, size_t(std::lround(n0 * 142.0 / 456.0)));
  Mesh low_paper = paperSimplifiedTo(elbow, size_t(std::lround(n0 * 47.0 / 456.0)));

  // Figure 10b: similar-sized fine models. The elbow's box is about 0.125 x 0.1 x 0.125 m.
  ShapeOptions fine = options;
  fine.segments_along = 8;
  TeeShape tee_shape;
  tee_shape.run_length = 0.125 + 0.05;
  tee_shape.branch_length = 0.125;
  Mesh tee = meshOf(makeTee(tee_shape, fine), "equal tee");
  ReducerShape reducer_shape;
  reducer_shape.length = 0.125;
  Mesh reducer = meshOf(makeReducer(reducer_shape, fine), "concentric reducer");
  PipeShape pipe_shape;
  pipe_shape.length = 0.125;
  Mesh tube = meshOf(makePipe(pipe_shape, fine), "tube");

  SimilarityOptions so;
  struct Row {
    const char* figure;
    const char* name;
    const Mesh* mesh;
    const char* paper_vertices;
    const char* paper_similarity;
  };
  const Row rows[] = {{"10a", "elbow (itself)", &elbow, "456", "1.0"},
                      {"10a", "elbow, paper QEM (pipeline/simplify.h) to ~31%", &mid_paper, "142", "0.984"},
                      {"10a", "elbow, paper QEM (pipeline/simplify.h) to ~10%", &low_paper, "47", "0.905"},
                      {"10a", "elbow, meshopt_simplify to ~31%", &mid, "142", "0.984"},
                      {"10a", "elbow, meshopt_simplify to ~10%", &low, "47", "0.905"},
                      {"10b", "equal tee", &tee, "-", "0.833 (best other)"},
                      {"10b", "concentric reducer", &reducer, "-", "< 0.833"},
                      {"10b", "tube", &tube, "-", "< 0.833"}};
  std::printf("# bench_instance figure10 (w1 = %.1f, w2 = %.1f; meshoptimizer %d)\n", so.w1, so.w2, MESHOPTIMIZER_VERSION);
  std::printf("| figure | mesh against the elbow | vertices | paper vertices | similarity (Eq. 3) | paper | "
              "cross-check: simplify stage's own Eq. 3 |\n");
  std::printf("|---|---|---:|---:|---:|---|---:|\n");
  for (const Row& r : rows) {
    SimilarityResult s = meshSimilarity(elbow, *r.mesh, so);
    std::printf("| %s | %s | %zu | %s | %.3f | %s | %.3f |\n", r.figure, r.name, weldedVertexCount(*r.mesh),
                r.paper_vertices, s.similarity, r.paper_similarity, simplificationSimilarity(elbow, *r.mesh));
  }
  return 0;
}

// Independent check of the result: every component is still there with its id, and its world
// geometry after the stage against before (symmetric sampled Hausdorff distance: vertices and
// triangle centres of each against the other's surface), whatever the stage reported.
struct NodeCheck {
  bool components_kept = true;
  double max_world_deviation = 0;
};
Mesh oneSoup(const Mesh& mesh) {
  Mesh out;
  out.primitives.emplace_back();
  for (const Primitive& p : mesh.primitives) {
    const uint32_t base = uint32_t(out.primitives[0].vertexCount());
    out.primitives[0].positions.insert(out.primitives[0].positions.end(), p.positions.begin(), p.positions.end());
    for (uint32_t i : p.indices) out.primitives[0].indices.push_back(base + i);
  }
  return out;
}

NodeCheck checkNodes(const Model& before, const Model& after) {
  NodeCheck out;
  if (before.components.size() != after.components.size()) {
    out.components_kept = false;
    return out;
  }
  for (size_t c = 0; c < before.components.size(); ++c) {
    const Component& b = before.components[c];
    const Component& a = after.components[c];
    if (a.id != b.id || (b.mesh >= 0) != (a.mesh >= 0)) out.components_kept = false;
    if (b.mesh < 0 || a.mesh < 0) continue;
    const Mesh& bm = before.meshes[size_t(b.mesh)];
    const Mesh& am = after.meshes[size_t(a.mesh)];
    // rebuilt = after mesh placed by after transform, expressed in before's local frame.
    Transform inverse;
    if (!invert(b.transform, inverse)) continue;
    Transform local = multiply(inverse, a.transform);
    // Unbounded: with a finite bound symmetricDeviation may answer with the largest displacement
    // of corresponding vertices, an upper bound that is far off for a pipe turned by one segment.
    // --share-parts regroups a mesh's triangles into other primitives: compare the soups then.
    double d = (am.primitives.size() == bm.primitives.size() ? symmetricDeviation(am, local, bm)
                                                             : symmetricDeviation(oneSoup(am), local, oneSoup(bm))) *
               maxStretch(b.transform);
    out.max_world_deviation = std::max(out.max_world_deviation, d);
  }
  return out;
}

// World geometry of component c (its mesh placed by its transform) and its signed volume.
Mesh worldMesh(const Model& model, size_t c) {
  Mesh out = model.meshes[size_t(model.components[c].mesh)];
  for (Primitive& p : out.primitives)
    for (size_t v = 0; v < p.vertexCount(); ++v) {
      std::array<double, 3> q = transformPoint(model.components[c].transform,
                                               {double(p.positions[v * 3]), double(p.positions[v * 3 + 1]), double(p.positions[v * 3 + 2])});
      for (int k = 0; k < 3; ++k) p.positions[v * 3 + size_t(k)] = float(q[size_t(k)]);
    }
  return out;
}
double signedVolume(const Mesh& mesh) {
  double v = 0;
  for (const Primitive& p : mesh.primitives)
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
      const float* a = &p.positions[p.indices[t] * 3];
      const float* b = &p.positions[p.indices[t + 1] * 3];
      const float* c = &p.positions[p.indices[t + 2] * 3];
      v += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) - double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
            double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) / 6.0;
    }
  return v;
}

int orientation(int argc, char** argv) {
  InstanceOptions options;
  std::vector<std::string> files;
  for (int i = 0; i < argc; ++i)
    if (!parseStageOption(argc, argv, i, options)) files.push_back(argv[i]);
  std::printf("# bench_instance orientation %s\n", describeOptions(options).c_str());
  for (const std::string& f : files) {
    Result<Model> read = readModel(f);
    if (!read.ok()) {
      std::fprintf(stderr, "bench_instance: %s\n", read.error().c_str());
      continue;
    }
    Model before = read.take();
    WeldOptions wo;
    wo.threads = options.threads;
    weldVertices(before, wo);
    size_t inside_out = 0;
    for (size_t c = 0; c < before.components.size(); ++c)
      if (before.components[c].mesh >= 0 && signedVolume(worldMesh(before, c)) < 0) ++inside_out;
    std::printf("\n%s: %zu components, %zu inside-out in the source (negative signed volume)\n", f.c_str(),
                before.components.size(), inside_out);
    for (bool checked : {false, true}) {
      InstanceOptions o = options;
      if (!checked) o.orientation_tolerance = 1.0;
      Model after = before;
      InstanceStats s = instanceComponents(after, o);
      std::printf("\n%s orientation check: %zu unique meshes, %zu rejected by orientation\n", checked ? "with the" : "without the",
                  s.unique_meshes_after, s.rejected_by_orientation);
      std::printf("| component | class | source volume (m3) | flipped area | mapped onto (a component of its mesh before) | its volume |\n|---|---|--:|--:|---|--:|\n");
      size_t flipped = 0;
      for (size_t c = 0; c < before.components.size(); ++c) {
        if (before.components[c].mesh < 0) continue;
        Mesh original = worldMesh(before, c);
        double fraction = flippedAreaFraction(worldMesh(after, c), kIdentityTransform, original, o.tolerance);
        if (fraction <= 0.01) continue;
        ++flipped;
        // A component whose source mesh is now the mesh this one references (the representative).
        size_t onto = c;
        for (size_t k = 0; k < before.components.size(); ++k)
          if (after.components[k].mesh == after.components[c].mesh && k != c &&
              flippedAreaFraction(worldMesh(after, k), kIdentityTransform, worldMesh(before, k), o.tolerance) <= 0.01) {
            onto = k;
            break;
          }
        std::printf("| %s | %s | %.5f | %.3f | %s | %.5f |\n", before.components[c].name.c_str(), before.components[c].ifc_class.c_str(),
                    signedVolume(original), fraction, before.components[onto].name.c_str(), signedVolume(worldMesh(before, onto)));
      }
      std::printf("%zu components drawn with faces turned against their source\n", flipped);
    }
  }
  return 0;
}

// The sharing web-ifc sees in each IFC file (compare/bench_instance_webifc.mjs --json), by file name.
struct WebIfcBaseline {
  size_t distinct_geometries = 0;
  size_t distinct_product_shapes = 0;
  size_t stored_triangles = 0;
};
std::map<std::string, WebIfcBaseline> readWebIfcBaseline(const std::string& path) {
  std::map<std::string, WebIfcBaseline> out;
  std::ifstream in(path);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_array()) {
    std::fprintf(stderr, "bench_instance: %s: not the JSON of compare/bench_instance_webifc.mjs\n", path.c_str());
    return out;
  }
  for (const auto& r : j) {
    WebIfcBaseline b;
    b.distinct_geometries = r.value("distinct_geometries", size_t(0));
    b.distinct_product_shapes = r.value("distinct_product_shapes", size_t(0));
    b.stored_triangles = r.value("stored_triangles", size_t(0));
    out[r.value("file", std::string())] = b;
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int models(int argc, char** argv) {
  InstanceOptions options;
  std::vector<std::string> files;
  std::string webifc_json;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (parseStageOption(argc, argv, i, options)) continue;
    if (a == "--webifc" && i + 1 < argc)
      webifc_json = argv[++i];
    else
      files.push_back(a);
  }
  std::map<std::string, WebIfcBaseline> baseline;
  if (!webifc_json.empty()) baseline = readWebIfcBaseline(webifc_json);
  std::printf("# bench_instance models %s%s\n", describeOptions(options).c_str(),
              webifc_json.empty() ? "" : (" --webifc " + webifc_json).c_str());
  std::printf("| model | components (all kept as nodes) | unique meshes before -> after (ratio) | stored triangles before -> after (ratio) | "
              "web-ifc distinct geometries / product shapes | unique meshes after / web-ifc geometries | ... / web-ifc product shapes | "
              "stored triangles after / web-ifc's | exact / similar / rotated | max deviation: reported / measured (mm) | read s | stage s | peak MB |\n");
  std::printf("|---|---|---|---|---|---:|---:|---:|---|---|---:|---:|---:|\n");
  std::vector<double> mesh_ratios, webifc_ratios, shape_ratios, triangle_ratios, webifc_triangle_ratios;
  for (const std::string& f : files) {
    auto t0 = std::chrono::steady_clock::now();
    Result<Model> read = readModel(f);
    if (!read.ok()) {
      std::fprintf(stderr, "bench_instance: %s\n", read.error().c_str());
      continue;
    }
    double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Model model = read.take();
    // Welded first, as `mepack optimize` does before the stage.
    WeldOptions wo;
    wo.threads = options.threads;
    weldVertices(model, wo);
    Model before = model;
    InstanceStats s = instanceComponents(model, options);
    NodeCheck check = checkNodes(before, model);
    std::string name = f.substr(f.find_last_of('/') + 1);
    auto ratio = [](size_t a, size_t b) { return b ? double(a) / double(b) : 1.0; };
    mesh_ratios.push_back(ratio(s.unique_meshes_after, s.unique_meshes_before));
    triangle_ratios.push_back(ratio(s.stored_triangles_after, s.stored_triangles_before));
    std::string webifc = "-", r_geometries = "-", r_shapes = "-", r_triangles = "-";
    auto it = baseline.find(name);
    if (it != baseline.end()) {
      const WebIfcBaseline& b = it->second;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%zu / %zu", b.distinct_geometries, b.distinct_product_shapes);
      webifc = buf;
      std::snprintf(buf, sizeof buf, "%.3f", ratio(s.unique_meshes_after, b.distinct_geometries));
      r_geometries = buf;
      std::snprintf(buf, sizeof buf, "%.3f", ratio(s.unique_meshes_after, b.distinct_product_shapes));
      r_shapes = buf;
      std::snprintf(buf, sizeof buf, "%.3f", ratio(s.stored_triangles_after, b.stored_triangles));
      r_triangles = buf;
      webifc_ratios.push_back(ratio(s.unique_meshes_after, b.distinct_geometries));
      shape_ratios.push_back(ratio(s.unique_meshes_after, b.distinct_product_shapes));
      webifc_triangle_ratios.push_back(ratio(s.stored_triangles_after, b.stored_triangles));
    }
    std::printf("| %s | %zu (%s) | %zu -> %zu (%.3f) | %zu -> %zu (%.3f) | %s | %s | %s | %s | %zu / %zu / %zu | %.3f / %.3f | %.2f | %.2f | %.0f |\n",
                name.c_str(), s.components, check.components_kept ? "yes" : "NO", s.unique_meshes_before,
                s.unique_meshes_after, ratio(s.unique_meshes_after, s.unique_meshes_before), s.stored_triangles_before,
                s.stored_triangles_after, ratio(s.stored_triangles_after, s.stored_triangles_before), webifc.c_str(),
                r_geometries.c_str(), r_shapes.c_str(), r_triangles.c_str(), s.exact_matches, s.similar_matches,
                s.rotated_matches, s.max_deviation * 1000, check.max_world_deviation * 1000, read_s, s.seconds,
                peakMegabytes());
    std::fflush(stdout);
  }
  std::printf("\nmedian over %zu models: unique meshes after / before %.3f, stored triangles after / before %.3f\n",
              mesh_ratios.size(), median(mesh_ratios), median(triangle_ratios));
  if (!webifc_ratios.empty())
    std::printf("median over the %zu IFC models: unique meshes after / web-ifc distinct geometries %.3f, "
                "/ web-ifc distinct product shapes %.3f; stored triangles after / web-ifc's %.3f\n",
                webifc_ratios.size(), median(webifc_ratios), median(shape_ratios), median(webifc_triangle_ratios));
  return 0;
}

int count(int argc, char** argv) {
  std::printf("| file | nodes (components) | unique meshes | stored triangles | drawn triangles |\n|---|---:|---:|---:|---:|\n");
  for (int i = 0; i < argc; ++i) {
    Result<Model> read = readModel(argv[i]);
    if (!read.ok()) {
      std::printf("| %s | unreadable: %s | | | |\n", argv[i], read.error().c_str());
      continue;
    }
    const Model& m = read.value();
    std::vector<char> used(m.meshes.size(), 0);
    size_t unique = 0, stored = 0;
    for (const Component& c : m.components)
      if (c.mesh >= 0 && !used[size_t(c.mesh)]) {
        used[size_t(c.mesh)] = 1;
        ++unique;
        stored += m.meshes[size_t(c.mesh)].triangleCount();
      }
    std::printf("| %s | %zu | %zu | %zu | %zu |\n", argv[i], m.components.size(), unique, stored,
                m.instancedTriangleCount());
  }
  return 0;
}


int designOf(const Component& c) {
  for (const Property& p : c.properties)
    if (p.set == "MepackGroundTruth" && p.name == "DesignId") return std::atoi(p.value.c_str());
  return -1;
}

// Pairwise diagnosis of two meshes the stage left apart: the stage's own comparison (alignment,
// discovery judgement, Eq. 3 on the aligned pair), carried on to an unbounded deviation.
void diagnosePair(const Mesh& a, const Mesh& b, const InstanceOptions& options, const std::string& label) {
  PairComparison pc = compareForInstancing(a, b, options, 1.0, true);
  std::printf("| %s | %zu / %zu | %s | %s | %.4f | %.2f |\n", label.c_str(), a.triangleCount(), b.triangleCount(),
              pc.aligned ? "yes" : "no", pc.judged ? "yes" : "no", pc.similarity, pc.deviation * 1000);
}

// Generates a preset with its ground truth (mep_generator.h), welds it as `mepack optimize`
// does, runs the stage and compares with the ideal: one mesh per part design (and material).
int generated(int argc, char** argv) {
  GeneratorOptions g;
  g.preset = GeneratorPreset::Checkin;
  g.ground_truth_properties = true;
  InstanceOptions options;
  bool diagnose = false;
  bool measure = true;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (parseStageOption(argc, argv, i, options)) continue;
    if (a == "--preset" && i + 1 < argc) {
      if (!parseGeneratorPreset(argv[++i], g.preset)) return 2;
    } else if (a == "--seed" && i + 1 < argc) {
      g.seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--scale" && i + 1 < argc) {
      g.scale = std::atof(argv[++i]);
    } else if (a == "--diagnose") {
      diagnose = true;
    } else if (a == "--no-measure") {
      measure = false;
    } else {
      std::fprintf(stderr, "bench_instance generated: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  auto now = [] { return std::chrono::steady_clock::now(); };
  auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  auto t0 = now();
  GeneratorTruth truth;
  Model model = generateMepModel(g, &truth);
  auto t1 = now();
  WeldOptions wo;
  wo.threads = options.threads;
  weldVertices(model, wo);
  auto t2 = now();
  Model before = diagnose || measure ? model : Model{};
  InstanceStats s = instanceComponents(model, options);
  auto t3 = now();
  double peak = peakMegabytes();
  NodeCheck check;
  if (measure) check = checkNodes(before, model);
  std::printf("# bench_instance generated --preset %s --seed %llu --scale %g %s\n", generatorPresetName(g.preset),
              (unsigned long long)g.seed, g.scale, describeOptions(options).c_str());
  std::printf("| preset | components | part designs (with materials) | unique meshes before -> after (ratio) | "
              "stored triangles before -> after (ratio) | geometry bytes before -> after (ratio) | exact / similar / rotated | "
              "max deviation: reported / measured (mm) | generate s | weld s | stage s | peak MB |\n");
  std::printf("|---|---:|---:|---|---|---|---|---|---:|---:|---:|---:|\n");
  std::string measured = "-";
  if (measure) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", check.max_world_deviation * 1000);
    measured = buf;
  }
  auto ratio = [](size_t a, size_t b) { return b ? double(a) / double(b) : 1.0; };
  std::printf("| %s | %zu | %zu (%zu) | %zu -> %zu (%.3f) | %zu -> %zu (%.3f) | %zu -> %zu (%.3f) | %zu / %zu / %zu | %.2f / %s | "
              "%.2f | %.2f | %.2f | %.0f |\n",
              generatorPresetName(g.preset), s.components, truth.part_designs, truth.design_materials,
              s.unique_meshes_before, s.unique_meshes_after, ratio(s.unique_meshes_after, s.unique_meshes_before),
              s.stored_triangles_before, s.stored_triangles_after,
              ratio(s.stored_triangles_after, s.stored_triangles_before), s.bytes_before, s.bytes_after,
              ratio(s.bytes_after, s.bytes_before), s.exact_matches, s.similar_matches, s.rotated_matches,
              s.max_deviation * 1000, measured.c_str(), seconds(t0, t1), seconds(t1, t2), seconds(t2, t3), peak);
  std::printf("\nunique geometries (stored geometry sets; meshes that differ only in material count once): %zu -> %zu "
              "(%.3f per component with geometry); %zu material variants; stored triangles above count each geometry once\n",
              s.unique_geometries_before, s.unique_geometries_after,
              ratio(s.unique_geometries_after, s.components_with_geometry), s.material_variants);

  // Against the ground truth: (design, material) groups the stage left in more than one mesh.
  std::map<std::pair<int, std::vector<int32_t>>, std::map<int32_t, size_t>> groups;  // -> mesh -> components
  for (const Component& c : model.components) {
    if (c.mesh < 0) continue;
    std::vector<int32_t> materials;
    if (!options.merge_materials)
      for (const Primitive& p : model.meshes[size_t(c.mesh)].primitives) materials.push_back(p.material);
    // A set: --share-parts splits a mesh into several primitives of one material.
    std::sort(materials.begin(), materials.end());
    materials.erase(std::unique(materials.begin(), materials.end()), materials.end());
    ++groups[{designOf(c), materials}][c.mesh];
  }
  size_t split = 0, extra = 0;
  std::map<int32_t, std::set<int>> designs_of_mesh;
  for (const auto& [key, meshes] : groups) {
    if (meshes.size() > 1) ++split, extra += meshes.size() - 1;
    for (const auto& [m, n] : meshes) designs_of_mesh[m].insert(key.first);
  }
  size_t mixed = 0;
  for (const auto& [m, designs] : designs_of_mesh) mixed += designs.size() > 1;
  std::printf("\ncomparisons %zu in %zu buckets; rejected by similarity %zu, by the tolerance (no alignment within "
              "it, or verification) %zu; stretched matches (--stretch) %zu; shared parts (--share-parts) %zu in %zu meshes, "
              "%zu triangles no longer stored\n",
              s.comparisons, s.buckets, s.rejected_by_similarity, s.rejected_by_verification, s.stretched_matches,
              s.shared_parts, s.part_meshes_split, s.part_triangles_shared);
  std::printf("ground truth: %zu %s; the stage keeps %zu meshes: %zu groups split into more than one mesh "
              "(%zu extra meshes), %zu meshes holding more than one design (%s)\n",
              groups.size(), options.merge_materials ? "part designs" : "(design, material) pairs", s.unique_meshes_after,
              split, extra, mixed,
              options.stretch_segments ? "with --stretch, segments of one section and other lengths share a mesh by design; "
                                         "their deviation is in the measured column"
                                       : "wrong maps");
  if (!diagnose) return 0;
  // Each split group: its two most used meshes against each other (in the input's frames).
  std::map<int32_t, int32_t> original_mesh;  // output mesh -> an input mesh of a component using it
  std::printf("\n| design (material) | triangles | aligned | discovery judgement | Eq. 3 after alignment | deviation (mm) |\n"
              "|---|---:|---|---|---:|---:|\n");
  for (const auto& [key, meshes] : groups) {
    if (meshes.size() < 2) continue;
    std::vector<std::pair<size_t, int32_t>> by_use;
    for (auto [m, n] : meshes) by_use.push_back({n, m});
    std::sort(by_use.rbegin(), by_use.rend());
    // Find an input component of each output mesh: the output keeps component order.
    auto inputMesh = [&](int32_t out_mesh) -> const Mesh& {
      for (size_t c = 0; c < model.components.size(); ++c)
        if (model.components[c].mesh == out_mesh) return before.meshes[size_t(before.components[c].mesh)];
      return before.meshes[0];
    };
    const Component* example = nullptr;
    for (const Component& c : model.components)
      if (c.mesh == by_use[0].second) example = &c;
    std::string label = std::to_string(key.first) + " " + (example ? example->type_name : std::string()) +
                        (key.second.empty() ? "" : " (" + std::to_string(key.second[0]) + ")");
    diagnosePair(inputMesh(by_use[0].second), inputMesh(by_use[1].second), options, label);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "figure10") == 0) return figure10();
  if (argc >= 2 && std::strcmp(argv[1], "models") == 0) return models(argc - 2, argv + 2);
  if (argc >= 2 && std::strcmp(argv[1], "count") == 0) return count(argc - 2, argv + 2);
  if (argc >= 2 && std::strcmp(argv[1], "orientation") == 0) return orientation(argc - 2, argv + 2);
  if (argc >= 2 && std::strcmp(argv[1], "generated") == 0) return generated(argc - 2, argv + 2);
  std::fprintf(stderr,
               "usage: bench_instance figure10 | models [stage options] [--webifc webifc.json] file... | count file... |\n"
               "       generated [--preset checkin|station] [--seed N] [--scale F] [stage options] [--diagnose]\n"
               "stage options: --mode paper|full --similarity D --tolerance M --threads N --merge-materials --no-share-geometry --no-verify\n"
               "               --vertex-similarity --max-comparisons N --stretch --share-parts\n");
  return 2;
}
