#include "pipeline/error_budget_quantization.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>

#include "pipeline/instance.h"
#include "pipeline/instance_geometry.h"
#include "pipeline/parallel.h"

namespace mepack {

namespace {

// Meshes with a primitive whose geometry another mesh has too: the writer stores such a
// primitive once at the smallest tolerance of its meshes, which this step would have to measure
// for all of them together. They keep their bound-based tolerance.
std::vector<char> meshesSharingGeometry(const Model& model) {
  std::map<uint64_t, std::vector<std::pair<size_t, size_t>>> by_hash;  // -> (mesh, primitive)
  for (size_t m = 0; m < model.meshes.size(); ++m)
    for (size_t p = 0; p < model.meshes[m].primitives.size(); ++p)
      by_hash[geometryHash(model.meshes[m].primitives[p])].emplace_back(m, p);
  std::vector<char> shared(model.meshes.size(), 0);
  for (const auto& [hash, uses] : by_hash)
    for (size_t i = 0; i < uses.size(); ++i)
      for (size_t j = 0; j < uses.size(); ++j) {
        if (uses[i].first == uses[j].first) continue;
        const Primitive& a = model.meshes[uses[i].first].primitives[uses[i].second];
        const Primitive& b = model.meshes[uses[j].first].primitives[uses[j].second];
        if (a.positions == b.positions && a.indices == b.indices) shared[uses[i].first] = 1;
      }
  return shared;
}

// The largest deviation of `mesh` decoded at `tolerance`, over every grid the encoder may pick for
// each primitive, from `input` (mesh units). A mesh of several primitives is decoded with all of
// them on the same candidate grid index, and each combination is measured.
double decodedDeviation(const Mesh& mesh, const Mesh& input, double tolerance, const QuantizationMeasureOptions& options,
                        const ErrorBudgetOptions& budget) {
  MeshStreamOptions stream = options.stream;
  stream.position_tolerance = tolerance;
  stream.made_normals = NormalOptions{NormalMethod::Keep};  // positions alone decide the grid
  std::vector<std::vector<Primitive>> grids;  // per primitive: its decoded candidates
  size_t combinations = 1;
  for (const Primitive& p : mesh.primitives) {
    Primitive positions_only;
    positions_only.positions = p.positions;
    positions_only.indices = p.indices;
    if (positions_only.indices.empty() || positions_only.vertexCount() == 0) continue;
    grids.push_back(decodedOnEveryGrid(positions_only, stream));
    if (grids.back().empty()) return std::numeric_limits<double>::infinity();
    combinations *= grids.back().size();
    if (combinations > 8) return std::numeric_limits<double>::infinity();  // too many to measure: not widened
  }
  double worst = 0;
  for (size_t combination = 0; combination < combinations; ++combination) {
    Mesh decoded;
    size_t rest = combination;
    for (const std::vector<Primitive>& candidates : grids) {
      decoded.primitives.push_back(candidates[rest % candidates.size()]);
      rest /= candidates.size();
    }
    worst = std::max(worst, meshDeviation(input, decoded, budget));
  }
  return worst;
}

}  // namespace

QuantizationMeasureStats widenQuantizationByMeasurement(const Model& model, const std::vector<Mesh>& stage_input,
                                                        const ErrorBudgetSplit& split,
                                                        const std::vector<double>& component_deviation,
                                                        const ErrorBudgetOptions& budget,
                                                        const QuantizationMeasureOptions& options,
                                                        std::vector<double>& tolerance) {
  QuantizationMeasureStats stats;
  const size_t count = model.meshes.size();
  stats.mesh_deviation.assign(count, -1.0);
  if (!split.enabled || options.stream.position_bits > 0 || tolerance.size() != count || stage_input.size() != count)
    return stats;
  // What the budget leaves each mesh's surface after weld, translation and the instance deviation
  // of every component drawing it, in mesh units (the components' stretch divided out).
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> allowed(count, inf);
  for (size_t i = 0; i < model.components.size(); ++i) {
    const Component& c = model.components[i];
    if (c.mesh < 0 || size_t(c.mesh) >= count) continue;
    double stretch = maxStretch(c.transform);
    if (!(stretch > 0) || !std::isfinite(stretch)) stretch = 1.0;
    const double instance = i < component_deviation.size() ? component_deviation[i] : 0.0;
    allowed[size_t(c.mesh)] =
        std::min(allowed[size_t(c.mesh)], (split.budget - split.weld - split.translation - instance) / stretch);
  }
  const std::vector<char> shared = meshesSharingGeometry(model);
  std::vector<double> widened = tolerance;
  std::vector<char> measured(count, 0);
  parallelFor(count, resolveThreadCount(options.threads), [&](size_t m) {
    if (shared[m] || !(allowed[m] < inf) || !(allowed[m] > 0) || !(tolerance[m] > 0)) return;
    if (model.meshes[m].triangleCount() == 0) return;
    measured[m] = 1;
    auto fits = [&](double factor) {
      const double deviation = decodedDeviation(model.meshes[m], stage_input[m], tolerance[m] * factor, options, budget);
      if (!(deviation <= options.margin * allowed[m])) return false;
      widened[m] = tolerance[m] * factor;
      stats.mesh_deviation[m] = deviation;
      return true;
    };
    double failed = 0;  // the last factor that did not fit
    for (double factor : options.factors) {
      if (!(factor > 1)) continue;
      if (!fits(factor)) {
        failed = factor;
        continue;
      }
      // Between the first factor that fits and the one before it, which did not; fits() keeps
      // the last probe that fitted.
      double fitting = factor;
      for (int step = 0; step < options.refine_steps && failed > 0; ++step) {
        const double middle = 0.5 * (fitting + failed);
        if (fits(middle)) fitting = middle;
        else failed = middle;
      }
      return;
    }
  });
  for (size_t m = 0; m < count; ++m) {
    stats.meshes_measured += measured[m] ? 1 : 0;
    stats.meshes_shared += shared[m] ? 1 : 0;
    if (stats.mesh_deviation[m] >= 0) {
      ++stats.meshes_widened;
      stats.largest_deviation = std::max(stats.largest_deviation, stats.mesh_deviation[m]);
    }
  }
  tolerance = std::move(widened);
  return stats;
}

}  // namespace mepack
