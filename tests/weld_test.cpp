#include "pipeline/weld.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <numeric>

#include <gtest/gtest.h>

namespace mepack {
namespace {

// A unit quad as two triangles that share no vertices (as IFC face sets arrive).
Primitive splitQuad() {
  Primitive p;
  p.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0,  0, 0, 0, 1, 1, 0, 0, 1, 0};
  p.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  p.indices = {0, 1, 2, 3, 4, 5};
  return p;
}

// The six faces of a unit cube, each face with its own four vertices and normal (24 vertices).
Primitive splitCube() {
  Primitive p;
  const float c[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  const float n[6][3] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {1, 0, 0}, {-1, 0, 0}};
  for (int f = 0; f < 6; ++f) {
    uint32_t base = uint32_t(p.vertexCount());
    for (int k = 0; k < 4; ++k) {
      p.positions.insert(p.positions.end(), {c[faces[f][k]][0], c[faces[f][k]][1], c[faces[f][k]][2]});
      p.normals.insert(p.normals.end(), {n[f][0], n[f][1], n[f][2]});
    }
    p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  return p;
}

TEST(Weld, SplitQuadWeldsToFourVertices) {
  Primitive p = splitQuad();
  WeldStats s = weldPrimitive(p);
  EXPECT_EQ(s.vertices_before, 6u);
  EXPECT_EQ(p.vertexCount(), 4u);
  EXPECT_EQ(p.triangleCount(), 2u);
  EXPECT_EQ(p.normals.size(), 12u);
}

TEST(Weld, VerticesWithinEpsilonWeldButFartherOnesDoNot) {
  Primitive p = splitQuad();
  p.positions[3 * 3 + 0] = 4e-6f;  // vertex 3 is 4 micrometres from vertex 0
  p.positions[4 * 3 + 1] = 1.001f; // vertex 4 is 1 mm from vertex 2
  weldPrimitive(p);
  EXPECT_EQ(p.vertexCount(), 5u);
}

TEST(Weld, DifferentNormalsKeepVerticesApart) {
  Primitive p = splitCube();
  weldPrimitive(p);
  EXPECT_EQ(p.vertexCount(), 24u);  // every corner has three normals
  EXPECT_EQ(p.triangleCount(), 12u);
}

TEST(Weld, PositionsOnlyWeldFindsEightCubeCorners) {
  Primitive p = splitCube();
  PositionWeld w = weldPositionsOnly(p);
  EXPECT_EQ(w.unique_count, 8u);
  ASSERT_EQ(w.remap.size(), 24u);
  EXPECT_EQ(w.remap[0], 0u);
  EXPECT_EQ(*std::max_element(w.remap.begin(), w.remap.end()), 7u);
  EXPECT_EQ(p.vertexCount(), 24u);  // input untouched
}

TEST(Weld, DifferentUvsKeepVerticesApart) {
  Primitive p = splitQuad();
  p.uvs = {0, 0, 1, 0, 1, 1, 0.5f, 0, 1, 1, 0, 1};  // vertex 3 has another uv than vertex 0
  weldPrimitive(p);
  EXPECT_EQ(p.vertexCount(), 5u);
  EXPECT_EQ(p.uvs.size(), 10u);
}

TEST(Weld, DegenerateTrianglesAreRemovedWhenAsked) {
  Primitive p = splitQuad();
  p.positions.insert(p.positions.end(), {0, 0, 0, 1e-6f, 0, 0, 2, 2, 0});
  p.normals.insert(p.normals.end(), {0, 0, 1, 0, 0, 1, 0, 0, 1});
  p.indices.insert(p.indices.end(), {6, 7, 8});  // 6 and 7 weld: the triangle collapses
  Primitive q = p;
  WeldStats s = weldPrimitive(p);
  EXPECT_EQ(s.degenerate_triangles_removed, 1u);
  EXPECT_EQ(p.triangleCount(), 2u);
  EXPECT_EQ(p.vertexCount(), 4u);  // the lonely far vertex is dropped with its triangle
  WeldOptions keep;
  keep.remove_degenerate = false;
  weldPrimitive(q, keep);
  EXPECT_EQ(q.triangleCount(), 3u);
  EXPECT_EQ(q.vertexCount(), 5u);
}

TEST(Weld, ChainOfCloseVerticesWeldsRegardlessOfOrder) {
  // Three vertices 0.8 epsilon apart in a row: a-b and b-c are within epsilon, a-c is not.
  // Union-find makes one group in either order.
  for (int order = 0; order < 2; ++order) {
    Primitive p;
    float xs[3] = {0.f, 8e-6f, 16e-6f};
    if (order == 1) std::swap(xs[0], xs[2]);
    for (float x : xs) p.positions.insert(p.positions.end(), {x, 0, 0});
    p.positions.insert(p.positions.end(), {1, 0, 0, 0, 1, 0});
    p.indices = {0, 3, 4, 1, 3, 4, 2, 3, 4};
    WeldOptions o;
    o.remove_degenerate = false;
    PositionWeld w = weldPositionsOnly(p, o.position_epsilon);
    EXPECT_EQ(w.unique_count, 3u) << "order " << order;
    EXPECT_EQ(w.remap[0], w.remap[2]);
  }
}

TEST(Weld, ModelWeldIsTheSameForAnyThreadCount) {
  Model a;
  for (int m = 0; m < 9; ++m) {
    Mesh mesh;
    mesh.primitives.push_back(m % 2 ? splitCube() : splitQuad());
    a.meshes.push_back(mesh);
  }
  Model b = a;
  WeldOptions one, many;
  one.threads = 1;
  many.threads = 4;
  WeldStats sa = weldVertices(a, one);
  WeldStats sb = weldVertices(b, many);
  EXPECT_EQ(sa.vertices_after, sb.vertices_after);
  EXPECT_EQ(sa.vertices_before, 5u * 6 + 4u * 24);
  EXPECT_EQ(sa.vertices_after, 5u * 4 + 4u * 24);
  for (size_t m = 0; m < a.meshes.size(); ++m) {
    EXPECT_EQ(a.meshes[m].primitives[0].positions, b.meshes[m].primitives[0].positions);
    EXPECT_EQ(a.meshes[m].primitives[0].indices, b.meshes[m].primitives[0].indices);
  }
}

TEST(Weld, FarFromOriginCoordinatesStillWeld) {
  Primitive p = splitQuad();
  for (size_t i = 0; i < p.positions.size(); i += 3) p.positions[i] += 100000.f;  // 100 km east
  p.positions[3 * 3] = std::nextafter(p.positions[0], 1e9f);  // one ULP apart
  weldPrimitive(p);
  EXPECT_EQ(p.vertexCount(), 4u);
}

// Reference partition: every pair compared (O(n^2)), joined transitively. The grid must give
// exactly this, including pairs that straddle cell boundaries.
std::vector<uint32_t> bruteForceGroups(const Primitive& p, float epsilon) {
  const size_t n = p.vertexCount();
  std::vector<uint32_t> group(n);
  std::iota(group.begin(), group.end(), 0u);
  std::function<uint32_t(uint32_t)> root = [&](uint32_t v) { return group[v] == v ? v : group[v] = root(group[v]); };
  for (size_t a = 0; a < n; ++a)
    for (size_t b = 0; b < a; ++b) {
      bool close = true;
      for (int k = 0; k < 3; ++k) close = close && std::fabs(p.positions[a * 3 + k] - p.positions[b * 3 + k]) <= epsilon;
      if (!close) continue;
      uint32_t ra = root(uint32_t(a)), rb = root(uint32_t(b));
      if (ra != rb) group[std::max(ra, rb)] = std::min(ra, rb);
    }
  for (size_t v = 0; v < n; ++v) group[v] = root(uint32_t(v));
  return group;
}

TEST(Weld, GridWeldGivesTheSamePartitionAsComparingEveryPair) {
  // Clumps of points scattered within about one epsilon of cell corners, where neighbouring
  // cells matter most, plus isolated points.
  std::mt19937 random(7);
  std::uniform_real_distribution<float> jitter(-1.2e-5f, 1.2e-5f);
  std::uniform_int_distribution<int> corner(0, 5);
  Primitive p;
  for (int i = 0; i < 1500; ++i) {
    float base[3] = {corner(random) * 1e-5f, corner(random) * 1e-5f, corner(random) * 1e-5f};
    for (float b : base) p.positions.push_back(b + jitter(random));
  }
  for (uint32_t t = 0; t + 2 < 1500; t += 3) p.indices.insert(p.indices.end(), {t, t + 1, t + 2});
  const float epsilon = 1e-5f;
  std::vector<uint32_t> expected = bruteForceGroups(p, epsilon);
  PositionWeld w = weldPositionsOnly(p, epsilon);
  ASSERT_EQ(w.remap.size(), expected.size());
  size_t groups = 0;
  for (size_t a = 0; a < expected.size(); ++a) {
    groups += expected[a] == a;
    for (size_t b = 0; b < a; b += 7) EXPECT_EQ(expected[a] == expected[b], w.remap[a] == w.remap[b]) << a << " " << b;
  }
  EXPECT_EQ(w.unique_count, groups);
  EXPECT_GT(groups, 1u);
  EXPECT_LT(groups, 1500u);
}

}  // namespace
}  // namespace mepack
