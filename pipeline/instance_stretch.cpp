#include "pipeline/instance_stretch.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "pipeline/rigid_alignment.h"
#include "pipeline/similarity.h"

namespace mepack {

namespace {

// Points of `points` with t (along the axis) within eps of `plane`, projected onto (u, w).
std::vector<std::array<double, 2>> sectionAt(const std::vector<Vec3>& points, const std::vector<double>& t, double plane,
                                             double eps, const Vec3& u, const Vec3& w) {
  std::vector<std::array<double, 2>> out;
  for (size_t i = 0; i < points.size(); ++i)
    if (std::fabs(t[i] - plane) <= eps) out.push_back({dot(points[i], u), dot(points[i], w)});
  // Split vertices (one per patch at a hard edge) are the same point: keep one.
  std::sort(out.begin(), out.end());
  std::vector<std::array<double, 2>> unique;
  for (const auto& p : out) {
    bool seen = false;
    for (size_t k = unique.size(); k-- > 0 && !seen;) {
      if (p[0] - unique[k][0] > eps) break;
      seen = std::fabs(p[1] - unique[k][1]) <= eps;
    }
    if (!seen) unique.push_back(p);
  }
  return unique;
}

// Every point of a within eps of a point of b and the other way (sections of a few hundred
// points at most: quadratic is fine).
bool sameSection(const std::vector<std::array<double, 2>>& a, const std::vector<std::array<double, 2>>& b, double eps) {
  auto covered = [eps](const std::vector<std::array<double, 2>>& from, const std::vector<std::array<double, 2>>& to) {
    for (const auto& p : from) {
      bool hit = false;
      for (const auto& q : to)
        if (std::fabs(p[0] - q[0]) <= eps && std::fabs(p[1] - q[1]) <= eps) {
          hit = true;
          break;
        }
      if (!hit) return false;
    }
    return true;
  };
  return covered(a, b) && covered(b, a);
}

bool tryAxis(const std::vector<Vec3>& points, const Vec3& d, double eps, int max_planes, SegmentAxis& out) {
  std::vector<double> t(points.size());
  for (size_t i = 0; i < points.size(); ++i) t[i] = dot(points[i], d);
  std::vector<double> sorted = t;
  std::sort(sorted.begin(), sorted.end());
  const double lo = sorted.front(), hi = sorted.back();
  if (!(hi - lo > 4 * eps)) return false;
  int planes = 1;
  for (size_t i = 1; i < sorted.size(); ++i)
    if (sorted[i] - sorted[i - 1] > eps && ++planes > max_planes) return false;
  // An orthonormal basis of the section plane.
  Vec3 helper = std::fabs(d[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 u = normalized(cross(d, helper));
  Vec3 w = cross(d, u);
  std::vector<std::array<double, 2>> start = sectionAt(points, t, lo, eps, u, w);
  std::vector<std::array<double, 2>> end = sectionAt(points, t, hi, eps, u, w);
  constexpr size_t kMaxSectionPoints = 4096;
  if (start.size() < 3 || start.size() != end.size() || start.size() > kMaxSectionPoints) return false;
  if (!sameSection(start, end, 2 * eps)) return false;
  // Section features: principal second moments about the centroid and the largest radius.
  double cu = 0, cw = 0;
  for (const auto& p : start) cu += p[0], cw += p[1];
  cu /= double(start.size());
  cw /= double(start.size());
  double suu = 0, sww = 0, suw = 0, rmax = 0;
  for (const auto& p : start) {
    double a = p[0] - cu, b = p[1] - cw;
    suu += a * a, sww += b * b, suw += a * b;
    rmax = std::max(rmax, std::sqrt(a * a + b * b));
  }
  suu /= double(start.size());
  sww /= double(start.size());
  suw /= double(start.size());
  double mean = 0.5 * (suu + sww), diff = std::sqrt(0.25 * (suu - sww) * (suu - sww) + suw * suw);
  out.found = true;
  out.direction = d;
  out.start = lo;
  out.end = hi;
  out.section = {std::sqrt(std::max(0.0, mean + diff)), std::sqrt(std::max(0.0, mean - diff)), rmax};
  return true;
}

}  // namespace

SegmentAxis findSegmentAxis(const Mesh& mesh, double epsilon, int max_planes) {
  std::vector<Vec3> points;
  for (const Primitive& p : mesh.primitives)
    for (size_t v = 0; v < p.vertexCount(); ++v) points.push_back(vertexPosition(p, v));
  if (points.size() < 6) return {};
  const double eps = epsilon > 0 ? epsilon : 1e-9;
  for (int k = 0; k < 3; ++k) {
    Vec3 d = {0, 0, 0};
    d[size_t(k)] = 1;
    SegmentAxis a;
    if (tryAxis(points, d, eps, max_planes, a)) {
      a.local_axis = k;
      return a;
    }
  }
  // A segment whose vertices carry a rotation (baked in by the exporter): its axis is a
  // principal axis of the surface (for an extrusion, the products of inertia with the axis vanish).
  SurfaceMoments moments = surfaceMoments(sampleMeshSurface(mesh, kIdentityTransform, eps));
  for (const Vec3& axis : moments.axes) {
    Vec3 d = normalized(axis);
    if (length(d) == 0) continue;
    SegmentAxis a;
    if (tryAxis(points, d, eps, max_planes, a)) return a;
  }
  return {};
}

Transform stretchAlongAxis(int axis, double origin, double factor) {
  Transform t = kIdentityTransform;
  if (axis < 0 || axis > 2) return t;
  t[size_t(axis) * 4 + size_t(axis)] = factor;
  t[12 + size_t(axis)] = origin * (1 - factor);
  return t;
}

Mesh transformedMesh(const Mesh& mesh, const Transform& transform) {
  Mesh out = mesh;
  Transform inverse;
  const bool invertible = invert(transform, inverse);
  for (Primitive& p : out.primitives) {
    for (size_t v = 0; v < p.vertexCount(); ++v) {
      Vec3 q = transformPoint(transform, vertexPosition(p, v));
      for (size_t k = 0; k < 3; ++k) p.positions[v * 3 + k] = float(q[k]);
    }
    if (p.normals.size() != p.positions.size()) continue;
    for (size_t v = 0; v + 2 < p.normals.size(); v += 3) {
      Vec3 n = {p.normals[v], p.normals[v + 1], p.normals[v + 2]};
      // Inverse transpose: row r of the inverse's linear part (column-major: inverse[c * 4 + r]).
      Vec3 m = n;
      if (invertible)
        for (size_t c = 0; c < 3; ++c) m[c] = inverse[c * 4 + 0] * n[0] + inverse[c * 4 + 1] * n[1] + inverse[c * 4 + 2] * n[2];
      m = normalized(m);
      for (size_t k = 0; k < 3; ++k) p.normals[v + k] = float(m[k]);
    }
  }
  return out;
}

}  // namespace mepack
