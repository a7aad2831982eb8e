// Benchmark of the similarity mapping (docs/similarity.md).
//
//   bench_instance figure10
//     The paper's Figure 10a/10b on generated shapes (assets/generator/shapes.h): an elbow against
//     itself simplified to about 31% and 10% of its vertices (meshopt_simplify from meshoptimizer
//     0.18), and against an equal tee, a concentric reducer and a straight tube of similar size.
//     Prints our Eq. 3 values beside the paper's.
//   bench_instance models [--mode paper|full] [--similarity D] [--tolerance M] file...
//     Runs the stage on each model (any format formats/model_io.h reads) and prints components,
//     unique meshes, stored triangles and vertices, geometry bytes before/after, time, peak
//     memory and the largest verified deviation, one row per model.
//   bench_instance count file...
//     Unique meshes, stored and drawn triangles and nodes of a glTF (to count a peer's output).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "assets/generator/shapes.h"
#include "formats/model_io.h"
#include "pipeline/instance.h"
#include "pipeline/similarity.h"
#include "pipeline/weld.h"

using namespace mepack;

namespace {

double peakMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;  // Linux: kilobytes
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
    const Mesh* mesh;
    const char* paper_vertices;
    const char* paper_similarity;
  };
  const Row rows[] = {{"10a", &elbow, "456", "1.0"},          {"10a", &mid, "142", "0.984"},
                      {"10a", &low, "47", "0.905"},           {"10b", &tee, "-", "0.833 (best other)"},
                      {"10b", &reducer, "-", "< 0.833"},      {"10b", &tube, "-", "< 0.833"}};
  std::printf("# bench_instance figure10 (w1 = %.1f, w2 = %.1f; simplification: meshopt_simplify, meshoptimizer %d)\n",
              so.w1, so.w2, MESHOPTIMIZER_VERSION);
  std::printf("| figure | mesh against the elbow | vertices | paper vertices | similarity (Eq. 3) | paper |\n");
  std::printf("|---|---|---:|---:|---:|---|\n");
  for (const Row& r : rows) {
    SimilarityResult s = meshSimilarity(elbow, *r.mesh, so);
    std::string name = r.mesh == &elbow ? "elbow (itself)" : r.mesh == &mid ? "elbow simplified (~31%)"
                                                           : r.mesh == &low ? "elbow simplified (~10%)"
                                                                            : r.mesh->name;
    std::printf("| %s | %s | %zu | %s | %.3f | %s |\n", r.figure, name.c_str(), weldedVertexCount(*r.mesh),
                r.paper_vertices, s.similarity, r.paper_similarity);
  }
  return 0;
}

int models(int argc, char** argv) {
  InstanceOptions options;
  std::vector<std::string> files;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--mode" && i + 1 < argc) {
      if (!parseInstanceMode(argv[++i], &options.mode)) return 2;
    } else if (a == "--similarity" && i + 1 < argc) {
      options.similarity_threshold = std::atof(argv[++i]);
    } else if (a == "--tolerance" && i + 1 < argc) {
      options.tolerance = std::atof(argv[++i]);
    } else if (a == "--threads" && i + 1 < argc) {
      options.threads = std::atoi(argv[++i]);
    } else {
      files.push_back(a);
    }
  }
  std::printf("# bench_instance models --mode %s --similarity %g --tolerance %g\n", instanceModeName(options.mode),
              options.similarity_threshold, options.tolerance);
  std::printf("| model | components | unique meshes before -> after (ratio) | stored triangles before -> after (ratio) | "
              "geometry bytes before -> after | exact / similar / rotated | max deviation (m) | read s | stage s | peak MB |\n");
  std::printf("|---|---:|---|---|---|---|---:|---:|---:|---:|\n");
  for (const std::string& f : files) {
    auto t0 = std::chrono::steady_clock::now();
    Result<Model> read = readModel(f);
    if (!read.ok()) {
      std::fprintf(stderr, "bench_instance: %s\n", read.error().c_str());
      continue;
    }
    double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Model model = read.take();
    InstanceStats s = instanceComponents(model, options);
    std::string name = f.substr(f.find_last_of('/') + 1);
    std::printf("| %s | %zu | %zu -> %zu (%.3f) | %zu -> %zu (%.3f) | %zu -> %zu | %zu / %zu / %zu | %.2g | %.2f | %.2f | %.0f |\n",
                name.c_str(), s.components, s.unique_meshes_before, s.unique_meshes_after,
                s.unique_meshes_before ? double(s.unique_meshes_after) / s.unique_meshes_before : 1.0,
                s.stored_triangles_before, s.stored_triangles_after,
                s.stored_triangles_before ? double(s.stored_triangles_after) / s.stored_triangles_before : 1.0,
                s.bytes_before, s.bytes_after, s.exact_matches, s.similar_matches, s.rotated_matches, s.max_deviation,
                read_s, s.seconds, peakMegabytes());
    std::fflush(stdout);
  }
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

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "figure10") == 0) return figure10();
  if (argc >= 2 && std::strcmp(argv[1], "models") == 0) return models(argc - 2, argv + 2);
  if (argc >= 2 && std::strcmp(argv[1], "count") == 0) return count(argc - 2, argv + 2);
  std::fprintf(stderr, "usage: bench_instance figure10 | models [--mode paper|full] [--similarity D] [--tolerance M] file... | count file...\n");
  return 2;
}
