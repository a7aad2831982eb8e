// Benchmark of normal regeneration (docs/normals.md): angular error against analytic normals and
// time, per method, on generated MEP shapes before and after simplification.
//
// The shapes come from assets/generator/shapes.h with their exact per-patch normals
// (ShapeNormals::Smooth, vertices split at hard edges, as exporters write them). Each case drops
// the normals, lets a method rebuild them, and compares every triangle corner's new normal with the
// analytic normal of the corner's original vertex (the stage keeps triangle and corner order).
// "After simplification" runs meshopt_simplify (meshoptimizer 0.18) to a share of the triangles
// first; it keeps a subset of the original vertices, so the analytic normals still apply.
//
// Usage: bench_normals [--repeat N] [--model file.glb ...]
// Real models (read with formats/model_io.h) have no analytic normals: their source normals are the
// reference, before and after simplification.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "assets/generator/shapes.h"
#include "formats/model_io.h"
#include "pipeline/regenerate_normals.h"
#include "pipeline/simplify.h"
#include "pipeline/weld.h"

using namespace mepack;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Case {
  std::string name;
  Primitive reference;           // positions, indices and reference vertex normals
  std::vector<Vec3> corner_normals;  // reference per triangle corner; from the vertices when empty
};

// A cone's apex has no normal; each triangle's limit along its own generator line is the
// reference there (the generator stores the axis at its one apex vertex).
void coneApexReference(Case& c, const Vec3& apex, double radius, double height) {
  const Primitive& p = c.reference;
  c.corner_normals.resize(p.indices.size());
  const double slant = std::hypot(radius, height);
  for (size_t corner = 0; corner < p.indices.size(); ++corner) {
    uint32_t v = p.indices[corner];
    Vec3 n{p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]};
    if (length(sub(vertexPosition(p, v), apex)) < 1e-9) {
      size_t t = corner / 3;
      Vec3 centroid = scale(add(add(vertexPosition(p, p.indices[t * 3]), vertexPosition(p, p.indices[t * 3 + 1])),
                                vertexPosition(p, p.indices[t * 3 + 2])), 1.0 / 3);
      double azimuth = std::atan2(centroid[1], centroid[0]);
      n = {height / slant * std::cos(azimuth), height / slant * std::sin(azimuth), radius / slant};
    }
    c.corner_normals[corner] = n;
  }
}

struct Method {
  std::string label;
  NormalMethod method;
  double angle;
};

// Keeps target_share of the triangles where meshopt_simplify can do so within an error of 1% of
// the mesh's extent (further would change the shape, not just its tessellation).
Case simplified(const Case& c, double target_share) {
  const Primitive& p = c.reference;
  Case result{c.name, p, {}};
  Primitive& out = result.reference;
  size_t target = size_t(double(p.indices.size()) * target_share) / 3 * 3;
  out.indices.resize(p.indices.size());
  size_t count = meshopt_simplify(out.indices.data(), p.indices.data(), p.indices.size(), p.positions.data(),
                                  p.vertexCount(), 12, std::max<size_t>(target, 3), 0.01f, 0, nullptr);
  out.indices.resize(count);
  if (!c.corner_normals.empty()) {
    // Carry per-corner references over by (vertex, nearest original corner of that vertex).
    std::vector<std::vector<std::pair<size_t, Vec3>>> by_vertex(p.vertexCount());
    for (size_t k = 0; k < p.indices.size(); ++k) by_vertex[p.indices[k]].push_back({k, c.corner_normals[k]});
    for (size_t k = 0; k < out.indices.size(); ++k) {
      size_t t = k / 3;
      Vec3 face = normalized(triangleCross(out, t));
      Vec3 best{0, 0, 0};
      double best_dot = -2;
      for (const auto& [corner, n] : by_vertex[out.indices[k]])
        if (dot(n, face) > best_dot) best_dot = dot(n, face), best = n;
      result.corner_normals.push_back(best);
    }
  }
  return result;
}

std::vector<Case> generatedCases() {
  std::vector<Case> cases;
  auto opts = [](int around, int bend = 8) {
    ShapeOptions o;
    o.segments_around = around;
    o.segments_bend = bend;
    o.normals = ShapeNormals::Smooth;
    o.sharing = VertexSharing::SplitAtHardEdges;
    return o;
  };
  cases.push_back({"pipe a=8", makePipe({}, opts(8)), {}});
  cases.push_back({"pipe a=16", makePipe({}, opts(16)), {}});
  cases.push_back({"pipe a=32", makePipe({}, opts(32)), {}});
  cases.push_back({"elbow a=12 b=6", makeElbow({}, opts(12, 6)), {}});
  cases.push_back({"elbow a=24 b=12", makeElbow({}, opts(24, 12)), {}});
  cases.push_back({"cone a=16", makeCone({}, opts(16)), {}});
  coneApexReference(cases.back(), {0, 0, 1}, 0.5, 1);
  cases.push_back({"cone a=32", makeCone({}, opts(32)), {}});
  coneApexReference(cases.back(), {0, 0, 1}, 0.5, 1);
  cases.push_back({"reducer a=16", makeReducer({}, opts(16)), {}});
  cases.push_back({"box", makeBox({0.4, 0.25, 1.0}, opts(16)), {}});
  cases.push_back({"sphere a=16", makeSphere({}, opts(16)), {}});
  cases.push_back({"sphere a=32", makeSphere({}, opts(32)), {}});
  // Composite MEP products: unions of closed parts, as IFC exporters write them.
  cases.push_back({"tee a=16", makeTee({}, opts(16)), {}});
  FlangeShape flange;
  flange.bolt_count = 8;
  cases.push_back({"flange a=24 8 bolts", makeFlange(flange, opts(24)), {}});
  cases.push_back({"gate valve a=16", makeValve({}, opts(16)), {}});
  cases.push_back({"pump a=24", makePump({}, opts(24)), {}});
  cases.push_back({"duct bend b=8", makeDuctBend({}, opts(16, 8)), {}});
  return cases;
}

struct Error {
  double weighted_sum = 0, weight = 0, max = 0;
  size_t corners = 0, over10 = 0;
  void add(double angle, double w) {
    weighted_sum += angle * w;
    weight += w;
    max = std::max(max, angle);
    ++corners;
    if (angle > 10.0) ++over10;
  }
  void merge(const Error& e) {
    weighted_sum += e.weighted_sum;
    weight += e.weight;
    max = std::max(max, e.max);
    corners += e.corners;
    over10 += e.over10;
  }
  double mean() const { return weight > 0 ? weighted_sum / weight : 0; }
};

// Area-weighted angular error (degrees) of out's corner normals against reference's vertex normals.
Error cornerError(const Case& c, const Primitive& out) {
  const Primitive& reference = c.reference;
  Error e;
  for (size_t t = 0; t < out.triangleCount(); ++t) {
    double area = triangleArea(out, t);
    for (int k = 0; k < 3; ++k) {
      uint32_t rv = reference.indices[t * 3 + k], ov = out.indices[t * 3 + k];
      Vec3 r = c.corner_normals.empty()
                   ? Vec3{reference.normals[rv * 3], reference.normals[rv * 3 + 1], reference.normals[rv * 3 + 2]}
                   : c.corner_normals[t * 3 + size_t(k)];
      Vec3 o{out.normals[ov * 3], out.normals[ov * 3 + 1], out.normals[ov * 3 + 2]};
      e.add(angleBetween(normalized(r), normalized(o)) * 180.0 / kPi, area / 3);
    }
  }
  return e;
}

Model modelOf(const std::vector<Primitive>& prims) {
  Model m;
  for (const Primitive& p : prims) {
    Mesh mesh;
    mesh.primitives.push_back(p);
    mesh.primitives.back().normals.clear();
    m.meshes.push_back(std::move(mesh));
  }
  return m;
}

// The fans of a primitive as the stage builds them (weld, face normals, corner angles).
std::vector<Fan> fansOf(const Primitive& p) {
  PositionWeld weld = weldPositionsOnly(p);
  std::vector<Vec3> faces = faceNormals(p);
  std::vector<Fan> fans(weld.unique_count);
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    if (length(faces[t]) == 0) continue;
    for (int k = 0; k < 3; ++k) {
      Fan& f = fans[weld.remap[p.indices[t * 3 + k]]];
      Vec3 a = vertexPosition(p, p.indices[t * 3 + k]);
      Vec3 u = sub(vertexPosition(p, p.indices[t * 3 + (k + 1) % 3]), a);
      Vec3 v = sub(vertexPosition(p, p.indices[t * 3 + (k + 2) % 3]), a);
      f.normals.push_back(faces[t]);
      f.weights.push_back(std::atan2(length(cross(u, v)), dot(u, v)));
      f.others.push_back({weld.remap[p.indices[t * 3 + (k + 1) % 3]], weld.remap[p.indices[t * 3 + (k + 2) % 3]]});
    }
  }
  return fans;
}

// Seconds to cluster every fan once (the method's own share of the stage's time).
double clusteringSeconds(const std::vector<std::vector<Fan>>& fans, const Method& m, int repeat, size_t copies) {
  double best = 1e30;
  std::vector<int> labels;
  FanClusterStats stats;
  const double beta = m.angle * kPi / 180.0;
  for (int r = 0; r < repeat; ++r) {
    size_t sink = 0;
    auto start = std::chrono::steady_clock::now();
    for (size_t c = 0; c < copies; ++c)
      for (const auto& mesh : fans)
        for (const Fan& f : mesh) {
          if (m.method == NormalMethod::KMeans) sink += size_t(clusterFanKMeans(f, beta, 32, labels, stats));
          else if (m.method == NormalMethod::Crease) sink += size_t(clusterFanCrease(f, beta, labels));
          else sink += size_t(clusterFanOnePass(f, m.method == NormalMethod::Flat ? 0.1 * kPi / 180 : beta, labels));
        }
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (sink == 0) s = 1e30;  // keeps the loop from being optimised away
    best = std::min(best, s);
  }
  return best / double(copies);
}

struct Run {
  Error error;
  double seconds = 0;
  double clustering_seconds = 0;
  size_t triangles = 0, vertices_out = 0;
  std::vector<Error> per_case;
};

Run runMethod(const std::vector<Case>& cases, const Method& method, int repeat) {
  std::vector<Primitive> references;
  for (const Case& c : cases) references.push_back(c.reference);
  NormalOptions options;
  options.method = method.method;
  options.angle_degrees = method.angle;
  options.skip_accurate_meshes = false;  // measure the method itself
  options.threads = 1;
  Run run;
  double best = 1e30;
  Model result;
  // Timing runs on enough copies of the set for about 50k triangles, so that it is measurable.
  size_t set_triangles = 0;
  for (const Primitive& p : references) set_triangles += p.triangleCount();
  const size_t copies = std::max<size_t>(1, 50000 / std::max<size_t>(1, set_triangles));
  std::vector<Primitive> timed;
  for (size_t c = 0; c < copies; ++c) timed.insert(timed.end(), references.begin(), references.end());
  for (int r = 0; r < repeat; ++r) {
    Model model = modelOf(timed);
    auto start = std::chrono::steady_clock::now();
    NormalStats stats = regenerateNormals(model, options);
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    best = std::min(best, s);
    run.vertices_out = stats.vertices_after / copies;
    result = std::move(model);
  }
  run.seconds = best / double(copies);
  std::vector<std::vector<Fan>> fans;
  for (const Primitive& p : references) fans.push_back(fansOf(p));
  run.clustering_seconds = clusteringSeconds(fans, method, repeat, copies);
  for (size_t i = 0; i < references.size(); ++i) {
    Error e = cornerError(cases[i], result.meshes[i].primitives[0]);
    run.per_case.push_back(e);
    run.error.merge(e);
    run.triangles += references[i].triangleCount();
  }
  return run;
}

std::vector<Method> methods() {
  return {{"flat (face normals)", NormalMethod::Flat, 60},
          {"smooth (one per position)", NormalMethod::OnePass, 180.5},
          {"kmeans b=30", NormalMethod::KMeans, 30},
          {"kmeans b=45", NormalMethod::KMeans, 45},
          {"kmeans b=60", NormalMethod::KMeans, 60},
          {"onepass b=30", NormalMethod::OnePass, 30},
          {"onepass b=45", NormalMethod::OnePass, 45},
          {"onepass b=60", NormalMethod::OnePass, 60},
          {"crease b=30", NormalMethod::Crease, 30},
          {"crease b=45", NormalMethod::Crease, 45},
          {"crease b=60", NormalMethod::Crease, 60}};
}

void printSet(const std::string& title, const std::vector<Case>& cases, int repeat, bool per_case) {
  size_t triangles = 0;
  for (const Case& c : cases) triangles += c.reference.triangleCount();
  std::printf("\n### %s (%zu meshes, %zu triangles)\n\n", title.c_str(), cases.size(), triangles);
  std::printf("| method | mean error (deg) | max error (deg) | corners > 10 deg | vertices out | stage time (ms) | stage ns/triangle | clustering ns/triangle |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<Run> runs;
  for (const Method& m : methods()) {
    Run r = runMethod(cases, m, repeat);
    const double tri = double(std::max<size_t>(1, r.triangles));
    std::printf("| %s | %.2f | %.1f | %.1f%% | %zu | %.3f | %.0f | %.0f |\n", m.label.c_str(), r.error.mean(), r.error.max,
                100.0 * double(r.error.over10) / double(std::max<size_t>(1, r.error.corners)), r.vertices_out,
                r.seconds * 1e3, r.seconds * 1e9 / tri, r.clustering_seconds * 1e9 / tri);
    runs.push_back(std::move(r));
  }
  if (!per_case) return;
  // Mean error per shape for the beta = 60 methods and the baselines.
  const std::vector<size_t> shown = {0, 1, 4, 7, 10};
  std::printf("\nMean / max error (deg) per shape:\n\n| shape | triangles |");
  for (size_t i : shown) std::printf(" %s |", methods()[i].label.c_str());
  std::printf("\n|---|---:|");
  for (size_t i = 0; i < shown.size(); ++i) std::printf("---:|");
  std::printf("\n");
  for (size_t c = 0; c < cases.size(); ++c) {
    std::printf("| %s | %zu |", cases[c].name.c_str(), cases[c].reference.triangleCount());
    for (size_t i : shown) std::printf(" %.2f / %.1f |", runs[i].per_case[c].mean(), runs[i].per_case[c].max);
    std::printf("\n");
  }
}

// The stage as the pipeline runs it (the paper's first step on, all threads) on a whole model:
// what it decided and what it cost.
void printStageOnModel(const std::string& title, const Model& model, int repeat) {
  std::printf("\n### %s: the stage with its defaults (%zu meshes, %zu triangles)\n\n", title.c_str(), model.meshes.size(),
              model.triangleCount());
  std::printf("| method | primitives regenerated / kept planar / kept dense | vertices before -> after | split positions | time (ms, all threads) |\n");
  std::printf("|---|---|---|---:|---:|\n");
  for (NormalMethod method : {NormalMethod::KMeans, NormalMethod::OnePass, NormalMethod::Crease, NormalMethod::Flat}) {
    NormalOptions options;
    options.method = method;
    double best = 1e30;
    NormalStats stats;
    for (int r = 0; r < repeat; ++r) {
      Model copy = model;
      auto start = std::chrono::steady_clock::now();
      stats = regenerateNormals(copy, options);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::printf("| %s | %zu / %zu / %zu | %zu -> %zu | %zu | %.1f |\n", normalMethodName(method), stats.regenerated,
                stats.kept_planar, stats.kept_dense, stats.vertices_before, stats.vertices_after, stats.split_positions,
                best * 1e3);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 7;
  std::vector<std::string> model_paths;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--model") && i + 1 < argc) {
      model_paths.push_back(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_normals [--repeat N] [--model file.glb ...]\n");
      return 2;
    }
  }
  std::printf("## Normal regeneration benchmark\n\ncommand: ");
  for (int i = 0; i < argc; ++i) std::printf("%s%s", i ? " " : "", argv[i]);
  std::printf("\n(one thread, best of %d runs; error = area-weighted angle between each triangle corner's\n"
              "normal and the analytic normal of its surface patch at that corner)\n",
              repeat);

  std::vector<Case> cases = generatedCases();
  printSet("Generated shapes, as tessellated", cases, repeat, true);
  for (double share : {0.5, 0.25}) {
    std::vector<Case> simple;
    for (const Case& c : cases) simple.push_back(simplified(c, share));
    char title[96];
    std::snprintf(title, sizeof title, "Generated shapes after meshopt_simplify to %.0f%% of the triangles", share * 100);
    printSet(title, simple, repeat, share == 0.25);
  }

  // Real models: their own normals are the reference.
  for (const std::string& path : model_paths) {
    Result<Model> read = readModel(path);
    if (!read.ok()) {
      std::fprintf(stderr, "bench_normals: %s\n", read.error().c_str());
      return 1;
    }
    printStageOnModel(path, read.value(), repeat);
    {
      Model simple = read.value();
      SimplifyStats ss = simplifyModel(simple);
      char title[64];
      std::snprintf(title, sizeof title, " after mepack's simplify stage (%zu -> %zu triangles)", ss.triangles_before,
                    ss.triangles_after);
      printStageOnModel(path + title, simple, repeat);
    }
    std::vector<Case> real, real_simple;
    for (const Mesh& mesh : read.value().meshes)
      for (const Primitive& p : mesh.primitives)
        if (!p.normals.empty() && p.triangleCount() > 0) {
          real.push_back({mesh.name, p, {}});
          real_simple.push_back(simplified(real.back(), 0.5));
        }
    if (real.empty()) continue;  // no source normals to compare with
    printSet(path + " (reference: its own normals)", real, repeat, false);
    printSet(path + " after meshopt_simplify to 50% (reference: its own normals)", real_simple, repeat, false);
  }
  return 0;
}
