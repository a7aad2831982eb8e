// Tests of InstanceOptions::share_parts (pipeline/instance_parts.h): a part that recurs at the
// same place in several meshes (the clamp ring of hangers with rods of other lengths) is stored
// once as a shared primitive; components keep their nodes, meshes and geometry.
#include "pipeline/instance_parts.h"

#include <set>

#include <gtest/gtest.h>

#include "assets/generator/shapes.h"
#include "compare/gltf_asset.h"
#include "compare/gltf_decode.h"
#include "formats/model_io.h"
#include "pipeline/check_model.h"
#include "pipeline/instance.h"
#include "pipeline/instance_geometry.h"
#include "pipeline/weld.h"
#include "tests/instance_fixtures.h"
#include "tests/test_support.h"

using namespace mepack;
using namespace mepack::test;

namespace {

Mesh hangerMesh(double rod_length, double pipe_radius = 0.038) {
  HangerShape shape;
  shape.pipe_radius = pipe_radius;
  shape.rod_length = rod_length;
  Mesh m;
  m.name = "hanger";
  m.primitives.push_back(makeHanger(shape));
  return m;
}

// One component per mesh, placed by `placements[i]`, welded as optimize does.
Model hangerModel(const std::vector<Mesh>& meshes) {
  Model model;
  for (size_t i = 0; i < meshes.size(); ++i) {
    model.meshes.push_back(meshes[i]);
    model.meshes.back().name = "hanger_" + std::to_string(i);
    Component c;
    c.name = "hanger " + std::to_string(i);
    c.id = "h" + std::to_string(i);
    c.ifc_class = "IfcDiscreteAccessory";
    c.mesh = int32_t(i);
    c.transform = rotationTransform({0, 1, 0}, 0.3 * double(i), {double(i), 0, 0});
    model.components.push_back(c);
  }
  WeldOptions wo;
  weldVertices(model, wo);
  return model;
}

double worldDeviation(const Model& before, const Model& after) {
  double worst = 0;
  for (size_t c = 0; c < before.components.size(); ++c) {
    Mesh b = bakedMesh(before.meshes[size_t(before.components[c].mesh)], before.components[c].transform);
    Mesh a = bakedMesh(after.meshes[size_t(after.components[c].mesh)], after.components[c].transform);
    // Compare as one soup each (the layouts of primitives differ).
    Mesh one_a, one_b;
    one_a.primitives.emplace_back();
    one_b.primitives.emplace_back();
    for (const Primitive& p : a.primitives) appendPrimitive(one_a.primitives[0], p);
    for (const Primitive& p : b.primitives) appendPrimitive(one_b.primitives[0], p);
    worst = std::max(worst, symmetricDeviation(one_a, kIdentityTransform, one_b));
  }
  return worst;
}

InstanceOptions partOptions() {
  InstanceOptions o;
  o.share_parts = true;
  return o;
}

}  // namespace

TEST(InstanceParts, HangersWithOtherRodLengthsStoreTheirRingOnce) {
  Model model = hangerModel({hangerMesh(0.40), hangerMesh(0.55), hangerMesh(0.81)});
  Model before = model;
  Model plain = model;
  InstanceStats without = instanceComponents(plain);
  EXPECT_EQ(without.unique_meshes_after, 3u);
  EXPECT_EQ(without.shared_parts, 0u);

  InstanceStats stats = instanceComponents(model, partOptions());
  EXPECT_EQ(checkModel(model), "");
  EXPECT_EQ(stats.unique_meshes_after, 3u);  // every hanger keeps its own mesh
  EXPECT_EQ(stats.shared_parts, 1u);
  EXPECT_EQ(stats.part_copies, 2u);
  ASSERT_EQ(model.meshes.size(), 3u);
  // Ring and rod, the ring first and bit for bit the same in every mesh.
  for (const Mesh& m : model.meshes) ASSERT_EQ(m.primitives.size(), 2u);
  EXPECT_TRUE(sameGeometry(model.meshes[0].primitives[0], model.meshes[1].primitives[0]));
  EXPECT_TRUE(sameGeometry(model.meshes[0].primitives[0], model.meshes[2].primitives[0]));
  EXPECT_FALSE(sameGeometry(model.meshes[0].primitives[1], model.meshes[1].primitives[1]));
  const size_t ring = model.meshes[0].primitives[0].triangleCount();
  EXPECT_EQ(stats.part_triangles_shared, 2 * ring);
  EXPECT_EQ(stats.stored_triangles_after, without.stored_triangles_after - 2 * ring);
  EXPECT_LE(stats.max_deviation, 1e-4);
  EXPECT_LE(worldDeviation(before, model), 1e-4);
}

TEST(InstanceParts, RingsOfOtherSizesOrPlacesAreNotShared) {
  Mesh moved = hangerMesh(0.5);
  for (Primitive& p : moved.primitives)
    for (size_t v = 0; v < p.vertexCount(); ++v) p.positions[v * 3] += 0.01f;  // the whole hanger 10 mm aside
  Model model = hangerModel({hangerMesh(0.4), hangerMesh(0.6, 0.03), moved});
  Model before = model;
  InstanceStats stats = instanceComponents(model, partOptions());
  EXPECT_EQ(stats.shared_parts, 0u);
  EXPECT_EQ(stats.part_meshes_split, 0u);
  for (const Mesh& m : model.meshes) EXPECT_EQ(m.primitives.size(), 1u);
  EXPECT_LE(worldDeviation(before, model), 1e-9);
}

TEST(InstanceParts, SubstitutionThatWouldExceedTheToleranceLeftIsRefused) {
  // Two meshes: the same box at the origin and a second box of another size further out.
  auto twoBoxes = [](double far_size, float shift) {
    Mesh m;
    m.primitives.push_back(makeBox({0.3, 0.3, 0.3}));
    for (float& x : m.primitives[0].positions) x += shift;
    appendPrimitive(m.primitives[0], makeBox({far_size, 0.1, 0.1}), translation(2, 0, 0));
    return m;
  };
  Model model = hangerModel({twoBoxes(0.2, 0), twoBoxes(0.4, 1e-4f)});
  PartSharingOptions o;
  o.quantum = 1e-3;  // the 0.1 mm shift stays in its grid cell: the same part, but it would move
  o.min_part_triangles = 1;
  std::vector<double> left_some(model.components.size(), 0.0);
  Model a = model;
  PartSharingStats taken = shareParts(a, left_some, o);
  EXPECT_EQ(taken.shared_parts, 1u);
  EXPECT_GT(taken.max_deviation, 1e-5);
  EXPECT_LE(taken.max_deviation, 2e-4);
  EXPECT_GT(left_some[1], 0.0);  // the copy's components carry the move
  // The components already used the whole tolerance: the copy may not move any more.
  std::vector<double> used(model.components.size(), 0.001);
  Model b = model;
  PartSharingStats refused = shareParts(b, used, o);
  EXPECT_EQ(refused.rejected, 1u);  // the copy; the stored one moves nothing
  EXPECT_EQ(refused.shared_parts, 0u);
  EXPECT_EQ(b.meshes[1].primitives.size(), 1u);
}

TEST(InstanceParts, OptimizeWritesTheSharedPartOnceInAValidFile) {
  Model model = hangerModel({hangerMesh(0.40), hangerMesh(0.55), hangerMesh(0.81), hangerMesh(1.2)});
  TempDir dir;
  ASSERT_TRUE(writeModel(model, dir.file("in.glb")).ok());
  size_t stored_plain = 0;
  for (const char* extra : {"", " --share-parts", " --share-parts --codec none", " --share-parts -mi --mi-min 2"}) {
    std::string command = cliPath() + " optimize -i " + dir.file("in.glb") + " -o " + dir.file("out.glb") + extra;
    ASSERT_EQ(runCommand(command), 0) << command;
    std::string report;
    EXPECT_EQ(validateGltf(dir.file("out.glb"), &report), 0) << extra << report;
    auto asset = compare::readGltfAsset(dir.file("out.glb"));
    ASSERT_TRUE(asset.ok()) << asset.error();
    const size_t stored = compare::storedTriangles(asset.value());
    if (std::string(extra).empty()) stored_plain = stored;
    else EXPECT_LT(stored, stored_plain * 2 / 3) << extra;  // four rings -> one
    Result<Model> out = readModel(dir.file("out.glb"));
    ASSERT_TRUE(out.ok()) << out.error();
    ASSERT_EQ(out.value().components.size(), 4u);
    EXPECT_LE(worldDeviation(model, out.value()), 0.001) << extra;
  }
}

TEST(InstanceParts, ResultDoesNotDependOnThreadCount) {
  std::vector<Mesh> meshes;
  for (int i = 0; i < 12; ++i) meshes.push_back(hangerMesh(0.3 + 0.07 * i, i % 2 ? 0.038 : 0.03));
  Model one = hangerModel(meshes), two = one;
  InstanceOptions o = partOptions();
  o.threads = 1;
  instanceComponents(one, o);
  o.threads = 2;
  instanceComponents(two, o);
  ASSERT_EQ(one.meshes.size(), two.meshes.size());
  for (size_t m = 0; m < one.meshes.size(); ++m) {
    ASSERT_EQ(one.meshes[m].primitives.size(), two.meshes[m].primitives.size());
    for (size_t k = 0; k < one.meshes[m].primitives.size(); ++k)
      EXPECT_TRUE(sameGeometry(one.meshes[m].primitives[k], two.meshes[m].primitives[k]));
  }
}

TEST(InstanceParts, AMeshTakesAtMostItsLargestSharedPartsAsPrimitives) {
  // Ten boxes of growing size shared by two meshes, and one box that differs.
  auto boxes = [](double odd_size) {
    Mesh m;
    m.primitives.emplace_back();
    for (int i = 0; i < 10; ++i)
      appendPrimitive(m.primitives[0], makeBox({0.1 + 0.01 * i, 0.1, 0.1}), translation(0.5 * i, 0, 0));
    appendPrimitive(m.primitives[0], makeBox({odd_size, 0.1, 0.1}), translation(0, 2, 0));
    return m;
  };
  Model model = hangerModel({boxes(0.2), boxes(0.4)});
  Model before = model;
  PartSharingOptions o;
  o.min_part_triangles = 1;
  o.max_parts_per_mesh = 8;
  std::vector<double> used;
  PartSharingStats stats = shareParts(model, used, o);
  EXPECT_EQ(stats.shared_parts, 8u);
  EXPECT_EQ(stats.part_copies, 8u);
  for (const Mesh& m : model.meshes) EXPECT_EQ(m.primitives.size(), 9u);  // 8 shared parts and the rest
  // All boxes have 12 triangles: the tie keeps the parts' order, so the first eight are shared.
  EXPECT_TRUE(sameGeometry(model.meshes[0].primitives[0], model.meshes[1].primitives[0]));
  EXPECT_LE(worldDeviation(before, model), 1e-9);
}
