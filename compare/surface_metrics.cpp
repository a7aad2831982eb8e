#include "compare/surface_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_set>

#include "pipeline/parallel.h"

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

#ifndef MEPACK_HAVE_SURFACE_DISTANCE
struct ReferenceSurface::Impl {};
ReferenceSurface::ReferenceSurface(const Primitive&, const SurfaceMeasureOptions&) {}
ReferenceSurface::~ReferenceSurface() = default;
SurfaceMeasure ReferenceSurface::measure(const Primitive&) const {
  SurfaceMeasure m;
  m.note = "compare/surface_distance.h not in this build";
  return m;
}
#else

namespace {

Vec3 barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 v0 = sub(b, a), v1 = sub(c, a), v2 = sub(p, a);
  double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1), d20 = dot(v2, v0), d21 = dot(v2, v1);
  double den = d00 * d11 - d01 * d01;
  if (std::fabs(den) < 1e-300) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
  double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1 - v - w, v, w};
}

Vec3 interpolatedNormal(const Primitive& p, const TriangleSoup& soup, uint32_t triangle, const Vec3& point) {
  const Vec3* c = &soup.corners[size_t(triangle) * 3];
  Vec3 bary = barycentric(point, c[0], c[1], c[2]);
  Vec3 n{0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    uint32_t v = p.indices[size_t(triangle) * 3 + k];
    n = add(n, scale({p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]}, bary[k]));
  }
  return normalized(n);
}

Vec3 faceNormal(const TriangleSoup& soup, uint32_t t) {
  const Vec3* c = &soup.corners[size_t(t) * 3];
  return normalized(cross(sub(c[1], c[0]), sub(c[2], c[0])));
}

// NaN when either direction is undefined (a degenerate triangle, or computed vertex normals that
// cancel where a double-sided surface shares its vertices): such points are left out of the
// normal statistics instead of counting as 90 degrees.
double angleDeg(const Vec3& a, const Vec3& b) {
  if (!(dot(a, a) > 0.5) || !(dot(b, b) > 0.5)) return NAN;
  return std::acos(std::clamp(dot(a, b), -1.0, 1.0)) * 180.0 / M_PI;
}

// The angle between `own` (a sample's normal) and the other surface's normal at its nearest
// point `nearest`; where several points of the other surface are about as near (within `slack`
// of the nearest distance: the far side of a thin wall, a coincident back face of double-sided
// IFC geometry, overlapping parts), the smallest of their angles. Without this matching every
// model's maximum read 180 degrees.
template <class NormalAt>
double matchedAngle(const Vec3& own, const TriangleBvh& other, const Vec3& point, const TriangleBvh::Hit& nearest, double slack,
                    NormalAt normal_at) {
  double best = angleDeg(own, normal_at(nearest));
  if (best == 0 || !(dot(own, own) > 0.5)) return best;
  other.forEachWithin(point, nearest.distance + slack, [&](const TriangleBvh::Hit& near) {
    double a = angleDeg(own, normal_at(near));
    if (!std::isnan(a) && !(a >= best)) best = a;  // also replaces a NaN best
  });
  return best;
}

struct AngleStats {
  double mean = NAN, p99 = NAN, max = NAN;
};

// Over the defined (non-NaN) angles.
AngleStats angleStats(const std::vector<const std::vector<double>*>& lists) {
  std::vector<double> all;
  for (const auto* v : lists)
    for (double a : *v)
      if (!std::isnan(a)) all.push_back(a);
  AngleStats s;
  if (all.empty()) return s;
  double sum = 0;
  for (double a : all) sum += a;
  s.mean = sum / double(all.size());
  std::sort(all.begin(), all.end());
  s.max = all.back();
  s.p99 = all[std::min(all.size() - 1, size_t(double(all.size()) * 0.99))];
  return s;
}

// Distinct vertex positions of a primitive, at most `cap` of them (deterministic stride).
std::vector<Vec3> distinctVertices(const Primitive& p, size_t cap) {
  struct Hash {
    size_t operator()(const std::array<float, 3>& v) const {
      uint32_t h[3];
      std::memcpy(h, v.data(), 12);
      return size_t(h[0]) * 73856093u ^ size_t(h[1]) * 19349663u ^ size_t(h[2]) * 83492791u;
    }
  };
  std::unordered_set<std::array<float, 3>, Hash> seen;
  std::vector<Vec3> out;
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    std::array<float, 3> key = {p.positions[v * 3], p.positions[v * 3 + 1], p.positions[v * 3 + 2]};
    if (seen.insert(key).second) out.push_back({key[0], key[1], key[2]});
  }
  if (out.size() > cap && cap > 0) {
    std::vector<Vec3> strided;
    double step = double(out.size()) / double(cap);
    for (size_t i = 0; i < cap; ++i) strided.push_back(out[size_t(double(i) * step)]);
    out.swap(strided);
  }
  return out;
}

struct SidePoints {
  std::vector<SurfacePointSample> area;  // area-uniform samples (with their triangle)
  std::vector<Vec3> vertices;       // distinct vertex positions
};

SidePoints sidePoints(const Primitive& p, const TriangleSoup& soup, const SurfaceMeasureOptions& o) {
  SidePoints s;
  s.area = sampleSurface(soup, o.samples, false);
  s.vertices = distinctVertices(p, o.max_vertices);
  return s;
}

}  // namespace

struct ReferenceSurface::Impl {
  SurfaceMeasureOptions options;
  Primitive primitive;
  TriangleSoup soup;
  std::unique_ptr<TriangleBvh> bvh;
  SidePoints points;
  double diagonal = 0;
  bool has_normals = false;
};

ReferenceSurface::ReferenceSurface(const Primitive& reference, const SurfaceMeasureOptions& options) : impl_(new Impl) {
  impl_->options = options;
  impl_->primitive = reference;
  impl_->has_normals = reference.normals.size() == reference.positions.size();
  impl_->soup = soupFromPrimitive(reference);
  if (impl_->soup.triangleCount() == 0) return;
  impl_->bvh = std::make_unique<TriangleBvh>(impl_->soup);
  impl_->points = sidePoints(reference, impl_->soup, options);
  Bounds b = computeBounds(reference);
  double dx = b.max[0] - b.min[0], dy = b.max[1] - b.min[1], dz = b.max[2] - b.min[2];
  impl_->diagonal = std::sqrt(dx * dx + dy * dy + dz * dz);
}

ReferenceSurface::~ReferenceSurface() = default;

SurfaceMeasure ReferenceSurface::measure(const Primitive& candidate) const {
  SurfaceMeasure m;
  const Impl& ref = *impl_;
  TriangleSoup cand = soupFromPrimitive(candidate);
  if (!ref.bvh || cand.triangleCount() == 0) {
    m.note = cand.triangleCount() == 0 ? "output has no triangles" : "baseline has no triangles";
    return m;
  }
  TriangleBvh cand_bvh(cand);
  if (cand_bvh.empty()) {
    m.note = "output has no triangles";
    return m;
  }
  SidePoints cp = sidePoints(candidate, cand, ref.options);
  if (cp.area.empty() || ref.points.area.empty()) {
    m.note = "a surface has no area";
    return m;
  }
  unsigned threads = resolveThreadCount(int(ref.options.threads));
  const double slack = ref.options.normal_match_slack_m;
  // Reference -> candidate.
  std::vector<double> ra(ref.points.area.size()), rv(ref.points.vertices.size()), rfn(ref.points.area.size());
  parallelFor(ra.size(), threads, [&](size_t i) {
    TriangleBvh::Hit h = cand_bvh.closest(ref.points.area[i].point);
    ra[i] = h.distance;
    rfn[i] = matchedAngle(faceNormal(ref.soup, ref.points.area[i].triangle), cand_bvh, ref.points.area[i].point, h, slack,
                          [&](const TriangleBvh::Hit& x) { return faceNormal(cand, x.triangle); });
  });
  parallelFor(rv.size(), threads, [&](size_t i) { rv[i] = cand_bvh.closest(ref.points.vertices[i]).distance; });
  // Candidate -> reference, with the normal comparison at the same closest points.
  bool normals = ref.has_normals && candidate.normals.size() == candidate.positions.size();
  std::vector<double> ca(cp.area.size()), cv(cp.vertices.size()), cfn(cp.area.size()), cn(cp.area.size(), 0);
  parallelFor(ca.size(), threads, [&](size_t i) {
    const SurfacePointSample& s = cp.area[i];
    TriangleBvh::Hit h = ref.bvh->closest(s.point);
    ca[i] = h.distance;
    cfn[i] = matchedAngle(faceNormal(cand, s.triangle), *ref.bvh, s.point, h, slack,
                          [&](const TriangleBvh::Hit& x) { return faceNormal(ref.soup, x.triangle); });
    if (normals)
      cn[i] = matchedAngle(interpolatedNormal(candidate, cand, s.triangle, s.point), *ref.bvh, s.point, h, slack,
                           [&](const TriangleBvh::Hit& x) { return interpolatedNormal(ref.primitive, ref.soup, x.triangle, x.point); });
  });
  parallelFor(cv.size(), threads, [&](size_t i) { cv[i] = ref.bvh->closest(cp.vertices[i]).distance; });

  double hmax = 0, sq = 0;
  for (const auto* v : {&ra, &rv, &ca, &cv})
    for (double d : *v) hmax = std::max(hmax, d);
  for (double d : ra) sq += d * d;
  for (double d : ca) sq += d * d;
  m.measured = true;
  m.hausdorff_m = hmax;
  m.rms_m = std::sqrt(sq / double(ra.size() + ca.size()));
  m.diagonal_m = ref.diagonal;
  m.hausdorff_relative = ref.diagonal > 0 ? hmax / ref.diagonal : 0;
  m.rms_relative = ref.diagonal > 0 ? m.rms_m / ref.diagonal : 0;
  AngleStats faces = angleStats({&rfn, &cfn});
  m.face_normal_mean_deg = faces.mean;
  m.face_normal_max_deg = faces.max;
  if (normals) {
    AngleStats shading = angleStats({&cn});
    m.normal_mean_deg = shading.mean;
    m.normal_max_deg = shading.max;
    m.normal_p99_deg = shading.p99;
  } else {
    m.normal_mean_deg = m.normal_max_deg = m.normal_p99_deg = NAN;
  }
  return m;
}
#endif

}  // namespace mepack::compare
