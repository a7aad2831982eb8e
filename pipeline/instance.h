// The instancing stage: find components whose geometry is the same or nearly the same up to a
// rigid motion, store each geometry once and let the components reference it through their
// transforms (glTF node instancing). The paper's section 4.1 "mapping-based model expression".
//
// Steps (each one an option):
//  1. source sharing is kept: a mesh already referenced by several components is one unit;
//  2. exact duplicates: units whose welded, canonicalized geometry hashes alike are translated
//     copies (pipeline/shape_signature.h), verified and merged without any similarity work;
//  3. buckets: the remaining units are grouped by component type (the paper's discovery
//     judgement, step 1), materials, and a rotation-invariant shape signature;
//  4. within a bucket, units are compared against class representatives: in `paper` mode by the
//     paper's algorithm (translation by AABB centres, discovery judgement, Eq. 1-3 >= delta); in
//     `full` mode after a rigid alignment (24 axis rotations, else principal axes + ICP), then
//     the discovery judgement and Eq. 1-3 on the aligned meshes;
//  5. verification: every accepted match is rebuilt from the representative and the transform,
//     and its deviation from the original is measured both ways (vertices and triangle centres of
//     each against the other's surface, a sampled symmetric Hausdorff distance) in world units;
//     above `tolerance` the match is rejected;
//  6. representative: the member already shared by the most components in the source, else the
//     most central member (closest to the class mean of the shape signatures);
//  7. mapping: each component stays a node with its own metadata; a matched one points at the
//     representative's mesh with transform = original transform x (representative -> member).
//     With share_geometry, units of different materials are matched too, and a member whose
//     materials differ from the representative's points at a "material variant": a mesh with
//     the representative's geometry and the member's materials (one per representative and
//     material combination). The glTF writer stores such geometry once
//     (pipeline/instance_geometry.h); the stats count it once.
//
// Buckets run in parallel (pipeline/parallel.h); the result does not depend on the thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/model.h"
#include "pipeline/rigid_alignment.h"
#include "pipeline/shape_signature.h"
#include "pipeline/similarity.h"

namespace mepack {

enum class InstanceMode {
  Paper,  // translation only, as the paper (Figure 2): faithful, misses rotated copies
  Full,   // rigid motions: 24 axis-aligned rotations, principal axes + ICP for arbitrary angles
};

struct InstanceOptions {
  bool enabled = true;                 // read by the optimize pipeline (pipeline/pipeline.cpp)
  InstanceMode mode = InstanceMode::Full;
  double similarity_threshold = 0.95;  // delta: Eq. 3 must reach this (the paper: 0.95; 0.99 on the check-in island)
  SimilarityOptions similarity;        // Eq. 1 weights, discovery judgement thresholds
  RigidAlignmentOptions alignment;     // full mode only
  // Full mode: Eq. 1 may pair a vertex with the closest point of the other surface as well as
  // with its vertices (SimilarityOptions::surface_correspondence), so that a copy tessellated
  // with other segment counts is not rejected by Eq. 3 when its surface coincides; paper mode
  // keeps the paper's vertex pairs (unless similarity.surface_correspondence is set).
  bool surface_similarity = true;
  ShapeSignatureOptions signature;
  bool exact_duplicates = true;        // hash fast path before any similarity
  double hash_quantum = 1e-5;          // metres: grid of the exact-duplicate hash
  bool bucket_by_signature = true;     // false: every pair of a type is compared, as the paper (quadratic)
  bool compare_types = true;           // discovery judgement step 1: only components of one IFC class map
  bool merge_materials = false;        // true: meshes of different materials may map onto each other (members take the representative's materials)
  // Meshes of different materials are matched by geometry and share it (material variants, see
  // step 7 above); each component keeps its materials. Ignored when merge_materials.
  bool share_geometry = true;
  // Beyond the paper's rigid mapping (pipeline/instance_stretch.h): straight segments (pipes,
  // ducts, cable trays: prisms in their own frame) that differ only in length map onto the
  // longest of them through a transform with a scale along the segment axis, each match verified
  // within the tolerance like every other. Off: rigid motions only, as the paper.
  bool stretch_segments = false;
  // Beyond the paper (pipeline/instance_parts.h): after the mapping, a part (a connected piece of
  // a primitive) that recurs at the same place in several meshes, as the clamp ring of hangers
  // whose rods differ, becomes a primitive of its own with the same vertices in each, which the
  // glTF writer stores once. Components keep their nodes and meshes.
  bool share_parts = false;
  bool verify = true;                  // rebuild and measure every accepted match
  double tolerance = 0.001;            // metres (world): largest accepted deviation of a rebuilt instance
  // Verification of face orientation: the largest fraction of a member's surface area whose
  // faces may point against the rebuilt representative's nearest faces. An inside-out copy
  // (reversed winding) lies on the same surface, so the distance test alone accepts it, and the
  // rebuilt instance would show the representative's orientation. 1 disables the test.
  double orientation_tolerance = 0.01;
  size_t max_comparisons = 8;          // representatives a unit is compared with before it becomes one
  size_t report_classes = 100;         // rows of the per-class table kept in the stats (largest savings first)
  int threads = 0;                     // 0: hardware concurrency
  std::function<void(double)> progress;  // fraction 0..1, called on the calling thread; may be empty
};

// One class of the result: a representative mesh and everything that now references it.
struct InstanceClass {
  std::string name;             // the representative mesh's name
  int32_t mesh = -1;            // index of the representative in the output model
  size_t meshes = 0;            // source meshes merged into this one (including itself)
  size_t components = 0;        // components referencing it now
  size_t triangles = 0;         // triangles of the representative
  size_t triangles_saved = 0;   // stored triangles removed by the merge
  size_t exact = 0;             // members merged by the exact-duplicate hash
  size_t similar = 0;           // members merged by similarity (Eq. 3 >= delta)
  size_t rotated = 0;           // members whose alignment includes a rotation
  size_t material_variants = 0; // meshes of other materials that share the representative's geometry
  size_t stretched = 0;         // members placed with a scale along the segment axis (stretch_segments)
  double min_similarity = 1.0;  // smallest Eq. 3 value among the similarity matches
  double max_deviation = 0;     // metres, world: largest verified deviation in the class
};

struct InstanceStats {
  size_t components = 0;
  size_t components_with_geometry = 0;
  size_t unique_meshes_before = 0;      // distinct meshes referenced by components (glTF meshes)
  size_t unique_meshes_after = 0;
  // Distinct geometry sets among those meshes (meshes that differ only in material count once):
  // what is stored (pipeline/instance_geometry.h). Before: measured by content (what sharing
  // could store); after, without share_geometry: the unique meshes (each is stored).
  size_t unique_geometries_before = 0;
  size_t unique_geometries_after = 0;
  size_t material_variants = 0;         // meshes after the stage that share another mesh's geometry
  // Stored triangles, vertices and raw geometry bytes (pipeline/model.h byteBreakdown without
  // properties). Before: each mesh of the input once, as read. After: each distinct geometry
  // once, as the writer stores it (pipeline/instance_geometry.h measureGeometrySharing); each
  // mesh once without share_geometry.
  size_t stored_triangles_before = 0;
  size_t stored_triangles_after = 0;
  size_t stored_vertices_before = 0;
  size_t stored_vertices_after = 0;
  size_t bytes_before = 0;
  size_t bytes_after = 0;
  size_t source_shared_components = 0;  // components that already shared a mesh in the source
  size_t exact_matches = 0;             // meshes merged by the exact-duplicate hash
  size_t similar_matches = 0;           // meshes merged after the similarity comparison
  size_t rotated_matches = 0;           // ... of which with a rotation
  size_t stretched_matches = 0;         // ... of which with a scale along a segment axis (stretch_segments)
  // share_parts: meshes rebuilt with shared primitives, parts stored once, copies replaced, and
  // the triangles those copies no longer store.
  size_t part_meshes_split = 0, shared_parts = 0, part_copies = 0, part_triangles_shared = 0;
  size_t rejected_by_similarity = 0;    // comparisons below delta or failing the discovery judgement
  size_t rejected_by_verification = 0;  // candidates (exact or similar) whose rebuilt geometry deviated too much (or faced the other way)
  size_t rejected_by_orientation = 0;   // ... of which similar pairs within the distance tolerance whose faces point the other way
  size_t buckets = 0;
  size_t comparisons = 0;               // representative/unit pairs compared
  double max_deviation = 0;             // metres, world: largest verified deviation of any accepted match
  double seconds = 0;
  size_t classes_total = 0;             // classes with more than one component
  std::vector<InstanceClass> classes;   // the report_classes largest savings, descending
  // Per component (index into model.components): the verified deviation of the geometry it now
  // references from its own (metres, world; 0 when it kept its mesh). Read by the error budget
  // (pipeline/error_budget.h); not part of the JSON stats.
  std::vector<double> component_deviation;
};

// Runs the stage on the model in place.
InstanceStats instanceComponents(Model& model, const InstanceOptions& options = {});

// Largest distance, both ways, between `member` and `representative` placed by `alignment`
// (representative coordinates -> member coordinates), in member coordinates: vertices and
// triangle centres of each against the other's surface. Primitives are compared pairwise in
// order (counts must match, else infinity). Stops early once the value exceeds stop_above.
// When the two primitives have the same triangles and a finite stop_above, the largest
// displacement of corresponding vertices may be returned instead: an upper bound of the
// deviation, and only when it is at most stop_above (so "<= stop_above" answers stay exact).
double symmetricDeviation(const Mesh& representative, const Transform& alignment, const Mesh& member,
                          double stop_above = std::numeric_limits<double>::infinity());

// The fraction (0..1) of the member's triangle area whose faces point against the surface of
// `representative` placed by `alignment`: a member triangle is flipped when the nearest
// triangle of the placed representative facing the same way (positive dot product of the face
// normals) is farther from its centre than the nearest triangle of any orientation plus
// `slack` (member units). About 0 for a copy, about 1 for an inside-out copy (reversed
// winding); coincident faces of both orientations (double-sided sheets) count as agreeing.
// Primitives are compared pairwise in order (counts must match, else 1).
double flippedAreaFraction(const Mesh& representative, const Transform& alignment, const Mesh& member, double slack = 0.0);

// One comparison as the stage makes it: the representative aligned onto the member (full mode:
// rigid alignment; paper mode: AABB centres), the discovery judgement, Eq. 1-3 against delta, and
// the verification in world units (`stretch`: the largest stretch of the member's component
// transforms). `diagnose` carries on past a failed gate and measures the deviation unbounded
// (for benchmarks); otherwise the deviation is only measured for a similar pair and only up to
// the tolerance.
struct PairComparison {
  bool aligned = false;       // an alignment was found (always in paper mode)
  bool judged = false;        // passed the discovery judgement
  bool similar = false;       // ... and Eq. 3 >= delta
  bool accepted = false;      // ... and verified within the tolerance (when options.verify)
  bool beyond_tolerance = false;  // full mode with verification: no alignment within the tolerance (RMS)
  bool flipped = false;       // within the distance tolerance but the faces point the other way (orientation_tolerance)
  double flipped_area = 0;    // flippedAreaFraction of the pair (measured for similar pairs within the tolerance)
  double similarity = 0;      // Eq. 3 on the aligned pair
  double deviation = std::numeric_limits<double>::infinity();  // metres, world
  Transform alignment = kIdentityTransform;  // representative coordinates -> member coordinates
};
PairComparison compareForInstancing(const Mesh& representative, const Mesh& member, const InstanceOptions& options,
                                    double stretch = 1.0, bool diagnose = false);

// "paper" / "full" (the CLI's --instance-mode words).
const char* instanceModeName(InstanceMode mode);
bool parseInstanceMode(const std::string& text, InstanceMode* mode);

// The stats as the JSON report's "stats" object of the instance stage (pipeline/pipeline.cpp).
nlohmann::json instanceStatsJson(const InstanceStats& stats);

// The largest factor by which `t` stretches a length (the spectral norm of its linear part).
double maxStretch(const Transform& t);

}  // namespace mepack
