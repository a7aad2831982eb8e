#include "pipeline/error_budget.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>

#include "compare/surface_distance.h"
#include "pipeline/error_budget_levels.h"
#include "pipeline/instance.h"
#include "pipeline/parallel.h"
#include "pipeline/simplify_meshopt.h"

namespace mepack {

ErrorBudgetSplit splitErrorBudget(const ErrorBudgetOptions& options, double weld_epsilon) {
  ErrorBudgetSplit s;
  if (!(options.max_error > 0)) return s;
  s.enabled = true;
  s.budget = options.max_error;
  // Weld joins positions within epsilon on every axis (transitively, but the chains of real
  // models are one step long): a welded vertex moves at most the cell diagonal.
  s.weld = std::max(0.0, weld_epsilon) * std::sqrt(3.0);
  // The node translations' share comes off the top like weld: it moves whole components.
  s.translation = std::min(std::max(0.0, options.translation_share) * s.budget, std::max(0.0, s.budget - s.weld));
  const double after_weld = std::max(0.0, s.budget - s.weld - s.translation);
  s.quantization = options.quantization > 0 ? options.quantization : std::max(0.0, options.quantization_share) * s.budget;
  s.quantization = std::min(s.quantization, after_weld);
  s.simplify_max = after_weld - s.quantization;
  const double floor = std::min(std::max(0.0, options.simplify_floor_share) * s.budget, s.simplify_max);
  s.instance_tolerance = options.instance_tolerance > 0 ? options.instance_tolerance : s.simplify_max - floor;
  s.simplify_floor = std::max(0.0, s.simplify_max - s.instance_tolerance);
  return s;
}

double simplificationShare(const ErrorBudgetSplit& split, const ErrorBudgetOptions& options, double instance_deviation) {
  double share = split.simplify_max - std::max(0.0, instance_deviation);
  if (options.simplify_cap > 0) share = std::min(share, options.simplify_cap);
  return std::max(0.0, share);
}

namespace {

bool sameGeometry(const Mesh& a, const Mesh& b) {
  if (a.primitives.size() != b.primitives.size()) return false;
  for (size_t i = 0; i < a.primitives.size(); ++i)
    if (a.primitives[i].positions != b.primitives[i].positions || a.primitives[i].indices != b.primitives[i].indices)
      return false;
  return true;
}

uint64_t geometryHash(const Mesh& mesh) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the bytes of positions and indices
  auto add = [&h](const void* data, size_t bytes) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  for (const Primitive& p : mesh.primitives) {
    add(p.positions.data(), p.positions.size() * sizeof(float));
    add(p.indices.data(), p.indices.size() * sizeof(uint32_t));
    const uint64_t sizes[2] = {p.positions.size(), p.indices.size()};
    add(sizes, sizeof sizes);
  }
  return h;
}

}  // namespace

void equalizeSharesOfEqualGeometry(const Model& model, std::vector<double>& share) {
  // Groups by hash, each group split into classes of exactly equal geometry (hash collisions).
  std::map<uint64_t, std::vector<std::vector<size_t>>> groups;
  for (size_t m = 0; m < model.meshes.size() && m < share.size(); ++m) {
    auto& classes = groups[geometryHash(model.meshes[m])];
    bool placed = false;
    for (auto& cls : classes)
      if (sameGeometry(model.meshes[cls.front()], model.meshes[m])) {
        cls.push_back(m);
        placed = true;
        break;
      }
    if (!placed) classes.push_back({m});
  }
  for (auto& [hash, classes] : groups)
    for (const auto& cls : classes) {
      if (cls.size() < 2) continue;
      double smallest = share[cls.front()];
      for (size_t m : cls) smallest = std::min(smallest, share[m]);
      for (size_t m : cls) share[m] = smallest;
    }
}

std::vector<double> meshWorldScale(const Model& model) {
  std::vector<double> scale(model.meshes.size(), 0.0);
  for (const Component& c : model.components)
    if (c.mesh >= 0 && size_t(c.mesh) < scale.size()) scale[size_t(c.mesh)] = std::max(scale[size_t(c.mesh)], maxStretch(c.transform));
  for (double& s : scale)
    if (!(s > 0) || !std::isfinite(s)) s = 1.0;
  return scale;
}

std::vector<double> meshInstanceDeviation(const Model& model, const std::vector<double>& component_deviation) {
  std::vector<double> deviation(model.meshes.size(), 0.0);
  for (size_t i = 0; i < model.components.size() && i < component_deviation.size(); ++i) {
    const Component& c = model.components[i];
    if (c.mesh >= 0 && size_t(c.mesh) < deviation.size())
      deviation[size_t(c.mesh)] = std::max(deviation[size_t(c.mesh)], component_deviation[i]);
  }
  return deviation;
}

namespace {

double boundsDiagonal(const Mesh& mesh) {
  Bounds b = computeBounds(mesh);
  if (b.empty) return 0;
  double dx = b.max[0] - b.min[0], dy = b.max[1] - b.min[1], dz = b.max[2] - b.min[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace

double meshDeviation(const Mesh& a, const Mesh& b, const ErrorBudgetOptions& options) {
  SurfaceDistanceOptions o;
  o.samples = std::clamp<size_t>(4 * std::max(a.triangleCount(), b.triangleCount()), options.min_verify_samples,
                                 options.max_verify_samples);
  o.include_vertices = true;
  SurfaceDistance d = surfaceDistance(soupFromMesh(a), soupFromMesh(b), o);
  if (!d.valid) return a.triangleCount() == 0 && b.triangleCount() == 0 ? 0.0 : std::numeric_limits<double>::infinity();
  return d.hausdorff;
}

SimplifyBudgetCheck enforceSimplificationBudget(Model& model, const std::vector<Mesh>& before,
                                                const std::vector<double>& share, const std::vector<double>& world_scale,
                                                const SimplifyOptions& simplify, const ErrorBudgetOptions& options,
                                                const ErrorBudgetSplit* split, const NormalOptions* normals) {
  SimplifyBudgetCheck check;
  const size_t count = std::min(before.size(), model.meshes.size());
  check.mesh_deviation.assign(before.size(), 0.0);
  struct Slot {
    bool measured = false, resimplified = false, reverted = false, relevelled = false;
    double deviation = 0;  // world
    size_t restored = 0;
    size_t saved = 0;  // estimated bytes saved by the level choice
  };
  std::vector<Slot> slots(count);
  parallelFor(count, resolveThreadCount(simplify.threads), [&](size_t m) {
    Mesh& out = model.meshes[m];
    const Mesh& in = before[m];
    if (out.triangleCount() == in.triangleCount() && out.vertexCount() == in.vertexCount()) return;  // untouched
    Slot& slot = slots[m];
    slot.measured = true;
    const double scale = m < world_scale.size() ? world_scale[m] : 1.0;
    const double allowed = m < share.size() ? share[m] : 0.0;
    double deviation = meshDeviation(in, out, options) * scale;
    if (deviation > allowed) {
      // The guard samples vertices, edge midpoints and centres; between them the surface can
      // stray further. Retry once with the bound tightened by the overshoot, with a margin.
      double tolerance = allowed / scale;
      if (simplify.max_error_relative > 0) tolerance = std::min(tolerance, simplify.max_error_relative * boundsDiagonal(in));
      tolerance *= 0.8 * allowed / deviation;
      MeshSimplifyResult again = simplifyMesh(in, simplify, tolerance);
      const double retry = again.mesh.triangleCount() < in.triangleCount() ? meshDeviation(in, again.mesh, options) * scale
                                                                              : std::numeric_limits<double>::infinity();
      const size_t had = out.triangleCount();
      if (!again.reverted && retry <= allowed) {
        slot.resimplified = true;
        deviation = retry;
        out = std::move(again.mesh);
      } else {
        slot.reverted = true;
        deviation = 0;
        out = in;
      }
      slot.restored = out.triangleCount() > had ? out.triangleCount() - had : 0;
    }
    slot.deviation = deviation;
    if (split == nullptr || !split->enabled || !options.choose_by_bytes || slot.reverted) return;
    // The level choice (pipeline/error_budget_levels.h). What the quantization of this mesh may
    // take after a simplification deviation d (world): the budget less weld and the worst
    // instance deviation, i.e. share + the quantization share, less d, and never below that share
    // (meshQuantizationTolerance computes the exact value later from the level kept).
    const double left = allowed + split->quantization;
    auto bytesAt = [&](const Mesh& mesh, double dev_world) {
      return estimatedGeometryBytes(mesh, std::max(split->quantization, left - dev_world) / scale, model, m, normals);
    };
    Mesh best = out;
    double best_deviation = deviation;
    const size_t stage_bytes = bytesAt(out, deviation);
    size_t best_bytes = stage_bytes;
    const EdgeCounts in_edges = countEdges(in, simplify.weld_epsilon);
    auto consider = [&](Mesh&& mesh, double dev_world) {
      if (!(dev_world <= allowed)) return;
      const size_t bytes = bytesAt(mesh, dev_world);
      if (bytes > best_bytes || (bytes == best_bytes && mesh.triangleCount() >= best.triangleCount())) return;
      EdgeCounts e = countEdges(mesh, simplify.weld_epsilon);
      if (e.boundary_edges > in_edges.boundary_edges || e.non_manifold_edges > in_edges.non_manifold_edges) return;
      best = std::move(mesh);
      best_deviation = dev_world;
      best_bytes = bytes;
    };
    consider(Mesh(in), 0.0);
    double tolerance = allowed / scale;
    if (simplify.max_error_relative > 0) tolerance = std::min(tolerance, simplify.max_error_relative * boundsDiagonal(in));
    // Candidates besides the stage's result and the input: the paper's simplifier alone at the
    // share and at half of it, and meshopt alone at the share (the stage keeps whichever of
    // those has the fewest triangles, which need not be the smallest stream).
    SimplifyOptions plain = simplify;
    plain.meshopt_candidate = false;
    for (double fraction : {1.0, 0.5}) {
      if (fraction == 1.0 && !simplify.meshopt_candidate) continue;  // the stage's result already
      MeshSimplifyResult ours = simplifyMesh(in, plain, tolerance * fraction);
      if (!ours.reverted && ours.mesh.triangleCount() < in.triangleCount()) {
        const double d = meshDeviation(in, ours.mesh, options) * scale;
        consider(std::move(ours.mesh), d);
      }
    }
    if (simplify.meshopt_candidate) {
      MeshoptCandidateOptions mo;
      mo.min_samples = options.min_verify_samples;
      mo.max_samples = options.max_verify_samples;
      MeshoptCandidate candidate = meshoptCandidate(in, in, tolerance, mo);
      if (candidate.valid) consider(std::move(candidate.mesh), candidate.deviation * scale);
    }
    if (best_bytes < stage_bytes) {
      slot.relevelled = true;
      slot.saved = stage_bytes - best_bytes;
      out = std::move(best);
      slot.deviation = best_deviation;
    }
  });
  for (size_t m = 0; m < count; ++m) {
    const Slot& slot = slots[m];
    if (!slot.measured) continue;
    ++check.meshes_measured;
    check.meshes_resimplified += slot.resimplified ? 1 : 0;
    check.meshes_reverted += slot.reverted ? 1 : 0;
    check.triangles_restored += slot.restored;
    check.meshes_relevelled += slot.relevelled ? 1 : 0;
    check.estimated_bytes_saved += slot.saved;
    check.mesh_deviation[m] = slot.deviation;
    check.largest_deviation = std::max(check.largest_deviation, slot.deviation);
    if (m < share.size() && share[m] > 0) check.largest_share_used = std::max(check.largest_share_used, slot.deviation / share[m]);
  }
  return check;
}

ComponentBound componentBound(const Model& model, const ErrorBudgetSplit& split, const std::vector<double>& component_deviation,
                              const std::vector<double>& mesh_simplify_deviation,
                              const std::vector<double>& mesh_position_tolerance,
                              const std::vector<double>* mesh_measured_deviation) {
  ComponentBound b;
  for (size_t i = 0; i < model.components.size(); ++i) {
    const Component& c = model.components[i];
    if (c.mesh < 0 || size_t(c.mesh) >= model.meshes.size()) continue;
    ++b.components;
    const double stretch = maxStretch(c.transform);
    const double instance = i < component_deviation.size() ? component_deviation[i] : 0.0;
    const double simplify =
        (size_t(c.mesh) < mesh_simplify_deviation.size() ? mesh_simplify_deviation[size_t(c.mesh)] : 0.0) * stretch;
    const double quantization =
        size_t(c.mesh) < mesh_position_tolerance.size() ? mesh_position_tolerance[size_t(c.mesh)] : 0.0;
    const double measured = mesh_measured_deviation != nullptr && size_t(c.mesh) < mesh_measured_deviation->size()
                                ? (*mesh_measured_deviation)[size_t(c.mesh)]
                                : -1.0;
    const double surface = measured >= 0 ? measured * stretch : simplify + quantization * stretch;
    const double bound = split.weld + split.translation + instance + surface;
    b.largest = std::max(b.largest, bound);
    b.largest_instance = std::max(b.largest_instance, instance);
    b.largest_simplify = std::max(b.largest_simplify, simplify);
    // A relative slack of 1e-9 for the rounding of the sums.
    if (split.enabled && bound > split.budget * (1 + 1e-9)) ++b.over_budget;
  }
  return b;
}

double encoderPositionTolerance(const Model& model, const ErrorBudgetSplit& split) {
  double stretch = 0;
  for (const Component& c : model.components)
    if (c.mesh >= 0) stretch = std::max(stretch, maxStretch(c.transform));
  if (!(stretch > 0) || !std::isfinite(stretch)) stretch = 1.0;
  return split.quantization / stretch;
}

std::vector<double> meshQuantizationTolerance(const Model& model, const ErrorBudgetSplit& split,
                                              const std::vector<double>& component_deviation,
                                              const std::vector<double>& mesh_simplify_deviation, double floor_tolerance) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> tolerance(model.meshes.size(), inf);
  for (size_t i = 0; i < model.components.size(); ++i) {
    const Component& c = model.components[i];
    if (c.mesh < 0 || size_t(c.mesh) >= tolerance.size()) continue;
    const size_t m = size_t(c.mesh);
    double stretch = maxStretch(c.transform);
    if (!(stretch > 0) || !std::isfinite(stretch)) stretch = 1.0;
    const double instance = i < component_deviation.size() ? component_deviation[i] : 0.0;
    const double simplify = (m < mesh_simplify_deviation.size() ? mesh_simplify_deviation[m] : 0.0) * stretch;
    const double left = (split.budget - split.weld - split.translation - instance - simplify) / stretch;
    tolerance[m] = std::min(tolerance[m], left);
  }
  for (double& t : tolerance)
    if (!(t >= floor_tolerance)) t = floor_tolerance;  // also the meshes nobody draws (inf stays)
  for (double& t : tolerance)
    if (t == inf) t = floor_tolerance;
  // The encoder stores a primitive shared by several meshes once: they all get its smallest value.
  std::map<uint64_t, std::vector<std::pair<size_t, size_t>>> by_hash;  // -> (mesh, primitive)
  for (size_t m = 0; m < model.meshes.size(); ++m)
    for (size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      Mesh one;
      one.primitives.push_back(model.meshes[m].primitives[p]);
      by_hash[geometryHash(one)].emplace_back(m, p);
    }
  for (int round = 0; round < 2; ++round)  // two rounds: a mesh lowered by one primitive lowers its others
    for (const auto& [hash, uses] : by_hash) {
      if (uses.size() < 2) continue;
      for (const auto& [m, p] : uses) {
        double smallest = tolerance[m];
        const Primitive& a = model.meshes[m].primitives[p];
        for (const auto& [m2, p2] : uses) {
          const Primitive& b = model.meshes[m2].primitives[p2];
          if (a.positions == b.positions && a.indices == b.indices) smallest = std::min(smallest, tolerance[m2]);
        }
        tolerance[m] = smallest;
      }
    }
  return tolerance;
}

std::vector<double> gltfMeshValues(const Model& model, const std::vector<double>& per_mesh) {
  std::vector<char> used(model.meshes.size(), 0);
  for (const Component& c : model.components) {
    if (c.mesh >= 0 && size_t(c.mesh) < used.size()) used[size_t(c.mesh)] = 1;
    for (int32_t lod : c.lod_meshes)
      if (lod >= 0 && size_t(lod) < used.size()) used[size_t(lod)] = 1;
  }
  std::vector<double> out;
  for (size_t m = 0; m < model.meshes.size(); ++m) {
    if (!used[m]) continue;
    bool written = false;
    for (const Primitive& p : model.meshes[m].primitives) written = written || (p.vertexCount() > 0 && !p.indices.empty());
    if (written) out.push_back(m < per_mesh.size() ? per_mesh[m] : 0.0);
  }
  return out;
}

nlohmann::json errorBudgetSplitJson(const ErrorBudgetSplit& split, const ErrorBudgetOptions& options) {
  return nlohmann::json{{"enabled", split.enabled},
                        {"max_error_m", split.budget},
                        {"quantization_share", options.quantization_share},
                        {"simplify_floor_share", options.simplify_floor_share},
                        {"split_m",
                         {{"weld", split.weld},
                          {"translation", split.translation},
                          {"instance_tolerance", split.instance_tolerance},
                          {"simplify_max", split.simplify_max},
                          {"simplify_floor", split.simplify_floor},
                          {"quantization", split.quantization}}}};
}

}  // namespace mepack
