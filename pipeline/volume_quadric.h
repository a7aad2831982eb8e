// Quadrics for edge-collapse simplification: the paper's volume error (section 4.2.3, Eq. 4)
// and Garland-Heckbert's plane quadric, with the optimal collapse position of Eq. 7.
//
// A plane p = (a, b, c, d) with a^2 + b^2 + c^2 = 1 has p^T v = signed distance of the point
// v = (x, y, z, 1). Garland and Heckbert ("Surface Simplification Using Quadric Error Metrics",
// SIGGRAPH 1997) sum p p^T over planes: v^T Q v is a sum of squared distances. The paper weights
// each plane by S_p^2 / 9, S_p the triangle's area: S_p (p^T v) / 3 is the volume of the pyramid
// with apex v over the triangle, so v^T Q v is a sum of squared volumes (Eq. 4).
#pragma once

#include <array>

#include "pipeline/mesh_geometry.h"

namespace mepack {

// Symmetric 4x4 matrix stored as its upper triangle: a11 a12 a13 a14 a22 a23 a24 a33 a34 a44.
struct Quadric {
  std::array<double, 10> q{};

  Quadric& operator+=(const Quadric& o) {
    for (int i = 0; i < 10; ++i) q[i] += o.q[i];
    return *this;
  }
  Quadric scaled(double s) const {
    Quadric r = *this;
    for (double& x : r.q) x *= s;
    return r;
  }
  // Sum of the plane weights (the trace of the 3x3 block, since each normal has unit length).
  double weight() const { return q[0] + q[4] + q[7]; }
  // v^T Q v for v = (x, y, z, 1).
  double evaluate(const Vec3& v) const;
};

// w * p p^T for the plane through `point` with unit `normal`.
Quadric planeQuadric(const Vec3& normal, const Vec3& point, double weight);

// The paper's Eq. 4 term of one triangle: (S_p^2 / 9) p p^T. Zero for a degenerate triangle.
Quadric volumeQuadric(const Vec3& a, const Vec3& b, const Vec3& c);

// Garland-Heckbert's area-weighted plane quadric of one triangle: S_p p p^T.
Quadric areaPlaneQuadric(const Vec3& a, const Vec3& b, const Vec3& c);

// The collapse position for edge (v1, v2) under quadric q (Eq. 7): the minimiser of v^T Q v
// when the upper-left 3x3 block is invertible (well conditioned) and the minimiser lies near the
// edge; otherwise the best point along the segment v1-v2 (a 1D quadratic), or the midpoint when
// that is flat too. Endpoints win ties, so flat regions keep original vertex positions.
struct OptimalPosition {
  Vec3 position;
  double error = 0;
  bool from_inverse = false;  // true when Eq. 7 gave the position
};
OptimalPosition optimalPosition(const Quadric& q, const Vec3& v1, const Vec3& v2);

// The best point on segment v1-v2 only (for collapses constrained to a feature line).
OptimalPosition bestOnSegment(const Quadric& q, const Vec3& v1, const Vec3& v2);

}  // namespace mepack
