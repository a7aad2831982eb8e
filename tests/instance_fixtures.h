// Small generated MEP shapes for the similarity and instancing tests: open tubes swept along a
// path (elbow, straight tube, reducer) and a tee made of two tubes. Kept here (not in the
// generator) so that these tests pin their own vertex counts, e.g. the paper's 456-vertex elbow.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/model.h"

namespace mepack::test {

constexpr double kPi = 3.14159265358979323846;

// Appends an open tube: rings[i] = centre c_i, axes (u_i, v_i) spanning the ring plane, radius r_i.
inline void appendTube(Primitive& p, const std::vector<std::array<double, 3>>& centres,
                       const std::vector<std::array<double, 3>>& us, const std::vector<std::array<double, 3>>& vs,
                       const std::vector<double>& radii, int around) {
  uint32_t base = uint32_t(p.vertexCount());
  for (size_t i = 0; i < centres.size(); ++i)
    for (int k = 0; k < around; ++k) {
      double a = 2 * kPi * k / around;
      for (int d = 0; d < 3; ++d)
        p.positions.push_back(float(centres[i][d] + radii[i] * (std::cos(a) * us[i][d] + std::sin(a) * vs[i][d])));
    }
  for (size_t i = 0; i + 1 < centres.size(); ++i)
    for (int k = 0; k < around; ++k) {
      uint32_t a = base + uint32_t(i * around + k), b = base + uint32_t(i * around + (k + 1) % around);
      uint32_t c = a + uint32_t(around), d = b + uint32_t(around);
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
}

// A 90-degree elbow: bend radius `bend`, pipe radius `radius`, (segments + 1) rings of `around`
// vertices. segments = 18, around = 24 gives the paper's 456 vertices.
inline Mesh elbowMesh(double radius = 0.05, double bend = 0.1, int segments = 18, int around = 24) {
  std::vector<std::array<double, 3>> c, u, v;
  std::vector<double> r;
  for (int i = 0; i <= segments; ++i) {
    double t = 0.5 * kPi * i / segments;
    c.push_back({bend * std::cos(t), bend * std::sin(t), 0});
    u.push_back({std::cos(t), std::sin(t), 0});
    v.push_back({0, 0, 1});
    r.push_back(radius);
  }
  Mesh mesh;
  mesh.name = "elbow";
  mesh.primitives.emplace_back();
  appendTube(mesh.primitives[0], c, u, v, r, around);
  return mesh;
}

// A straight tube along x from x0 to x1 with radii r0 -> r1 (a concentric reducer when they differ).
inline void appendStraight(Primitive& p, double x0, double x1, double r0, double r1, int rings, int around,
                           const std::array<double, 3>& offset = {0, 0, 0}, bool along_y = false) {
  std::vector<std::array<double, 3>> c, u, v;
  std::vector<double> r;
  for (int i = 0; i < rings; ++i) {
    double t = double(i) / (rings - 1);
    double x = x0 + (x1 - x0) * t;
    if (along_y) {
      c.push_back({offset[0], offset[1] + x, offset[2]});
      u.push_back({1, 0, 0});
      v.push_back({0, 0, 1});
    } else {
      c.push_back({offset[0] + x, offset[1], offset[2]});
      u.push_back({0, 1, 0});
      v.push_back({0, 0, 1});
    }
    r.push_back(r0 + (r1 - r0) * t);
  }
  appendTube(p, c, u, v, r, around);
}

inline Mesh tubeMesh(double length = 0.15, double radius = 0.05, int rings = 19, int around = 24) {
  Mesh mesh;
  mesh.name = "tube";
  mesh.primitives.emplace_back();
  appendStraight(mesh.primitives[0], 0, length, radius, radius, rings, around);
  return mesh;
}

inline Mesh reducerMesh(double length = 0.15, double r0 = 0.05, double r1 = 0.03, int rings = 19, int around = 24) {
  Mesh mesh;
  mesh.name = "reducer";
  mesh.primitives.emplace_back();
  appendStraight(mesh.primitives[0], 0, length, r0, r1, rings, around);
  return mesh;
}

// An equal tee: a run along x of `length` and a branch along +y from the run's middle.
inline Mesh teeMesh(double length = 0.3, double radius = 0.05, int rings = 13, int around = 24) {
  Mesh mesh;
  mesh.name = "tee";
  mesh.primitives.emplace_back();
  appendStraight(mesh.primitives[0], -length / 2, length / 2, radius, radius, rings, around);
  appendStraight(mesh.primitives[0], 0, length / 2, radius, radius, rings / 2 + 1, around, {0, 0, 0}, true);
  return mesh;
}

// Appends a closed box [lo, hi] whose four long faces (along z) are cut into `along` segments,
// as a duct or a tray exported with more or fewer rings: the same surface, other vertices.
inline void appendBox(Primitive& p, std::array<double, 3> lo, std::array<double, 3> hi, int along = 1) {
  uint32_t base = uint32_t(p.vertexCount());
  const double corners[4][2] = {{lo[0], lo[1]}, {hi[0], lo[1]}, {hi[0], hi[1]}, {lo[0], hi[1]}};
  for (int i = 0; i <= along; ++i) {
    double z = lo[2] + (hi[2] - lo[2]) * i / along;
    for (const auto& c : corners) p.positions.insert(p.positions.end(), {float(c[0]), float(c[1]), float(z)});
  }
  for (int i = 0; i < along; ++i)
    for (uint32_t k = 0; k < 4; ++k) {
      uint32_t a = base + uint32_t(i) * 4 + k, b = base + uint32_t(i) * 4 + (k + 1) % 4;
      p.indices.insert(p.indices.end(), {a, b, b + 4, a, b + 4, a + 4});
    }
  uint32_t top = base + uint32_t(along) * 4;
  p.indices.insert(p.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
  p.indices.insert(p.indices.end(), {top, top + 1, top + 2, top, top + 2, top + 3});
}

// A closed box of w x h x length (centred in x and y), long faces in `along` segments.
inline Mesh boxMesh(double w, double h, double length, int along = 1) {
  Mesh mesh;
  mesh.name = "box";
  mesh.primitives.emplace_back();
  appendBox(mesh.primitives[0], {-w / 2, -h / 2, 0}, {w / 2, h / 2, length}, along);
  return mesh;
}

// A U channel (a cable tray): two walls and a bottom plate of thickness t, open at the top.
// Turned upside down about its length, its corners all lie on (or within 0.1 mm of) its faces.
inline Mesh channelMesh(double w = 0.3, double h = 0.06, double length = 1.0, double t = 0.004, int along = 1) {
  Mesh mesh;
  mesh.name = "channel";
  mesh.primitives.emplace_back();
  Primitive& p = mesh.primitives[0];
  appendBox(p, {-w / 2, -h / 2, 0}, {-w / 2 + t, h / 2, length}, along);
  appendBox(p, {w / 2 - t, -h / 2, 0}, {w / 2, h / 2, length}, along);
  // 0.1 mm clear of the walls, so that each of the three boxes stays a closed surface when welded.
  appendBox(p, {-w / 2 + t + 1e-4, -h / 2, 0}, {w / 2 - t - 1e-4, -h / 2 + t, length}, along);
  return mesh;
}

// Rotation about a unit axis by an angle (radians), then a translation.
inline Transform rotationTransform(std::array<double, 3> axis, double angle, std::array<double, 3> t = {0, 0, 0}) {
  double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n, c = std::cos(angle), s = std::sin(angle), C = 1 - c;
  // Column-major.
  return {x * x * C + c,     y * x * C + z * s, z * x * C - y * s, 0,
          x * y * C - z * s, y * y * C + c,     z * y * C + x * s, 0,
          x * z * C + y * s, y * z * C - x * s, z * z * C + c,     0,
          t[0],              t[1],              t[2],              1};
}

// The mesh with `t` baked into its positions (and normals), as exporters that flatten placement do.
inline Mesh bakedMesh(const Mesh& mesh, const Transform& t) {
  Mesh out = mesh;
  for (Primitive& p : out.primitives) {
    for (size_t v = 0; v < p.vertexCount(); ++v) {
      auto q = transformPoint(t, {p.positions[v * 3], p.positions[v * 3 + 1], p.positions[v * 3 + 2]});
      for (int k = 0; k < 3; ++k) p.positions[v * 3 + k] = float(q[k]);
    }
    for (size_t v = 0; v * 3 < p.normals.size(); ++v) {
      auto q = transformDirection(t, {p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]});
      for (int k = 0; k < 3; ++k) p.normals[v * 3 + k] = float(q[k]);
    }
  }
  return out;
}

// Moves every vertex by uniform noise in [-amplitude, amplitude] per axis (seeded, deterministic).
inline Mesh perturbedMesh(const Mesh& mesh, double amplitude, uint32_t seed = 7) {
  Mesh out = mesh;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-amplitude, amplitude);
  for (Primitive& p : out.primitives)
    for (float& x : p.positions) x = float(x + noise(rng));
  return out;
}

}  // namespace mepack::test
