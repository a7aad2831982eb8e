// Bad-input corpus (issue 9): hostile and degenerate files of every input format run through the
// whole `mepack optimize` pipeline (every reader and every stage). Each must end in a clear
// one-line error with exit code 1 and no output file, or in a clean result that passes the
// glTF validator: never a crash, a hang or a partial output.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/model_io.h"
#include "pipeline/check_model.h"
#include "tests/test_support.h"

using namespace mepack;
using nlohmann::json;

namespace {

enum class Expect { Error, Clean, ErrorOrClean };

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

using test::readText;

std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    uint32_t v = uint8_t(bytes[i]) << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// A one-mesh glTF with an embedded buffer holding `positions` (xyz floats) and `indices` (uint32).
json triangleGltf(const std::vector<float>& positions, const std::vector<uint32_t>& indices) {
  std::string bytes(reinterpret_cast<const char*>(positions.data()), positions.size() * sizeof(float));
  size_t index_offset = bytes.size();
  bytes.append(reinterpret_cast<const char*>(indices.data()), indices.size() * sizeof(uint32_t));
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (size_t v = 0; v + 2 < positions.size(); v += 3)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], positions[v + k]);
      hi[k] = std::max(hi[k], positions[v + k]);
    }
  return json{
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", json::array({{{"nodes", json::array({0})}}})},
      {"nodes", json::array({{{"mesh", 0}, {"name", "part"}}})},
      {"meshes", json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}})}}})},
      {"buffers", json::array({{{"byteLength", bytes.size()},
                                {"uri", "data:application/octet-stream;base64," + base64(bytes)}}})},
      {"bufferViews", json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", index_offset}},
                                   {{"buffer", 0}, {"byteOffset", index_offset},
                                    {"byteLength", bytes.size() - index_offset}}})},
      {"accessors", json::array({{{"bufferView", 0},
                                  {"componentType", 5126},
                                  {"count", positions.size() / 3},
                                  {"type", "VEC3"},
                                  {"min", {lo[0], lo[1], lo[2]}},
                                  {"max", {hi[0], hi[1], hi[2]}}},
                                 {{"bufferView", 1}, {"componentType", 5125}, {"count", indices.size()},
                                  {"type", "SCALAR"}}})}};
}

const std::vector<float> kQuad = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};

// The same document as a GLB: the embedded buffer moves into the BIN chunk.
std::string toGlb(json gltf, const std::string& bin) {
  gltf["buffers"][0].erase("uri");
  gltf["buffers"][0]["byteLength"] = bin.size();
  std::string text = gltf.dump();
  while (text.size() % 4) text += ' ';
  std::string padded = bin;
  while (padded.size() % 4) padded += '\0';
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  return "glTF" + u32(2) + u32(uint32_t(12 + 8 + text.size() + 8 + padded.size())) + u32(uint32_t(text.size())) +
         "JSON" + text + u32(uint32_t(padded.size())) + std::string("BIN\0", 4) + padded;
}

std::string bufferBytes(const std::vector<float>& positions, const std::vector<uint32_t>& indices) {
  return std::string(reinterpret_cast<const char*>(positions.data()), positions.size() * sizeof(float)) +
         std::string(reinterpret_cast<const char*>(indices.data()), indices.size() * sizeof(uint32_t));
}

std::string triangleGlb(const std::vector<float>& positions, const std::vector<uint32_t>& indices) {
  return toGlb(triangleGltf(positions, indices), bufferBytes(positions, indices));
}

// Geometry that is legal but hostile to the stages: zero-area triangles, a repeated triangle, an
// edge shared by three triangles (non-manifold), a bow-tie vertex and a collinear sliver.
const std::vector<float> kDegeneratePositions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 2, 0, 0,
                                                 3, 3, 3, 4, 3, 3, 3, 4, 3, 5, 5, 5, 6, 6, 6, 7, 7, 7};
const std::vector<uint32_t> kDegenerateIndices = {0, 1, 2, 0, 1, 3, 0, 1, 4, 0, 1, 2, 0, 5, 1, 0, 0, 0,
                                                  6, 7, 8, 0, 6, 7, 9, 10, 11, 9, 9, 10};

// A minimal IFC4 file: project in millimetres, a storey, and `body` (entities numbered from #300).
std::string ifcFile(const std::string& body) {
  return "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('','',(''),(''),'','','');\n"
         "FILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n"
         "#1=IFCPROJECT('0Project00000000000000',$,'P',$,$,$,$,(#20),#10);\n"
         "#10=IFCUNITASSIGNMENT((#11));\n#11=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);\n"
         "#20=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05,#21,$);\n#21=IFCAXIS2PLACEMENT3D(#22,$,$);\n"
         "#22=IFCCARTESIANPOINT((0.,0.,0.));\n"
         "#23=IFCGEOMETRICREPRESENTATIONSUBCONTEXT('Body','Model',*,*,*,*,#20,$,.MODEL_VIEW.,$);\n"
         "#30=IFCSITE('0Site00000000000000000',$,'Site',$,$,#31,$,$,.ELEMENT.,$,$,$,$,$);\n#31=IFCLOCALPLACEMENT($,#21);\n"
         "#34=IFCBUILDINGSTOREY('0Storey000000000000000',$,'Level 1',$,$,#35,$,$,.ELEMENT.,0.);\n"
         "#35=IFCLOCALPLACEMENT(#31,#21);\n#36=IFCRELAGGREGATES('0RelAggProject00000000',$,$,$,#1,(#30));\n"
         "#37=IFCRELAGGREGATES('0RelAggSite00000000000',$,$,$,#30,(#34));\n" +
         body + "ENDSEC;\nEND-ISO-10303-21;\n";
}

// A pipe segment placed by `placement` whose body is the tessellated face set #301 over the
// point list #300 (`points`, "(x,y,z),(x,y,z),...") with triangles `triangles` ("(1,2,3),...").
std::string ifcTessellatedPipe(const std::string& points, const std::string& triangles,
                               const std::string& placement = "#35") {
  return "#300=IFCCARTESIANPOINTLIST3D((" + points + "));\n#301=IFCTRIANGULATEDFACESET(#300,$,$,(" + triangles +
         "),$);\n#400=IFCPIPESEGMENT('0PipeSegment0000000000',$,'Pipe',$,$,#401,#410,$,.RIGIDSEGMENT.);\n"
         "#401=IFCLOCALPLACEMENT(" + placement + ",#21);\n#410=IFCPRODUCTDEFINITIONSHAPE($,$,(#411));\n"
         "#411=IFCSHAPEREPRESENTATION(#23,'Body','Tessellation',(#301));\n"
         "#420=IFCRELCONTAINEDINSPATIALSTRUCTURE('0RelContained000000000',$,$,$,(#400),#34);\n";
}

const std::string kIfcQuadPoints = "(0.,0.,0.),(1000.,0.,0.),(1000.,1000.,0.),(0.,1000.,0.)";

class BadInputCorpus : public ::testing::Test {
 protected:
  // Runs `mepack optimize` on `input` (written into the temp dir) and checks the outcome.
  // `options` are extra `mepack optimize` flags (stages and codecs other than the defaults).
  void check(const std::string& name, const std::string& contents, Expect expect, const std::string& options = "") {
    SCOPED_TRACE(name + " " + options);
    std::string input = dir_.file(name);
    writeText(input, contents);
    run(input, expect, options);
  }

  void run(const std::string& input, Expect expect, const std::string& options = "") {
    std::string output = dir_.file("out.glb");
    std::string err = dir_.file("stderr.txt");
    std::filesystem::remove(output);
    // `timeout` turns a hang into exit 124; a crash shows as 128 + signal.
    std::string command = "timeout 120 '" + test::cliPath() + "' optimize -i '" + input + "' -o '" + output +
                          "' " + options + " 2>'" + err + "' >/dev/null";
    int code = test::runCommand(command);
    std::string message = readText(err);
    ASSERT_NE(code, 124) << "hang: " << input;
    ASSERT_TRUE(code == 0 || code == 1) << "exit " << code << " (crash?) on " << input << ": " << message;
    if (code == 1) {
      EXPECT_NE(expect, Expect::Clean) << input << " should load: " << message;
      EXPECT_FALSE(std::filesystem::exists(output)) << "partial output left for " << input;
      EXPECT_EQ(message.rfind("mepack:", 0), 0u) << "error is not a mepack one-liner: " << message;
      EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << "error is not one line: " << message;
    } else {
      EXPECT_NE(expect, Expect::Error) << input << " should have been refused";
      ASSERT_TRUE(std::filesystem::exists(output)) << "exit 0 without output for " << input;
      std::string report;
      EXPECT_EQ(test::validateGltf(output, &report), 0) << report;
    }
    // Nothing else (temporary files) may be left beside the output.
    for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
      std::string leaf = entry.path().filename().string();
      EXPECT_TRUE(leaf == "out.glb" || leaf == "stderr.txt" || entry.path().string() == input ||
                  leaf.find("input") == 0)
          << "stray file " << leaf;
    }
  }

  test::TempDir dir_;
};

}  // namespace

TEST_F(BadInputCorpus, EmptyFilesOfEveryFormatFailCleanly) {
  for (const char* name : {"input.glb", "input.gltf", "input.obj", "input.ifc"}) check(name, "", Expect::ErrorOrClean);
  check("input.glb", "", Expect::Error);
  check("input.ifc", "", Expect::Error);
}

TEST_F(BadInputCorpus, GarbageBytesOfEveryFormatFailCleanly) {
  std::string garbage;
  uint32_t state = 12345;
  for (int i = 0; i < 4096; ++i) {
    state = state * 1664525u + 1013904223u;
    garbage += char(state >> 24);
  }
  check("input.glb", garbage, Expect::Error);
  check("input.gltf", garbage, Expect::Error);
  check("input.ifc", garbage, Expect::Error);
  check("input.obj", garbage, Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, NonFiniteCoordinatesAreRefusedInEveryFormat) {
  std::vector<float> nan_quad = kQuad;
  nan_quad[4] = std::nanf("");
  check("input-nan.gltf", triangleGltf(nan_quad, {0, 1, 2, 0, 2, 3}).dump(), Expect::Error);
  std::vector<float> inf_quad = kQuad;
  inf_quad[0] = INFINITY;
  check("input-inf.gltf", triangleGltf(inf_quad, {0, 1, 2, 0, 2, 3}).dump(), Expect::Error);
  check("input-nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", Expect::Error);
  check("input-inf.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n", Expect::Error);
}

TEST_F(BadInputCorpus, IndicesOutOfRangeAreRefused) {
  check("input.gltf", triangleGltf(kQuad, {0, 1, 2, 0, 2, 7}).dump(), Expect::Error);
  check("input.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n", Expect::Error);
  check("input-neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -7\n", Expect::Error);
}

TEST_F(BadInputCorpus, HugeDeclaredCountsAreRefusedWithoutAllocating) {
  json gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  gltf["accessors"][0]["count"] = 4000000000ull;
  check("input-count.gltf", gltf.dump(), Expect::Error);
  gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  gltf["buffers"][0]["byteLength"] = 1ull << 40;
  check("input-buffer.gltf", gltf.dump(), Expect::Error);
}

// Every stage and codec that is not on by default, each run on the degenerate input.
const char* const kStageVariants[] = {
    "--simplify-algorithm classic -si 0.2",
    "--instance-mode full --no-type-check -mi --mi-min 2",
    "--normals onepass --normals-all --lod 2",
    "--normals crease --codec draco",
    "--normals flat -vp 10 -vn 12",
    "--no-weld --no-instance --no-simplify --normals keep --no-compress --fallback",
    "--mepack --preset-dictionary --normal-codec spherical --fallback",
    "-cc -mi --mi-min 2",
    "--codec quantize",
};

TEST_F(BadInputCorpus, DegenerateAndNonManifoldGeometryGivesACleanResult) {
  // Zero-area triangles, a repeated triangle and an edge shared by three triangles (non-manifold),
  // plus a bow-tie vertex: every stage must cope and the output must stay valid.
  std::string gltf = triangleGltf(kDegeneratePositions, kDegenerateIndices).dump();
  check("input-degenerate.gltf", gltf, Expect::Clean);
  check("input-degenerate.glb", triangleGlb(kDegeneratePositions, kDegenerateIndices), Expect::Clean);
  check("input-degenerate.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 0 -1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 2 5\nf 1 2 3\nf 1 6 2\n"
        "f 1 1 1\nf 1 2 2\nf 1 2 6\n",
        Expect::Clean);
  // Only degenerate triangles: nothing with area is left for the stages.
  check("input-all-degenerate.gltf", triangleGltf(kQuad, {0, 0, 0, 1, 1, 2, 3, 3, 3}).dump(), Expect::ErrorOrClean);
  for (const char* options : kStageVariants) check("input-degenerate.gltf", gltf, Expect::Clean, options);
}

TEST_F(BadInputCorpus, TruncatedGltfAndGlbFailCleanly) {
  std::string glb = triangleGlb(kQuad, {0, 1, 2, 0, 2, 3});
  for (size_t cut : {size_t(4), size_t(11), size_t(12), size_t(19), size_t(20), glb.size() / 2, glb.size() - 8,
                     glb.size() - 1})
    check("input-truncated.glb", glb.substr(0, cut), Expect::Error);
  std::string gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3}).dump();
  for (size_t cut : {size_t(1), gltf.size() / 3, gltf.size() / 2, gltf.size() - 1})
    check("input-truncated.gltf", gltf.substr(0, cut), Expect::Error);
  // A valid header whose chunks are garbage.
  std::string garbage = glb.substr(0, 20);
  for (size_t i = 20; i < glb.size(); ++i) garbage += char((i * 2654435761u) >> 13);
  check("input-garbage-chunks.glb", garbage, Expect::Error);
}

TEST_F(BadInputCorpus, HostileGeometryInAGlbIsRefusedLikeInAGltf) {
  std::vector<float> nan_quad = kQuad;
  nan_quad[4] = std::nanf("");
  check("input-nan.glb", triangleGlb(nan_quad, {0, 1, 2, 0, 2, 3}), Expect::Error);
  std::vector<float> inf_quad = kQuad;
  inf_quad[2] = -INFINITY;
  check("input-inf.glb", triangleGlb(inf_quad, {0, 1, 2, 0, 2, 3}), Expect::Error);
  check("input-range.glb", triangleGlb(kQuad, {0, 1, 2, 0, 2, 4}), Expect::Error);
  json gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  gltf["accessors"][1]["count"] = 0xFFFFFFFFull;
  check("input-count.glb", toGlb(gltf, bufferBytes(kQuad, {0, 1, 2, 0, 2, 3})), Expect::Error);
  gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  gltf["bufferViews"][1]["byteOffset"] = 0xFFFFFFF0ull;
  check("input-offset.glb", toGlb(gltf, bufferBytes(kQuad, {0, 1, 2, 0, 2, 3})), Expect::Error);
}

TEST_F(BadInputCorpus, HugeButFiniteCoordinatesEndCleanly) {
  // Finite in the file, but far beyond any building: squared lengths and grid cells overflow.
  std::vector<float> huge = {0, 0, 0, 3e38f, 0, 0, 3e38f, 3e38f, 0, -3e38f, 1, 0};
  check("input-huge.gltf", triangleGltf(huge, {0, 1, 2, 0, 2, 3}).dump(), Expect::ErrorOrClean);
  std::vector<float> far = {1e30f, 1e30f, 1e30f, 1e30f + 1e24f, 1e30f, 1e30f, 1e30f, 1e30f + 1e24f, 1e30f};
  check("input-far.gltf", triangleGltf(far, {0, 1, 2}).dump(), Expect::ErrorOrClean);
  check("input-huge.obj", "v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n", Expect::Error);  // beyond float: infinite
  check("input-far.obj", "v 3e38 0 0\nv -3e38 0 0\nv 0 3e38 0\nf 1 2 3\n", Expect::ErrorOrClean);
  json node_scale = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  node_scale["nodes"][0]["scale"] = {1e38, 1e38, 1e38};
  check("input-scale.gltf", node_scale.dump(), Expect::ErrorOrClean);
  node_scale["nodes"][0]["scale"] = {0, 0, 0};
  check("input-zero-scale.gltf", node_scale.dump(), Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, TruncatedAndHostileObjEndsCleanly) {
  std::string obj = "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf 1/1/1 2/1/1 3/1/1 4/1/1\n";
  for (size_t cut = 1; cut < obj.size(); cut += 7) check("input-truncated.obj", obj.substr(0, cut), Expect::ErrorOrClean);
  check("input-overflow.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9223372036854775808\n", Expect::Error);
  check("input-lowest.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\n", Expect::Error);
  std::string many = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf";
  for (int i = 0; i < 70000; ++i) many += " 1 2 3";
  check("input-corners.obj", many + "\n", Expect::Error);
  check("input-lines-only.obj", "v 0 0 0\nv 1 0 0\nl 1 2\nf 1 2\n", Expect::ErrorOrClean);
  check("input-slashes.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2// 3///\n", Expect::Error);
}

TEST_F(BadInputCorpus, EmptyModelGivesACleanResultOrAClearError) {
  check("input-empty.gltf", R"({"asset":{"version":"2.0"}})", Expect::ErrorOrClean);
  check("input-nomesh.gltf", R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"name":"n"}]})",
        Expect::ErrorOrClean);
  check("input-empty.obj", "# nothing here\n", Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, DeepAndCyclicNodeHierarchiesNeverCrash) {
  json gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  const int depth = 100000;  // recursion of this depth overflows an 8 MiB stack
  json nodes = json::array();
  for (int i = 0; i < depth; ++i) {
    json node = {{"name", "n" + std::to_string(i)}, {"translation", {0.001, 0, 0}}};
    if (i + 1 < depth) node["children"] = json::array({i + 1});
    else node["mesh"] = 0;
    nodes.push_back(node);
  }
  gltf["nodes"] = nodes;
  check("input-deep.gltf", gltf.dump(), Expect::ErrorOrClean);
  check("input-deep.glb", toGlb(gltf, bufferBytes(kQuad, {0, 1, 2, 0, 2, 3})), Expect::ErrorOrClean);
  gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  gltf["nodes"] = json::array({{{"children", {1}}}, {{"children", {0}}, {"mesh", 0}}});
  check("input-cycle.gltf", gltf.dump(), Expect::Error);
}

TEST_F(BadInputCorpus, TruncatedAndHostileIfcFailsCleanly) {
  const std::string header =
      "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('','',(''),(''),'','','');\n"
      "FILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n";
  check("input-header-only.ifc", header, Expect::ErrorOrClean);
  check("input-truncated.ifc", header + "#1=IFCPROJECT('0YvctVUKr0kugbFTf53O9L',$,'P',$,$,$,$,(#2),#3);\n#2=IFCGEOMETRICREPRESENTATIONCONTE",
        Expect::ErrorOrClean);
  // A placement that is its own parent: a reader that follows it naively recurses forever.
  check("input-cycle.ifc",
        header +
            "#1=IFCCARTESIANPOINT((0.,0.,0.));\n#2=IFCAXIS2PLACEMENT3D(#1,$,$);\n#3=IFCLOCALPLACEMENT(#3,#2);\n"
            "#4=IFCPIPESEGMENT('1YvctVUKr0kugbFTf53O9L',$,'pipe',$,$,#3,$,$,$);\nENDSEC;\nEND-ISO-10303-21;\n",
        Expect::ErrorOrClean);
  check("input-unknown.ifc", header + "#1=IFCNOTANENTITY(1,2,3);\n#2=IFCPIPESEGMENT(#1,#1,#1);\nENDSEC;\nEND-ISO-10303-21;\n",
        Expect::ErrorOrClean);
  check("input-overflow.ifc", header + "#1=IFCCARTESIANPOINT((1.E400,-1.E400,0.));\nENDSEC;\nEND-ISO-10303-21;\n",
        Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, EveryPrefixOfARealIfcFileEndsCleanly) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "eneff-bim/4.1_AHUheating_VDI6020.ifc");
  std::string text = readText(path);
  for (double fraction : {0.1, 0.5, 0.9, 0.999}) check("input-prefix.ifc", text.substr(0, size_t(text.size() * fraction)),
                                                      Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, HostileIfcGeometryEndsCleanly) {
  // The tessellated pipe itself loads: the fixture of the cases below is sound.
  check("input-tessellated.ifc", ifcFile(ifcTessellatedPipe(kIfcQuadPoints, "(1,2,3),(1,3,4)")), Expect::Clean);
  // Non-finite and overflowing coordinates.
  check("input-nan.ifc", ifcFile(ifcTessellatedPipe("(0.,0.,0.),(1.E400,0.,0.),(0.,1000.,0.)", "(1,2,3)")),
        Expect::ErrorOrClean);
  check("input-huge.ifc", ifcFile(ifcTessellatedPipe("(0.,0.,0.),(1.E300,0.,0.),(0.,1.E300,0.)", "(1,2,3)")),
        Expect::ErrorOrClean);
  check("input-far-placement.ifc",
        ifcFile(ifcTessellatedPipe(kIfcQuadPoints, "(1,2,3),(1,3,4)", "#35") +
                "#500=IFCLOCALPLACEMENT(#35,#501);\n#501=IFCAXIS2PLACEMENT3D(#502,$,$);\n"
                "#502=IFCCARTESIANPOINT((1.E300,-1.E300,1.E308));\n"
                "#510=IFCPIPESEGMENT('0PipeSegmentFar0000000',$,'Far',$,$,#500,#410,$,.RIGIDSEGMENT.);\n"),
        Expect::ErrorOrClean);
  // Indices out of range, zero, negative and huge.
  for (const char* triangles : {"(1,2,9)", "(0,1,2)", "(-1,1,2)", "(1,2,4294967297)", "(1,2)", "()"})
    check("input-index.ifc", ifcFile(ifcTessellatedPipe(kIfcQuadPoints, triangles)), Expect::ErrorOrClean);
  // Zero-area and degenerate triangles, a non-manifold edge (three triangles on edge 1-2).
  check("input-degenerate.ifc",
        ifcFile(ifcTessellatedPipe("(0.,0.,0.),(1000.,0.,0.),(2000.,0.,0.),(0.,1000.,0.),(0.,0.,1000.),(0.,-1000.,0.)",
                                   "(1,2,3),(1,1,2),(1,2,4),(1,2,5),(1,2,6),(1,2,4)")),
        Expect::ErrorOrClean);
  // A zero-depth extrusion of a zero-size profile, and a circle of radius 0.
  check("input-zero-extrusion.ifc",
        ifcFile("#300=IFCRECTANGLEPROFILEDEF(.AREA.,$,#303,0.,0.);\n#303=IFCAXIS2PLACEMENT2D(#304,$);\n"
                "#304=IFCCARTESIANPOINT((0.,0.));\n#305=IFCDIRECTION((0.,0.,1.));\n"
                "#306=IFCCIRCLEPROFILEDEF(.AREA.,$,#303,0.);\n"
                "#301=IFCEXTRUDEDAREASOLID(#300,#21,#305,0.);\n#302=IFCEXTRUDEDAREASOLID(#306,#21,#305,-5.);\n"
                "#400=IFCPIPESEGMENT('0PipeSegment0000000000',$,'Pipe',$,$,#35,#410,$,.RIGIDSEGMENT.);\n"
                "#410=IFCPRODUCTDEFINITIONSHAPE($,$,(#411));\n"
                "#411=IFCSHAPEREPRESENTATION(#23,'Body','SweptSolid',(#301,#302));\n"),
        Expect::ErrorOrClean);
  // Huge entity ids and a huge tessellation request.
  check("input-huge-ids.ifc",
        ifcFile("#99999999999999999999=IFCCARTESIANPOINT((0.,0.,0.));\n#4294967296=IFCCARTESIANPOINT((0.,0.,0.));\n" +
                ifcTessellatedPipe(kIfcQuadPoints, "(1,2,3),(1,3,4)")),
        Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, DeepIfcHierarchiesNeverOverflowTheStack) {
  // 100,000 placements, each relative to the one before: a recursive walk overflows the stack.
  const int depth = 100000;
  std::string chain = "#1000=IFCLOCALPLACEMENT(#35,#21);\n";
  for (int i = 1; i < depth; ++i)
    chain += "#" + std::to_string(1000 + i) + "=IFCLOCALPLACEMENT(#" + std::to_string(999 + i) + ",#21);\n";
  check("input-deep-placement.ifc",
        ifcFile(chain + ifcTessellatedPipe(kIfcQuadPoints, "(1,2,3),(1,3,4)", "#" + std::to_string(999 + depth))),
        Expect::ErrorOrClean);
  // An attribute nested 100,000 parentheses deep.
  std::string nested = std::string(depth, '(') + "0." + std::string(depth, ')');
  check("input-deep-list.ifc", ifcFile("#300=IFCCARTESIANPOINT(" + nested + ");\n"), Expect::ErrorOrClean);
  // 100,000 nested aggregations (element decomposes element decomposes ...).
  std::string aggregation;
  for (int i = 0; i < depth; ++i) {
    std::string id = std::to_string(1000000 + 2 * i);
    aggregation += "#" + id + "=IFCBUILDINGELEMENTPROXY('" + std::string(22 - std::min<size_t>(22, id.size()), '0') + id +
                   "',$,'x',$,$,$,$,$,$);\n";
    if (i > 0)
      aggregation += "#" + std::to_string(1000001 + 2 * i) + "=IFCRELAGGREGATES('" + std::string(15, '1') + id.substr(0, 7) +
                     "',$,$,$,#" + std::to_string(1000000 + 2 * (i - 1)) + ",(#" + id + "));\n";
  }
  check("input-deep-aggregation.ifc", ifcFile(aggregation + ifcTessellatedPipe(kIfcQuadPoints, "(1,2,3)")),
        Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, EmptyIfcModelsEndCleanly) {
  check("input-project-only.ifc", ifcFile(""), Expect::ErrorOrClean);
  check("input-no-geometry.ifc",
        ifcFile("#400=IFCPIPESEGMENT('0PipeSegment0000000000',$,'Pipe',$,$,#35,$,$,.RIGIDSEGMENT.);\n"),
        Expect::ErrorOrClean);
  check("input-empty-body.ifc",
        ifcFile("#400=IFCPIPESEGMENT('0PipeSegment0000000000',$,'Pipe',$,$,#35,#410,$,.RIGIDSEGMENT.);\n"
                "#410=IFCPRODUCTDEFINITIONSHAPE($,$,(#411));\n#411=IFCSHAPEREPRESENTATION(#23,'Body','Tessellation',());\n"),
        Expect::ErrorOrClean);
  check("input-whitespace.ifc", "   \n\t\n", Expect::Error);
}

TEST(BadInputTransforms, SingularOrOutOfRangeTransformsAreNamed) {
  EXPECT_EQ(transformProblem(kIdentityTransform), "");
  Transform t = kIdentityTransform;
  t[0] = t[5] = t[10] = 0;
  EXPECT_NE(transformProblem(t).find("singular"), std::string::npos);
  t = kIdentityTransform;
  t[12] = 1e300;
  EXPECT_NE(transformProblem(t).find("out of range"), std::string::npos);
  t = kIdentityTransform;
  t[3] = 1;
  EXPECT_NE(transformProblem(t).find("affine"), std::string::npos);
  t = kIdentityTransform;
  t[0] = t[5] = t[10] = 1e-3;  // a millimetre scale is fine
  EXPECT_EQ(transformProblem(t), "");
}

TEST(BadInputTransforms, ZeroScaleNodesAreDroppedWithAWarningNotWritten) {
  test::TempDir dir;
  json gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  gltf["nodes"][0]["scale"] = {0, 0, 0};
  gltf["nodes"].push_back({{"mesh", 0}, {"name", "visible"}});
  gltf["scenes"][0]["nodes"].push_back(1);
  writeText(dir.file("zero.gltf"), gltf.dump());
  Result<Model> model = readModel(dir.file("zero.gltf"));
  ASSERT_TRUE(model.ok()) << model.error();
  ASSERT_EQ(model.value().components.size(), 1u);
  EXPECT_EQ(model.value().components[0].name, "visible");
  bool warned = false;
  for (const auto& w : model.value().warnings) warned = warned || w.find("unusable transform") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_TRUE(writeModel(model.value(), dir.file("out.glb")).ok());
  std::string report;
  EXPECT_EQ(test::validateGltf(dir.file("out.glb"), &report), 0) << report;
}
