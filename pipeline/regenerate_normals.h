// Normal regeneration for display: smooth curved surfaces, keep hard edges hard.
//
// This is the paper's section 4.3.2 (Figures 8 and 9): after simplification and compression a
// mesh's normals are rebuilt from its triangles. For every vertex position the triangles around
// it (its "fan") are grouped into clusters of similar normals; each cluster gets one vertex whose
// normal is the angle-weighted average of its triangles' normals (Thürmer and Wüthrich, the
// paper's reference [51]). A vertex inside a smooth surface gets one cluster, a vertex on the
// meeting line of several surfaces gets one per surface.
//
// Three ways to cluster a fan, one file each:
//   kmeans  (normals_kmeans.cpp)  the paper's method: k-means with k growing from 1 until the
//                                 largest angle between two normals in any cluster is below beta.
//   onepass (normals_onepass.cpp) beyond the paper (its stated future work): complete-linkage
//                                 agglomerative clustering, one pass, no search over k.
//   crease  (normals_crease.cpp)  the common crease-angle smoothing of modelling tools: triangles
//                                 around a vertex join across shared edges that bend less than beta.
// and two that do not cluster: flat (one normal per triangle, the faceted look) and keep.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/mesh_geometry.h"
#include "pipeline/model.h"
#include "pipeline/normals_component_type.h"

namespace mepack {

enum class NormalMethod : uint8_t { Keep, Flat, KMeans, OnePass, Crease };

// "keep", "flat", "kmeans", "onepass", "crease".
const char* normalMethodName(NormalMethod method);
// Parses a name as written by normalMethodName; returns false for anything else.
bool parseNormalMethod(const std::string& name, NormalMethod& method);

struct NormalOptions {
  NormalMethod method = NormalMethod::KMeans;
  // The paper's beta, degrees (0..180): kmeans and onepass put two triangle normals in one cluster
  // only if they are less than beta apart; crease joins two neighbours whose normals differ by less.
  double angle_degrees = 60.0;
  // The paper's first step: leave a mesh alone when its triangles already describe it well, either
  // because it is mostly planar or because its curves have enough triangles (see below).
  bool skip_accurate_meshes = true;
  // Mostly planar: at most this share (0..1) of the interior edges bends by an angle in
  // (flat_edge_degrees, beta); the others are flat or sharp, which face normals show exactly.
  double curved_edge_share = 0.05;
  double flat_edge_degrees = 1.0;
  // Enough triangles: every curved edge bends by less than this (degrees), so facets do not show.
  double dense_edge_degrees = 2.5;
  // The paper judges "according to the component type" too (pipeline/normals_component_type.h):
  // a mesh of curved components (pipes, elbows, valves, ...) is never "mostly planar" while it
  // has any curved edge (only "enough triangles" skips it); a mesh of planar components (walls,
  // slabs, plates, ...) is mostly planar up to this larger share of curved edges.
  bool use_component_type = true;
  double planar_type_curved_edge_share = 0.25;
  // Positions closer than this on every axis are one vertex position (metres; pipeline/weld.h).
  float weld_epsilon = 1e-5f;
  int max_kmeans_iterations = 32;  // Lloyd iterations per k
  int threads = 0;                 // 0: all hardware threads
};

struct NormalStats {
  size_t primitives = 0;           // primitives seen
  size_t regenerated = 0;          // primitives whose normals were rebuilt by clustering or flat
  size_t kept_planar = 0;          // skipped by the paper's first step: mostly planar
  size_t kept_dense = 0;           // skipped: enough triangles for their curves
  size_t typed_curved = 0;         // primitives judged as curved by their components' type
  size_t typed_planar = 0;         // primitives judged as planar by their components' type
  size_t vertices_before = 0;      // over all primitives
  size_t vertices_after = 0;
  size_t positions = 0;            // welded vertex positions in regenerated primitives
  size_t split_positions = 0;      // positions that got more than one normal
  size_t clusters = 0;             // clusters over all positions (= normals made)
  size_t kmeans_rounds = 0;        // k values tried in total (kmeans only)
  int max_clusters_at_position = 0;
};

// Rebuilds the normals of every primitive of every mesh (levels of detail included); vertices are
// split once per cluster and re-indexed, uvs and colours carried along. Parallel over meshes and
// deterministic for any thread count. Method Keep changes nothing.
NormalStats regenerateNormals(Model& model, const NormalOptions& options = {});

// Building blocks, exposed for the tests and the benchmark.

// The triangles around one vertex position.
struct Fan {
  std::vector<Vec3> normals;                  // unit face normal of each triangle
  std::vector<double> weights;                // the triangle's interior angle at the vertex, radians
  std::vector<std::array<uint32_t, 2>> others;  // welded ids of the triangle's other two corners
};

struct FanClusterStats {
  size_t kmeans_rounds = 0;
  // Operations done (dot products and comparisons, counted the same in C++ and JavaScript); the
  // stream decoder (formats/mesh_stream_codec_clustered_normals.h) bounds its total.
  uint64_t work = 0;
};

// Working vectors of the clusterings. A caller that clusters many fans (the pipeline, the stream
// decoder) keeps one and passes it on, so that a fan allocates nothing once the vectors have
// grown; without one, each call uses its own. The results do not depend on it.
struct FanScratch {
  std::vector<Vec3> points, centres, sums;
  std::vector<double> weights, nearest, cluster_weight, similarity;
  std::vector<int> point_of, point_labels, renumber, head, tail, next;
  std::vector<char> alive;
  std::vector<uint32_t> parent;
  std::vector<std::pair<uint32_t, uint32_t>> spokes;
};

// Each labels fan triangle i with a cluster labels[i] in [0, count) and returns count (>= 1 for a
// non-empty fan). Labels are numbered in order of first appearance. beta in radians.
// These wrap the cosine forms below with cos_beta = std::cos(beta).
int clusterFanKMeans(const Fan& fan, double beta, int max_iterations, std::vector<int>& labels,
                     FanClusterStats& stats);
int clusterFanOnePass(const Fan& fan, double beta, std::vector<int>& labels);
int clusterFanCrease(const Fan& fan, double beta, std::vector<int>& labels);

// The same clusterings with every angle test written as a dot product against cos_beta ("less
// than beta apart" is dot > cos_beta): only +, -, *, / and sqrt, in a fixed order, so that the
// JavaScript decoder (formats/js/mepack_decoder.js) gives the same labels bit for bit. The
// pipeline and the stream decoder (formats/mesh_stream_codec_clustered_normals.h) both call these.
// K-means fans with more than kMaxKMeansDirections distinct directions, and one-pass fans with more
// than kMaxCompleteLinkageDirections, use the greedy leader clustering (clusterFanLeaderCos), which
// keeps the work per fan bounded (quadratic instead of cubic or worse).
constexpr size_t kMaxKMeansDirections = 64;
constexpr size_t kMaxCompleteLinkageDirections = 256;
// Two fan normals with a dot product above this are one direction (1e-5 rad: float noise between
// coplanar triangles); cos(1e-5) = 1 - 5e-11.
constexpr double kSameDirectionCos = 0.99999999995;
int clusterFanKMeansCos(const Fan& fan, double cos_beta, int max_iterations, std::vector<int>& labels,
                        FanClusterStats& stats, FanScratch* scratch = nullptr);
int clusterFanOnePassCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats,
                         FanScratch* scratch = nullptr);
int clusterFanCreaseCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats,
                        FanScratch* scratch = nullptr);
// Greedy leader clustering of the distinct directions: each joins the first cluster whose every
// member it is within beta of (dot > cos_beta), else opens a new cluster.
int clusterFanLeaderCos(const Fan& fan, double cos_beta, std::vector<int>& labels, FanClusterStats& stats,
                        FanScratch* scratch = nullptr);
// Dispatch: KMeans, OnePass, Crease; Flat is OnePass (the caller passes the flat cosine).
int clusterFanCos(NormalMethod method, const Fan& fan, double cos_beta, int max_iterations, std::vector<int>& labels,
                  FanClusterStats& stats, FanScratch* scratch = nullptr);

// The normal of each cluster (appended to `normals`, count of them): the normalised sum of
// weight * normal over its members in fan order (multiplied by 1 / length), or, where opposite
// normals cancel, the heaviest member's normal (first of equal weights). Returns the cluster with
// the largest summed weight (first of equal ones), which takes the position's degenerate corners.
int fanClusterNormals(const Fan& fan, const std::vector<int>& labels, int count, std::vector<Vec3>& normals,
                      FanScratch* scratch = nullptr);

// The cosine the Flat method clusters with (0.1 degrees: coplanar triangles still share a vertex).
double flatClusterCos();

// Does `method` with `options` (angle, iterations, weld), applied to p's positions and triangles
// without the skip step, give p's normals within max_degrees at every corner of a non-degenerate
// triangle? The encoder asks this to learn whether a primitive's normals are the pipeline's
// (formats/mesh_stream_codec.h, MeshStreamOptions::made_normals).
bool normalsMadeBy(const Primitive& p, NormalMethod method, const NormalOptions& options, double max_degrees);

// Largest angle (radians) between two normals that share a label; 0 when no two do.
double largestClusterAngle(const std::vector<Vec3>& normals, const std::vector<int>& labels);

// Angle between two unit vectors, radians, robust near 0 and pi.
double angleBetween(const Vec3& a, const Vec3& b);

}  // namespace mepack
