#include "pipeline/mesh_geometry.h"

#include "pipeline/closest_point_on_triangle.h"

#include <cmath>

namespace mepack {

double length(const Vec3& a) { return std::sqrt(dot(a, a)); }

Vec3 normalized(const Vec3& a) {
  double l = length(a);
  return l > 0 ? scale(a, 1.0 / l) : Vec3{0, 0, 0};
}

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  return detail::closestPointOnTriangleInline(p, a, b, c);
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
