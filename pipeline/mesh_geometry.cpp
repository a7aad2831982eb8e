#include "pipeline/mesh_geometry.h"

#include <cmath>

namespace mepack {

double length(const Vec3& a) { return std::sqrt(dot(a, a)); }

Vec3 normalized(const Vec3& a) {
  double l = length(a);
  return l > 0 ? scale(a, 1.0 / l) : Vec3{0, 0, 0};
}

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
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

Vec3 triangleCross(const Primitive& p, size_t t) {
  Vec3 a = vertexPosition(p, p.indices[t * 3]);
  Vec3 b = vertexPosition(p, p.indices[t * 3 + 1]);
  Vec3 c = vertexPosition(p, p.indices[t * 3 + 2]);
  return cross(sub(b, a), sub(c, a));
}

double triangleArea(const Primitive& p, size_t t) { return 0.5 * length(triangleCross(p, t)); }

double surfaceArea(const Primitive& p) {
  double area = 0;
  for (size_t t = 0; t < p.triangleCount(); ++t) area += triangleArea(p, t);
  return area;
}

std::vector<Vec3> faceNormals(const Primitive& p) {
  std::vector<Vec3> normals(p.triangleCount());
  for (size_t t = 0; t < normals.size(); ++t) normals[t] = normalized(triangleCross(p, t));
  return normals;
}

std::vector<Vec3> areaWeightedVertexNormals(const Primitive& p) {
  // The cross product's length is twice the area, so summing raw crosses weights by area.
  std::vector<Vec3> normals(p.vertexCount(), Vec3{0, 0, 0});
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    Vec3 n = triangleCross(p, t);
    for (int k = 0; k < 3; ++k) normals[p.indices[t * 3 + k]] = add(normals[p.indices[t * 3 + k]], n);
  }
  for (Vec3& n : normals) n = normalized(n);
  return normals;
}

std::vector<double> vertexAdjacentAreas(const Primitive& p) {
  std::vector<double> areas(p.vertexCount(), 0.0);
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    double a = triangleArea(p, t);
    for (int k = 0; k < 3; ++k) areas[p.indices[t * 3 + k]] += a;
  }
  return areas;
}

}  // namespace mepack
