// OBJ reader: groups, materials, index forms, triangulation, and what it refuses.
#include <gtest/gtest.h>

#include <fstream>

#include "formats/model_io.h"
#include "formats/obj_reader.h"
#include "test_support.h"

using namespace mepack;

namespace {
Result<Model> parse(const std::string& text) { return readObjFromMemory(text.data(), text.size(), ""); }

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}
}  // namespace

TEST(ObjReader, EachObjectOrGroupBecomesAComponent) {
  Result<Model> model = parse(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
      "o Pipe\nf 1 2 3\n"
      "g Valve\nf 1 2 4\nf 2 3 4\n");
  ASSERT_TRUE(model.ok()) << model.error();
  ASSERT_EQ(model.value().components.size(), 2u);
  EXPECT_EQ(model.value().components[0].name, "Pipe");
  EXPECT_EQ(model.value().components[1].name, "Valve");
  EXPECT_EQ(model.value().meshes[size_t(model.value().components[1].mesh)].triangleCount(), 2u);
  // Each component only keeps the vertices it uses.
  EXPECT_EQ(model.value().meshes[0].vertexCount(), 3u);
}

TEST(ObjReader, PolygonsAreFanTriangulatedAndNegativeIndicesAreRelative) {
  Result<Model> model = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\nf -5 -4 -3 -2 -1\n");
  ASSERT_TRUE(model.ok()) << model.error();
  const Primitive& p = model.value().meshes[0].primitives[0];
  EXPECT_EQ(p.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  EXPECT_EQ(model.value().components[0].name, "object");  // faces before any o/g
}

TEST(ObjReader, CornersWithNormalsAndUvsBecomeDistinctVertices) {
  Result<Model> model = parse(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\nvn 0 0 -1\n"
      "f 1/1/1 2/2/1 3/1/1\nf 1/1/2 3/1/2 2/2/2\n");
  ASSERT_TRUE(model.ok()) << model.error();
  const Primitive& p = model.value().meshes[0].primitives[0];
  EXPECT_EQ(p.vertexCount(), 6u);  // same positions, two normals
  EXPECT_EQ(p.normals.size(), 18u);
  EXPECT_EQ(p.uvs.size(), 12u);
  EXPECT_EQ(p.normals[2], 1.f);
  EXPECT_EQ(p.normals[17], -1.f);
}

TEST(ObjReader, PrimitiveWithSomeCornersWithoutNormalsDropsNormals) {
  Result<Model> model = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3\n");
  ASSERT_TRUE(model.ok()) << model.error();
  EXPECT_TRUE(model.value().meshes[0].primitives[0].normals.empty());
}

TEST(ObjReader, MtlColoursBecomeMaterialsAndUsemtlSplitsPrimitives) {
  test::TempDir dir;
  writeText(dir.file("m.mtl"), "newmtl red\nKd 1 0 0\nnewmtl glass\nKd 0 0.5 1\nd 0.25\n");
  writeText(dir.file("m.obj"),
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
            "o Tank\nusemtl red\nf 1 2 3\nusemtl glass\nf 1 2 4\nusemtl red\nf 2 3 4\n");
  Result<Model> model = readModel(dir.file("m.obj"));
  ASSERT_TRUE(model.ok()) << model.error();
  ASSERT_EQ(model.value().materials.size(), 2u);
  EXPECT_EQ(model.value().materials[0].name, "red");
  EXPECT_EQ(model.value().materials[0].base_color, (std::array<float, 4>{1, 0, 0, 1}));
  EXPECT_EQ(model.value().materials[1].base_color, (std::array<float, 4>{0, 0.5f, 1, 0.25f}));
  ASSERT_EQ(model.value().components.size(), 1u);
  const Mesh& mesh = model.value().meshes[0];
  ASSERT_EQ(mesh.primitives.size(), 2u);
  EXPECT_EQ(mesh.primitives[0].material, 0);
  EXPECT_EQ(mesh.primitives[0].triangleCount(), 2u);
  EXPECT_EQ(mesh.primitives[1].material, 1);
}

TEST(ObjReader, MissingMtlIsAWarningNotAnError) {
  test::TempDir dir;
  writeText(dir.file("a.obj"), "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl steel\nf 1 2 3\n");
  Result<Model> model = readModel(dir.file("a.obj"));
  ASSERT_TRUE(model.ok()) << model.error();
  EXPECT_GE(model.value().warnings.size(), 2u);
  EXPECT_EQ(model.value().materials.size(), 1u);
  EXPECT_EQ(model.value().components[0].name, "a");
}

TEST(ObjReader, OutOfRangeIndexIsAnErrorNamingTheLine) {
  Result<Model> model = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.error(), "line 4: vertex index 4 out of range (3 defined)");
  EXPECT_FALSE(parse("v 0 0 0\nf 1 1 -2\n").ok());
  EXPECT_FALSE(parse("v 0 0 0\nf 1 1 0\n").ok());
  EXPECT_FALSE(parse("v 0 0 0\nf 1 1 99999999999999999999999\n").ok());
}

TEST(ObjReader, NonFiniteOrMalformedNumbersAreErrors) {
  EXPECT_NE(parse("v nan 0 0\n").error().find("non-finite"), std::string::npos);
  EXPECT_NE(parse("v 1e999 0 0\n").error().find("line 1"), std::string::npos);
  EXPECT_NE(parse("v 1 two 3\n").error().find("malformed vertex"), std::string::npos);
  EXPECT_NE(parse("v 0 0 0\nf 1/x 1 1\n").error().find("malformed face"), std::string::npos);
}

TEST(ObjReader, BinaryGarbageIsNotAnObjFile) {
  test::TempDir dir;
  std::string bytes(256, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = char(i * 37 + 11);
  writeText(dir.file("garbage.obj"), bytes);
  Result<Model> model = readModel(dir.file("garbage.obj"));
  ASSERT_FALSE(model.ok());
  EXPECT_NE(model.error().find("not an OBJ file"), std::string::npos) << model.error();
}
