// Tests of InstanceOptions::stretch_segments (pipeline/instance_stretch.h): straight segments
// that differ only in length share one mesh through a scale along their axis, verified.
#include "pipeline/instance_stretch.h"

#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "assets/generator/shapes.h"
#include "formats/gltf_gpu_instancing.h"
#include "formats/model_io.h"
#include "pipeline/check_model.h"
#include "pipeline/instance.h"
#include "pipeline/weld.h"
#include "tests/instance_fixtures.h"
#include "tests/test_support.h"

using namespace mepack;
using namespace mepack::test;

namespace {

Mesh pipeMesh(double length, double radius = 0.03, double inner = 0, int around = 16, int along = 1) {
  ShapeOptions o;
  o.segments_around = around;
  o.segments_along = along;
  Mesh m;
  m.name = "pipe";
  m.primitives.push_back(makePipe({radius, length, inner}, o));
  return m;
}

// One component per part; the mesh is the part with `baked` applied to its vertices, placed by
// `placement`.
struct Part {
  Mesh mesh;
  Transform placement = kIdentityTransform;
  Transform baked = kIdentityTransform;
};
Model modelOf(const std::vector<Part>& parts, const std::string& ifc_class = "IfcPipeSegment") {
  Model model;
  for (size_t i = 0; i < parts.size(); ++i) {
    Mesh m = bakedMesh(parts[i].mesh, parts[i].baked);
    m.name = "part_" + std::to_string(i);
    model.meshes.push_back(m);
    Component c;
    c.name = "segment " + std::to_string(i);
    c.id = "id" + std::to_string(i);
    c.ifc_class = ifc_class;
    c.mesh = int32_t(i);
    c.transform = parts[i].placement;
    model.components.push_back(c);
  }
  WeldOptions wo;
  weldVertices(model, wo);
  return model;
}

// Largest deviation of a component's world geometry after the stage from before (unbounded).
double worldDeviation(const Model& before, const Model& after) {
  double worst = 0;
  for (size_t c = 0; c < before.components.size(); ++c) {
    Mesh b = bakedMesh(before.meshes[size_t(before.components[c].mesh)], before.components[c].transform);
    Mesh a = bakedMesh(after.meshes[size_t(after.components[c].mesh)], after.components[c].transform);
    worst = std::max(worst, symmetricDeviation(a, kIdentityTransform, b));
  }
  return worst;
}

InstanceOptions stretchOptions() {
  InstanceOptions o;
  o.stretch_segments = true;
  return o;
}

}  // namespace

TEST(InstanceStretch, SegmentAxisOfAPipeIsItsLocalZWithItsSection) {
  SegmentAxis a = findSegmentAxis(pipeMesh(1.25, 0.03));
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.local_axis, 2);
  EXPECT_NEAR(a.length(), 1.25, 1e-6);
  // A ring of 16 vertices on a 30 mm circle (and the cap centre): largest radius 30 mm.
  EXPECT_NEAR(a.section[2], 0.03, 1e-6);
  // Split along its length, the same prism.
  SegmentAxis two = findSegmentAxis(pipeMesh(1.25, 0.03, 0, 16, 2));
  ASSERT_TRUE(two.found);
  EXPECT_EQ(two.local_axis, 2);
}

TEST(InstanceStretch, SegmentAxisOfARotatedPipeIsFoundAlongItsPrincipalAxis) {
  Mesh turned = bakedMesh(pipeMesh(0.9), rotationTransform({0.3, 0.8, -0.5}, 0.7));
  SegmentAxis a = findSegmentAxis(turned);
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.local_axis, -1);
  EXPECT_NEAR(a.length(), 0.9, 1e-5);
}

TEST(InstanceStretch, ElbowsAndTeesAreNoSegments) {
  EXPECT_FALSE(findSegmentAxis(elbowMesh()).found);
  Mesh tee;
  tee.primitives.push_back(makeTee({0.05, 0.3, 0.05, 0.15}));
  EXPECT_FALSE(findSegmentAxis(tee).found);
}

TEST(InstanceStretch, PipesOfOtherLengthsMapOntoTheLongestWithinTheTolerance) {
  Model model = modelOf({{pipeMesh(3.0), translation(0, 0, 0)},
                         {pipeMesh(0.5), rotationTransform({0, 1, 0}, kPi / 2, {1, 2, 3})},
                         {pipeMesh(1.234), rotationTransform({0.2, 0.9, 0.4}, 0.6, {-3, 1, 2})},
                         // vertices turned by the exporter, placed by identity
                         {pipeMesh(2.0), kIdentityTransform, rotationTransform({1, 0, 0}, 0.3, {0, 5, 0})},
                         {pipeMesh(0.75, 0.03, 0, 16, 2), translation(4, 0, 0)}});
  Model before = model;
  Model rigid = model;
  InstanceStats without = instanceComponents(rigid);
  EXPECT_EQ(without.unique_meshes_after, 5u);
  EXPECT_EQ(without.stretched_matches, 0u);

  InstanceStats stats = instanceComponents(model, stretchOptions());
  EXPECT_EQ(checkModel(model), "");
  EXPECT_EQ(stats.unique_meshes_after, 1u);
  EXPECT_EQ(stats.stretched_matches, 4u);
  EXPECT_LE(stats.max_deviation, 0.001);
  EXPECT_LE(worldDeviation(before, model), 0.001);
  // The representative is the longest one; the others shrink along its axis.
  ASSERT_EQ(model.meshes.size(), 1u);
  EXPECT_NEAR(findSegmentAxis(model.meshes[0]).length(), 3.0, 1e-5);
  for (const Component& c : model.components) {
    EXPECT_LE(maxStretch(c.transform), 1 + 1e-9);
    std::array<double, 3> t, s;
    std::array<double, 4> q;
    EXPECT_TRUE(decomposeTrs(c.transform, t, q, s)) << c.name << ": a glTF node must stay TRS";
  }
}

TEST(InstanceStretch, OtherDiametersAndNonPrismsDoNotMap) {
  Mesh tee_short, tee_long;
  tee_short.primitives.push_back(makeTee({0.05, 0.3, 0.05, 0.15}));
  tee_long.primitives.push_back(makeTee({0.05, 0.5, 0.05, 0.15}));
  // A pipe with a flange-like collar at one end: a prism in its vertices' planes but not stretchable.
  Mesh collar = pipeMesh(1.0);
  {
    ShapeOptions o;
    Primitive ring = makePipe({0.06, 0.02, 0}, o);
    appendPrimitive(collar.primitives[0], ring, kIdentityTransform);
  }
  Mesh collar_long = pipeMesh(2.0);
  {
    ShapeOptions o;
    Primitive ring = makePipe({0.06, 0.02, 0}, o);
    appendPrimitive(collar_long.primitives[0], ring, kIdentityTransform);
  }
  Model model = modelOf({{pipeMesh(1.0, 0.03)},
                         {pipeMesh(2.0, 0.04), translation(1, 0, 0)},
                         {tee_short, translation(2, 0, 0)},
                         {tee_long, translation(3, 0, 0)},
                         {collar, translation(4, 0, 0)},
                         {collar_long, translation(5, 0, 0)}});
  Model before = model;
  InstanceStats stats = instanceComponents(model, stretchOptions());
  EXPECT_EQ(stats.unique_meshes_after, 6u);
  EXPECT_EQ(stats.stretched_matches, 0u);
  EXPECT_LE(worldDeviation(before, model), 1e-6);
}

TEST(InstanceStretch, RigidMembersFollowTheirRepresentativeOntoTheStretchedOne) {
  // Two classes of copies: three 0.6 m pipes and two 2.4 m pipes, turned.
  Model model = modelOf({{pipeMesh(0.6), translation(0, 0, 0)},
                         {pipeMesh(0.6), rotationTransform({0, 0, 1}, kPi / 2, {1, 0, 0})},
                         {pipeMesh(0.6), rotationTransform({1, 0, 0}, kPi / 2, {2, 0, 0})},
                         {pipeMesh(2.4), translation(3, 0, 0)},
                         {pipeMesh(2.4), rotationTransform({0, 1, 0}, kPi / 2, {4, 0, 0})}});
  Model before = model;
  InstanceStats stats = instanceComponents(model, stretchOptions());
  EXPECT_EQ(stats.unique_meshes_after, 1u);
  EXPECT_LE(worldDeviation(before, model), 0.001);
  ASSERT_EQ(stats.classes.size(), 1u);
  EXPECT_EQ(stats.classes[0].components, 5u);
  EXPECT_EQ(stats.classes[0].stretched, 3u);
}

TEST(InstanceStretch, ResultDoesNotDependOnThreadCount) {
  std::vector<Part> parts;
  for (int i = 0; i < 24; ++i)
    parts.push_back({pipeMesh(0.3 + 0.11 * i, i % 3 ? 0.03 : 0.045),
                     rotationTransform({double(i % 2), 1.0, double(i % 3)}, 0.2 * i, {double(i), 0, 0})});
  Model one = modelOf(parts), two = one;
  InstanceOptions o = stretchOptions();
  o.threads = 1;
  InstanceStats s1 = instanceComponents(one, o);
  o.threads = 2;
  InstanceStats s2 = instanceComponents(two, o);
  EXPECT_EQ(s1.unique_meshes_after, 2u);
  EXPECT_EQ(s1.unique_meshes_after, s2.unique_meshes_after);
  ASSERT_EQ(one.components.size(), two.components.size());
  for (size_t c = 0; c < one.components.size(); ++c) {
    EXPECT_EQ(one.components[c].mesh, two.components[c].mesh);
    EXPECT_EQ(one.components[c].transform, two.components[c].transform);
  }
  EXPECT_EQ(one.meshes.size(), two.meshes.size());
}

TEST(InstanceStretch, OptimizeWritesAValidFileWhoseSegmentsStayInPlace) {
  Model model = modelOf({{pipeMesh(3.0)},
                         {pipeMesh(0.5), rotationTransform({0, 1, 0}, kPi / 2, {1, 2, 3})},
                         {pipeMesh(1.7), rotationTransform({0.2, 0.9, 0.4}, 0.6, {-3, 1, 2})}});
  TempDir dir;
  ASSERT_TRUE(writeModel(model, dir.file("in.glb")).ok());
  for (const char* extra : {"", " -mi --mi-min 2"}) {
    std::string command = cliPath() + " optimize -i " + dir.file("in.glb") + " -o " + dir.file("out.glb") + " -r " +
                          dir.file("report.json") + " --instance-stretch --codec none" + extra;
    ASSERT_EQ(runCommand(command), 0) << command;
    std::string report;
    EXPECT_EQ(validateGltf(dir.file("out.glb"), &report), 0) << report;
    Result<Model> out = readModel(dir.file("out.glb"));
    ASSERT_TRUE(out.ok()) << out.error();
    ASSERT_EQ(out.value().components.size(), 3u);
    std::set<int32_t> meshes;
    for (const Component& c : out.value().components) meshes.insert(c.mesh);
    EXPECT_EQ(meshes.size(), 1u) << extra;
    EXPECT_LE(worldDeviation(model, out.value()), 0.001) << extra;
  }
}
