// Tests of the instancing stage: known answers on generated shapes (rotated and translated
// copies map to one mesh, other shapes do not, rebuilt instances stay within tolerance).
#include "pipeline/instance.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/gltf_gpu_instancing.h"
#include "formats/model_io.h"
#include "assets/generator/mep_generator.h"
#include "pipeline/check_model.h"
#include "pipeline/weld.h"
#include "tests/test_support.h"
#include "tests/instance_fixtures.h"

using namespace mepack;
using namespace mepack::test;

namespace {

// A model whose components each own a mesh with the placement baked in (identity transforms),
// as flattening exporters write them.
Model bakedModel(const std::vector<std::pair<Mesh, Transform>>& parts, const std::string& ifc_class = "IfcPipeFitting") {
  Model model;
  for (size_t i = 0; i < parts.size(); ++i) {
    Mesh m = bakedMesh(parts[i].first, parts[i].second);
    m.name = parts[i].first.name + "_" + std::to_string(i);
    model.meshes.push_back(m);
    Component c;
    c.name = "part " + std::to_string(i);
    c.id = "id" + std::to_string(i);
    c.ifc_class = ifc_class;
    c.properties.push_back({"Pset_Test", "Index", std::to_string(i), "", PropertyType::Integer});
    c.mesh = int32_t(i);
    model.components.push_back(c);
  }
  return model;
}

// The world-space geometry of a component as one mesh.
Mesh worldMesh(const Model& model, size_t c) {
  return bakedMesh(model.meshes[size_t(model.components[c].mesh)], model.components[c].transform);
}

// Largest deviation of any component's world geometry from the same component's before the stage
// (exact up to 5 cm; beyond, some value above 5 cm: enough for the assertions).
double worldDeviation(const Model& before, const Model& after) {
  double worst = 0;
  for (size_t c = 0; c < before.components.size(); ++c)
    worst = std::max(worst, symmetricDeviation(worldMesh(after, c), kIdentityTransform, worldMesh(before, c), 0.05));
  return worst;
}

}  // namespace

TEST(Instance, ElbowTranslatedAndRotatedMapsToOneMesh) {
  Mesh elbow = elbowMesh();
  Model model = bakedModel({{elbow, kIdentityTransform},
                            {elbow, translation(2, 0, 1)},
                            {elbow, rotationTransform({0, 0, 1}, kPi / 2, {0, 3, 0})},
                            {elbow, rotationTransform({1, 0, 0}, -kPi / 2, {4, 4, 4})},
                            {elbow, rotationTransform({0.2, 0.9, 0.4}, 0.6, {-3, 1, 2})}});
  Model before = model;
  InstanceStats stats = instanceComponents(model);
  EXPECT_EQ(checkModel(model), "");
  EXPECT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(stats.unique_meshes_before, 5u);
  EXPECT_EQ(stats.unique_meshes_after, 1u);
  EXPECT_EQ(stats.stored_triangles_after * 5, stats.stored_triangles_before);
  EXPECT_GE(stats.rotated_matches, 3u);  // relative to whichever copy represents the class
  EXPECT_LE(stats.max_deviation, 0.001);
  EXPECT_LE(worldDeviation(before, model), 0.001);
  ASSERT_EQ(model.components.size(), 5u);
  for (size_t c = 0; c < 5; ++c) {
    EXPECT_EQ(model.components[c].id, before.components[c].id);
    EXPECT_EQ(model.components[c].properties, before.components[c].properties);
  }
}

TEST(Instance, DuctWithOtherSegmentsAtAnArbitraryAngleMapsToOneMesh) {
  // Same surface, five segments instead of one, turned by 0.6 rad: full mode maps it (within
  // 1 mm); with the paper's vertex pairs Eq. 3 rejects it.
  std::vector<std::pair<Mesh, Transform>> parts = {
      {boxMesh(0.4, 0.25, 2.0, 1), translation(0, 0, 0)},
      {boxMesh(0.4, 0.25, 2.0, 1), translation(5, 0, 0)},
      {boxMesh(0.4, 0.25, 2.0, 5), rotationTransform({0.2, 1, 0.1}, 0.6, {3, -1, 2})}};
  Model model = bakedModel(parts, "IfcDuctSegment");
  Model vertex_pairs = model;
  Model before = model;
  InstanceStats stats = instanceComponents(model);
  EXPECT_EQ(stats.unique_meshes_after, 1u);
  EXPECT_LE(worldDeviation(before, model), 0.001);
  InstanceOptions options;
  options.surface_similarity = false;
  EXPECT_EQ(instanceComponents(vertex_pairs, options).unique_meshes_after, 2u);
}

TEST(Instance, PaperModeMapsTranslatedCopiesOnly) {
  Mesh elbow = elbowMesh();
  Model model = bakedModel({{elbow, kIdentityTransform},
                            {elbow, translation(2, 0, 1)},
                            {elbow, rotationTransform({0, 0, 1}, kPi / 2, {0, 3, 0})}});
  Model before = model;
  InstanceOptions options;
  options.mode = InstanceMode::Paper;
  options.exact_duplicates = false;  // the paper's own path: Eq. 1-3 decides
  InstanceStats stats = instanceComponents(model, options);
  EXPECT_EQ(model.meshes.size(), 2u);
  EXPECT_EQ(stats.similar_matches, 1u);
  EXPECT_EQ(stats.rotated_matches, 0u);
  EXPECT_LE(worldDeviation(before, model), 0.001);
}

TEST(Instance, TeeAndElbowOfTheSameSizeDoNotMap) {
  Model model = bakedModel({{elbowMesh(), kIdentityTransform}, {teeMesh(0.3, 0.05), translation(1, 0, 0)}});
  InstanceOptions options;
  options.compare_types = false;  // even without the type judgement
  options.bucket_by_signature = false;
  InstanceStats stats = instanceComponents(model, options);
  EXPECT_EQ(model.meshes.size(), 2u);
  EXPECT_EQ(stats.comparisons, 1u);
  // Rejected early (no alignment within the tolerance); Eq. 3 on their best alignment says
  // dissimilar too.
  EXPECT_EQ(stats.rejected_by_similarity + stats.rejected_by_verification, 1u);
  PairComparison pc = compareForInstancing(elbowMesh(), teeMesh(0.3, 0.05), options, 1.0, true);
  EXPECT_LT(pc.similarity, options.similarity_threshold);
  EXPECT_FALSE(pc.similar);
}

TEST(Instance, DifferentTypesDoNotMapUnlessAsked) {
  Mesh elbow = elbowMesh();
  Model model = bakedModel({{elbow, kIdentityTransform}, {elbow, translation(1, 0, 0)}});
  model.components[1].ifc_class = "IfcDuctFitting";
  Model copy = model;
  instanceComponents(model);
  EXPECT_EQ(model.meshes.size(), 2u);
  InstanceOptions options;
  options.compare_types = false;
  instanceComponents(copy, options);
  EXPECT_EQ(copy.meshes.size(), 1u);
}

TEST(Instance, DifferentMaterialsDoNotMapUnlessAsked) {
  Mesh elbow = elbowMesh();
  Mesh red = elbow;
  red.primitives[0].material = 1;
  Model model = bakedModel({{elbow, kIdentityTransform}, {red, translation(1, 0, 0)}});
  model.materials.resize(2);
  Model copy = model;
  instanceComponents(model);
  EXPECT_EQ(model.meshes.size(), 2u);
  InstanceOptions options;
  options.merge_materials = true;
  instanceComponents(copy, options);
  EXPECT_EQ(copy.meshes.size(), 1u);
}

TEST(Instance, PerturbedCopyAboveToleranceIsRejectedByVerification) {
  Mesh elbow = elbowMesh();
  Mesh noisy = perturbedMesh(elbow, 0.004);  // up to 4 mm per axis: Eq. 3 says similar, 1 mm says no
  Model model = bakedModel({{elbow, kIdentityTransform}, {noisy, translation(1, 0, 0)}});
  Model before = model;
  InstanceOptions options;
  options.bucket_by_signature = false;  // noise grows the area: this test is about verification
  InstanceStats stats = instanceComponents(model, options);
  EXPECT_EQ(model.meshes.size(), 2u);
  EXPECT_EQ(stats.rejected_by_verification, 1u);

  Model loose = before;
  options.tolerance = 0.02;
  stats = instanceComponents(loose, options);
  EXPECT_EQ(loose.meshes.size(), 1u);
  EXPECT_GT(stats.max_deviation, 0.001);
  EXPECT_LE(stats.max_deviation, 0.02);
  EXPECT_LE(worldDeviation(before, loose), 0.02);
}

TEST(Instance, SourceSharedMeshStaysTheRepresentative) {
  Mesh elbow = elbowMesh();
  Model model = bakedModel({{elbow, translation(5, 0, 0)}, {elbow, kIdentityTransform}});
  model.meshes[1].name = "shared";
  // Two more components already share mesh 1 through their transforms.
  for (int k = 0; k < 2; ++k) {
    Component c = model.components[1];
    c.id = "extra" + std::to_string(k);
    c.transform = translation(0, 2.0 + k, 0);
    model.components.push_back(c);
  }
  Model before = model;
  InstanceStats stats = instanceComponents(model);
  ASSERT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(model.meshes[0].name, "shared");
  EXPECT_EQ(stats.source_shared_components, 3u);
  EXPECT_LE(worldDeviation(before, model), 0.001);
}

TEST(Instance, ComponentTransformsAreComposedNotReplaced) {
  // Components that carry their placement in the transform (local meshes differ by a rotation).
  Mesh elbow = elbowMesh();
  Model model;
  model.meshes = {elbow, bakedMesh(elbow, rotationTransform({0, 1, 0}, kPi, {0.5, 0, 0}))};
  for (int i = 0; i < 2; ++i) {
    Component c;
    c.mesh = i;
    c.transform = multiply(translation(10.0 * i, 0, 3), rotationTransform({1, 0, 0}, 0.3 * i));
    model.components.push_back(c);
  }
  Model before = model;
  instanceComponents(model);
  EXPECT_EQ(model.meshes.size(), 1u);
  EXPECT_LE(worldDeviation(before, model), 0.001);
}

TEST(Instance, ScaledComponentTransformsVerifyInWorldUnits) {
  // The same local noise of 0.6 mm is 0.6 mm in the world at scale 1 and 6 mm at scale 10.
  Mesh elbow = elbowMesh();
  Mesh noisy = perturbedMesh(elbow, 0.0006);
  Model model;
  model.meshes = {elbow, noisy};
  for (int i = 0; i < 2; ++i) {
    Component c;
    c.mesh = i;
    model.components.push_back(c);
  }
  Model scaled = model;
  for (Component& c : scaled.components) c.transform = {10, 0, 0, 0, 0, 10, 0, 0, 0, 0, 10, 0, 0, 0, 0, 1};
  InstanceOptions options;
  options.bucket_by_signature = false;
  instanceComponents(model, options);
  instanceComponents(scaled, options);
  EXPECT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(scaled.meshes.size(), 2u);
}

TEST(Instance, ResultDoesNotDependOnThreadCount) {
  std::vector<std::pair<Mesh, Transform>> parts;
  Mesh elbow = elbowMesh(), tube = tubeMesh(), tee = teeMesh();
  for (int i = 0; i < 12; ++i) {
    const Mesh& m = i % 3 == 0 ? elbow : i % 3 == 1 ? tube : tee;
    parts.push_back({m, rotationTransform({0, 0, 1}, kPi / 2 * (i % 4), {double(i), 0, 0})});
  }
  Model a = bakedModel(parts, ""), b = a;
  InstanceOptions one, two;
  one.threads = 1;
  two.threads = 2;
  InstanceStats sa = instanceComponents(a, one);
  InstanceStats sb = instanceComponents(b, two);
  EXPECT_EQ(a.meshes.size(), 3u);
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (size_t c = 0; c < a.components.size(); ++c) {
    EXPECT_EQ(a.components[c].mesh, b.components[c].mesh);
    EXPECT_EQ(a.components[c].transform, b.components[c].transform);
  }
  EXPECT_EQ(sa.classes.size(), sb.classes.size());
}

TEST(Instance, ComponentsWithLevelsOfDetailAreLeftAlone) {
  Mesh elbow = elbowMesh();
  Model model = bakedModel({{elbow, kIdentityTransform}, {elbow, translation(1, 0, 0)}});
  model.meshes.push_back(elbowMesh(0.05, 0.1, 6, 8));
  model.components[1].lod_meshes = {2};
  instanceComponents(model);
  EXPECT_EQ(model.meshes.size(), 3u);
  EXPECT_EQ(checkModel(model), "");
}

TEST(Instance, OptimizeCommandMapsRotatedCopiesAndReportsTheStage) {
  Mesh elbow = elbowMesh();
  Model model = bakedModel({{elbow, kIdentityTransform},
                            {elbow, rotationTransform({0, 1, 0}, kPi / 2, {1, 0, 0})},
                            {elbow, rotationTransform({0, 0, 1}, kPi, {0, 2, 0})}});
  TempDir dir;
  ASSERT_TRUE(writeModel(model, dir.file("in.glb")).ok());
  std::string command = cliPath() + " optimize -i " + dir.file("in.glb") + " -o " + dir.file("out.glb") + " -r " +
                        dir.file("report.json") + " --similarity 0.99 --instance-tolerance 0.0005";
  ASSERT_EQ(runCommand(command), 0) << command;
  std::ifstream in(dir.file("report.json"));
  nlohmann::json report = nlohmann::json::parse(in);
  nlohmann::json stage;
  for (const auto& s : report["stages"])
    if (s["name"] == "instance") stage = s;
  ASSERT_TRUE(stage.is_object());
  EXPECT_EQ(stage["stats"]["unique_meshes"]["before"], 3);
  EXPECT_EQ(stage["stats"]["unique_meshes"]["after"], 1);
  EXPECT_LE(stage["stats"]["max_deviation_m"].get<double>(), 0.0005);
  Result<Model> out = readModel(dir.file("out.glb"));
  ASSERT_TRUE(out.ok()) << out.error();
  EXPECT_EQ(out.value().meshes.size(), 1u);
  EXPECT_EQ(out.value().components.size(), 3u);
  EXPECT_LE(worldDeviation(model, out.value()), 0.001);

  EXPECT_EQ(runCommand(cliPath() + " optimize -i " + dir.file("in.glb") + " -o " + dir.file("x.glb") +
                       " --instance-mode rotate 2>/dev/null"),
            2);
}

TEST(Instance, RealEngineKeepsItsSharingAndEveryInstanceWithinOneMillimetre) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "gltf-2cylinderengine/2CylinderEngine.gltf");
  Result<Model> read = readModel(path);
  ASSERT_TRUE(read.ok()) << read.error();
  Model model = read.take();
  Model before = model;
  InstanceStats stats = instanceComponents(model);
  EXPECT_EQ(checkModel(model), "");
  EXPECT_EQ(model.components.size(), before.components.size());
  EXPECT_LE(stats.unique_meshes_after, stats.unique_meshes_before);
  EXPECT_LE(stats.max_deviation, 0.001);
  // Every component's world geometry is where it was (units of this model: its own, at most 1 mm apart).
  EXPECT_LE(worldDeviation(before, model), 0.001);
}

namespace {

nlohmann::json glbJson(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < 20) return nullptr;
  uint32_t length = 0;
  std::memcpy(&length, bytes.data() + 12, 4);
  return nlohmann::json::parse(bytes.substr(20, length), nullptr, false);
}

}  // namespace

TEST(GpuInstancing, TrsDecompositionRebuildsTheTransform) {
  Transform t = multiply(rotationTransform({0.3, -0.4, 0.8}, 2.1, {5, -6, 7}),
                         Transform{2, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1});
  std::array<double, 3> tr, sc;
  std::array<double, 4> q;
  ASSERT_TRUE(decomposeTrs(t, tr, q, sc));
  double x = q[0], y = q[1], z = q[2], w = q[3];
  // Quaternion -> matrix, times scale, plus translation.
  double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
                 2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                 2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) EXPECT_NEAR(t[c * 4 + row], r[row * 3 + c] * sc[size_t(c)], 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(t[12 + k], tr[size_t(k)]);
  Transform mirror = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  Transform shear = {1, 0, 0, 0, 0.5, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_FALSE(decomposeTrs(mirror, tr, q, sc));
  EXPECT_FALSE(decomposeTrs(shear, tr, q, sc));
}

TEST(GpuInstancing, LargeGroupsBecomeOneInstancedNodeWithMetadataPerInstance) {
  Mesh elbow = elbowMesh();
  std::vector<std::pair<Mesh, Transform>> parts;
  for (int i = 0; i < 10; ++i) parts.push_back({elbow, rotationTransform({0, 1, 0}, kPi / 2 * i, {double(i), 0, 0})});
  parts.push_back({teeMesh(), translation(0, 5, 0)});  // a mesh of its own stays a plain node
  Model model = bakedModel(parts);
  instanceComponents(model);
  ASSERT_EQ(model.meshes.size(), 2u);
  TempDir dir;
  WriteOptions options;
  options.gpu_instancing = true;
  options.min_instances = 8;
  ASSERT_TRUE(writeModel(model, dir.file("mi.glb"), options).ok());
  nlohmann::json doc = glbJson(dir.file("mi.glb"));
  ASSERT_TRUE(doc.is_object());
  ASSERT_EQ(doc["nodes"].size(), 2u);
  const nlohmann::json& node = doc["nodes"][0];
  ASSERT_TRUE(node["extensions"].contains("EXT_mesh_gpu_instancing"));
  const nlohmann::json& attributes = node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
  EXPECT_EQ(doc["accessors"][attributes["TRANSLATION"].get<size_t>()]["count"], 10);
  EXPECT_TRUE(attributes.contains("ROTATION"));
  EXPECT_FALSE(attributes.contains("SCALE"));
  const nlohmann::json& instances = node["extras"]["mepack"]["instances"];
  ASSERT_EQ(instances.size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(instances[i]["id"], model.components[i].id);
    EXPECT_EQ(instances[i]["name"], model.components[i].name);
    EXPECT_EQ(instances[i]["properties"][0]["value"], std::to_string(i));
  }
  EXPECT_EQ(doc["nodes"][1]["extras"]["mepack"]["id"], model.components[10].id);
  std::string report;
  int errors = validateGltf(dir.file("mi.glb"), &report);
  if (errors < 0) GTEST_SKIP() << "gltf-validator unavailable: " << report;
  EXPECT_EQ(errors, 0) << report;

  // Reading it back gives every component again, with its metadata and its placement.
  Result<Model> back = readModel(dir.file("mi.glb"));
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back.value().components.size(), model.components.size());
  for (size_t c = 0; c < model.components.size(); ++c) {
    const Component& a = model.components[c];
    const Component* b = nullptr;
    for (const Component& x : back.value().components)
      if (x.id == a.id) b = &x;
    ASSERT_NE(b, nullptr) << a.id;
    EXPECT_EQ(b->name, a.name);
    EXPECT_EQ(b->properties, a.properties);
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(b->transform[k], a.transform[k], 1e-6);
  }

  // Below the threshold nothing changes: one node per component.
  options.min_instances = 11;
  ASSERT_TRUE(writeModel(model, dir.file("plain.glb"), options).ok());
  EXPECT_EQ(glbJson(dir.file("plain.glb"))["nodes"].size(), 11u);
}

// An inside-out copy (every triangle's winding reversed, as some exporters write mirrored
// parts) lies on the same surface: only the orientation check tells it apart. Mapped onto the
// normally wound elbow, it would be drawn with its faces (and lighting) turned around.
TEST(Instance, ElbowWithReversedWindingDoesNotMapOntoTheNormalOne) {
  // Thin and long (20 mm pipe, 2 m bend radius): Eq. 3 divides by the squared distances from the
  // centre, so for such parts it stays above delta (0.998) although every normal points the
  // other way, as for the inside-out pipes of bim2sim/hvac_heating (docs/similarity.md).
  Mesh elbow = elbowMesh(0.02, 2.0);
  Mesh inside_out = elbow;
  for (size_t t = 0; t + 2 < inside_out.primitives[0].indices.size(); t += 3)
    std::swap(inside_out.primitives[0].indices[t + 1], inside_out.primitives[0].indices[t + 2]);
  for (float& n : inside_out.primitives[0].normals) n = -n;
  EXPECT_GT(flippedAreaFraction(elbow, kIdentityTransform, inside_out), 0.99);
  EXPECT_LT(flippedAreaFraction(elbow, kIdentityTransform, elbow), 0.01);
  // Faces of both windings on one surface (a double-sided sheet) agree with either orientation.
  Mesh both = elbow;
  both.primitives[0].indices.insert(both.primitives[0].indices.end(), inside_out.primitives[0].indices.begin(),
                                    inside_out.primitives[0].indices.end());
  EXPECT_LT(flippedAreaFraction(both, kIdentityTransform, inside_out), 0.01);
  EXPECT_LT(flippedAreaFraction(both, kIdentityTransform, elbow), 0.01);
  for (InstanceMode mode : {InstanceMode::Full, InstanceMode::Paper}) {
    SCOPED_TRACE(instanceModeName(mode));
    Model model = bakedModel({{elbow, kIdentityTransform},
                              {inside_out, translation(1, 0, 0)},
                              {elbow, translation(0, 1, 0)},
                              {inside_out, multiply(translation(0, 0, 1), Transform{0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1})}});
    const Model before = model;
    InstanceOptions options;
    options.mode = mode;
    InstanceStats s = instanceComponents(model, options);
    // The normal elbows map onto each other and the inside-out ones onto each other, never across.
    EXPECT_EQ(s.unique_meshes_after, mode == InstanceMode::Full ? 2u : 3u);
    EXPECT_EQ(model.components[0].mesh, model.components[2].mesh);
    EXPECT_EQ(model.components[1].mesh == model.components[3].mesh, mode == InstanceMode::Full);  // paper: no rotations
    EXPECT_NE(model.components[0].mesh, model.components[1].mesh);
    EXPECT_GT(s.rejected_by_orientation, 0u);
    for (size_t c = 0; c < 4; ++c) {
      Mesh rebuilt = bakedMesh(model.meshes[size_t(model.components[c].mesh)], model.components[c].transform);
      Mesh original = bakedMesh(before.meshes[size_t(before.components[c].mesh)], before.components[c].transform);
      EXPECT_LT(flippedAreaFraction(original, kIdentityTransform, rebuilt), 0.01) << c;
    }
    // Without the check (orientation_tolerance 1) the distance test alone maps them: the bug.
    Model unchecked = before;
    options.orientation_tolerance = 1.0;
    instanceComponents(unchecked, options);
    EXPECT_EQ(unchecked.components[0].mesh, unchecked.components[1].mesh);
  }
}

// Re-centred classes compose their transforms through a general 4x4 inverse; every transform the
// stage writes must still be exactly affine, or readers drop the component (it happened to 4
// hangers of the checkin preset, written with a bottom-right entry of 1.0000000000000002).
TEST(Instance, EveryComposedTransformStaysExactlyAffine) {
  GeneratorOptions g;
  g.preset = GeneratorPreset::Checkin;
  Model model = generateMepModel(g);
  weldVertices(model, WeldOptions{});
  InstanceStats s = instanceComponents(model);
  EXPECT_GT(s.rotated_matches, 0u);
  size_t bad = 0;
  for (const Component& c : model.components)
    if (!transformProblem(c.transform).empty()) ++bad;
  EXPECT_EQ(bad, 0u);
}
