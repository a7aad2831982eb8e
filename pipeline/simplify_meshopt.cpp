#include "pipeline/simplify_meshopt.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <meshoptimizer.h>

#include "compare/surface_distance.h"

namespace mepack {

double denseMeshDeviation(const Mesh& a, const Mesh& b, size_t min_samples, size_t max_samples) {
  SurfaceDistanceOptions o;
  o.samples = std::clamp<size_t>(4 * std::max(a.triangleCount(), b.triangleCount()), min_samples, max_samples);
  o.include_vertices = true;
  SurfaceDistance d = surfaceDistance(soupFromMesh(a), soupFromMesh(b), o);
  if (!d.valid) return a.triangleCount() == 0 && b.triangleCount() == 0 ? 0.0 : std::numeric_limits<double>::infinity();
  return d.hausdorff;
}

namespace {

// One primitive at an absolute error (its units); unused vertices dropped, their order kept.
Primitive simplifyPrimitive(const Primitive& src, double absolute_error, bool lock_border) {
  const size_t vertex_count = src.vertexCount();
  if (src.indices.size() < 3 || vertex_count == 0) return src;
  const float scale = meshopt_simplifyScale(src.positions.data(), vertex_count, sizeof(float) * 3);
  if (!(scale > 0)) return src;
  std::vector<unsigned int> out(src.indices.size());
  const unsigned int flags = lock_border ? meshopt_SimplifyLockBorder : 0;
  out.resize(meshopt_simplify(out.data(), src.indices.data(), src.indices.size(), src.positions.data(), vertex_count,
                              sizeof(float) * 3, 0, float(absolute_error / scale), flags, nullptr));
  Primitive p;
  p.material = src.material;
  std::vector<uint32_t> remap(vertex_count, UINT32_MAX);
  for (unsigned int v : out) remap[v] = 0;
  uint32_t next = 0;
  for (size_t v = 0; v < vertex_count; ++v) {
    if (remap[v] == UINT32_MAX) continue;
    remap[v] = next++;
    p.positions.insert(p.positions.end(), src.positions.begin() + v * 3, src.positions.begin() + v * 3 + 3);
    if (!src.normals.empty()) p.normals.insert(p.normals.end(), src.normals.begin() + v * 3, src.normals.begin() + v * 3 + 3);
    if (!src.uvs.empty()) p.uvs.insert(p.uvs.end(), src.uvs.begin() + v * 2, src.uvs.begin() + v * 2 + 2);
    if (!src.colors.empty()) p.colors.insert(p.colors.end(), src.colors.begin() + v * 4, src.colors.begin() + v * 4 + 4);
  }
  p.indices.reserve(out.size());
  for (unsigned int v : out) p.indices.push_back(remap[v]);
  return p;
}

}  // namespace

MeshoptCandidate meshoptCandidate(const Mesh& mesh, const Mesh& reference, double tolerance, const MeshoptCandidateOptions& options) {
  MeshoptCandidate best;
  if (!(tolerance > 0) || mesh.triangleCount() == 0) return best;
  const double bound = tolerance * options.margin;
  const bool lock_border = mesh.primitives.size() > 1;
  double target = bound;
  for (int attempt = 0; attempt < std::max(1, options.attempts); ++attempt) {
    Mesh candidate;
    candidate.name = mesh.name;
    for (const Primitive& p : mesh.primitives) candidate.primitives.push_back(simplifyPrimitive(p, target, lock_border));
    best.attempts = attempt + 1;
    if (candidate.triangleCount() >= mesh.triangleCount()) break;  // nothing gained; lower targets gain less
    const double deviation = denseMeshDeviation(reference, candidate, options.min_samples, options.max_samples);
    if (deviation <= bound) {
      best.valid = true;
      best.mesh = std::move(candidate);
      best.deviation = deviation;
      break;
    }
    // Over the bound: meshopt's quadric error underestimated the distance; aim lower by the
    // overshoot (at least 30 % lower).
    target *= std::min(0.7, bound / deviation);
  }
  return best;
}

}  // namespace mepack
