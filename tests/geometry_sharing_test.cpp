// Geometry shared between meshes that differ only in material (pipeline/instance_geometry.h):
// the instancing stage matches them and keeps each component's materials; the glTF writer and
// every output encoding store the geometry once; decoding gives the components back.
#include "pipeline/instance_geometry.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/gltf_decode.h"
#include "formats/gltf_document.h"
#include "formats/model_io.h"
#include "pipeline/check_model.h"
#include "pipeline/instance.h"
#include "tests/instance_fixtures.h"
#include "tests/test_support.h"

using namespace mepack;
using namespace mepack::test;
using nlohmann::json;

namespace {

const Transform kPlacements[4] = {
    kIdentityTransform,
    {0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1},  // 90 degrees about z, 1 m along x
    {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 2, 0, 1},
    {1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 3, 1},  // 90 degrees about x, 3 m along z
};

// Four elbows with their placement baked in: components 0 and 2 red, 1 and 3 blue.
Model twoMaterialModel() {
  Model model;
  model.materials = {Material{"red", {1, 0, 0, 1}, 0, 1, false}, Material{"blue", {0, 0, 1, 1}, 0, 1, false}};
  for (size_t i = 0; i < 4; ++i) {
    Mesh m = bakedMesh(elbowMesh(), kPlacements[i]);
    m.name = "elbow_" + std::to_string(i);
    m.primitives[0].material = int32_t(i % 2);
    model.meshes.push_back(m);
    Component c;
    c.name = "elbow " + std::to_string(i);
    c.id = "id" + std::to_string(i);
    c.ifc_class = "IfcPipeFitting";
    c.mesh = int32_t(i);
    model.components.push_back(c);
  }
  return model;
}

std::string materialName(const Model& model, size_t component) {
  int32_t material = model.meshes[size_t(model.components[component].mesh)].primitives[0].material;
  return material >= 0 ? model.materials[size_t(material)].name : std::string();
}

double worldDeviation(const Model& a, const Model& b, size_t c) {
  Mesh wa = bakedMesh(a.meshes[size_t(a.components[c].mesh)], a.components[c].transform);
  Mesh wb = bakedMesh(b.meshes[size_t(b.components[c].mesh)], b.components[c].transform);
  return symmetricDeviation(wa, kIdentityTransform, wb, 0.05);
}

}  // namespace

TEST(GeometrySharing, MeshesOfDifferentMaterialsShareOneGeometryAndKeepTheirMaterials) {
  const Model before = twoMaterialModel();
  Model model = before;
  InstanceStats s = instanceComponents(model);
  EXPECT_EQ(s.unique_meshes_before, 4u);
  EXPECT_EQ(s.unique_geometries_before, 4u);
  EXPECT_EQ(s.unique_meshes_after, 2u);  // one per material
  EXPECT_EQ(s.unique_geometries_after, 1u);
  EXPECT_EQ(s.material_variants, 1u);
  EXPECT_EQ(s.stored_triangles_after, elbowMesh().triangleCount());
  ASSERT_EQ(model.meshes.size(), 2u);
  EXPECT_TRUE(sameGeometry(model.meshes[0].primitives[0], model.meshes[1].primitives[0]));
  EXPECT_NE(model.meshes[0].primitives[0].material, model.meshes[1].primitives[0].material);
  EXPECT_EQ(checkModel(model), "");
  for (size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(materialName(model, c), materialName(before, c)) << c;
    EXPECT_LE(worldDeviation(model, before, c), 1e-3) << c;
  }
  nlohmann::json j = instanceStatsJson(s);
  EXPECT_EQ(j["unique_geometries"]["after"], 1);
  EXPECT_EQ(j["material_variants"], 1);
}

TEST(GeometrySharing, WithoutSharingEachMaterialKeepsItsOwnGeometry) {
  Model model = twoMaterialModel();
  InstanceOptions options;
  options.share_geometry = false;
  InstanceStats s = instanceComponents(model, options);
  EXPECT_EQ(s.unique_meshes_after, 2u);
  EXPECT_EQ(s.unique_geometries_after, 2u);
  EXPECT_EQ(s.material_variants, 0u);
  EXPECT_EQ(s.stored_triangles_after, 2 * elbowMesh().triangleCount());
}

TEST(GeometrySharing, MeasureCountsEqualPrimitivesOnceWhateverTheirMaterial) {
  Model model = twoMaterialModel();
  model.meshes[1] = model.meshes[0];
  model.meshes[1].primitives[0].material = 1;
  GeometrySharing g = measureGeometrySharing(model);
  EXPECT_EQ(g.meshes, 4u);
  EXPECT_EQ(g.geometries, 3u);
  EXPECT_EQ(g.triangles, 3 * elbowMesh().triangleCount());
  model.meshes[1].primitives[0].positions[0] += 1e-3f;  // one float apart: not the same geometry
  EXPECT_EQ(measureGeometrySharing(model).geometries, 4u);
}

// Every encoding: both glTF meshes point at one set of accessors (and one compressed stream),
// with their own materials; the file validates; reading it back gives every component its
// geometry and material.
TEST(GeometrySharing, EveryOutputEncodingStoresTheGeometryOnceAndValidates) {
  const Model before = twoMaterialModel();
  Model model = before;
  instanceComponents(model);
  ASSERT_EQ(model.meshes.size(), 2u);
  struct Case {
    const char* name;
    OutputCodec codec;
    bool fallback;
    bool gpu_instancing;
    const char* extension;  // the primitive extension that must be shared too, or ""
  };
  const Case cases[] = {
      {"plain", OutputCodec::None, false, false, ""},
      {"mepack", OutputCodec::Mepack, false, false, "MEPACK_mesh_compression"},
      {"mepack-fallback", OutputCodec::Mepack, true, false, "MEPACK_mesh_compression"},
      {"draco", OutputCodec::Draco, false, false, "KHR_draco_mesh_compression"},
      {"quantize", OutputCodec::Quantize, false, false, ""},
      {"meshopt", OutputCodec::Meshopt, false, false, ""},
      {"plain-mi", OutputCodec::None, false, true, ""},
      {"mepack-mi", OutputCodec::Mepack, false, true, "MEPACK_mesh_compression"},
      {"meshopt-mi", OutputCodec::Meshopt, false, true, ""},
  };
  TempDir dir;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    WriteOptions options;
    options.encode.codec = c.codec;
    options.encode.mepack.fallback = c.fallback;
    options.gpu_instancing = c.gpu_instancing;
    options.min_instances = 2;
    options.share_geometry = true;
    const std::string path = dir.file(std::string(c.name) + ".glb");
    ASSERT_TRUE(writeModel(model, path, options).ok());
    Result<GltfDocument> doc = readGltfDocument(path);
    ASSERT_TRUE(doc.ok()) << doc.error();
    // Required mode lists stream locations in one table: resolve them into the primitives.
    ASSERT_TRUE(expandMepackTables(doc.value()).ok());
    const json& meshes = doc.value().json["meshes"];
    ASSERT_EQ(meshes.size(), 2u);
    const json& a = meshes[0]["primitives"][0];
    const json& b = meshes[1]["primitives"][0];
    EXPECT_EQ(a["attributes"], b["attributes"]);
    EXPECT_EQ(a["indices"], b["indices"]);
    EXPECT_NE(a["material"], b["material"]);
    if (*c.extension) {
      ASSERT_TRUE(a.contains("extensions") && a["extensions"].contains(c.extension));
      EXPECT_EQ(a["extensions"][c.extension], b["extensions"][c.extension]);
    }
    std::string report;
    EXPECT_EQ(validateGltf(path, &report), 0) << report;
    Result<Model> read = readModel(path);
    ASSERT_TRUE(read.ok()) << read.error();
    ASSERT_EQ(read.value().components.size(), 4u);
    // By id: EXT_mesh_gpu_instancing writes a group as one node, so the order read back differs.
    Model ordered = read.take();
    std::vector<Component> by_id;
    for (const Component& original : before.components)
      for (const Component& r : ordered.components)
        if (r.id == original.id) by_id.push_back(r);
    ASSERT_EQ(by_id.size(), 4u);
    ordered.components = by_id;
    for (size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(materialName(ordered, i), materialName(before, i)) << i;
      EXPECT_LE(worldDeviation(ordered, before, i), 2e-3) << i;  // the codecs' quantization is within 1 mm
    }
  }
}

TEST(GeometrySharing, WritersShareOnlyWhenAsked) {
  Model model = twoMaterialModel();
  instanceComponents(model);
  TempDir dir;
  for (bool share : {false, true}) {
    WriteOptions options;
    options.share_geometry = share;
    const std::string path = dir.file(share ? "shared.glb" : "plain.glb");
    ASSERT_TRUE(writeModel(model, path, options).ok());
    Result<GltfDocument> doc = readGltfDocument(path);
    ASSERT_TRUE(doc.ok()) << doc.error();
    // Required mode lists stream locations in one table: resolve them into the primitives.
    ASSERT_TRUE(expandMepackTables(doc.value()).ok());
    const json& meshes = doc.value().json["meshes"];
    ASSERT_EQ(meshes.size(), 2u);
    EXPECT_EQ(meshes[0]["primitives"][0]["attributes"] == meshes[1]["primitives"][0]["attributes"], share);
  }
}
