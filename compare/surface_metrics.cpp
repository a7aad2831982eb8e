#include "compare/surface_metrics.h"

#include <algorithm>
#include <cmath>

#if __has_include("compare/surface_distance.h")
#include "compare/surface_distance.h"
#define MEPACK_HAVE_SURFACE_DISTANCE 1
#endif

namespace mepack::compare {

bool surfaceMetricsAvailable() {
#ifdef MEPACK_HAVE_SURFACE_DISTANCE
  return true;
#else
  return false;
#endif
}

#ifdef MEPACK_HAVE_SURFACE_DISTANCE
namespace {

// Barycentric coordinates of p (on or near triangle abc).
Vec3 barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 v0 = sub(b, a), v1 = sub(c, a), v2 = sub(p, a);
  double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1), d20 = dot(v2, v0), d21 = dot(v2, v1);
  double den = d00 * d11 - d01 * d01;
  if (std::fabs(den) < 1e-300) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
  double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1 - v - w, v, w};
}

Vec3 interpolatedNormal(const Primitive& p, uint32_t triangle, const Vec3& bary) {
  Vec3 n{0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    uint32_t v = p.indices[size_t(triangle) * 3 + k];
    n = add(n, scale({p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]}, bary[k]));
  }
  return normalized(n);
}

}  // namespace
#endif

SurfaceMeasure measureSurface(const Primitive& reference, const Primitive& candidate, const SurfaceMeasureOptions& options) {
  SurfaceMeasure m;
#ifndef MEPACK_HAVE_SURFACE_DISTANCE
  (void)reference;
  (void)candidate;
  (void)options;
  m.note = "compare/surface_distance.h not in this build";
  return m;
#else
  TriangleSoup ref = soupFromPrimitive(reference);
  TriangleSoup cand = soupFromPrimitive(candidate);
  if (ref.triangleCount() == 0 || cand.triangleCount() == 0) {
    m.note = cand.triangleCount() == 0 ? "output has no triangles" : "baseline has no triangles";
    return m;
  }
  SurfaceDistanceOptions so;
  so.samples = options.samples;
  SurfaceDistance d = surfaceDistance(ref, cand, so);
  if (!d.valid) {
    m.note = "a surface has no area";
    return m;
  }
  m.measured = true;
  m.hausdorff_m = d.hausdorff;
  m.rms_m = d.rms;
  m.hausdorff_relative = d.hausdorff_relative;
  m.rms_relative = d.rms_relative;
  m.diagonal_m = d.diagonal;
  m.face_normal_mean_deg = d.normal_deviation_mean_degrees;
  m.face_normal_max_deg = d.normal_deviation_max_degrees;
  // Vertex normals: candidate samples against the closest reference point.
  if (reference.normals.size() == reference.positions.size() && candidate.normals.size() == candidate.positions.size()) {
    TriangleBvh bvh(ref);
    std::vector<SurfaceSample> samples = sampleSurface(cand, options.normal_samples, false);
    std::vector<double> angles;
    angles.reserve(samples.size());
    for (const SurfaceSample& s : samples) {
      const Vec3* c = &cand.corners[size_t(s.triangle) * 3];
      Vec3 nc = interpolatedNormal(candidate, s.triangle, barycentric(s.point, c[0], c[1], c[2]));
      TriangleBvh::Hit hit = bvh.closest(s.point);
      if (hit.distance < 0) continue;
      const Vec3* r = &ref.corners[size_t(hit.triangle) * 3];
      Vec3 nr = interpolatedNormal(reference, hit.triangle, barycentric(hit.point, r[0], r[1], r[2]));
      if (length(nc) == 0 || length(nr) == 0) continue;
      angles.push_back(std::acos(std::clamp(dot(nc, nr), -1.0, 1.0)) * 180.0 / M_PI);
    }
    if (!angles.empty()) {
      double sum = 0;
      for (double a : angles) sum += a;
      m.normal_mean_deg = sum / double(angles.size());
      std::sort(angles.begin(), angles.end());
      m.normal_max_deg = angles.back();
      m.normal_p99_deg = angles[std::min(angles.size() - 1, size_t(double(angles.size()) * 0.99))];
    }
  }
  return m;
#endif
}

}  // namespace mepack::compare
