// Closest point on a triangle (Ericson, Real-Time Collision Detection, 5.1.5), inline so that the
// k-d tree's search loop can inline it (the call was a fifth of the instancing stage's time at
// station scale) while mesh_geometry.cpp's closestPointOnTriangle stays the one shared definition.
#pragma once

#include <cmath>

#include "pipeline/mesh_geometry.h"

namespace mepack {
namespace detail {

inline Vec3 closestPointOnTriangleInline(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  Vec3 bp = sub(p, b);
  double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    double v = d1 / (d1 - d3);
    return add(a, scale(ab, v));
  }
  Vec3 cp = sub(p, c);
  double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    double w = d2 / (d2 - d6);
    return add(a, scale(ac, w));
  }
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return add(b, scale(sub(c, b), w));
  }
  double denom = va + vb + vc;
  if (!(std::fabs(denom) > 0)) return a;  // degenerate triangle: a corner is as good as any
  double v = vb / denom, w = vc / denom;
  return add(a, add(scale(ab, v), scale(ac, w)));
}

}  // namespace detail
}  // namespace mepack
