// glTF reader and writer: round trips, the real 2CylinderEngine model, validator checks, and
// the reader's handling of hierarchies, strips, quantized and sparse accessors.
#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/gltf_reader.h"
#include "formats/gltf_writer.h"
#include "formats/model_io.h"
#include "pipeline/check_model.h"
#include "test_support.h"

using namespace mepack;
using nlohmann::json;

namespace {

Primitive box(float size, bool with_extras) {
  Primitive p;
  // 8 corners, 12 triangles; normals point along +Z / -Z so they are exactly unit.
  for (int i = 0; i < 8; ++i) {
    p.positions.insert(p.positions.end(), {(i & 1) * size, ((i >> 1) & 1) * size, ((i >> 2) & 1) * size});
    p.normals.insert(p.normals.end(), {0.f, 0.f, (i >> 2) & 1 ? 1.f : -1.f});
    if (with_extras) {
      p.uvs.insert(p.uvs.end(), {float(i & 1), float((i >> 1) & 1)});
      p.colors.insert(p.colors.end(), {0.25f, 0.5f, 0.75f, 1.f});
    }
  }
  p.indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  return p;
}

// Two meshes, one shared by two components; a component without geometry; every metadata field.
Model fixtureModel() {
  Model model;
  Material steel;
  steel.name = "Steel";
  steel.base_color = {0.5f, 0.5f, 0.55f, 1.f};
  steel.metallic = 1.f;
  steel.roughness = 0.25f;
  Material glass;
  glass.name = "Glass";
  glass.base_color = {0.2f, 0.4f, 0.8f, 0.5f};
  glass.double_sided = true;
  model.materials = {steel, glass};

  Mesh pipe;
  pipe.name = "pipe";
  pipe.primitives.push_back(box(1.f, true));
  pipe.primitives[0].material = 0;
  Mesh valve;
  valve.name = "valve";
  valve.primitives.push_back(box(0.5f, false));
  valve.primitives.push_back(box(0.25f, false));
  valve.primitives[1].material = 1;
  model.meshes = {pipe, valve};

  Component a;
  a.name = "Pipe 1";
  a.id = "2O2Fr$t4X7Zf8NOew3FLOH";
  a.ifc_class = "IfcPipeSegment";
  a.predefined_type = "RIGIDSEGMENT";
  a.object_type = "Steel pipe";
  a.type_name = "Standard";
  a.storey = "Level 1";
  a.systems = {"Heating supply", "Loop A"};
  a.properties = {{"Pset_PipeSegmentTypeCommon", "NominalDiameter", "0.05", "m", PropertyType::Real},
                  {"Pset_PipeSegmentTypeCommon", "Reference", "DN50", "", PropertyType::String},
                  {"Pset_ManufacturerTypeInformation", "Manufacturer", "Acme", "", PropertyType::String},
                  {"Pset_Counts", "Joints", "4", "", PropertyType::Integer},
                  {"Pset_Flags", "IsExternal", "FALSE", "", PropertyType::Boolean}};
  a.mesh = 0;
  Component b = a;
  b.name = "Pipe 2";
  b.id = "3ab";
  b.properties.resize(1);
  b.systems.clear();
  // 90 degrees about Y, then a translation.
  b.transform = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0, 3.25, -2, 5.125, 1};
  Component c;
  c.name = "Valve";
  c.id = "valve-1";
  c.ifc_class = "IfcValve";
  c.mesh = 1;
  c.transform = translation(0.1, 0.2, 0.3);
  Component d;
  d.name = "Space";
  d.id = "space-1";
  d.ifc_class = "IfcSpace";
  d.mesh = -1;
  model.components = {a, b, c, d};
  model.properties = {{"Project", "Name", "Test project", "", PropertyType::String}};
  return model;
}

void expectSameModel(const Model& x, const Model& y) {
  ASSERT_EQ(x.components.size(), y.components.size());
  for (size_t i = 0; i < x.components.size(); ++i) {
    const Component& a = x.components[i];
    const Component& b = y.components[i];
    SCOPED_TRACE("component " + std::to_string(i));
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.ifc_class, b.ifc_class);
    EXPECT_EQ(a.predefined_type, b.predefined_type);
    EXPECT_EQ(a.object_type, b.object_type);
    EXPECT_EQ(a.type_name, b.type_name);
    EXPECT_EQ(a.storey, b.storey);
    EXPECT_EQ(a.systems, b.systems);
    EXPECT_EQ(a.properties, b.properties);
    EXPECT_EQ(a.transform, b.transform);
    EXPECT_EQ(a.mesh, b.mesh);
  }
  ASSERT_EQ(x.meshes.size(), y.meshes.size());
  for (size_t m = 0; m < x.meshes.size(); ++m) {
    ASSERT_EQ(x.meshes[m].primitives.size(), y.meshes[m].primitives.size());
    EXPECT_EQ(x.meshes[m].name, y.meshes[m].name);
    for (size_t k = 0; k < x.meshes[m].primitives.size(); ++k) {
      const Primitive& p = x.meshes[m].primitives[k];
      const Primitive& q = y.meshes[m].primitives[k];
      EXPECT_EQ(p.positions, q.positions);
      EXPECT_EQ(p.normals, q.normals);
      EXPECT_EQ(p.uvs, q.uvs);
      EXPECT_EQ(p.colors, q.colors);
      EXPECT_EQ(p.indices, q.indices);
      EXPECT_EQ(p.material, q.material);
    }
  }
  ASSERT_EQ(x.materials.size(), y.materials.size());
  for (size_t i = 0; i < x.materials.size(); ++i) {
    EXPECT_EQ(x.materials[i].name, y.materials[i].name);
    EXPECT_EQ(x.materials[i].base_color, y.materials[i].base_color);
    EXPECT_EQ(x.materials[i].metallic, y.materials[i].metallic);
    EXPECT_EQ(x.materials[i].roughness, y.materials[i].roughness);
    EXPECT_EQ(x.materials[i].double_sided, y.materials[i].double_sided);
  }
  EXPECT_EQ(x.properties, y.properties);
}

json readJsonFile(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// A GLB in memory from a JSON document and a BIN chunk.
std::vector<uint8_t> makeGlb(const json& doc, const std::vector<uint8_t>& bin) {
  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> padded_bin = bin;
  while (padded_bin.size() % 4) padded_bin.push_back(0);
  std::vector<uint8_t> out = glbHeader(text.size(), padded_bin.size());
  out.insert(out.end(), text.begin(), text.end());
  if (!padded_bin.empty()) {
    for (uint32_t x : {uint32_t(padded_bin.size()), uint32_t(0x004E4942)})
      for (int k = 0; k < 4; ++k) out.push_back(uint8_t(x >> (8 * k)));
    out.insert(out.end(), padded_bin.begin(), padded_bin.end());
  }
  return out;
}

template <class T>
void append(std::vector<uint8_t>& bin, std::initializer_list<T> values) {
  for (T v : values) {
    uint8_t bytes[sizeof(T)];
    std::memcpy(bytes, &v, sizeof(T));
    bin.insert(bin.end(), bytes, bytes + sizeof(T));
  }
}

}  // namespace

TEST(GltfIo, GlbRoundTripKeepsGeometryTransformsAndMetadata) {
  test::TempDir dir;
  Model model = fixtureModel();
  ASSERT_EQ(checkModel(model), "");
  std::string path = dir.file("fixture.glb");
  ASSERT_TRUE(writeModel(model, path).ok());
  Result<Model> back = readModel(path);
  ASSERT_TRUE(back.ok()) << back.error();
  expectSameModel(model, back.value());
}

TEST(GltfIo, GltfWithExternalOrEmbeddedBufferRoundTrips) {
  test::TempDir dir;
  Model model = fixtureModel();
  std::string path = dir.file("fixture.gltf");
  ASSERT_TRUE(writeModel(model, path).ok());
  EXPECT_TRUE(std::filesystem::exists(dir.file("fixture.bin")));
  EXPECT_EQ(readJsonFile(path)["buffers"][0]["uri"], "fixture.bin");
  Result<Model> back = readModel(path);
  ASSERT_TRUE(back.ok()) << back.error();
  expectSameModel(model, back.value());

  WriteOptions embed;
  embed.embed_buffers = true;
  std::string embedded = dir.file("embedded.gltf");
  ASSERT_TRUE(writeModel(model, embedded, embed).ok());
  EXPECT_FALSE(std::filesystem::exists(dir.file("embedded.bin")));
  Result<Model> back2 = readModel(embedded);
  ASSERT_TRUE(back2.ok()) << back2.error();
  expectSameModel(model, back2.value());
}

TEST(GltfIo, SharedMeshesStaySharedGltfMeshes) {
  test::TempDir dir;
  std::string path = dir.file("shared.gltf");
  ASSERT_TRUE(writeModel(fixtureModel(), path).ok());
  json doc = readJsonFile(path);
  ASSERT_EQ(doc["meshes"].size(), 2u);
  ASSERT_EQ(doc["nodes"].size(), 4u);
  EXPECT_EQ(doc["nodes"][0]["mesh"], 0);
  EXPECT_EQ(doc["nodes"][1]["mesh"], 0);
  EXPECT_EQ(doc["nodes"][2]["mesh"], 1);
  EXPECT_FALSE(doc["nodes"][3].contains("mesh"));
}

TEST(GltfIo, WriterDocumentFollowsTheDocumentedLayout) {
  test::TempDir dir;
  std::string path = dir.file("layout.gltf");
  ASSERT_TRUE(writeModel(fixtureModel(), path).ok());
  json doc = readJsonFile(path);
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  EXPECT_EQ(doc["asset"]["generator"], "mepack");
  EXPECT_EQ(doc["scene"], 0);
  EXPECT_EQ(doc["scenes"][0]["nodes"].size(), 4u);
  // Identity transforms are omitted, others written as matrix.
  EXPECT_FALSE(doc["nodes"][0].contains("matrix"));
  EXPECT_EQ(doc["nodes"][1]["matrix"].size(), 16u);
  const json& meta = doc["nodes"][0]["extras"]["mepack"];
  EXPECT_EQ(meta["class"], "IfcPipeSegment");
  EXPECT_EQ(meta["id"], "2O2Fr$t4X7Zf8NOew3FLOH");
  EXPECT_EQ(meta["properties"][0], json({{"set", "Pset_PipeSegmentTypeCommon"}, {"name", "NominalDiameter"},
                                         {"value", "0.05"}, {"unit", "m"}, {"type", "real"}}));
  EXPECT_EQ(meta["properties"][1], json({{"set", "Pset_PipeSegmentTypeCommon"}, {"name", "Reference"}, {"value", "DN50"}}));
  // Materials: alpha < 1 blends, doubleSided kept.
  EXPECT_FALSE(doc["materials"][0].contains("alphaMode"));
  EXPECT_EQ(doc["materials"][1]["alphaMode"], "BLEND");
  EXPECT_EQ(doc["materials"][1]["doubleSided"], true);
  // POSITION accessors carry exact min/max.
  int pos = doc["meshes"][1]["primitives"][0]["attributes"]["POSITION"];
  EXPECT_EQ(doc["accessors"][size_t(pos)]["min"], json({0.0, 0.0, 0.0}));
  EXPECT_EQ(doc["accessors"][size_t(pos)]["max"], json({0.5, 0.5, 0.5}));
  // Every bufferView starts 4-byte aligned.
  for (const json& view : doc["bufferViews"]) EXPECT_EQ(view.value("byteOffset", 0) % 4, 0);
  EXPECT_EQ(doc["asset"]["extras"]["mepack"]["properties"][0]["value"], "Test project");
}

TEST(GltfIo, WriterOutputPassesKhronosValidatorWithNoErrors) {
  test::TempDir dir;
  Model model = fixtureModel();
  // A mesh over 65535 vertices takes the uint32 index path.
  Primitive big;
  for (uint32_t i = 0; i < 70000; ++i) {
    big.positions.insert(big.positions.end(), {float(i % 300), float(i / 300), float(i % 7)});
  }
  for (uint32_t i = 0; i + 301 < 70000; i += 2) big.indices.insert(big.indices.end(), {i, i + 1, i + 300});
  model.meshes.push_back({"big", {big}});
  Component c;
  c.name = "big";
  c.mesh = 2;
  model.components.push_back(c);
  for (const char* name : {"valid.glb", "valid.gltf"}) {
    std::string path = dir.file(name);
    ASSERT_TRUE(writeModel(model, path).ok());
    std::string report;
    EXPECT_EQ(test::validateGltf(path, &report), 0) << report;
  }
  EXPECT_EQ(readJsonFile(dir.file("valid.gltf"))["accessors"].back()["componentType"], gltf::kUnsignedInt);
}

TEST(GltfIo, TwoCylinderEngineLoadsWithItsNodesMeshesAndTriangles) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "gltf-2cylinderengine/2CylinderEngine.gltf");
  GltfReadInfo info;
  Result<Model> model = readGltf(path, {}, &info);
  ASSERT_TRUE(model.ok()) << model.error();
  // The file has 82 nodes (67 with a mesh, 15 grouping nodes) over 29 meshes with 75,730
  // triangles; nodes reuse meshes, so 121,496 triangles are drawn.
  EXPECT_EQ(info.nodes, 82u);
  EXPECT_EQ(info.meshes, 29u);
  EXPECT_EQ(model.value().components.size(), 67u);
  EXPECT_EQ(model.value().meshes.size(), 29u);
  EXPECT_EQ(model.value().triangleCount(), 75730u);
  EXPECT_EQ(model.value().instancedTriangleCount(), 121496u);
  EXPECT_EQ(model.value().materials.size(), 34u);

  test::TempDir dir;
  std::string out = dir.file("engine.glb");
  ASSERT_TRUE(writeModel(model.value(), out).ok());
  std::string report;
  EXPECT_EQ(test::validateGltf(out, &report), 0) << report;
  Result<Model> back = readModel(out);
  ASSERT_TRUE(back.ok()) << back.error();
  expectSameModel(model.value(), back.value());
}

TEST(GltfIo, NodeHierarchyIsFlattenedIntoWorldTransforms) {
  std::vector<uint8_t> bin;
  append<float>(bin, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  json doc = json::parse(R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"name": "group", "translation": [10, 0, 0], "children": [1]},
                {"name": "child", "rotation": [0, 0.7071067811865476, 0, 0.7071067811865476], "scale": [2, 2, 2], "mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "buffers": [{"byteLength": 36}]})");
  std::vector<uint8_t> glb = makeGlb(doc, bin);
  Result<Model> model = readGltfFromMemory(glb.data(), glb.size(), "");
  ASSERT_TRUE(model.ok()) << model.error();
  ASSERT_EQ(model.value().components.size(), 1u);
  const Component& c = model.value().components[0];
  EXPECT_EQ(c.name, "child");
  EXPECT_EQ(c.id, "node-1");
  // (1,0,0) rotated 90 degrees about Y is (0,0,-1); scaled by 2, moved by the parent.
  auto p = transformPoint(c.transform, {1, 0, 0});
  EXPECT_NEAR(p[0], 10, 1e-12);
  EXPECT_NEAR(p[1], 0, 1e-12);
  EXPECT_NEAR(p[2], -2, 1e-12);
  // Non-indexed primitives get sequential indices.
  EXPECT_EQ(model.value().meshes[0].primitives[0].indices, (std::vector<uint32_t>{0, 1, 2}));
}

TEST(GltfIo, StripsAndFansBecomeTriangleListsAndLinesAreSkipped) {
  std::vector<uint8_t> bin;
  append<float>(bin, {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0});
  json doc = json::parse(R"({
      "asset": {"version": "2.0"}, "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 5},
                                 {"attributes": {"POSITION": 0}, "mode": 6},
                                 {"attributes": {"POSITION": 0}, "mode": 1}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"}],
      "bufferViews": [{"buffer": 0, "byteLength": 48}],
      "buffers": [{"byteLength": 48}]})");
  std::vector<uint8_t> glb = makeGlb(doc, bin);
  Result<Model> model = readGltfFromMemory(glb.data(), glb.size(), "");
  ASSERT_TRUE(model.ok()) << model.error();
  const Mesh& mesh = model.value().meshes[0];
  ASSERT_EQ(mesh.primitives.size(), 2u);
  EXPECT_EQ(mesh.primitives[0].indices, (std::vector<uint32_t>{0, 1, 2, 2, 1, 3}));  // strip: second flipped
  EXPECT_EQ(mesh.primitives[1].indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));  // fan around vertex 0
  ASSERT_FALSE(model.value().warnings.empty());
  EXPECT_NE(model.value().warnings.back().find("lines"), std::string::npos);
}

TEST(GltfIo, QuantizedStridedAndSparseAccessorsAreDecoded) {
  std::vector<uint8_t> bin;
  // Positions as int16 VEC3 with a stride of 8 (KHR_mesh_quantization style): 3 vertices.
  append<int16_t>(bin, {0, 0, 0, 0, 100, 0, 0, 0, 0, 100, 0, 0});
  // Normals as normalized int8 VEC3, stride 4.
  append<int8_t>(bin, {0, 0, 127, 0, 0, 127, 0, 0, 0, 0, -127, 0});
  // Sparse override of vertex 2's position: index (uint16) then value (int16 VEC3).
  append<uint16_t>(bin, {2, 0});
  append<int16_t>(bin, {0, 50, 0, 0});
  json doc = json::parse(R"({
      "asset": {"version": "2.0"},
      "extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"],
      "nodes": [{"mesh": 0, "scale": [0.01, 0.01, 0.01]}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}}]}],
      "accessors": [
        {"bufferView": 0, "componentType": 5122, "count": 3, "type": "VEC3",
         "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 3}}},
        {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3"}],
      "bufferViews": [
        {"buffer": 0, "byteLength": 24, "byteStride": 8},
        {"buffer": 0, "byteOffset": 24, "byteLength": 12, "byteStride": 4},
        {"buffer": 0, "byteOffset": 36, "byteLength": 2},
        {"buffer": 0, "byteOffset": 40, "byteLength": 6}],
      "buffers": [{"byteLength": 48}]})");
  std::vector<uint8_t> glb = makeGlb(doc, bin);
  Result<Model> model = readGltfFromMemory(glb.data(), glb.size(), "");
  ASSERT_TRUE(model.ok()) << model.error();
  const Primitive& p = model.value().meshes[0].primitives[0];
  EXPECT_EQ(p.positions, (std::vector<float>{0, 0, 0, 100, 0, 0, 0, 50, 0}));
  EXPECT_EQ(p.normals, (std::vector<float>{0, 0, 1, 0, 1, 0, 0, 0, -1}));
  EXPECT_NEAR(model.value().components[0].transform[0], 0.01, 1e-15);
}

TEST(GltfIo, ForeignExtrasBecomeLoosePropertiesInKeyOrder) {
  std::vector<uint8_t> bin;
  append<float>(bin, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  json doc = json::parse(R"({
      "asset": {"version": "2.0"},
      "nodes": [{"mesh": 0, "extras": {"ElementId": 1234, "Category": "Pipes", "Flow": 0.5, "Valid": true}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "buffers": [{"byteLength": 36}]})");
  std::vector<uint8_t> glb = makeGlb(doc, bin);
  Result<Model> model = readGltfFromMemory(glb.data(), glb.size(), "");
  ASSERT_TRUE(model.ok()) << model.error();
  std::vector<Property> expected = {{"", "Category", "Pipes", "", PropertyType::String},
                                    {"", "ElementId", "1234", "", PropertyType::Integer},
                                    {"", "Flow", "0.5", "", PropertyType::Real},
                                    {"", "Valid", "TRUE", "", PropertyType::Boolean}};
  EXPECT_EQ(model.value().components[0].properties, expected);
}

TEST(GltfIo, UnsupportedRequiredExtensionIsAClearError) {
  json doc = json::parse(R"({"asset": {"version": "2.0"}, "extensionsRequired": ["EXT_meshopt_compression"],
                             "extensionsUsed": ["EXT_meshopt_compression"]})");
  std::string text = doc.dump();
  Result<Model> model = readGltfFromMemory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "");
  ASSERT_FALSE(model.ok());
  EXPECT_NE(model.error().find("EXT_meshopt_compression"), std::string::npos) << model.error();
}

TEST(GltfIo, ReadErrorsNameTheFile) {
  test::TempDir dir;
  std::string path = dir.file("broken.glb");
  std::vector<uint8_t> glb = makeGlb(json::parse(R"({"asset": {"version": "2.0"}})"), {1, 2, 3, 4});
  glb.resize(glb.size() - 2);  // cut into the BIN chunk
  ASSERT_TRUE(writeFileAtomically(path, glb.data(), glb.size()).ok());
  Result<Model> model = readModel(path);
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.error(), path + ": truncated GLB (length in header past end of file)");
}

TEST(GltfIo, AtomicWriteLeavesNoTemporaryFiles) {
  test::TempDir dir;
  std::string path = dir.file("atomic.glb");
  ASSERT_TRUE(writeModel(fixtureModel(), path).ok());
  ASSERT_TRUE(writeModel(fixtureModel(), path).ok());  // replaces the existing file
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1u);

  // Missing folders are created.
  ASSERT_TRUE(writeModel(fixtureModel(), dir.file("new/folder/out.glb")).ok());
  EXPECT_TRUE(std::filesystem::exists(dir.file("new/folder/out.glb")));
  // A folder that cannot exist (its parent is a file): an error naming the output, nothing left.
  Status status = writeModel(fixtureModel(), dir.file("atomic.glb/out.glb"));
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("atomic.glb/out.glb"), std::string::npos) << status.message();
}

TEST(GltfIo, WriterHooksAddPrimitiveNodeAndDocumentExtensions) {
  GltfWriteHooks hooks;
  size_t primitives = 0;
  hooks.encode_primitive = [&](const Primitive& p, GltfBuilder& builder, json& out) {
    ++primitives;
    MEPACK_RETURN_IF_ERROR(encodePrimitiveDefault(p, builder, out));
    out["extensions"]["MEPACK_test"] = {{"triangles", p.triangleCount()}};
    builder.addExtensionUsed("MEPACK_test");
    return Status();
  };
  hooks.on_node = [](const Model& model, size_t c, GltfBuilder&, json& node) {
    node["extensions"]["MEPACK_test"] = {{"component", model.components[c].id}};
    return Status();
  };
  hooks.on_document = [](const Model& model, GltfBuilder& builder) {
    builder.document()["extensions"]["MEPACK_test"] = {{"components", model.components.size()}};
    return Status();
  };
  test::TempDir dir;
  std::string path = dir.file("hooks.gltf");
  ASSERT_TRUE(writeGltf(fixtureModel(), path, {}, hooks).ok());
  EXPECT_EQ(primitives, 3u);  // pipe 1 + valve 2; the shared mesh is written once
  json doc = readJsonFile(path);
  EXPECT_EQ(doc["extensionsUsed"], json({"MEPACK_test"}));
  EXPECT_EQ(doc["meshes"][1]["primitives"][1]["extensions"]["MEPACK_test"]["triangles"], 12);
  EXPECT_EQ(doc["nodes"][2]["extensions"]["MEPACK_test"]["component"], "valve-1");
  EXPECT_EQ(doc["extensions"]["MEPACK_test"]["components"], 4);
  std::string report;
  EXPECT_EQ(test::validateGltf(path, &report), 0) << report;
  // Unknown extensions that are not required do not stop our own reader.
  Result<Model> back = readModel(path);
  ASSERT_TRUE(back.ok()) << back.error();
  expectSameModel(fixtureModel(), back.value());
}

TEST(GltfIo, BufferViewHookCanReplaceBytesAndMoveViewsToAFallbackBuffer) {
  // The shape EXT_meshopt_compression needs: the view's real bytes live in buffer 0 under the
  // extension, the view itself points into a fallback buffer without data.
  GltfWriteHooks hooks;
  hooks.encode_buffer_view = [](GltfBuilder& builder, int view) -> Status {
    if (builder.viewJson(view).value("target", 0) != gltf::kElementArrayBuffer) return Status();
    std::vector<uint8_t>& bytes = builder.viewBytes(view);
    size_t offset = builder.appendToMainBuffer(bytes.data(), bytes.size());
    int fallback = builder.addBuffer({{"byteLength", bytes.size()}});
    json& v = builder.viewJson(view);
    v["extensions"]["TEST_compressed"] = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes.size()}};
    v["buffer"] = fallback;
    v["byteOffset"] = 0;
    bytes.clear();
    return Status();
  };
  Result<GltfOutput> out = buildGltf(fixtureModel(), {}, hooks, "", false);
  ASSERT_TRUE(out.ok()) << out.error();
  json doc = json::parse(out.value().json);
  ASSERT_EQ(doc["buffers"].size(), 2u);
  int moved = 0;
  for (const json& v : doc["bufferViews"])
    if (v.contains("extensions")) {
      ++moved;
      EXPECT_EQ(v["buffer"], 1);
      EXPECT_EQ(v["byteLength"], doc["buffers"][1]["byteLength"]);
      EXPECT_LE(v["extensions"]["TEST_compressed"]["byteOffset"].get<size_t>() + v["byteLength"].get<size_t>(),
                out.value().bin.size());
    }
  EXPECT_EQ(moved, 1);  // one shared index view
  EXPECT_EQ(doc["buffers"][0]["byteLength"], out.value().bin.size());
}

TEST(GltfIo, LodMeshesAreWrittenAsMsftLodNodes) {
  Model model = fixtureModel();
  model.meshes.push_back(model.meshes[1]);
  model.meshes.back().primitives.resize(1);
  model.components[2].lod_meshes = {2};
  test::TempDir dir;
  std::string path = dir.file("lod.gltf");
  ASSERT_TRUE(writeModel(model, path).ok());
  json doc = readJsonFile(path);
  EXPECT_EQ(doc["extensionsUsed"], json({"MSFT_lod"}));
  ASSERT_EQ(doc["nodes"].size(), 5u);
  EXPECT_EQ(doc["nodes"][2]["extensions"]["MSFT_lod"]["ids"], json({4}));
  EXPECT_EQ(doc["nodes"][4]["mesh"], 2);
  EXPECT_EQ(doc["nodes"][4]["matrix"], doc["nodes"][2]["matrix"]);
  EXPECT_EQ(doc["scenes"][0]["nodes"].size(), 4u);  // LOD nodes are reached through MSFT_lod only
  std::string report;
  EXPECT_EQ(test::validateGltf(path, &report), 0) << report;
  Result<Model> back = readModel(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back.value().components.size(), 4u);
}
