#include "pipeline/regenerate_normals.h"

#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "pipeline/check_model.h"

using namespace mepack;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Fixtures are triangle soups without normals (every triangle has its own three vertices), as
// faceted exports and simplified meshes often are: the stage must weld them itself.
void addTriangle(Primitive& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  for (const Vec3* v : {&a, &b, &c}) {
    p.indices.push_back(uint32_t(p.vertexCount()));
    for (double x : *v) p.positions.push_back(float(x));
  }
}

// Closed cylinder about the Y axis from y = 0 to y = height, caps fan-triangulated.
Primitive cylinder(int segments, double radius = 0.5, double height = 2.0) {
  Primitive p;
  auto rim = [&](int i, double y) {
    double a = 2 * kPi * i / segments;
    return Vec3{radius * std::cos(a), y, -radius * std::sin(a)};
  };
  for (int i = 0; i < segments; ++i) {
    Vec3 a = rim(i, 0), b = rim(i + 1, 0), c = rim(i + 1, height), d = rim(i, height);
    addTriangle(p, a, b, c);
    addTriangle(p, a, c, d);
  }
  for (int i = 1; i + 1 < segments; ++i) {
    addTriangle(p, rim(0, height), rim(i, height), rim(i + 1, height));
    addTriangle(p, rim(0, 0), rim(i + 1, 0), rim(i, 0));
  }
  return p;
}

Primitive box(double sx = 1, double sy = 2, double sz = 3) {
  Primitive p;
  auto corner = [&](int i) { return Vec3{(i & 1) ? sx : 0, (i & 2) ? sy : 0, (i & 4) ? sz : 0}; };
  // Each face as two triangles, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& f : faces) {
    addTriangle(p, corner(f[0]), corner(f[1]), corner(f[2]));
    addTriangle(p, corner(f[0]), corner(f[2]), corner(f[3]));
  }
  return p;
}

// UV sphere of radius 1 centred at the origin.
Primitive sphere(int segments, int rings) {
  Primitive p;
  auto point = [&](int i, int j) {
    double lon = 2 * kPi * i / segments, lat = kPi * j / rings;
    return Vec3{std::sin(lat) * std::cos(lon), std::cos(lat), -std::sin(lat) * std::sin(lon)};
  };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      Vec3 a = point(i, j), b = point(i, j + 1), c = point(i + 1, j + 1), d = point(i + 1, j);
      if (j > 0) addTriangle(p, a, b, d);
      if (j + 1 < rings) addTriangle(p, b, c, d);
    }
  return p;
}

Model modelOf(const Primitive& p) {
  Model model;
  model.meshes.emplace_back();
  model.meshes[0].primitives.push_back(p);
  model.components.emplace_back();
  model.components[0].mesh = 0;
  return model;
}

Vec3 normalAt(const Primitive& p, uint32_t v) { return {p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]}; }

// Distinct normals per position (positions compared exactly).
std::map<std::array<float, 3>, std::set<std::array<float, 3>>> normalsByPosition(const Primitive& p) {
  std::map<std::array<float, 3>, std::set<std::array<float, 3>>> result;
  for (size_t v = 0; v < p.vertexCount(); ++v)
    result[{p.positions[v * 3], p.positions[v * 3 + 1], p.positions[v * 3 + 2]}].insert(
        {p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]});
  return result;
}

class EveryMethod : public ::testing::TestWithParam<NormalMethod> {
 protected:
  NormalOptions options() const {
    NormalOptions o;
    o.method = GetParam();
    o.angle_degrees = 60;
    o.threads = 1;
    return o;
  }
};

}  // namespace

TEST_P(EveryMethod, CylinderGetsSmoothSidesAndSharpCapEdges) {
  Model model = modelOf(cylinder(16));
  NormalStats stats = regenerateNormals(model, options());
  ASSERT_EQ(checkModel(model), "");
  EXPECT_EQ(stats.regenerated, 1u);
  const Primitive& p = model.meshes[0].primitives[0];
  // Every corner of a side triangle has the radial normal; every cap corner the axis.
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    Vec3 face = normalized(triangleCross(p, t));
    for (int k = 0; k < 3; ++k) {
      uint32_t v = p.indices[t * 3 + k];
      Vec3 n = normalAt(p, v);
      if (std::abs(face[1]) > 0.99) {
        EXPECT_NEAR(n[1], face[1], 1e-6) << "cap corner";
      } else {
        Vec3 radial = normalized(Vec3{p.positions[v * 3], 0, p.positions[v * 3 + 2]});
        EXPECT_LT(angleBetween(n, radial), 1e-4) << "side corner of triangle " << t;
      }
    }
  }
  // 32 rim positions, each with one side normal and one cap normal: 64 vertices.
  auto by_position = normalsByPosition(p);
  EXPECT_EQ(by_position.size(), 32u);
  for (const auto& [position, normals] : by_position) EXPECT_EQ(normals.size(), 2u);
  EXPECT_EQ(p.vertexCount(), 64u);
}

TEST_P(EveryMethod, BoxKeepsThreeNormalsPerCorner) {
  for (bool skip : {true, false}) {
    Model model = modelOf(box());
    NormalOptions o = options();
    o.skip_accurate_meshes = skip;
    regenerateNormals(model, o);
    ASSERT_EQ(checkModel(model), "");
    const Primitive& p = model.meshes[0].primitives[0];
    auto by_position = normalsByPosition(p);
    ASSERT_EQ(by_position.size(), 8u);
    for (const auto& [position, normals] : by_position) {
      ASSERT_EQ(normals.size(), 3u);
      for (const auto& n : normals) {
        // Axis-aligned unit normals, one per face meeting at the corner.
        EXPECT_NEAR(std::abs(n[0]) + std::abs(n[1]) + std::abs(n[2]), 1.0, 1e-6);
      }
    }
    EXPECT_EQ(p.vertexCount(), 24u);
  }
}

TEST_P(EveryMethod, SphereGetsOneNormalPerVertex) {
  Model model = modelOf(sphere(24, 12));
  NormalStats stats = regenerateNormals(model, options());
  ASSERT_EQ(checkModel(model), "");
  EXPECT_EQ(stats.regenerated, 1u);
  EXPECT_EQ(stats.split_positions, 0u);
  const Primitive& p = model.meshes[0].primitives[0];
  EXPECT_EQ(p.vertexCount(), size_t(24 * 11 + 2));
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    Vec3 radial = normalized(vertexPosition(p, v));
    EXPECT_LT(angleBetween(normalAt(p, v), radial), 1.0 * kDeg);
  }
}

TEST_P(EveryMethod, IsTheSameForAnyThreadCount) {
  Model one;
  for (int i = 0; i < 12; ++i) {
    Mesh mesh;
    mesh.primitives.push_back(i % 3 == 0 ? cylinder(8 + i) : i % 3 == 1 ? sphere(10 + i, 7) : box(1, i + 1, 2));
    one.meshes.push_back(mesh);
  }
  Model many = one;
  NormalOptions o = options();
  o.threads = 1;
  NormalStats s1 = regenerateNormals(one, o);
  o.threads = 4;
  NormalStats s4 = regenerateNormals(many, o);
  EXPECT_EQ(s1.clusters, s4.clusters);
  EXPECT_EQ(s1.vertices_after, s4.vertices_after);
  for (size_t m = 0; m < one.meshes.size(); ++m) {
    EXPECT_EQ(one.meshes[m].primitives[0].normals, many.meshes[m].primitives[0].normals);
    EXPECT_EQ(one.meshes[m].primitives[0].indices, many.meshes[m].primitives[0].indices);
  }
}

INSTANTIATE_TEST_SUITE_P(Normals, EveryMethod,
                         ::testing::Values(NormalMethod::KMeans, NormalMethod::OnePass, NormalMethod::Crease),
                         [](const ::testing::TestParamInfo<NormalMethod>& info) {
                           return std::string(normalMethodName(info.param));
                         });

TEST(Normals, FlatShadingGivesEveryTriangleItsFaceNormal) {
  Model model = modelOf(cylinder(12));
  NormalOptions o;
  o.method = NormalMethod::Flat;
  regenerateNormals(model, o);
  const Primitive& p = model.meshes[0].primitives[0];
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    Vec3 face = normalized(triangleCross(p, t));
    for (int k = 0; k < 3; ++k) EXPECT_LT(angleBetween(normalAt(p, p.indices[t * 3 + k]), face), 1e-5);
  }
}

TEST(Normals, KeepChangesNothing) {
  Model model = modelOf(sphere(8, 5));
  Model before = model;
  NormalOptions o;
  o.method = NormalMethod::Keep;
  regenerateNormals(model, o);
  EXPECT_EQ(model.meshes[0].primitives[0].positions, before.meshes[0].primitives[0].positions);
  EXPECT_TRUE(model.meshes[0].primitives[0].normals.empty());
}

TEST(Normals, MostlyPlanarMeshWithNormalsIsLeftAlone) {
  Primitive p = box();
  p.normals.assign(p.positions.size(), 0.f);
  for (size_t v = 0; v < p.vertexCount(); ++v) p.normals[v * 3 + 1] = 1.f;  // deliberately odd
  Model model = modelOf(p);
  NormalStats stats = regenerateNormals(model, {});
  EXPECT_EQ(stats.kept_planar, 1u);
  EXPECT_EQ(stats.regenerated, 0u);
  EXPECT_EQ(model.meshes[0].primitives[0].normals, p.normals);
}

TEST(Normals, FinelyTessellatedCurveIsLeftAloneAndCoarseOneIsNot) {
  // 200 segments bend 1.8 degrees per edge: below the dense threshold of 2.5.
  Primitive fine = cylinder(200);
  fine.normals.assign(fine.positions.size(), 0.f);
  for (size_t v = 0; v < fine.vertexCount(); ++v) fine.normals[v * 3] = 1.f;
  Model model = modelOf(fine);
  NormalStats stats = regenerateNormals(model, {});
  EXPECT_EQ(stats.kept_dense, 1u);
  EXPECT_EQ(model.meshes[0].primitives[0].normals, fine.normals);

  Model coarse = modelOf(cylinder(24));
  stats = regenerateNormals(coarse, {});
  EXPECT_EQ(stats.regenerated, 1u);
  EXPECT_EQ(stats.kept_dense + stats.kept_planar, 0u);
}

// A flat grid of n x n squares at y = -1 next to a 16-segment cylinder, in one primitive: the
// cylinder's 16 side edges are its only curved edges (22.5 degrees each).
Primitive gridWithCylinder(int n) {
  Primitive p = cylinder(16);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      Vec3 a{2.0 + i, -1, double(j)}, b{2.0 + i, -1, j + 1.0}, c{3.0 + i, -1, j + 1.0}, d{3.0 + i, -1, double(j)};
      addTriangle(p, a, b, c);
      addTriangle(p, a, c, d);
    }
  return p;
}

NormalStats regenerateAs(const Primitive& p, const std::string& ifc_class, const std::string& name = "") {
  Model model = modelOf(p);
  model.components[0].ifc_class = ifc_class;
  model.components[0].name = name;
  return regenerateNormals(model, {});
}

TEST(Normals, ComponentTypeNamesPipesAndFittingsCurvedAndWallsPlanar) {
  auto hint = [](const std::string& ifc_class, const std::string& name) {
    Component c;
    c.ifc_class = ifc_class;
    c.name = name;
    return shapeHintForComponent(c);
  };
  EXPECT_EQ(hint("IfcPipeSegment", ""), ShapeHint::Curved);
  EXPECT_EQ(hint("IfcPipeFitting", "Elbow 90"), ShapeHint::Curved);
  EXPECT_EQ(hint("IfcValve", ""), ShapeHint::Curved);
  EXPECT_EQ(hint("IfcWallStandardCase", ""), ShapeHint::Planar);
  EXPECT_EQ(hint("IfcSlab", "round opening"), ShapeHint::Planar);  // the class wins over words
  EXPECT_EQ(hint("IfcBuildingElementProxy", "Heizungsrohr DN 20"), ShapeHint::Curved);
  EXPECT_EQ(hint("IfcFlowFitting", "Rohrbogen 90"), ShapeHint::Curved);
  EXPECT_EQ(hint("", "Elbow:Standard:1234"), ShapeHint::Curved);
  EXPECT_EQ(hint("IfcBuildingElementProxy", "Ground floor plate"), ShapeHint::Planar);  // "ground" is not "round"
  EXPECT_EQ(hint("IfcBuildingElementProxy", "Steel frame"), ShapeHint::Unknown);     // "steel" holds no "tee"
  EXPECT_EQ(hint("IfcDuctSegment", ""), ShapeHint::Unknown);  // round or rectangular: geometry decides
}

TEST(Normals, CurvedComponentTypeRegeneratesAMeshGeometryCallsMostlyPlanar) {
  // 16 curved edges among ~1,300: under 5%, so geometry alone keeps face normals.
  Primitive p = gridWithCylinder(20);
  NormalStats unknown = regenerateAs(p, "IfcBuildingElementProxy");
  EXPECT_EQ(unknown.kept_planar, 1u);
  EXPECT_EQ(unknown.regenerated, 0u);
  NormalStats valve = regenerateAs(p, "IfcValve");
  EXPECT_EQ(valve.typed_curved, 1u);
  EXPECT_EQ(valve.kept_planar, 0u);
  EXPECT_EQ(valve.regenerated, 1u);
  NormalStats named = regenerateAs(p, "", "Rohrbogen DN 50");
  EXPECT_EQ(named.regenerated, 1u);
}

TEST(Normals, PlanarComponentTypeKeepsFaceNormalsOnAFewCurvedEdges) {
  // 16 curved edges among ~150: over 5% (regenerated when the type is unknown) but under 25%.
  Primitive p = gridWithCylinder(4);
  NormalStats unknown = regenerateAs(p, "");
  EXPECT_EQ(unknown.regenerated, 1u);
  NormalStats wall = regenerateAs(p, "IfcWall");
  EXPECT_EQ(wall.typed_planar, 1u);
  EXPECT_EQ(wall.kept_planar, 1u);
  EXPECT_EQ(wall.regenerated, 0u);
  NormalOptions geometry_only;
  geometry_only.use_component_type = false;
  Model model = modelOf(p);
  model.components[0].ifc_class = "IfcWall";
  EXPECT_EQ(regenerateNormals(model, geometry_only).regenerated, 1u);
}

TEST(Normals, VerticesWithDifferentUvsStayApart) {
  Primitive p = box();
  // Give every original vertex its own uv: nothing may merge, but normals are still per face.
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    p.uvs.push_back(float(v));
    p.uvs.push_back(0.f);
  }
  Model model = modelOf(p);
  NormalOptions o;
  o.skip_accurate_meshes = false;
  regenerateNormals(model, o);
  const Primitive& out = model.meshes[0].primitives[0];
  EXPECT_EQ(out.vertexCount(), 36u);
  ASSERT_EQ(out.uvs.size(), 72u);
  for (size_t c = 0; c < out.indices.size(); ++c) EXPECT_EQ(out.uvs[out.indices[c] * 2], float(c));
}

TEST(Normals, DegenerateTriangleStillGetsAUnitNormal) {
  Primitive p = box();
  addTriangle(p, {0, 0, 0}, {0, 0, 0}, {1, 0, 0});
  Model model = modelOf(p);
  NormalOptions o;
  o.skip_accurate_meshes = false;
  regenerateNormals(model, o);
  ASSERT_EQ(checkModel(model), "");
  const Primitive& out = model.meshes[0].primitives[0];
  for (size_t v = 0; v < out.vertexCount(); ++v) EXPECT_NEAR(length(normalAt(out, v)), 1.0, 1e-6);
  EXPECT_EQ(out.triangleCount(), 13u);
}

TEST(Normals, MethodNamesRoundTrip) {
  for (NormalMethod m : {NormalMethod::Keep, NormalMethod::Flat, NormalMethod::KMeans, NormalMethod::OnePass,
                         NormalMethod::Crease}) {
    NormalMethod parsed = NormalMethod::Keep;
    ASSERT_TRUE(parseNormalMethod(normalMethodName(m), parsed));
    EXPECT_EQ(parsed, m);
  }
  NormalMethod unused;
  EXPECT_FALSE(parseNormalMethod("smooth", unused));
}

// Fan-level behaviour of the three clusterings, where they differ.

namespace {

// A fan of triangles around a vertex whose normals turn by `step` degrees about the X axis from
// one triangle to the next; consecutive triangles share an edge.
Fan bendingFan(int triangles, double step_degrees) {
  Fan fan;
  for (int i = 0; i < triangles; ++i) {
    double a = i * step_degrees * kDeg;
    fan.normals.push_back({0, std::cos(a), std::sin(a)});
    fan.weights.push_back(0.5);
    fan.others.push_back({uint32_t(i + 1), uint32_t(i + 2)});
  }
  return fan;
}

}  // namespace

TEST(NormalsFan, KMeansGrowsKUntilEveryClusterIsNarrowerThanBeta) {
  Fan fan = bendingFan(7, 20);  // spans 120 degrees
  std::vector<int> labels;
  FanClusterStats stats;
  int k = clusterFanKMeans(fan, 50 * kDeg, 32, labels, stats);
  EXPECT_EQ(k, 3);
  EXPECT_EQ(stats.kmeans_rounds, 3u);  // k = 1, 2, 3
  EXPECT_LT(largestClusterAngle(fan.normals, labels), 50 * kDeg);
}

TEST(NormalsFan, OnePassMeetsTheSameBoundWithoutSearchingOverK) {
  Fan fan = bendingFan(7, 20);
  std::vector<int> labels;
  int k = clusterFanOnePass(fan, 50 * kDeg, labels);
  EXPECT_EQ(k, 3);
  EXPECT_LT(largestClusterAngle(fan.normals, labels), 50 * kDeg);
}

TEST(NormalsFan, CreaseChainsASlowBendIntoOneGroup) {
  // Every neighbour step (20) is below the crease angle, so the whole 120-degree bend is one group.
  Fan fan = bendingFan(7, 20);
  std::vector<int> labels;
  EXPECT_EQ(clusterFanCrease(fan, 50 * kDeg, labels), 1);
  EXPECT_GT(largestClusterAngle(fan.normals, labels), 100 * kDeg);
}

TEST(NormalsFan, CreaseKeepsApartSimilarPlanesThatShareNoEdge) {
  // Two triangles 10 degrees apart that touch only at the vertex (a bow tie).
  Fan fan = bendingFan(2, 10);
  fan.others[1] = {7, 8};
  std::vector<int> labels, kmeans_labels;
  FanClusterStats stats;
  EXPECT_EQ(clusterFanCrease(fan, 50 * kDeg, labels), 2);
  EXPECT_EQ(clusterFanKMeans(fan, 50 * kDeg, 32, kmeans_labels, stats), 1);
}

TEST(NormalsFan, CoplanarTrianglesCountAsOneDirection) {
  Fan fan = bendingFan(4, 0);
  std::vector<int> labels;
  FanClusterStats stats;
  EXPECT_EQ(clusterFanKMeans(fan, 1e-9, 32, labels, stats), 1);
  EXPECT_EQ(clusterFanOnePass(fan, 1e-9, labels), 1);
}
