// Small geometric helpers on primitives shared by the stages: face normals and areas,
// area-weighted vertex normals. Double precision inside, float at the boundary.
#pragma once

#include <array>
#include <vector>

#include "pipeline/model.h"

namespace mepack {

using Vec3 = std::array<double, 3>;

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double length(const Vec3& a);
Vec3 normalized(const Vec3& a);  // returns (0,0,0) for a zero vector

inline Vec3 vertexPosition(const Primitive& p, size_t v) {
  return {p.positions[v * 3], p.positions[v * 3 + 1], p.positions[v * 3 + 2]};
}

// Un-normalized normal of triangle t (length = twice its area).
Vec3 triangleCross(const Primitive& p, size_t t);
double triangleArea(const Primitive& p, size_t t);
double surfaceArea(const Primitive& p);

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// Unit normal per triangle ((0,0,0) for degenerate triangles).
std::vector<Vec3> faceNormals(const Primitive& p);

// Vertex normals as the area-weighted average of adjacent face normals (the paper's Eq. 1 input).
std::vector<Vec3> areaWeightedVertexNormals(const Primitive& p);

// Sum of the areas of the triangles adjacent to each vertex (the paper's Eq. 2 weights A_i).
std::vector<double> vertexAdjacentAreas(const Primitive& p);

}  // namespace mepack
