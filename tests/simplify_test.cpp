#include "pipeline/simplify.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <set>

#include <gtest/gtest.h>

#include "assets/generator/shapes.h"
#include "compare/surface_distance.h"
#include "formats/model_io.h"
#include "pipeline/edge_collapse.h"
#include "pipeline/simplify_similarity.h"
#include "pipeline/surface_division.h"
#include "pipeline/vertex_classification.h"
#include "pipeline/volume_quadric.h"
#include "pipeline/weld.h"
#include "tests/test_support.h"

namespace mepack {
namespace {

// An n x n grid of quads on [0,1]^2 in the plane z = 0.
Primitive grid(int n) {
  Primitive p;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      p.positions.push_back(float(i) / n);
      p.positions.push_back(float(j) / n);
      p.positions.push_back(0.f);
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
  return p;
}

// A unit cube centred on the origin whose six faces are n x n grids with their own vertices and
// normals (split at the hard edges, as exporters write them).
Primitive subdividedCube(int n) {
  Primitive cube;
  const float axes[6][3][3] = {
      {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},   {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}, {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},
      {{0, 0, 1}, {0, 1, 0}, {-1, 0, 0}}, {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}};
  for (const auto& f : axes) {
    Primitive g = grid(n);
    uint32_t base = uint32_t(cube.vertexCount());
    for (size_t v = 0; v < g.vertexCount(); ++v) {
      float u = g.positions[v * 3] - 0.5f, w = g.positions[v * 3 + 1] - 0.5f;
      for (int k = 0; k < 3; ++k) {
        cube.positions.push_back(u * f[0][k] + w * f[1][k] + 0.5f * f[2][k]);
        cube.normals.push_back(f[2][k]);
      }
    }
    for (uint32_t i : g.indices) cube.indices.push_back(base + i);
  }
  return cube;
}

Mesh meshOf(Primitive p) {
  Mesh m;
  m.primitives.push_back(std::move(p));
  return m;
}

std::set<std::array<float, 3>> uniquePositions(const Mesh& m) {
  std::set<std::array<float, 3>> s;
  for (const Primitive& p : m.primitives)
    for (size_t v = 0; v < p.vertexCount(); ++v) s.insert({p.positions[v * 3], p.positions[v * 3 + 1], p.positions[v * 3 + 2]});
  return s;
}

double hausdorff(const Mesh& a, const Mesh& b) {
  SurfaceDistanceOptions o;
  o.samples = 20000;
  return surfaceDistance(soupFromMesh(a), soupFromMesh(b), o).hausdorff;
}

TEST(VolumeQuadric, EvaluatesTheSquaredPyramidVolume) {
  // Triangle of area 0.5 in z = 0; apex at height 3: volume = S h / 3 = 0.5, squared 0.25.
  Quadric q = volumeQuadric({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  EXPECT_NEAR(q.evaluate({0.2, 0.3, 3}), 0.25, 1e-12);
  EXPECT_NEAR(q.evaluate({5, -2, 0}), 0, 1e-12);
}

TEST(VolumeQuadric, OptimalPositionIsTheCornerOfThreePlanes) {
  // Planes x = 1, y = 2, z = 3 (Eq. 7 with an invertible block).
  Quadric q = planeQuadric({1, 0, 0}, {1, 0, 0}, 1);
  q += planeQuadric({0, 1, 0}, {0, 2, 0}, 1);
  q += planeQuadric({0, 0, 1}, {0, 0, 3}, 1);
  OptimalPosition o = optimalPosition(q, {0.8, 2.1, 2.9}, {1.2, 1.9, 3.2});
  EXPECT_TRUE(o.from_inverse);
  EXPECT_NEAR(o.position[0], 1, 1e-9);
  EXPECT_NEAR(o.position[1], 2, 1e-9);
  EXPECT_NEAR(o.position[2], 3, 1e-9);
}

TEST(VolumeQuadric, SingularQuadricFallsBackAlongTheEdge) {
  // One plane z = 0: the block is singular; the edge crosses the plane at its midpoint.
  Quadric q = planeQuadric({0, 0, 1}, {0, 0, 0}, 1);
  OptimalPosition o = optimalPosition(q, {0, 0, -1}, {0, 0, 1});
  EXPECT_FALSE(o.from_inverse);
  EXPECT_NEAR(o.position[2], 0, 1e-9);
  EXPECT_NEAR(o.error, 0, 1e-12);
}

TEST(SurfaceDivision, SplitCubeHasSixSurfacesAndEightCornerPositions) {
  Mesh m = meshOf(makeBox({}, {}));
  SurfaceDivision d = divideSurfaces(m);
  EXPECT_EQ(d.surface_count, 6u);
  EXPECT_EQ(d.position_count, 8u);
  SurfaceDivision unassociated = divideSurfaces(m, false);
  EXPECT_EQ(unassociated.position_count, 24u);
}

TEST(VertexClassification, CubeCornersAreIrreducibleEdgesLaggingAndFacesOrdinary) {
  Mesh m = meshOf(subdividedCube(2));
  SurfaceDivision d = divideSurfaces(m);
  std::vector<Vec3> pts;
  for (size_t v = 0; v < m.primitives[0].vertexCount(); ++v) pts.push_back(vertexPosition(m.primitives[0], v));
  VertexClassification c = classifyVertices(d, pts, 30);
  size_t counts[3] = {0, 0, 0};
  for (Reducibility k : c.position_kind) ++counts[int(k)];
  EXPECT_EQ(d.position_count, 26u);
  EXPECT_EQ(counts[int(Reducibility::Reducible)], 6u);         // face centres
  EXPECT_EQ(counts[int(Reducibility::LaggingReducible)], 12u); // edge midpoints
  EXPECT_EQ(counts[int(Reducibility::Irreducible)], 8u);       // corners
  // Per surface every vertex on a face's rim is a boundary vertex, the centre ordinary.
  size_t boundary = 0, ordinary = 0;
  for (VertexType t : c.vertex_type) {
    boundary += t == VertexType::Boundary;
    ordinary += t == VertexType::Ordinary;
  }
  EXPECT_EQ(ordinary, 6u);
  EXPECT_EQ(boundary, 48u);
}

TEST(VertexClassification, SmoothlyWeldedCubeFindsFeatureEdges) {
  Mesh m = meshOf(subdividedCube(2));
  weldPrimitive(m.primitives[0], [] {
    WeldOptions o;
    o.normal_epsilon = 10;  // ignore normals: one surface, creases inside it
    return o;
  }());
  m.primitives[0].normals.clear();
  SurfaceDivision d = divideSurfaces(m);
  EXPECT_EQ(d.surface_count, 1u);
  std::vector<Vec3> pts;
  for (size_t v = 0; v < m.primitives[0].vertexCount(); ++v) pts.push_back(vertexPosition(m.primitives[0], v));
  VertexClassification c = classifyVertices(d, pts, 30);
  size_t inner_edge = 0, poignant = 0;
  for (VertexType t : c.vertex_type) {
    inner_edge += t == VertexType::InnerEdge;
    poignant += t == VertexType::PoignantAngular;
  }
  EXPECT_EQ(inner_edge, 12u);
  EXPECT_EQ(poignant, 8u);
  EXPECT_EQ(c.feature_edges, 24u);
}

TEST(Simplify, FlatGridCollapsesToTwoTriangles) {
  Mesh m = meshOf(grid(12));
  MeshSimplifyResult r = simplifyMesh(m, {}, 1e-3);
  ASSERT_EQ(r.mesh.triangleCount(), 2u);
  std::set<std::array<float, 3>> corners = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  EXPECT_EQ(uniquePositions(r.mesh), corners);
  EXPECT_NEAR(surfaceArea(r.mesh.primitives[0]), 1.0, 1e-6);
}

TEST(Simplify, DuplicatedTrianglesAreDroppedSoThePartStillSimplifies) {
  // Every triangle written twice (as some IFC exporters do, once per representation item):
  // each edge has four triangles, which would make every vertex complex and irreducible.
  Primitive p = grid(6);
  const size_t n = p.indices.size();
  for (size_t i = 0; i < n; ++i) p.indices.push_back(p.indices[i]);
  // A double-sided copy (opposite winding) of one triangle is not a duplicate and stays.
  p.indices.insert(p.indices.end(), {p.indices[0], p.indices[2], p.indices[1]});
  Mesh m = meshOf(p);
  MeshSimplifyResult r = simplifyMesh(m, {}, 1e-3);
  EXPECT_LT(r.mesh.triangleCount(), 12u);
  EXPECT_GT(r.collapses, 0u);
  EXPECT_NEAR(surfaceArea(r.mesh.primitives[0]), 1.0 + 1.0 / 72, 0.02);
}

TEST(SimplifySimilarity, ExactlyCollapsedFlatGridScoresHighOnSurfaceSamplesButNotOnVertices) {
  Mesh m = meshOf(grid(12));
  MeshSimplifyResult r = simplifyMesh(m, {}, 1e-3);
  ASSERT_EQ(r.mesh.triangleCount(), 2u);
  // The surface is unchanged: sampled on the surface, Eq. 3 sees that...
  EXPECT_GT(simplificationSimilarity(m, r.mesh, SimilaritySampling::Surface), 0.95);
  // ...while on vertices (169 grid points against 4 corners) it does not.
  EXPECT_LT(simplificationSimilarity(m, r.mesh, SimilaritySampling::Vertices), 0.7);
  // And a real change still lowers the surface score: the grid folded up by a quarter of its size.
  Mesh bent = m;
  for (size_t v = 0; v < bent.primitives[0].vertexCount(); ++v)
    if (bent.primitives[0].positions[v * 3] > 0.5f) bent.primitives[0].positions[v * 3 + 2] = 0.25f;
  EXPECT_LT(simplificationSimilarity(m, bent, SimilaritySampling::Surface), 0.95);
}

TEST(Simplify, FlatGridStopsAtTwoTrianglesWithThePapersSimilarityThreshold) {
  Mesh m = meshOf(grid(12));
  SimplifyOptions o;
  o.similarity_threshold = 0.95;  // the paper's threshold
  MeshSimplifyResult r = simplifyMesh(m, o, 1e-3);
  EXPECT_EQ(r.mesh.triangleCount(), 2u);
  EXPECT_FALSE(r.stopped_by_similarity);
}

TEST(Simplify, ClosedBoxStaysClosedWithItsEightCorners) {
  Mesh m = meshOf(subdividedCube(6));
  MeshSimplifyResult r = simplifyMesh(m, {}, 1e-3);
  EXPECT_FALSE(r.reverted);
  EXPECT_EQ(r.mesh.triangleCount(), 12u);
  EXPECT_EQ(countEdges(r.mesh).boundary_edges, 0u);
  std::set<std::array<float, 3>> corners;
  for (float x : {-0.5f, 0.5f})
    for (float y : {-0.5f, 0.5f})
      for (float z : {-0.5f, 0.5f}) corners.insert({x, y, z});
  EXPECT_EQ(uniquePositions(r.mesh), corners);
  // Normals stay those of the faces: the six surfaces never mixed.
  const Primitive& p = r.mesh.primitives[0];
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    Vec3 face = normalized(triangleCross(p, t));
    for (int k = 0; k < 3; ++k) {
      uint32_t v = p.indices[t * 3 + k];
      EXPECT_NEAR(dot(face, {p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]}), 1.0, 1e-6);
    }
  }
}

TEST(Simplify, CylinderKeepsTheCirclesAtItsCaps) {
  const double radius = 0.1, length = 1.0, tol = 1e-3;
  ShapeOptions so;
  so.segments_around = 48;
  so.segments_along = 6;
  Mesh m = meshOf(makePipe({radius, length, 0}, so));
  MeshSimplifyResult r = simplifyMesh(m, {}, tol);
  EXPECT_LT(r.mesh.triangleCount(), m.triangleCount());
  EXPECT_EQ(countEdges(r.mesh).boundary_edges, 0u);
  size_t rim[2] = {0, 0};
  for (const auto& q : uniquePositions(r.mesh)) {
    double rr = std::hypot(q[0], q[1]);
    bool at_cap = std::fabs(q[2]) < 1e-6 || std::fabs(q[2] - length) < 1e-6;
    EXPECT_TRUE(at_cap) << "vertex left the caps: z = " << q[2];  // intermediate rings go
    if (rr > 1e-6) {
      EXPECT_NEAR(rr, radius, tol) << "a rim vertex left its circle";
      ++rim[std::fabs(q[2]) < 1e-6 ? 0 : 1];
    }
  }
  // Each circle is still a circle: with 1 mm on a 10 cm radius at least 12 of 48 points remain.
  EXPECT_GE(rim[0], 12u);
  EXPECT_GE(rim[1], 12u);
  EXPECT_LE(hausdorff(m, r.mesh), tol * 1.05);
}

TEST(Simplify, SeamsBetweenSurfacesNeverOpenEvenWhenPushedHard) {
  ShapeOptions so;
  so.segments_around = 32;
  so.segments_bend = 16;
  Mesh m = meshOf(makeElbow({0.05, 0.075, 90, 0}, so));
  ASSERT_EQ(countEdges(m).boundary_edges, 0u);
  SimplifyOptions o;
  o.target_ratio = 0.1;
  o.similarity_threshold = 0;
  o.verify_topology = false;  // the guarantee must hold by construction, not by the fallback
  MeshSimplifyResult r = simplifyMesh(m, o, 0.02);
  EXPECT_LT(r.mesh.triangleCount(), m.triangleCount() / 2);
  EXPECT_EQ(countEdges(r.mesh).boundary_edges, 0u);
  EXPECT_EQ(countEdges(r.mesh).non_manifold_edges, 0u);
}

TEST(Simplify, ClosedInputNeverGainsABoundaryEdge) {
  ShapeOptions so;
  so.segments_around = 24;
  const std::vector<Primitive> shapes = {makeTee({}, so), makeValve({}, so), makePump({}, so), makeFlange({0.0825, 0.03, 0.018, 4}, so),
                                         makeDuctBend({}, so), makeReducer({}, so)};
  for (size_t i = 0; i < shapes.size(); ++i) {
    Mesh m = meshOf(shapes[i]);
    EdgeCounts before = countEdges(m);
    for (double tol : {1e-3, 1e-2}) {
      SimplifyOptions o;
      o.verify_topology = false;
      o.max_error_relative = 0;
      MeshSimplifyResult r = simplifyMesh(m, o, tol);
      EdgeCounts after = countEdges(r.mesh);
      EXPECT_LE(after.boundary_edges, before.boundary_edges) << "shape " << i << " tol " << tol;
      EXPECT_LE(after.non_manifold_edges, before.non_manifold_edges) << "shape " << i << " tol " << tol;
    }
  }
}

TEST(Simplify, ResultStaysWithinTheErrorBound) {
  ShapeOptions so;
  so.segments_around = 48;
  so.segments_bend = 24;
  Mesh m = meshOf(makeElbow({0.1, 0.15, 90, 0}, so));
  for (double tol : {5e-4, 2e-3}) {
    MeshSimplifyResult r = simplifyMesh(m, {}, tol);
    EXPECT_LT(r.mesh.triangleCount(), m.triangleCount());
    EXPECT_LE(hausdorff(m, r.mesh), tol * 1.05) << "tol " << tol;
  }
}

TEST(Simplify, NoTriangleIsFlipped) {
  // One closed solid (no overlapping parts), so the nearest original triangle of any point of
  // the result is the one it came from: a flipped triangle would show as ~180 degrees.
  ShapeOptions so;
  so.segments_around = 32;
  so.segments_bend = 16;
  Mesh m = meshOf(makeElbow({0.1, 0.15, 90, 0.09}, so));
  SimplifyOptions o;
  o.max_error_relative = 0;
  MeshSimplifyResult r = simplifyMesh(m, o, 5e-3);
  SurfaceDistanceOptions d;
  d.samples = 20000;
  d.include_vertices = false;
  SurfaceDistance s = surfaceDistance(soupFromMesh(m), soupFromMesh(r.mesh), d);
  EXPECT_LT(r.mesh.triangleCount(), m.triangleCount() / 2);
  // Samples on a crease may find the face across it (90 degrees); a flip shows as ~180.
  EXPECT_LT(s.normal_deviation_max_degrees, 135.0);
}

TEST(Simplify, MaterialsKeepTheirTrianglesAndTheSeamBetweenThemHolds) {
  // A grid cut into two materials along x = 0.5, with vertices duplicated along the cut.
  Primitive whole = grid(8);
  Mesh m;
  for (int half = 0; half < 2; ++half) {
    Primitive p;
    p.material = half;
    std::vector<uint32_t> remap(whole.vertexCount(), UINT32_MAX);
    for (size_t t = 0; t < whole.triangleCount(); ++t) {
      float cx = 0;
      for (int k = 0; k < 3; ++k) cx += whole.positions[whole.indices[t * 3 + k] * 3] / 3;
      if ((cx < 0.5f) != (half == 0)) continue;
      for (int k = 0; k < 3; ++k) {
        uint32_t v = whole.indices[t * 3 + k];
        if (remap[v] == UINT32_MAX) {
          remap[v] = uint32_t(p.vertexCount());
          for (int c = 0; c < 3; ++c) p.positions.push_back(whole.positions[v * 3 + c]);
        }
        p.indices.push_back(remap[v]);
      }
    }
    m.primitives.push_back(p);
  }
  MeshSimplifyResult r = simplifyMesh(m, {}, 1e-3);
  ASSERT_EQ(r.mesh.primitives.size(), 2u);
  EXPECT_EQ(r.mesh.primitives[0].material, 0);
  EXPECT_EQ(r.mesh.primitives[1].material, 1);
  EXPECT_EQ(r.mesh.primitives[0].triangleCount(), 2u);
  EXPECT_EQ(r.mesh.primitives[1].triangleCount(), 2u);
  for (const Primitive& p : r.mesh.primitives) EXPECT_NEAR(surfaceArea(p), 0.5, 1e-6);
  EXPECT_EQ(countEdges(r.mesh).boundary_edges, 6u);  // the rectangle's rim: 2 + 1 + 2 + 1
}

TEST(Simplify, ClassicBaselineOpensSeamsThatThePaperKeeps) {
  ShapeOptions so;
  so.segments_around = 24;
  Mesh m = meshOf(makePipe({0.05, 1.0, 0}, so));
  SimplifyOptions o;
  o.target_ratio = 0.25;
  o.similarity_threshold = 0;
  o.verify_topology = false;
  o.algorithm = SimplifyAlgorithm::Classic;
  MeshSimplifyResult classic = simplifyMesh(m, o, 0);
  o.algorithm = SimplifyAlgorithm::Paper;
  MeshSimplifyResult paper = simplifyMesh(m, o, 0.02);
  EXPECT_GT(countEdges(classic.mesh).boundary_edges, 0u);
  EXPECT_EQ(countEdges(paper.mesh).boundary_edges, 0u);
}

TEST(Simplify, SmallMeshesAreLeftAloneByThePolicy) {
  Model model;
  model.meshes.push_back(meshOf(makeBox({}, {})));  // 12 triangles
  model.components.push_back({});
  model.components[0].mesh = 0;
  Primitive before = model.meshes[0].primitives[0];
  SimplifyStats s = simplifyModel(model, {});
  EXPECT_EQ(s.meshes_skipped, 1u);
  EXPECT_EQ(model.meshes[0].primitives[0].positions, before.positions);
}

TEST(Simplify, ModelResultIsTheSameForAnyThreadCount) {
  ShapeOptions so;
  so.segments_around = 24;
  Model a;
  for (int i = 0; i < 6; ++i) {
    a.meshes.push_back(meshOf(i % 3 == 0 ? makeElbow({}, so) : i % 3 == 1 ? makeTee({}, so) : makeValve({}, so)));
    Component c;
    c.mesh = i;
    a.components.push_back(c);
  }
  Model b = a;
  SimplifyOptions one, many;
  one.threads = 1;
  many.threads = 3;
  SimplifyStats sa = simplifyModel(a, one), sb = simplifyModel(b, many);
  EXPECT_EQ(sa.triangles_after, sb.triangles_after);
  EXPECT_LT(sa.triangles_after, sa.triangles_before);
  for (size_t m = 0; m < a.meshes.size(); ++m) {
    EXPECT_EQ(a.meshes[m].primitives[0].indices, b.meshes[m].primitives[0].indices);
    EXPECT_EQ(a.meshes[m].primitives[0].positions, b.meshes[m].primitives[0].positions);
  }
}

TEST(Simplify, LevelsOfDetailGetCoarserAndAreLinkedFromTheComponents) {
  ShapeOptions so;
  so.segments_around = 48;
  so.segments_bend = 24;
  Model model;
  model.meshes.push_back(meshOf(makeElbow({0.1, 0.15, 90, 0}, so)));
  Component c;
  c.mesh = 0;
  model.components.push_back(c);
  SimplifyOptions o;
  o.lod_levels = 2;
  SimplifyStats s = simplifyModel(model, o);
  ASSERT_EQ(s.lod_meshes_added, 2u);
  ASSERT_EQ(model.components[0].lod_meshes.size(), 2u);
  size_t previous = model.meshes[0].triangleCount();
  for (int32_t lod : model.components[0].lod_meshes) {
    size_t n = model.meshes[lod].triangleCount();
    EXPECT_LT(n, previous);
    EXPECT_EQ(countEdges(model.meshes[lod]).boundary_edges, 0u);
    previous = n;
  }
}

TEST(Simplify, LevelsOfDetailAreWrittenAsMsftLodThatValidates) {
  ShapeOptions so;
  so.segments_around = 32;
  so.segments_bend = 16;
  so.normals = ShapeNormals::Smooth;
  Model model;
  model.meshes.push_back(meshOf(makeElbow({0.1, 0.15, 90, 0.09}, so)));
  Component c;
  c.name = "elbow";
  c.mesh = 0;
  model.components.push_back(c);
  SimplifyOptions o;
  o.lod_levels = 2;
  simplifyModel(model, o);
  ASSERT_FALSE(model.components[0].lod_meshes.empty());
  test::TempDir dir;
  std::string path = dir.file("lod.glb");
  ASSERT_TRUE(writeModel(model, path).ok());
  auto back = readModel(path);
  ASSERT_TRUE(back.ok()) << back.error();
  std::string report;
  int errors = test::validateGltf(path, &report);
  if (errors < 0) GTEST_SKIP() << "gltf-validator unavailable: " << report;
  EXPECT_EQ(errors, 0) << report;
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("\"MSFT_lod\":{\"ids\""), std::string::npos);
}


TEST(VertexClassification, FeatureNeighboursFollowTheCreasesButNotSurfaceBoundaries) {
  // One surface with creases: each corner has its three crease neighbours, each edge midpoint its two.
  Mesh smooth = meshOf(subdividedCube(2));
  weldPrimitive(smooth.primitives[0], [] {
    WeldOptions o;
    o.normal_epsilon = 10;
    return o;
  }());
  smooth.primitives[0].normals.clear();
  SurfaceDivision d = divideSurfaces(smooth);
  std::vector<Vec3> pts;
  for (size_t v = 0; v < smooth.primitives[0].vertexCount(); ++v) pts.push_back(vertexPosition(smooth.primitives[0], v));
  VertexClassification c = classifyVertices(d, pts, 30);
  size_t sizes[4] = {0, 0, 0, 0};
  for (const auto& f : c.feature_neighbours) ++sizes[std::min<size_t>(f.size(), 3)];
  EXPECT_EQ(sizes[0], 6u);   // face centres
  EXPECT_EQ(sizes[2], 12u);  // edge midpoints
  EXPECT_EQ(sizes[3], 8u);   // corners
  // Split at the hard edges, the creases are surface boundaries: nothing may slide there.
  Mesh split = meshOf(subdividedCube(2));
  SurfaceDivision ds = divideSurfaces(split);
  std::vector<Vec3> ps;
  for (size_t v = 0; v < split.primitives[0].vertexCount(); ++v) ps.push_back(vertexPosition(split.primitives[0], v));
  VertexClassification cs = classifyVertices(ds, ps, 30);
  for (const auto& f : cs.feature_neighbours) EXPECT_TRUE(f.empty());
}

TEST(Simplify, PaperModeAsWrittenStillPassesTheKnownAnswers) {
  SimplifyOptions paper;
  paper.improved = false;
  Mesh flat = meshOf(grid(12));
  EXPECT_EQ(simplifyMesh(flat, paper, 1e-3).mesh.triangleCount(), 2u);
  Mesh box = meshOf(subdividedCube(6));
  MeshSimplifyResult r = simplifyMesh(box, paper, 1e-3);
  EXPECT_EQ(countEdges(r.mesh).boundary_edges, countEdges(box).boundary_edges);
  std::set<std::array<float, 3>> corners;
  for (float x : {-0.5f, 0.5f})
    for (float y : {-0.5f, 0.5f})
      for (float z : {-0.5f, 0.5f}) corners.insert({x, y, z});
  std::set<std::array<float, 3>> kept = uniquePositions(r.mesh);
  for (const auto& c : corners) EXPECT_TRUE(kept.count(c)) << "corner lost";
  EXPECT_LE(hausdorff(box, r.mesh), 1e-3 * 1.05);
}

TEST(Simplify, ImprovedModeKeepsAPipeRimCloserToItsCircleThanThePaperAtTheSameCount) {
  // A pipe of one segment along (every vertex on a rim, as IFC pipe segments come): the paper's
  // lagging vertices slide to points inside the chords, which add up around the circle; the
  // improved mode drops rim vertices (endpoints) first.
  ShapeOptions so;
  so.segments_around = 48;
  so.segments_along = 1;
  so.normals = ShapeNormals::Smooth;
  Mesh m = meshOf(makePipe({0.057, 2.0, 0.0525}, so));
  weldPrimitive(m.primitives[0]);
  SimplifyOptions improved, paper;
  paper.improved = false;
  for (SimplifyOptions* o : {&improved, &paper}) {
    o->target_ratio = 0.6;
    o->similarity_threshold = 0;
  }
  MeshSimplifyResult ri = simplifyMesh(m, improved, 1e-3), rp = simplifyMesh(m, paper, 1e-3);
  ASSERT_LE(ri.mesh.triangleCount(), size_t(0.6 * double(m.triangleCount())));
  ASSERT_LE(rp.mesh.triangleCount(), size_t(0.6 * double(m.triangleCount())));
  const double hi = hausdorff(m, ri.mesh), hp = hausdorff(m, rp.mesh);
  EXPECT_LT(hi, hp);
  // Dropping every other vertex of the 48-gon costs its sagitta: 57 mm (1 - cos 7.5 deg) = 0.49 mm.
  EXPECT_LT(hi, 0.5e-3);
  EXPECT_EQ(countEdges(ri.mesh).boundary_edges, countEdges(m).boundary_edges);
}

TEST(Simplify, ImprovedModeSimplifiesAFacetedThermostaticValveFurtherWithinTheBound) {
  // The EnEff thermostatic valve: a coarse faceted part where the paper's classes mark 1,309 of
  // 1,330 positions lagging or irreducible (docs/simplification.md).
  MEPACK_REQUIRE_SHARED_MODEL(path, "eneff-bim/1.2_BoilerGasRadiatorDomesticHotWater.ifc");
  auto read = readModel(path);
  ASSERT_TRUE(read.ok()) << read.error();
  Model model = read.take();
  weldVertices(model, {});
  const Mesh* valve = nullptr;
  for (const Component& c : model.components)
    if (c.mesh >= 0 && c.name.find("Thermostatic Valve") != std::string::npos) valve = &model.meshes[c.mesh];
  ASSERT_NE(valve, nullptr);
  SimplifyOptions improved, paper;
  paper.improved = false;
  for (SimplifyOptions* o : {&improved, &paper}) o->verify_topology = false;
  MeshSimplifyResult ri = simplifyMesh(*valve, improved, 1e-3), rp = simplifyMesh(*valve, paper, 1e-3);
  EXPECT_LT(double(ri.mesh.triangleCount()), 0.7 * double(rp.mesh.triangleCount()));
  EXPECT_LE(hausdorff(*valve, ri.mesh), 1e-3);
  EXPECT_LE(countEdges(ri.mesh).boundary_edges, countEdges(*valve).boundary_edges);
  EXPECT_LE(countEdges(ri.mesh).non_manifold_edges, countEdges(*valve).non_manifold_edges);
}

}  // namespace
}  // namespace mepack
