// Malformed and hostile inputs: each must fail with a clear one-line message, make the CLI exit
// with 1 and leave no output file behind, and never crash.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/gltf_reader.h"
#include "formats/gltf_writer.h"
#include "formats/model_io.h"
#include "test_support.h"

using namespace mepack;
using nlohmann::json;

namespace {

// One triangle, indexed, with a valid layout: positions at 0 (36 bytes), indices at 36 (6 bytes).
json triangleDoc() {
  return json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "tri", "mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
      {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "bufferViews": [{"buffer": 0, "byteLength": 36, "target": 34962},
                    {"buffer": 0, "byteOffset": 36, "byteLength": 6, "target": 34963}],
    "buffers": [{"byteLength": 44}]})");
}

std::vector<uint8_t> triangleBin(float nan_at = -1, uint16_t last_index = 2) {
  float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  if (nan_at >= 0) positions[int(nan_at)] = std::nanf("");
  uint16_t indices[4] = {0, 1, last_index, 0};
  std::vector<uint8_t> bin(44);
  std::memcpy(bin.data(), positions, 36);
  std::memcpy(bin.data() + 36, indices, 8);
  return bin;
}

std::vector<uint8_t> makeGlb(const json& doc, const std::vector<uint8_t>& bin) {
  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> out = glbHeader(text.size(), bin.size());
  out.insert(out.end(), text.begin(), text.end());
  for (uint32_t x : {uint32_t(bin.size()), uint32_t(0x004E4942)})
    for (int k = 0; k < 4; ++k) out.push_back(uint8_t(x >> (8 * k)));
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

using CliRun = test::CommandOutput;
using test::runCli;

size_t filesIn(const std::string& dir) {
  size_t n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) n += entry.is_regular_file() ? 1 : 0;
  return n;
}

// Reads `bytes` as `name` through the library and the CLI; expects a one-line error containing
// `expected`, exit code 1 and no output file.
void expectRejected(const std::string& name, const std::vector<uint8_t>& bytes, const std::string& expected) {
  SCOPED_TRACE(name + ": " + expected);
  test::TempDir dir;
  std::string input = dir.file(name);
  writeBytes(input, bytes);
  Result<Model> model = readModel(input);
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.error().rfind(input + ": ", 0), 0u) << model.error();
  EXPECT_NE(model.error().find(expected), std::string::npos) << model.error();
  EXPECT_EQ(model.error().find('\n'), std::string::npos) << model.error();

  std::string output = dir.file("out.glb");
  CliRun run = runCli("convert -i " + test::shellQuote(input) + " -o " + test::shellQuote(output));
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_EQ(run.output, "mepack: " + model.error() + "\n");
  EXPECT_FALSE(std::filesystem::exists(output));
  EXPECT_EQ(filesIn(dir.path()), 1u);  // only the input: no temporary file left
}

}  // namespace

TEST(MalformedInput, ValidTriangleIsAccepted) {
  // The base every other case breaks: it must load, or the other tests prove nothing.
  std::vector<uint8_t> glb = makeGlb(triangleDoc(), triangleBin());
  Result<Model> model = readGltfFromMemory(glb.data(), glb.size(), "");
  ASSERT_TRUE(model.ok()) << model.error();
  EXPECT_EQ(model.value().triangleCount(), 1u);
}

TEST(MalformedInput, EmptyFileFailsCleanly) {
  expectRejected("empty.glb", {}, "empty file");
  expectRejected("empty.gltf", {}, "empty file");
  expectRejected("empty.obj", {}, "empty file");
}

TEST(MalformedInput, TruncatedGlbFailsCleanly) {
  std::vector<uint8_t> glb = makeGlb(triangleDoc(), triangleBin());
  std::vector<uint8_t> cut(glb.begin(), glb.end() - 10);
  expectRejected("cut.glb", cut, "truncated GLB (length in header past end of file)");
  // Header says the file is as long as it is, but the BIN chunk claims more.
  std::vector<uint8_t> lying = glb;
  uint32_t chunk = 0xFFFF;
  size_t bin_header = glb.size() - 44 - 8;
  std::memcpy(lying.data() + bin_header, &chunk, 4);
  expectRejected("chunk.glb", lying, "truncated GLB (chunk length past end of file)");
  expectRejected("header.glb", {'g', 'l', 'T', 'F', 2, 0, 0}, "truncated GLB");
}

TEST(MalformedInput, EveryPrefixOfAGlbFailsOrLoadsWithoutCrashing) {
  std::vector<uint8_t> glb = makeGlb(triangleDoc(), triangleBin());
  size_t loaded = 0;
  for (size_t n = 0; n < glb.size(); ++n) {
    Result<Model> model = readGltfFromMemory(glb.data(), n, "");
    if (model.ok()) ++loaded;
    else EXPECT_FALSE(model.error().empty());
  }
  EXPECT_EQ(loaded, 0u);  // every proper prefix is truncated
}

TEST(MalformedInput, BadAccessorOffsetsFailCleanly) {
  json doc = triangleDoc();
  doc["accessors"][0]["byteOffset"] = 400;
  expectRejected("offset.glb", makeGlb(doc, triangleBin()), "extends past the end of bufferView 0");
  doc = triangleDoc();
  doc["bufferViews"][1]["byteOffset"] = 40;
  expectRejected("view.glb", makeGlb(doc, triangleBin()), "bufferView 1 extends past the end of buffer 0");
  doc = triangleDoc();
  doc["accessors"][0]["bufferView"] = 7;
  expectRejected("missing.glb", makeGlb(doc, triangleBin()), "bufferView 7 does not exist");
  doc = triangleDoc();
  doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 9;
  expectRejected("accessor.glb", makeGlb(doc, triangleBin()), "accessor 9 does not exist");
}

TEST(MalformedInput, IndicesOutOfRangeFailCleanly) {
  expectRejected("indices.glb", makeGlb(triangleDoc(), triangleBin(-1, 7)), "index 7 out of range (3 vertices)");
}

TEST(MalformedInput, NaNPositionsFailCleanly) {
  expectRejected("nan.glb", makeGlb(triangleDoc(), triangleBin(4)), "non-finite");
}

TEST(MalformedInput, GarbageBytesFailCleanly) {
  std::vector<uint8_t> garbage(1000);
  std::mt19937 rng(7);
  for (uint8_t& b : garbage) b = uint8_t(rng());
  expectRejected("garbage.glb", garbage, "not a glTF file");
  expectRejected("garbage.gltf", garbage, "not a glTF file");
  expectRejected("garbage.obj", garbage, "not an OBJ file");
  std::string broken_json = "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [";
  expectRejected("json.gltf", std::vector<uint8_t>(broken_json.begin(), broken_json.end()), "invalid glTF");
}

TEST(MalformedInput, HugeCountsFailWithoutAllocating) {
  json doc = triangleDoc();
  doc["accessors"][0]["count"] = 2000000000;
  expectRejected("count.glb", makeGlb(doc, triangleBin()), "count 2000000000 out of range");
  doc = triangleDoc();
  doc["accessors"][0]["count"] = 100000000;
  expectRejected("count2.glb", makeGlb(doc, triangleBin()), "extends past the end of bufferView 0");
  doc = triangleDoc();
  doc["accessors"][1]["count"] = 4000000000u;
  expectRejected("indexcount.glb", makeGlb(doc, triangleBin()), "out of range");
  // An accessor without a bufferView is all zeros by the spec; a tiny file cannot ask for gigabytes.
  doc = triangleDoc();
  doc["accessors"][0].erase("bufferView");
  doc["accessors"][0]["count"] = 200000000;
  expectRejected("zeros.glb", makeGlb(doc, triangleBin()), "out of proportion");
}

TEST(MalformedInput, DeepJsonNestingIsRefusedBeforeParsing) {
  std::string text = "{\"asset\": {\"version\": \"2.0\"}, \"extras\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  expectRejected("deep.gltf", std::vector<uint8_t>(text.begin(), text.end()), "nested deeper");
}

TEST(MalformedInput, BrokenHierarchyFailsCleanly) {
  json doc = triangleDoc();
  doc["nodes"][0]["children"] = {0};
  expectRejected("cycle.glb", makeGlb(doc, triangleBin()), "not a tree");
  doc = triangleDoc();
  doc["nodes"].push_back({{"children", {0}}});
  doc["nodes"].push_back({{"children", {0}}});
  doc["scenes"][0]["nodes"] = {1, 2};
  expectRejected("parents.glb", makeGlb(doc, triangleBin()), "two parents");
}

TEST(MalformedInput, ExternalBufferMustBeARegularFileOfTheRightSize) {
  json doc = triangleDoc();
  doc["buffers"][0]["uri"] = "/dev/zero";
  std::string text = doc.dump();
  expectRejected("dev.gltf", std::vector<uint8_t>(text.begin(), text.end()), "invalid glTF");
  doc["buffers"][0]["uri"] = "absent.bin";
  text = doc.dump();
  expectRejected("absent.gltf", std::vector<uint8_t>(text.begin(), text.end()), "invalid glTF");
}

TEST(MalformedInput, RandomByteFlipsNeverCrashTheReader) {
  std::vector<uint8_t> glb = makeGlb(triangleDoc(), triangleBin());
  std::mt19937 rng(12345);
  size_t failures = 0;
  for (int round = 0; round < 2000; ++round) {
    std::vector<uint8_t> bytes = glb;
    int flips = 1 + int(rng() % 4);
    for (int k = 0; k < flips; ++k) bytes[rng() % bytes.size()] = uint8_t(rng());
    Result<Model> model = readGltfFromMemory(bytes.data(), bytes.size(), "");
    if (!model.ok()) {
      ++failures;
      EXPECT_EQ(model.error().find('\n'), std::string::npos) << model.error();
    }
  }
  EXPECT_GT(failures, 0u);
}
