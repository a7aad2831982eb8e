#include "compare/surface_distance.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mepack {
namespace {

// An n x n grid of quads over [0,size]^2 at height z.
Primitive grid(int n, float size, float z) {
  Primitive p;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) p.positions.insert(p.positions.end(), {size * i / n, size * j / n, z});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
  return p;
}

// A closed latitude-longitude sphere of radius r (poles shared).
Primitive sphere(int stacks, int slices, float r) {
  Primitive p;
  // push_back rather than insert({...}): GCC 12 warns falsely (-Wstringop-overflow) on the latter.
  auto put = [&p](float x, float y, float z) {
    p.positions.push_back(x);
    p.positions.push_back(y);
    p.positions.push_back(z);
  };
  put(0, 0, r);
  for (int i = 1; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      double th = M_PI * i / stacks, ph = 2 * M_PI * j / slices;
      put(float(r * std::sin(th) * std::cos(ph)), float(r * std::sin(th) * std::sin(ph)), float(r * std::cos(th)));
    }
  put(0, 0, -r);
  uint32_t south = uint32_t(p.vertexCount() - 1);
  auto ring = [&](int i, int j) { return uint32_t(1 + (i - 1) * slices + (j % slices)); };
  for (int j = 0; j < slices; ++j) p.indices.insert(p.indices.end(), {0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < stacks; ++i)
    for (int j = 0; j < slices; ++j)
      p.indices.insert(p.indices.end(), {ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
  for (int j = 0; j < slices; ++j) p.indices.insert(p.indices.end(), {ring(stacks - 1, j), south, ring(stacks - 1, j + 1)});
  return p;
}

TEST(SurfaceDistance, IdenticalMeshesAreZeroApart) {
  TriangleSoup a = soupFromPrimitive(grid(4, 1, 0));
  SurfaceDistance d = surfaceDistance(a, a);
  ASSERT_TRUE(d.valid);
  EXPECT_NEAR(d.hausdorff, 0, 1e-12);
  EXPECT_NEAR(d.rms, 0, 1e-12);
  EXPECT_NEAR(d.normal_deviation_max_degrees, 0, 1e-6);
}

TEST(SurfaceDistance, PlaneOffsetByOneCentimetreIsOneCentimetreAway) {
  TriangleSoup a = soupFromPrimitive(grid(8, 2, 0));
  TriangleSoup b = soupFromPrimitive(grid(3, 2, 0.01f));
  SurfaceDistance d = surfaceDistance(a, b);
  EXPECT_NEAR(d.hausdorff, 0.01, 1e-6);
  EXPECT_NEAR(d.rms, 0.01, 1e-6);
  EXPECT_NEAR(d.diagonal, std::sqrt(8.0), 1e-6);
  EXPECT_NEAR(d.hausdorff_relative, 0.01 / std::sqrt(8.0), 1e-6);
}

TEST(SurfaceDistance, SphereScaledByTenPercentIsAboutOneTenthOfTheRadiusAway) {
  TriangleSoup a = soupFromPrimitive(sphere(48, 96, 1.0f));
  TriangleSoup b = soupFromPrimitive(sphere(48, 96, 1.1f));
  SurfaceDistance d = surfaceDistance(a, b);
  EXPECT_NEAR(d.hausdorff, 0.1, 0.002);
  EXPECT_NEAR(d.rms, 0.1, 0.002);
  EXPECT_LT(d.normal_deviation_mean_degrees, 3.0);  // facets are 3.75 degrees apart
}

TEST(SurfaceDistance, HausdorffIsSymmetricAndCatchesAMissingPart) {
  // B is A plus a far square 3 m away: A is close to B, but B is not close to A.
  Primitive pa = grid(2, 1, 0);
  TriangleSoup a = soupFromPrimitive(pa);
  TriangleSoup b = a;
  b.append(soupFromPrimitive(pa, translation(0, 0, 3)));
  SurfaceDistance d = surfaceDistance(a, b);
  EXPECT_NEAR(d.a_to_b_max, 0, 1e-9);
  EXPECT_NEAR(d.b_to_a_max, 3, 1e-6);
  EXPECT_NEAR(d.hausdorff, 3, 1e-6);
}

TEST(SurfaceDistance, BvhClosestPointMatchesBruteForce) {
  TriangleSoup s = soupFromPrimitive(sphere(12, 24, 1.0f));
  TriangleBvh bvh(s);
  for (int i = 0; i < 200; ++i) {
    Vec3 q{std::sin(i * 1.7) * 1.5, std::cos(i * 0.9) * 1.3, std::sin(i * 0.37) * 1.2};
    double best = 1e300;
    for (size_t t = 0; t < s.triangleCount(); ++t) {
      Vec3 c = closestPointOnTriangle(q, s.corners[t * 3], s.corners[t * 3 + 1], s.corners[t * 3 + 2]);
      best = std::min(best, length(sub(c, q)));
    }
    EXPECT_NEAR(bvh.closest(q).distance, best, 1e-12);
  }
}

TEST(SurfaceDistance, FlippedSurfaceShowsAsNormalDeviation) {
  Primitive p = grid(2, 1, 0);
  Primitive q = p;
  for (size_t t = 0; t < q.triangleCount(); ++t) std::swap(q.indices[t * 3 + 1], q.indices[t * 3 + 2]);
  SurfaceDistance d = surfaceDistance(soupFromPrimitive(p), soupFromPrimitive(q));
  EXPECT_NEAR(d.hausdorff, 0, 1e-9);
  EXPECT_NEAR(d.normal_deviation_mean_degrees, 180, 1e-6);
}

TEST(SurfaceDistance, SamplingIsDeterministicAndAreaUniform) {
  TriangleSoup s = soupFromPrimitive(grid(1, 1, 0));  // two triangles of equal area
  std::vector<SurfacePointSample> a = sampleSurface(s, 1000, false), b = sampleSurface(s, 1000, false);
  ASSERT_EQ(a.size(), 1000u);
  size_t first = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].point, b[i].point);
    if (a[i].triangle == 0) ++first;
  }
  EXPECT_EQ(first, 500u);
}

TEST(EdgeCounts, ClosedSphereHasNoBoundaryAndGridHasItsRim) {
  EdgeCounts s = countEdges(sphere(8, 16, 1.0f));
  EXPECT_EQ(s.boundary_edges, 0u);
  EXPECT_EQ(s.non_manifold_edges, 0u);
  EdgeCounts g = countEdges(grid(3, 1, 0));
  EXPECT_EQ(g.boundary_edges, 12u);
}

TEST(EdgeCounts, SplitVerticesAtSeamsAreNotBoundaries) {
  // Two grids side by side with duplicated vertices along x = 1, in two primitives.
  Mesh m;
  m.primitives.push_back(grid(2, 1, 0));
  Primitive right = grid(2, 1, 0);
  for (size_t i = 0; i < right.positions.size(); i += 3) right.positions[i] += 1;
  m.primitives.push_back(right);
  EdgeCounts c = countEdges(m);
  EXPECT_EQ(c.boundary_edges, 12u);  // the outer rim of the 2 x 1 rectangle: 4 + 4 + 2 + 2
}

TEST(EdgeCounts, ThreeTrianglesOnOneEdgeAreNonManifold) {
  Primitive p;
  p.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  p.indices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  EXPECT_EQ(countEdges(p).non_manifold_edges, 1u);
}

}  // namespace
}  // namespace mepack
