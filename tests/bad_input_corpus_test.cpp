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

#include "tests/test_support.h"

using namespace mepack;
using nlohmann::json;

namespace {

enum class Expect { Error, Clean, ErrorOrClean };

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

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

class BadInputCorpus : public ::testing::Test {
 protected:
  // Runs `mepack optimize` on `input` (written into the temp dir) and checks the outcome.
  void check(const std::string& name, const std::string& contents, Expect expect) {
    SCOPED_TRACE(name);
    std::string input = dir_.file(name);
    writeText(input, contents);
    run(input, expect);
  }

  void run(const std::string& input, Expect expect) {
    std::string output = dir_.file("out.glb");
    std::string err = dir_.file("stderr.txt");
    std::filesystem::remove(output);
    // `timeout` turns a hang into exit 124; a crash shows as 128 + signal.
    std::string command = "timeout 120 '" + test::cliPath() + "' optimize -i '" + input + "' -o '" + output +
                          "' 2>'" + err + "' >/dev/null";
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

TEST_F(BadInputCorpus, DegenerateAndNonManifoldGeometryGivesACleanResult) {
  // Zero-area triangles, a repeated triangle and an edge shared by three triangles (non-manifold),
  // plus a bow-tie vertex: every stage must cope and the output must stay valid.
  std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 2, 0, 0, 3, 3, 3, 4, 3, 3, 3, 4, 3};
  std::vector<uint32_t> indices = {0, 1, 2, 0, 1, 3, 0, 1, 4, 0, 1, 2, 0, 5, 1, 0, 0, 0, 6, 7, 8, 0, 6, 7};
  check("input-degenerate.gltf", triangleGltf(positions, indices).dump(), Expect::Clean);
}

TEST_F(BadInputCorpus, EmptyModelGivesACleanResultOrAClearError) {
  check("input-empty.gltf", R"({"asset":{"version":"2.0"}})", Expect::ErrorOrClean);
  check("input-nomesh.gltf", R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"name":"n"}]})",
        Expect::ErrorOrClean);
  check("input-empty.obj", "# nothing here\n", Expect::ErrorOrClean);
}

TEST_F(BadInputCorpus, DeepAndCyclicNodeHierarchiesNeverCrash) {
  json gltf = triangleGltf(kQuad, {0, 1, 2, 0, 2, 3});
  const int depth = 20000;
  json nodes = json::array();
  for (int i = 0; i < depth; ++i) {
    json node = {{"name", "n" + std::to_string(i)}, {"translation", {0.001, 0, 0}}};
    if (i + 1 < depth) node["children"] = json::array({i + 1});
    else node["mesh"] = 0;
    nodes.push_back(node);
  }
  gltf["nodes"] = nodes;
  check("input-deep.gltf", gltf.dump(), Expect::ErrorOrClean);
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
