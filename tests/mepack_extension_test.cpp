#include "formats/mepack_extension.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "formats/draco_compression.h"
#include "formats/gltf_decode.h"
#include "formats/gltf_document.h"
#include "formats/gltf_writer.h"
#include "formats/lzma_stream.h"
#include "formats/mepack_extension_meshes.h"
#include "formats/mepack_extension_nodes.h"
#include "formats/model_io.h"
#include "formats/output_encoding_meshopt.h"
#include "test_support.h"
#include "primitive_fixtures.h"

using namespace mepack;
using nlohmann::json;

namespace {

// Runs the Khronos validator (npm gltf-validator) on a file; returns numErrors or -1.
int khronosErrors(const std::string& path, std::string* report = nullptr) {
  std::string script = test::sourceDir() + "/formats/js/tests/validate_errors.mjs";
  std::string command = "node '" + script + "' '" + path + "' 2>&1";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return -1;
  std::string out;
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
  pclose(pipe);
  if (report) *report = out;
  json j = json::parse(out, nullptr, false);
  return j.is_object() && j.contains("numErrors") ? j["numErrors"].get<int>() : -1;
}

void addFloats(GltfDocument& doc, json& attributes, const char* name, const std::vector<float>& data, const char* type,
               size_t count, bool bounds) {
  json acc = {{"bufferView", appendBufferView(doc, data.data(), data.size() * 4, 34962)},
              {"componentType", 5126}, {"count", count}, {"type", type}};
  if (bounds) {
    std::vector<float> lo(3, 1e30f), hi(3, -1e30f);
    for (size_t i = 0; i < count; ++i)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], data[i * 3 + a]);
        hi[a] = std::max(hi[a], data[i * 3 + a]);
      }
    acc["min"] = lo;
    acc["max"] = hi;
  }
  attributes[name] = appendAccessor(doc, acc);
}


// A plain glTF: two meshes, three nodes with mepack-style extras, asset extras.
GltfDocument plainDocument() {
  GltfDocument doc;
  doc.json = {{"asset", {{"version", "2.0"}, {"extras", {{"mepack", {{"properties", json::array({{{"name", "Project"}, {"value", "Test"}}})}}}}}}}};
  std::vector<Primitive> prims = {test::openTube(0.05f, 3.0f, 16), test::openTube(0.2f, 0.5f, 24)};
  for (const Primitive& p : prims) {
    json attributes = json::object();
    addFloats(doc, attributes, "POSITION", p.positions, "VEC3", p.vertexCount(), true);
    addFloats(doc, attributes, "NORMAL", p.normals, "VEC3", p.vertexCount(), false);
    std::vector<uint16_t> idx(p.indices.begin(), p.indices.end());
    int view = appendBufferView(doc, idx.data(), idx.size() * 2, 34963);
    int ia = appendAccessor(doc, {{"bufferView", view}, {"componentType", 5123}, {"count", idx.size()}, {"type", "SCALAR"}});
    doc.json["meshes"].push_back({{"primitives", json::array({{{"attributes", attributes}, {"indices", ia}}})}});
  }
  for (int n = 0; n < 3; ++n) {
    json props = json::array({{{"set", "Pset_PipeSegmentTypeCommon"}, {"name", "NominalDiameter"}, {"value", "0.05"}, {"unit", "m"}, {"type", "real"}},
                              {{"set", "Pset_ManufacturerTypeInformation"}, {"name", "Manufacturer"}, {"value", "ACME " + std::to_string(n)}}});
    doc.json["nodes"].push_back({{"name", "Pipe " + std::to_string(n)}, {"mesh", n % 2},
                                 {"extras", {{"mepack", {{"id", "guid-" + std::to_string(n)}, {"class", "IfcPipeSegment"}, {"properties", props}}}}}});
  }
  doc.json["scenes"] = json::array({{{"nodes", {0, 1, 2}}}});
  doc.json["scene"] = 0;
  return doc;
}

std::vector<float> accessorFloats(const GltfDocument& doc, size_t accessor) {
  AccessorData d = readAccessor(doc, accessor).take();
  return std::vector<float>(d.values.begin(), d.values.end());
}

}  // namespace

TEST(MepackExtension, RequiredModeIsValidSmallerAndHasNoGeometryOutsideTheExtension) {
  test::TempDir dir;
  GltfDocument doc = plainDocument();
  size_t plain_size = serializeGlb(doc).size();
  MepackEncodeStats stats;
  ASSERT_TRUE(encodeMepack(doc, {}, &stats).ok());
  EXPECT_EQ(stats.primitives, 2u);
  EXPECT_EQ(stats.property_records, 4u);
  EXPECT_LE(stats.max_position_error, 0.0005);
  for (const json& a : doc.json.value("accessors", json::array())) EXPECT_FALSE(a.contains("bufferView"));
  // The meshes and their accessors are the node table's mesh table (no JSON meshes at all).
  EXPECT_FALSE(doc.json.contains("meshes"));
  EXPECT_FALSE(doc.json.contains("accessors"));
  EXPECT_EQ(doc.json["extensionsRequired"], json::array({kMepackMeshCompression, kMepackNodes}));
  // The nodes are one table (no extras any more); the primitives' stream locations another.
  EXPECT_FALSE(doc.json.contains("nodes"));
  EXPECT_EQ(doc.json["extensions"][kMepackNodes]["count"], 3);
  // One part-major block of two streams (session 8): its length instead of the streams'.
  EXPECT_FALSE(doc.json["extensions"][kMepackMeshCompression].contains("streams"));
  EXPECT_EQ(doc.json["extensions"][kMepackMeshCompression]["blocks"][0]["streams"], 2);
  EXPECT_LT(serializeGlb(doc).size(), plain_size);
  ASSERT_TRUE(writeGltfDocument(doc, dir.file("required.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("required.glb"), &report), 0) << report;
}

TEST(MepackExtension, DecodeGivesValidPlainGltfWithinToleranceAndExactProperties) {
  test::TempDir dir;
  GltfDocument original = plainDocument();
  GltfDocument doc = original;
  ASSERT_TRUE(encodeMepack(doc, {}).ok());
  GltfDocument encoded_glb = parseGlb(serializeGlb(doc).data(), serializeGlb(doc).size()).take();
  DecodeStats stats;
  ASSERT_TRUE(decodeMepack(encoded_glb, &stats).ok());
  EXPECT_EQ(stats.primitives, 2u);
  EXPECT_FALSE(usesMepack(encoded_glb));
  for (size_t n = 0; n < 3; ++n) EXPECT_EQ(encoded_glb.json["nodes"][n]["extras"], original.json["nodes"][n]["extras"]);
  EXPECT_EQ(encoded_glb.json["asset"]["extras"], original.json["asset"]["extras"]);
  // Every decoded vertex lies within tolerance of an input vertex; triangle counts are kept.
  for (size_t m = 0; m < 2; ++m) {
    const json& a = original.json["meshes"][m]["primitives"][0];
    const json& b = encoded_glb.json["meshes"][m]["primitives"][0];
    std::vector<float> pa = accessorFloats(original, a["attributes"]["POSITION"]);
    std::vector<float> pb = accessorFloats(encoded_glb, b["attributes"]["POSITION"]);
    EXPECT_EQ(readAccessor(encoded_glb, b["indices"]).value().count, readAccessor(original, a["indices"]).value().count);
    for (size_t i = 0; i < pb.size() / 3; ++i) {
      double best = 1e9;
      for (size_t j = 0; j < pa.size() / 3; ++j) {
        double d = 0;
        for (int k = 0; k < 3; ++k) d += std::pow(pa[j * 3 + k] - pb[i * 3 + k], 2);
        best = std::min(best, std::sqrt(d));
      }
      EXPECT_LE(best, 0.0005 + 1e-6);
    }
  }
  ASSERT_TRUE(writeGltfDocument(encoded_glb, dir.file("plain.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("plain.glb"), &report), 0) << report;
}

TEST(MepackExtension, FallbackModeHoldsTheDecodedGeometryAndIsValid) {
  test::TempDir dir;
  GltfDocument doc = plainDocument();
  MepackEncodeOptions options;
  options.fallback = true;
  ASSERT_TRUE(encodeMepack(doc, options).ok());
  EXPECT_FALSE(doc.json.contains("extensionsRequired"));
  GltfDocument decoded = doc;
  ASSERT_TRUE(decodeMepack(decoded).ok());
  for (size_t m = 0; m < 2; ++m) {
    const json& a = doc.json["meshes"][m]["primitives"][0]["attributes"]["POSITION"];
    const json& b = decoded.json["meshes"][m]["primitives"][0]["attributes"]["POSITION"];
    EXPECT_EQ(accessorFloats(doc, a), accessorFloats(decoded, b));
  }
  ASSERT_TRUE(writeGltfDocument(doc, dir.file("fallback.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("fallback.glb"), &report), 0) << report;
}

TEST(MepackExtension, PresetDictionaryModeRoundTrips) {
  GltfDocument original = plainDocument();
  GltfDocument doc = original;
  MepackEncodeOptions options;
  options.preset_dictionary = true;
  ASSERT_TRUE(encodeMepack(doc, options).ok());
  ASSERT_TRUE(decodeMepack(doc).ok());
  EXPECT_EQ(doc.json["nodes"][2]["extras"], original.json["nodes"][2]["extras"]);
}

TEST(MepackExtension, DecodingWithAnotherDictionaryFailsNamingBoth) {
  GltfDocument doc = plainDocument();
  ASSERT_TRUE(encodeMepack(doc, {}).ok());
  PropertyDictionary other = parsePropertyDictionary("# id: mepack-properties-v0\nproperties\nmepack\n").take();
  Status s = decodeMepack(doc, nullptr, other);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("mepack-properties-v0"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(builtinPropertyDictionary().id), std::string::npos) << s.message();
}

TEST(MepackExtension, EncodedInputIsRefusedInsteadOfDoubleEncoded) {
  GltfDocument doc = plainDocument();
  ASSERT_TRUE(encodeMepack(doc, {}).ok());
  EXPECT_FALSE(encodeMepack(doc, {}).ok());
}

TEST(MepackExtension, CorruptedFilesFailCleanly) {
  GltfDocument doc = plainDocument();
  ASSERT_TRUE(encodeMepack(doc, {}).ok());
  std::vector<uint8_t> glb = serializeGlb(doc);
  std::mt19937 rng(11);
  size_t failures = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<uint8_t> bad = glb;
    if (trial % 2) bad.resize(rng() % bad.size());
    else for (int k = 0; k < 4; ++k) bad[rng() % bad.size()] = uint8_t(rng());
    Result<GltfDocument> parsed = parseGlb(bad.data(), bad.size());
    if (!parsed.ok()) {
      ++failures;
      continue;
    }
    failures += !decodeMepack(parsed.value()).ok();
  }
  EXPECT_GT(failures, 100u);
}

TEST(MepackExtension, RealGltfModelRoundTripsWithinTolerance) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "gltf-2cylinderengine/2CylinderEngine.gltf");
  test::TempDir dir;
  GltfDocument original = readGltfDocument(path).take();
  GltfDocument doc = original;
  MepackEncodeStats stats;
  ASSERT_TRUE(encodeMepack(doc, {}, &stats).ok());
  EXPECT_GT(stats.primitives, 10u);
  EXPECT_LE(stats.max_position_error, 0.0005);
  ASSERT_TRUE(writeGltfDocument(doc, dir.file("engine.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("engine.glb"), &report), 0) << report;
  ASSERT_TRUE(decodeFile(dir.file("engine.glb"), dir.file("plain.glb")).ok());
  EXPECT_EQ(khronosErrors(dir.file("plain.glb"), &report), 0) << report;
  GltfDocument plain = readGltfDocument(dir.file("plain.glb")).take();
  ASSERT_EQ(plain.json["meshes"].size(), original.json["meshes"].size());
  for (size_t m = 0; m < plain.json["meshes"].size(); ++m) {
    const json& a = original.json["meshes"][m]["primitives"][0];
    const json& b = plain.json["meshes"][m]["primitives"][0];
    AccessorData pa = readAccessor(original, a["attributes"]["POSITION"]).take();
    AccessorData pb = readAccessor(plain, b["attributes"]["POSITION"]).take();
    // Bounds agree within the tolerance.
    for (int k = 0; k < 3; ++k) {
      double lo_a = 1e30, lo_b = 1e30;
      for (size_t i = 0; i < pa.count; ++i) lo_a = std::min(lo_a, pa.values[i * 3 + k]);
      for (size_t i = 0; i < pb.count; ++i) lo_b = std::min(lo_b, pb.values[i * 3 + k]);
      EXPECT_NEAR(lo_a, lo_b, 0.0005);
    }
  }
}

namespace {

// Encodes a real model with the C++ encoder and decodes it with the C++ decoder into `dir`.
bool encodeAndDecodeEngine(const std::string& path, const test::TempDir& dir) {
  GltfDocument doc = readGltfDocument(path).take();
  // Node extras, so that properties travel too.
  for (size_t n = 0; n < doc.json["nodes"].size(); ++n) {
    doc.json["nodes"][n]["extras"] = {{"mepack", {{"id", "node-" + std::to_string(n)}, {"class", "IfcFlowFitting"},
        {"properties", json::array({{{"set", "Pset_Test"}, {"name", "Index"}, {"value", std::to_string(n)}}})}}}};
    // Names as the IFC import writes them ("<class> <GlobalId>", rebuilt by the decoders) and others.
    doc.json["nodes"][n]["name"] = n % 2 ? "Part " + std::to_string(n) : "IfcFlowFitting node-" + std::to_string(n);
  }
  if (!encodeMepack(doc, {}).ok() || !writeGltfDocument(doc, dir.file("encoded.glb")).ok()) return false;
  return decodeFile(dir.file("encoded.glb"), dir.file("plain.glb")).ok();
}

}  // namespace

TEST(MepackExtension, JavaScriptDecoderEqualsTheCppDecoderOnARealModel) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "gltf-2cylinderengine/2CylinderEngine.gltf");
  test::TempDir dir;
  ASSERT_TRUE(encodeAndDecodeEngine(path, dir));
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/roundtrip.mjs' '" + dir.file("encoded.glb") +
                        "' '" + dir.file("plain.glb") + "'";
  EXPECT_EQ(test::runCommand(command), 0) << command;
}

// Every real model's properties round-trip through the C++ codec in
// PropertyColumns.EveryRealModelsPropertiesRoundTripExactlyAndShrinkOverall; here the JavaScript
// decoder on the IFC models of four different exporters (Revit, ArchiCAD, IFC2x3, an old
// hand-made file), held out of the dictionary's training.
TEST(MepackExtension, JavaScriptDecoderRestoresTheSamePropertiesAsTheCppDecoderOnIfcModels) {
  if (test::sharedModel("eneff-bim/4.1_AHUheating_VDI6020.ifc").empty()) GTEST_SKIP() << "shared models not found";
  size_t models = 0;
  for (const char* relative : {"eneff-bim/4.1_AHUheating_VDI6020.ifc", "web-ifc/AC20-FZK-Haus.ifc",
                               "buildingsmart-duplex/Duplex_Electrical_20121207.ifc",
                               "bimserver-testfiles/PART02_Wilfer_200302_20070209_IFC.ifc"}) {
    MEPACK_REQUIRE_SHARED_MODEL(path, relative);
    {
      std::filesystem::path file(path);
      SCOPED_TRACE(file.filename().string());
      test::TempDir dir;
      Result<Model> model = readModel(path);
      ASSERT_TRUE(model.ok()) << model.error();
      Result<GltfDocument> doc = buildGltfDocument(model.value(), WriteOptions{}, GltfWriteHooks{}, "", false);
      ASSERT_TRUE(doc.ok()) << doc.error();
      MepackEncodeStats stats;
      ASSERT_TRUE(encodeMepack(doc.value(), {}, &stats).ok());
      EXPECT_GT(stats.property_records, 0u);
      ASSERT_TRUE(writeGltfDocument(doc.value(), dir.file("encoded.glb")).ok());
      ASSERT_TRUE(decodeFile(dir.file("encoded.glb"), dir.file("plain.glb")).ok());
      std::string command = "node '" + test::sourceDir() + "/formats/js/tests/roundtrip.mjs' '" + dir.file("encoded.glb") +
                            "' '" + dir.file("plain.glb") + "'";
      EXPECT_EQ(test::runCommand(command), 0) << command;
      ++models;
    }
  }
  EXPECT_EQ(models, 4u);
}

TEST(MepackExtension, ThreeJsInHeadlessChromiumDecodesTheSameGeometry) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "gltf-2cylinderengine/2CylinderEngine.gltf");
  if (test::runCommand("test -x /usr/bin/chromium") != 0) GTEST_SKIP() << "/usr/bin/chromium not installed";
  test::TempDir dir;
  ASSERT_TRUE(encodeAndDecodeEngine(path, dir));
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/browser_test.mjs' '" + dir.file("encoded.glb") +
                        "' '" + dir.file("plain.glb") + "'";
  EXPECT_EQ(test::runCommand(command), 0) << command;
}

TEST(StandardCompression, DracoOutputAndItsDecodingAreValidGltf) {
  test::TempDir dir;
  GltfDocument doc = plainDocument();
  DracoStats stats;
  ASSERT_TRUE(encodeDraco(doc, {}, &stats).ok());
  EXPECT_EQ(stats.primitives, 2u);
  EXPECT_EQ(doc.json["extensionsRequired"], json::array({"KHR_draco_mesh_compression"}));
  ASSERT_TRUE(writeGltfDocument(doc, dir.file("draco.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("draco.glb"), &report), 0) << report;
  ASSERT_TRUE(decodeDraco(doc).ok());
  EXPECT_FALSE(doc.json.contains("extensionsRequired"));
  EXPECT_EQ(readAccessor(doc, doc.json["meshes"][0]["primitives"][0]["indices"]).value().count, 16u * 6);
  ASSERT_TRUE(writeGltfDocument(doc, dir.file("plain.glb")).ok());
  EXPECT_EQ(khronosErrors(dir.file("plain.glb"), &report), 0) << report;
}

TEST(MepackExtension, GlbWhoseHeaderLengthIsShorterThanTheHeaderIsRejected) {
  // Found by fuzz_gltf_decode: length < 20 underflowed the JSON-chunk bound (heap over-read).
  GltfDocument doc = plainDocument();
  std::vector<uint8_t> glb = serializeGlb(doc);
  glb[8] = 4;
  glb[9] = glb[10] = glb[11] = 0;
  Result<GltfDocument> r = parseGlb(glb.data(), glb.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("shorter than the header"), std::string::npos) << r.error();
}

namespace {

// plainDocument() plus a node with translation/rotation/scale and a node carrying
// EXT_mesh_gpu_instancing (two instances), all showing the same meshes.
GltfDocument placedDocument() {
  GltfDocument doc = plainDocument();
  doc.json["nodes"][1]["translation"] = {10.0, -2.0, 3.5};
  doc.json["nodes"][1]["rotation"] = {0.0, 0.38268343, 0.0, 0.92387953};  // 45 degrees about +Y
  doc.json["nodes"][1]["scale"] = {2.0, 2.0, 2.0};
  std::vector<float> t = {1, 2, 3, -4, 0, 1}, r = {0, 0, 0, 1, 0.70710678f, 0, 0, 0.70710678f}, s = {1, 1, 1, 0.5f, 0.5f, 0.5f};
  auto add = [&](const std::vector<float>& v, const char* type) {
    int view = appendBufferView(doc, v.data(), v.size() * 4);
    return appendAccessor(doc, {{"bufferView", view}, {"componentType", 5126}, {"count", 2}, {"type", type}});
  };
  json inst = {{"attributes", {{"TRANSLATION", add(t, "VEC3")}, {"ROTATION", add(r, "VEC4")}, {"SCALE", add(s, "VEC3")}}}};
  doc.json["nodes"].push_back({{"name", "Instanced"}, {"mesh", 0}, {"extensions", {{"EXT_mesh_gpu_instancing", inst}}}});
  doc.json["scenes"][0]["nodes"].push_back(3);
  addExtensionUsed(doc, "EXT_mesh_gpu_instancing", false);
  return doc;
}

using Vec3d = std::array<double, 3>;

Vec3d applyTrs(const double t[3], const double q[4], const double s[3], const Vec3d& v) {
  const double p[3] = {v[0] * s[0], v[1] * s[1], v[2] * s[2]};
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double tx = 2 * (y * p[2] - z * p[1]), ty = 2 * (z * p[0] - x * p[2]), tz = 2 * (x * p[1] - y * p[0]);
  return {p[0] + w * tx + (y * tz - z * ty) + t[0], p[1] + w * ty + (z * tx - x * tz) + t[1],
          p[2] + w * tz + (x * ty - y * tx) + t[2]};
}

// World positions of every vertex of every primitive of node n, per instance (glTF semantics:
// world = node matrix (or TRS) x instance TRS x vertex).
std::vector<Vec3d> worldPositions(const GltfDocument& doc, size_t n) {
  const json& node = doc.json["nodes"][n];
  std::vector<Vec3d> out;
  std::vector<std::array<double, 10>> instances;  // t, q, s
  if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing")) {
    const json& a = node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
    AccessorData t = readAccessor(doc, a["TRANSLATION"]).take(), r = readAccessor(doc, a["ROTATION"]).take(),
                 s = readAccessor(doc, a["SCALE"]).take();
    for (size_t i = 0; i < t.count; ++i) {
      instances.push_back({t.values[i * 3], t.values[i * 3 + 1], t.values[i * 3 + 2], r.values[i * 4], r.values[i * 4 + 1],
                           r.values[i * 4 + 2], r.values[i * 4 + 3], s.values[i * 3], s.values[i * 3 + 1], s.values[i * 3 + 2]});
    }
  } else {
    instances.push_back({0, 0, 0, 0, 0, 0, 1, 1, 1, 1});
  }
  for (const json& prim : doc.json["meshes"][node["mesh"].get<size_t>()]["primitives"]) {
    AccessorData p = readAccessor(doc, prim["attributes"]["POSITION"]).take();
    for (const auto& inst : instances) {
      for (size_t v = 0; v < p.count; ++v) {
        Vec3d x = applyTrs(&inst[0], &inst[3], &inst[7], {p.values[v * 3], p.values[v * 3 + 1], p.values[v * 3 + 2]});
        if (node.contains("matrix")) {
          const json& m = node["matrix"];
          Vec3d y;
          for (int k = 0; k < 3; ++k) {
            y[size_t(k)] = m[size_t(k)].get<double>() * x[0] + m[size_t(4 + k)].get<double>() * x[1] +
                           m[size_t(8 + k)].get<double>() * x[2] + m[size_t(12 + k)].get<double>();
          }
          x = y;
        } else if (node.contains("translation") || node.contains("rotation") || node.contains("scale")) {
          double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
          for (int k = 0; k < 3 && node.contains("translation"); ++k) t[k] = node["translation"][size_t(k)];
          for (int k = 0; k < 4 && node.contains("rotation"); ++k) q[k] = node["rotation"][size_t(k)];
          for (int k = 0; k < 3 && node.contains("scale"); ++k) s[k] = node["scale"][size_t(k)];
          x = applyTrs(t, q, s, x);
        }
        out.push_back(x);
      }
    }
  }
  return out;
}

double worldScaleOf(const GltfDocument& doc, size_t n) {
  return doc.json["nodes"][n].contains("scale") ? 2.0 : 1.0;  // placedDocument: node 1 scales by 2
}

}  // namespace

TEST(StandardCompression, QuantizedOutputIsValidAndKeepsEveryPlacedVertexWithinTheTolerance) {
  test::TempDir dir;
  GltfDocument original = placedDocument();
  GltfDocument doc = original;
  QuantizeStats stats;
  ASSERT_TRUE(quantizeMeshes(doc, {}, &stats).ok());
  EXPECT_EQ(stats.meshes, 2u);
  EXPECT_LE(stats.max_position_error, 0.0005);
  EXPECT_EQ(doc.json["extensionsRequired"], json::array({kKhrMeshQuantization}));
  for (const json& mesh : doc.json["meshes"]) {
    EXPECT_EQ(doc.json["accessors"][mesh["primitives"][0]["attributes"]["POSITION"].get<size_t>()]["componentType"], 5123);
  }
  for (size_t n = 0; n < original.json["nodes"].size(); ++n) {
    std::vector<Vec3d> a = worldPositions(original, n), b = worldPositions(doc, n);
    ASSERT_EQ(a.size(), b.size()) << n;
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      worst = std::max(worst, std::sqrt(std::pow(a[i][0] - b[i][0], 2) + std::pow(a[i][1] - b[i][1], 2) +
                                        std::pow(a[i][2] - b[i][2], 2)));
    }
    // The tolerance holds in mesh space; nodes and instances scale it (node 1 by 2). Float32
    // transforms add a little.
    EXPECT_LE(worst, 0.0005 * worldScaleOf(original, n) + 1e-5) << "node " << n;
  }
  ASSERT_TRUE(writeGltfDocument(doc, dir.file("quantized.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("quantized.glb"), &report), 0) << report;
}

TEST(StandardCompression, MeshoptOutputIsValidSmallerAndDecodesToTheQuantizedDocumentExactly) {
  test::TempDir dir;
  GltfDocument quantized = placedDocument();
  ASSERT_TRUE(quantizeMeshes(quantized, {}).ok());
  GltfDocument doc = quantized;
  MeshoptStats stats;
  ASSERT_TRUE(compressMeshopt(doc, &stats).ok());
  EXPECT_GE(stats.views, 6u);  // 2 x (positions, normals, indices) and the instance attributes
  EXPECT_LT(stats.bytes_after, stats.bytes_before);
  const json required = doc.json["extensionsRequired"];
  EXPECT_NE(std::find(required.begin(), required.end(), kExtMeshoptCompression), required.end());
  ASSERT_TRUE(writeGltfDocument(doc, dir.file("meshopt.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("meshopt.glb"), &report), 0) << report;

  GltfDocument decoded = readGltfDocument(dir.file("meshopt.glb")).take();
  ASSERT_TRUE(usesMeshopt(decoded));
  ASSERT_TRUE(decodeMeshopt(decoded).ok());
  EXPECT_FALSE(usesMeshopt(decoded));
  for (size_t m = 0; m < quantized.json["meshes"].size(); ++m) {
    const json& a = quantized.json["meshes"][m]["primitives"][0];
    const json& b = decoded.json["meshes"][m]["primitives"][0];
    for (const char* name : {"POSITION", "NORMAL"}) {
      EXPECT_EQ(readAccessor(quantized, a["attributes"][name]).take().values,
                readAccessor(decoded, b["attributes"][name]).take().values) << m << " " << name;
    }
    // The meshopt index codec may rotate a triangle's corners (winding kept): compare each
    // triangle rotated to start at its smallest index.
    auto canonical = [](std::vector<double> v) {
      for (size_t t = 0; t + 2 < v.size(); t += 3) {
        while (v[t] > v[t + 1] || v[t] > v[t + 2]) std::rotate(v.begin() + long(t), v.begin() + long(t) + 1, v.begin() + long(t) + 3);
      }
      return v;
    };
    EXPECT_EQ(canonical(readAccessor(quantized, a["indices"]).take().values),
              canonical(readAccessor(decoded, b["indices"]).take().values));
  }
  for (size_t n = 0; n < quantized.json["nodes"].size(); ++n) {
    EXPECT_EQ(worldPositions(quantized, n), worldPositions(decoded, n)) << n;
  }
  ASSERT_TRUE(writeGltfDocument(decoded, dir.file("decoded.glb")).ok());
  EXPECT_EQ(khronosErrors(dir.file("decoded.glb"), &report), 0) << report;
}

TEST(StandardCompression, CorruptMeshoptDataFailsCleanly) {
  GltfDocument doc = placedDocument();
  ASSERT_TRUE(quantizeMeshes(doc, {}).ok());
  ASSERT_TRUE(compressMeshopt(doc).ok());
  std::mt19937 rng(7);
  size_t failures = 0;
  for (int trial = 0; trial < 300; ++trial) {
    GltfDocument bad = doc;
    if (trial % 3 == 0) {
      bad.bin.resize(rng() % bad.bin.size());  // truncated
    } else if (trial % 3 == 1) {
      for (int k = 0; k < 8; ++k) bad.bin[rng() % bad.bin.size()] ^= uint8_t(1 + rng() % 255);
    } else {
      json& view = bad.json["bufferViews"][rng() % bad.json["bufferViews"].size()];
      if (view.contains("extensions")) view["extensions"][kExtMeshoptCompression]["count"] = 1u << 28;
      else bad.bin.clear();
    }
    if (!decodeMeshopt(bad).ok()) ++failures;
  }
  EXPECT_GT(failures, 150u);  // most corruptions are detected; none may crash (ASan/fuzzer check the rest)
}

TEST(StandardCompression, ThreeJsLoadsMeshoptOutputWithInstancingAsTheCppDecoderDecodesIt) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "gltf-2cylinderengine/2CylinderEngine.gltf");
  if (test::runCommand("test -x /usr/bin/chromium") != 0) GTEST_SKIP() << "/usr/bin/chromium not installed";
  test::TempDir dir;
  std::string mepack = test::cliPath();
  ASSERT_EQ(test::runCommand("'" + mepack + "' optimize -i '" + path + "' -o '" + dir.file("meshopt.glb") +
                             "' --codec meshopt -mi > /dev/null 2>&1"), 0);
  ASSERT_EQ(test::runCommand("'" + mepack + "' decode '" + dir.file("meshopt.glb") + "' -o '" + dir.file("plain.glb") + "'"), 0);
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("meshopt.glb"), &report), 0) << report;
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/browser_test.mjs' '" + dir.file("meshopt.glb") +
                        "' '" + dir.file("plain.glb") + "'";
  EXPECT_EQ(test::runCommand(command), 0) << command;
}

TEST(MepackExtension, NodeNamesMadeOfClassAndIdAreRebuiltByTheDecoderAndOthersKept) {
  GltfDocument original = plainDocument();
  original.json["nodes"][0]["name"] = "IfcPipeSegment guid-0";  // derivable: dropped, rebuilt
  original.json["nodes"][1]["name"] = "Riser 2";                // not derivable: kept
  GltfDocument doc = original;
  MepackEncodeStats stats;
  MepackEncodeOptions json_table;
  json_table.node_stream = false;  // the table's name column readable here
  ASSERT_TRUE(encodeMepack(doc, json_table, &stats).ok());
  EXPECT_EQ(stats.derived_node_names, 1u);
  EXPECT_TRUE(doc.json["extensions"][kMepackNodes]["name"][0].is_null());
  EXPECT_EQ(doc.json["extensions"][kMepackNodes]["name"][1], "Riser 2");
  EXPECT_EQ(doc.json["asset"]["extensions"][kMepackProperties]["nodeNames"], "classId");
  ASSERT_TRUE(decodeMepack(doc).ok());
  for (size_t n = 0; n < 3; ++n) EXPECT_EQ(doc.json["nodes"][n]["name"], original.json["nodes"][n]["name"]) << n;

  // A node with class and id but no name would get one: the rule is then not used.
  GltfDocument unnamed = plainDocument();
  unnamed.json["nodes"][0]["name"] = "IfcPipeSegment guid-0";
  unnamed.json["nodes"][2].erase("name");
  GltfDocument encoded = unnamed;
  ASSERT_TRUE(encodeMepack(encoded, {}, &stats).ok());
  EXPECT_EQ(stats.derived_node_names, 0u);
  ASSERT_TRUE(decodeMepack(encoded).ok());
  EXPECT_EQ(encoded.json["nodes"], unnamed.json["nodes"]);
}

TEST(MepackExtension, CompactTransformsKeepTheirFloat32ValuesAndSnapOnlyTheNoise) {
  GltfDocument doc = plainDocument();
  const std::vector<double> matrix = {6.123233995736766e-17, 0.0, -1.0, 0.0, -0.99999994, 0.0, -6.123233995736766e-17, 0.0,
                                      0.0, 1.0, 0.0, 0.0, 1.932699680328369, 2.4492127e-16, -5.358900547027588, 1.0};
  doc.json["nodes"][0]["matrix"] = matrix;
  MepackEncodeOptions options;
  options.node_table = false;
  ASSERT_TRUE(encodeMepack(doc, options).ok());
  const json& m = doc.json["nodes"][0]["matrix"];
  for (size_t i = 0; i < 16; ++i) {
    const double x = matrix[i];
    const bool noise = std::fabs(x) <= kTransformSnap || std::fabs(std::fabs(x) - 1) <= kTransformSnap;
    if (noise) {
      EXPECT_EQ(m[i].get<double>(), std::round(x)) << i;
      EXPECT_TRUE(m[i].is_number_integer()) << i;  // "0", "-1", not "0.0", "-1.0"
    } else {
      EXPECT_EQ(float(m[i].get<double>()), float(x)) << i;
    }
  }
  EXPECT_EQ(m[4], -1);
  EXPECT_EQ(m[13], 0);
  EXPECT_LT(m.dump().size() * 2, json(matrix).dump().size());
  // A rotation angle of 1e-6 rad is not noise: kept.
  GltfDocument small = plainDocument();
  small.json["nodes"][0]["matrix"] = {1.0, 1e-6, 0.0, 0.0, -1e-6, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0};
  ASSERT_TRUE(encodeMepack(small, options).ok());
  EXPECT_EQ(float(small.json["nodes"][0]["matrix"][1].get<double>()), 1e-6f);
}

namespace {

// Every node of plainDocument() gets a transform (noise included), so the table has something to carry.
GltfDocument placedPlainDocument() {
  GltfDocument doc = plainDocument();
  doc.json["nodes"][0]["matrix"] = {6.123233995736766e-17, 0.0, -1.0, 0.0, -1.0, 0.0, -6.123233995736766e-17, 0.0,
                                    0.0, 1.0, 0.0, 0.0, 1.932699680328369, -0.3, -5.358900547027588, 1.0};
  doc.json["nodes"][1]["matrix"] = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.75, -2.1, -13.885, 1.0};
  doc.json["nodes"][2]["name"] = "IfcPipeSegment guid-2";  // derived from its record: no name in the table
  return doc;
}

}  // namespace

TEST(MepackExtension, NodeAndStreamTablesDecodeToTheSameDocumentAsTheJsonLayout) {
  test::TempDir dir;
  GltfDocument tables = placedPlainDocument();
  MepackEncodeStats stats;
  MepackEncodeOptions json_table;
  json_table.node_stream = false;  // the node table as JSON columns (the binary form: NodeStream tests)
  ASSERT_TRUE(encodeMepack(tables, json_table, &stats).ok());
  EXPECT_EQ(stats.table_nodes, 3u);
  // Required mode's JSON: no nodes, no scene, no NORMAL accessors, no "mode", empty stream objects.
  EXPECT_FALSE(tables.json.contains("nodes"));
  EXPECT_FALSE(tables.json.contains("scenes"));
  for (const json& mesh : tables.json["meshes"]) {
    for (const json& prim : mesh["primitives"]) {
      EXPECT_FALSE(prim["attributes"].contains("NORMAL"));
      EXPECT_FALSE(prim.contains("mode"));
      EXPECT_EQ(prim["extensions"][kMepackMeshCompression], json::object());
    }
  }
  const json& table = tables.json["extensions"][kMepackNodes];
  EXPECT_EQ(table["basis"].size(), 3u);  // two rotations and node 2's identity
  EXPECT_EQ(table["basis"][0], json({0, 0, -1, -1, 0, 0, 0, 1, 0}));  // the noise snapped
  ASSERT_TRUE(writeGltfDocument(tables, dir.file("tables.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("tables.glb"), &report), 0) << report;

  GltfDocument json_layout = placedPlainDocument();
  MepackEncodeOptions options;
  options.node_table = false;
  ASSERT_TRUE(encodeMepack(json_layout, options).ok());
  ASSERT_TRUE(json_layout.json.contains("nodes"));

  GltfDocument a = readGltfDocument(dir.file("tables.glb")).take();
  ASSERT_TRUE(decodeMepack(a).ok());
  GltfDocument b = json_layout;
  ASSERT_TRUE(decodeMepack(b).ok());
  EXPECT_EQ(a.json["nodes"], b.json["nodes"]);
  EXPECT_EQ(a.json["scenes"], b.json["scenes"]);
  EXPECT_EQ(a.json["scene"], 0);
  EXPECT_EQ(a.json["nodes"][2]["name"], "IfcPipeSegment guid-2");
  EXPECT_FALSE(a.json["nodes"][2].contains("matrix"));  // identity: left out, as the writer does
  EXPECT_EQ(a.json["nodes"][1]["matrix"], json({1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 2.75, -2.1, -13.885, 1}));
  for (size_t m = 0; m < 2; ++m) {
    const json& pa = a.json["meshes"][m]["primitives"][0];
    const json& pb = b.json["meshes"][m]["primitives"][0];
    ASSERT_TRUE(pa["attributes"].contains("NORMAL"));  // added back by the decoder
    for (const char* name : {"POSITION", "NORMAL"}) {
      EXPECT_EQ(accessorFloats(a, pa["attributes"][name]), accessorFloats(b, pb["attributes"][name])) << name;
    }
    EXPECT_EQ(readAccessor(a, pa["indices"]).take().values, readAccessor(b, pb["indices"]).take().values);
  }
  EXPECT_FALSE(usesMepack(a));
  ASSERT_TRUE(writeGltfDocument(a, dir.file("plain.glb")).ok());
  EXPECT_EQ(khronosErrors(dir.file("plain.glb"), &report), 0) << report;
}

// translation_tolerance (the error budget's translation share): each node translation becomes
// the shortest decimal that moves the node by at most the tolerance; 0 keeps them exact.
TEST(MepackExtension, NodeTranslationsRoundToShortDecimalsWithinTheirTolerance) {
  auto translations = [](const GltfDocument& encoded) {
    GltfDocument d = encoded;
    EXPECT_TRUE(decodeMepack(d).ok());
    std::vector<std::array<double, 3>> t;
    for (const json& node : d.json["nodes"]) {
      std::array<double, 3> v = {0, 0, 0};
      if (node.contains("matrix"))
        for (size_t a = 0; a < 3; ++a) v[a] = node["matrix"][12 + a].get<double>();
      t.push_back(v);
    }
    return t;
  };
  GltfDocument exact = placedPlainDocument(), rounded = exact;
  MepackEncodeStats exact_stats, rounded_stats;
  ASSERT_TRUE(encodeMepack(exact, {}, &exact_stats).ok());
  MepackEncodeOptions o;
  o.translation_tolerance = 1e-5;
  ASSERT_TRUE(encodeMepack(rounded, o, &rounded_stats).ok());
  const auto a = translations(exact), b = translations(rounded);
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(exact_stats.max_translation_move, 0.0);
  EXPECT_GT(rounded_stats.max_translation_move, 0.0);
  EXPECT_LE(rounded_stats.max_translation_move, 1e-5);
  // Node 0: float32 noise 1.9326997 -0.3 -5.3589005 -> 1.9327 -0.3 -5.3589 (moves 0.6 um).
  EXPECT_EQ(a[0][0], 1.9326997);
  EXPECT_EQ(b[0][0], 1.9327);
  EXPECT_EQ(b[0][2], -5.3589);
  for (size_t i = 0; i < 3; ++i) {
    double moved = 0;
    for (size_t k = 0; k < 3; ++k) moved += (a[i][k] - b[i][k]) * (a[i][k] - b[i][k]);
    EXPECT_LE(std::sqrt(moved), 1e-5) << i;
  }
  EXPECT_EQ(b[1], a[1]);  // 2.75 -2.1 -13.885 are short already
}

TEST(MepackExtension, NodesThatAreNotPlainSceneRootsStayInTheJson) {
  GltfDocument with_children = plainDocument();
  with_children.json["nodes"][0]["children"] = {2};
  with_children.json["scenes"][0]["nodes"] = {0, 1};
  GltfDocument with_extension = plainDocument();
  with_extension.json["nodes"][1]["extensions"]["MSFT_lod"] = {{"ids", {2}}};
  GltfDocument reordered = plainDocument();
  reordered.json["scenes"][0]["nodes"] = {1, 0, 2};
  for (GltfDocument* doc : {&with_children, &with_extension, &reordered}) {
    const json nodes_before = doc->json["nodes"];
    MepackEncodeStats stats;
    ASSERT_TRUE(encodeMepack(*doc, {}, &stats).ok());
    EXPECT_EQ(stats.table_nodes, 0u);
    ASSERT_TRUE(doc->json.contains("nodes"));
    EXPECT_FALSE(doc->json.contains("extensions") && doc->json["extensions"].contains(kMepackNodes));
    const json used = doc->json["extensionsUsed"];
    EXPECT_EQ(std::find(used.begin(), used.end(), kMepackNodes), used.end());
    ASSERT_TRUE(decodeMepack(*doc).ok());
    EXPECT_EQ(doc->json["nodes"].size(), nodes_before.size());
  }
}

TEST(MepackExtension, HostileNodeAndStreamTablesFailWithOneLineErrors) {
  GltfDocument good = placedPlainDocument();
  GltfDocument part_major = good;
  MepackEncodeOptions json_table;
  json_table.node_stream = false;  // hostile node streams: HostileNodeStreamsFailWithOneLineErrors
  ASSERT_TRUE(encodeMepack(part_major, json_table).ok());
  json_table.self_delimited_streams = false;  // the listed stream lengths (part-major blocks below)
  ASSERT_TRUE(encodeMepack(good, json_table).ok());
  auto nodes = [](GltfDocument& d) -> json& { return d.json["extensions"][kMepackNodes]; };
  auto streams = [](GltfDocument& d) -> json& { return d.json["extensions"][kMepackMeshCompression]; };
  std::vector<std::pair<std::string, std::function<void(GltfDocument&)>>> cases = {
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["mesh"][0] = 99; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["mesh"][0] = -2; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["basisIndex"][1] = 5; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["count"] = 1000000000000; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["count"] = -1; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["translation"][2].erase(0); }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["translation"][0][0] = "x"; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["basis"][0] = {1, 2, 3}; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d)["name"][1] = 7; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { nodes(d) = "nodes"; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { d.json["nodes"] = json::array({json::object()}); }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { streams(d)["streams"].push_back(10); }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { streams(d)["blocks"][0]["streams"] = 3; }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { streams(d)["streams"][0] = size_t(1) << 31; }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { streams(d)["streams"][1] = -5; }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { streams(d).erase("blocks"); }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { d.json["extensions"].erase(kMepackMeshCompression); }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) {
         d.json["meshes"][1]["primitives"][0]["extensions"][kMepackMeshCompression]["stream"] = 2;
       }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { streams(d)["streams"][0] = 3; }},
  };
  // Part-major blocks (formats/mesh_block_layout.h): the block's length instead of the streams'.
  const size_t part_major_cases = cases.size();
  ASSERT_FALSE(streams(part_major).contains("streams"));
  ASSERT_TRUE(streams(part_major)["blocks"][0].contains("byteLength"));
  for (auto change : std::vector<std::function<void(GltfDocument&)>>{
           [&](GltfDocument& d) { streams(d)["blocks"][0].erase("byteLength"); },
           [&](GltfDocument& d) { streams(d)["blocks"][0]["byteLength"] = size_t(1) << 31; },
           [&](GltfDocument& d) { streams(d)["blocks"][0]["byteLength"] = "x"; },
           [&](GltfDocument& d) { streams(d)["blocks"][0]["byteLength"] = streams(d)["blocks"][0]["byteLength"].get<size_t>() + 1; },
           [&](GltfDocument& d) { streams(d)["blocks"][0]["streams"] = streams(d)["blocks"][0]["streams"].get<size_t>() + 1; },
           [&](GltfDocument& d) { streams(d)["blocks"][0]["streams"] = 1; },
           [&](GltfDocument& d) { streams(d)["blocks"][0]["streams"] = size_t(1) << 40; },
           [&](GltfDocument& d) { streams(d)["streams"] = json::array({10, 20}); },
       }) {
    cases.push_back({"MEPACK_mesh_compression", change});
  }
  for (size_t i = 0; i < cases.size(); ++i) {
    GltfDocument bad = i < part_major_cases ? good : part_major;
    cases[i].second(bad);
    Status s = decodeMepack(bad);
    ASSERT_FALSE(s.ok()) << "case " << i;
    EXPECT_NE(s.message().find(cases[i].first), std::string::npos) << "case " << i << ": " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }
}

TEST(MepackExtension, PartMajorBlocksDecodeAsListedStreamsDo) {
  // The default (part-major blocks, no stream lengths) and the listed form hold the same streams:
  // both decode to the same document.
  GltfDocument part_major = placedPlainDocument(), listed = part_major;
  MepackEncodeOptions options;
  ASSERT_TRUE(encodeMepack(part_major, options).ok());
  options.self_delimited_streams = false;
  ASSERT_TRUE(encodeMepack(listed, options).ok());
  const json& root = part_major.json["extensions"][kMepackMeshCompression];
  EXPECT_FALSE(root.contains("streams"));
  EXPECT_TRUE(listed.json["extensions"][kMepackMeshCompression].contains("streams"));
  EXPECT_LT(part_major.json.dump().size(), listed.json.dump().size());
  ASSERT_TRUE(decodeMepack(part_major).ok());
  ASSERT_TRUE(decodeMepack(listed).ok());
  EXPECT_EQ(part_major.json, listed.json);
  EXPECT_EQ(part_major.bin, listed.bin);
}

// The default (the node stream) and the JSON table decode to the same nodes, value for value,
// and the stream is what the document stores instead of the JSON columns.
namespace {

// The C++ decoder's table of a node stream as formats/js/tests/node_stream.mjs prints the JS
// decoder's: numbers as the hex of their 64 bits; or null when the C++ decoder refuses it.
json nodeStreamBits(const std::vector<uint8_t>& stream, size_t count) {
  Result<json> t = decodeNodeStream(stream.data(), stream.size(), count);
  if (!t.ok()) return nullptr;
  auto bits = [](const json& x) {
    const double d = x.get<double>();
    uint64_t b;
    std::memcpy(&b, &d, sizeof b);
    char hex[20];
    std::snprintf(hex, sizeof hex, "%llx", static_cast<unsigned long long>(b));
    return std::string(hex);
  };
  json out = {{"mesh", t.value()["mesh"]}, {"basisIndex", t.value()["basisIndex"]},
              {"name", t.value().value("name", json())}, {"meshName", t.value().value("meshName", json())},
              {"meshes", t.value().value("meshes", json())},
              {"basis", json::array()}, {"translation", json::array()}};
  for (const json& b : t.value()["basis"]) {
    json v = json::array();
    for (const json& x : b) v.push_back(bits(x));
    out["basis"].push_back(v);
  }
  for (const json& axis : t.value()["translation"]) {
    json v = json::array();
    for (const json& x : axis) v.push_back(bits(x));
    out["translation"].push_back(v);
  }
  return out;
}

// Runs node_stream.mjs on the streams; one parsed line per stream.
std::vector<json> jsNodeStreams(const test::TempDir& dir, const std::vector<std::vector<uint8_t>>& streams, size_t count) {
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/node_stream.mjs' " + std::to_string(count);
  for (size_t k = 0; k < streams.size(); ++k) {
    const std::string file = dir.file("stream" + std::to_string(k) + ".bin");
    FILE* f = std::fopen(file.c_str(), "wb");
    if (!f) return {};
    if (!streams[k].empty()) std::fwrite(streams[k].data(), 1, streams[k].size(), f);  // data() may be null
    std::fclose(f);
    command += " '" + file + "'";
  }
  test::CommandOutput out = test::runCapturing(command);
  std::vector<json> lines;
  size_t at = 0;
  while (at < out.output.size()) {
    size_t end = out.output.find('\n', at);
    if (end == std::string::npos) end = out.output.size();
    if (end > at) lines.push_back(json::parse(out.output.substr(at, end - at), nullptr, false));
    at = end + 1;
  }
  return lines;
}

// The JavaScript decoder refuses what the C++ decoder refuses (cleanly) and decodes the rest to
// the same table, bit for bit; returns how many probes both accepted.
size_t expectJsDecodesNodeStreamsAsCpp(const std::vector<std::vector<uint8_t>>& probes, size_t count) {
  test::TempDir dir;
  std::vector<json> js = jsNodeStreams(dir, probes, count);
  EXPECT_EQ(js.size(), probes.size());
  if (js.size() != probes.size()) return 0;
  size_t accepted = 0;
  for (size_t k = 0; k < probes.size(); ++k) {
    const json cpp = nodeStreamBits(probes[k], count);
    if (cpp.is_null()) {
      EXPECT_EQ(js[k]["ok"], false) << "probe " << k;
      EXPECT_EQ(js[k]["clean"], true) << "probe " << k << ": " << js[k].dump();
    } else {
      ++accepted;
      EXPECT_EQ(js[k]["ok"], true) << "probe " << k << ": " << js[k].dump();
      EXPECT_EQ(js[k]["table"], cpp) << "probe " << k;
    }
  }
  return accepted;
}

// `trials` copies of `stream` with one random bit flipped, each decoded in the document
// `withStream` makes: an error is one line (or the table decodes); never a crash. Returns them.
std::vector<std::vector<uint8_t>> expectBitFlipsFailCleanly(const std::vector<uint8_t>& stream, unsigned seed, int trials,
                                                            const std::function<GltfDocument(const std::vector<uint8_t>&)>& withStream) {
  std::mt19937 rng(seed);
  std::vector<std::vector<uint8_t>> flipped;
  for (int t = 0; t < trials; ++t) {
    std::vector<uint8_t> bad = stream;
    bad[rng() % bad.size()] ^= uint8_t(1u << (rng() % 8));
    GltfDocument d = withStream(bad);
    Status s = decodeMepack(d);
    if (!s.ok()) {
      EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
    }
    flipped.push_back(std::move(bad));
  }
  return flipped;
}

}  // namespace

TEST(MepackExtension, NodeStreamDecodesToTheSameNodesAsTheJsonTable) {
  test::TempDir dir;
  GltfDocument streamed = placedPlainDocument();
  streamed.json["nodes"][1]["name"] = "Riser \xC3\xA9 2";  // a name that stays in the table (UTF-8)
  streamed.json["meshes"][0]["name"] = "Riser";  // mesh names go into the stream; mesh 1 has none
  streamed.json["meshes"][1].erase("name");
  GltfDocument tabled = streamed, plain_nodes = streamed, json_meshes = streamed;
  MepackEncodeStats stats;
  MepackEncodeOptions own_view;  // the stream in a bufferView of its own (after the properties: below)
  own_view.node_stream_in_properties = false;
  ASSERT_TRUE(encodeMepack(streamed, own_view, &stats).ok());
  MepackEncodeOptions no_mesh_table = own_view;
  no_mesh_table.mesh_table = false;
  ASSERT_TRUE(encodeMepack(json_meshes, no_mesh_table).ok());
  EXPECT_FALSE(json_meshes.json["meshes"][0].contains("name"));  // the name is in the stream
  EXPECT_TRUE(json_meshes.json.contains("accessors"));
  EXPECT_EQ(stats.table_nodes, 3u);
  EXPECT_GT(stats.node_stream_bytes, 0u);
  const json& table = streamed.json["extensions"][kMepackNodes];
  EXPECT_EQ(table["count"], 3);
  EXPECT_TRUE(table.contains("bufferView"));
  for (const char* column : {"mesh", "name", "basis", "basisIndex", "translation"}) EXPECT_FALSE(table.contains(column)) << column;
  EXPECT_FALSE(streamed.json.contains("meshes"));  // the mesh table holds them (and their names)
  EXPECT_FALSE(streamed.json.contains("accessors"));
  ASSERT_TRUE(writeGltfDocument(streamed, dir.file("streamed.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("streamed.glb"), &report), 0) << report;

  MepackEncodeOptions json_table;
  json_table.node_stream = false;
  ASSERT_TRUE(encodeMepack(tabled, json_table, &stats).ok());
  EXPECT_EQ(stats.node_stream_bytes, 0u);
  EXPECT_TRUE(tabled.json["extensions"][kMepackNodes].contains("translation"));
  MepackEncodeOptions json_nodes;
  json_nodes.node_table = false;
  ASSERT_TRUE(encodeMepack(plain_nodes, json_nodes).ok());

  GltfDocument a = readGltfDocument(dir.file("streamed.glb")).take();
  ASSERT_TRUE(decodeMepack(a).ok());
  ASSERT_TRUE(decodeMepack(tabled).ok());
  ASSERT_TRUE(decodeMepack(plain_nodes).ok());
  ASSERT_TRUE(decodeMepack(json_meshes).ok());
  // The decoded documents are the same, meshes and accessors (with their bounds) included.
  for (const GltfDocument* other : {&tabled, &plain_nodes, &json_meshes}) {
    for (const char* key : {"meshes", "accessors", "bufferViews", "materials"}) {
      EXPECT_EQ(a.json.value(key, json()).dump(), other->json.value(key, json()).dump()) << key;
    }
    EXPECT_EQ(a.bin, other->bin);
  }
  EXPECT_EQ(a.json["nodes"].dump(), tabled.json["nodes"].dump());  // dump: number types too
  EXPECT_EQ(a.json["nodes"].dump(), plain_nodes.json["nodes"].dump());
  EXPECT_EQ(a.json["scenes"], tabled.json["scenes"]);
  EXPECT_EQ(a.json["meshes"][0]["name"], "Riser");
  EXPECT_FALSE(a.json["meshes"][1].contains("name"));
  EXPECT_EQ(a.json["nodes"][1]["name"], "Riser \xC3\xA9 2");
  // Indices as the JSON parser makes them (tools test is_number_unsigned, compare/ does).
  EXPECT_TRUE(a.json["nodes"][0]["mesh"].is_number_unsigned());
  EXPECT_EQ(a.json["bufferViews"].size(), tabled.json["bufferViews"].size());  // the stream's view is gone
  EXPECT_FALSE(usesMepack(a));
  ASSERT_TRUE(writeGltfDocument(a, dir.file("plain.glb")).ok());
  EXPECT_EQ(khronosErrors(dir.file("plain.glb"), &report), 0) << report;
}

// Every number comes back bit for bit: short decimals as mantissa and exponent, others (beyond
// the exponent range, negative zero, 17-digit values) as their 64 bits; names as UTF-8 bytes.
TEST(MepackExtension, NodeStreamKeepsEveryNumberAndNameExactly) {
  const std::vector<double> numbers = {0.0, 1.0, -1.0, 2.75, -13.885, 5.087464, 0.1, 1e-7, -4.2965237e-07,
                                       2.4492127e-16, 1e25, 1.7976931348623157e308, 4.9e-324, 0.30000000000000004,
                                       123456789.125, -295.0, 3.0e22, 9007199254740993.0};
  const size_t n = numbers.size();
  json table = {{"count", n}, {"mesh", json::array()}, {"basisIndex", json::array()}, {"name", json::array()},
                {"basis", json::array()}, {"translation", json::array({json::array(), json::array(), json::array()})}};
  const std::vector<std::string> names = {"", "Wand-002", "\xEF\xBB\xBF" "BOM first", "Gr\xC3\xBC" "n \xE2\x82\xAC \xF0\x9F\x94\xA7"};
  for (size_t i = 0; i < n; ++i) {
    table["mesh"].push_back(int64_t(i % 4) - 1);
    table["basisIndex"].push_back(i % 2);
    table["name"].push_back(i % 5 == 4 ? json(nullptr) : json(names[i % 4]));
    for (size_t a = 0; a < 3; ++a) {
      const double x = numbers[(i + a * 5) % n];
      // As the encoder writes them: integral values as JSON integers.
      table["translation"][a].push_back(x == std::floor(x) && std::fabs(x) < 9e15 ? json(int64_t(x)) : json(x));
    }
  }
  table["basis"].push_back({1, 0, 0, 0, 0, -1, 0, 1, 0});
  table["basis"].push_back({-0.66896474, 0, -0.7432941, -0.7432941, 0, 0.66896474, 0, 1, 0});
  table["meshName"] = {"Wand-002", nullptr, "M\xC3\xBC" "ll"};
  const std::vector<uint8_t> stream = encodeNodeStream(table);
  ASSERT_FALSE(stream.empty());
  Result<json> back = decodeNodeStream(stream.data(), stream.size(), n);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back.value().dump(), table.dump());
  for (size_t a = 0; a < 3; ++a) {
    for (size_t i = 0; i < n; ++i) {
      const double x = table["translation"][a][i].get<double>(), y = back.value()["translation"][a][i].get<double>();
      EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0) << a << " " << i << " " << x;
    }
  }
  // Short decimals are short: a table of n translations 2.75 takes about 2 bytes a number.
  json small = {{"count", 100}, {"mesh", json::array()}, {"basisIndex", json::array()}, {"basis", {{1, 0, 0, 0, 1, 0, 0, 0, 1}}},
                {"translation", json::array({json::array(), json::array(), json::array()})}};
  for (int i = 0; i < 100; ++i) {
    small["mesh"].push_back(0);
    small["basisIndex"].push_back(0);
    for (size_t a = 0; a < 3; ++a) small["translation"][a].push_back(2.75);
  }
  EXPECT_LE(encodeNodeStream(small).size(), 100u * (2 + 3 * 3) + 40);
  // The JavaScript decoder gives the same values, bit for bit.
  test::TempDir dir;
  std::vector<json> js = jsNodeStreams(dir, {stream}, n);
  ASSERT_EQ(js.size(), 1u);
  EXPECT_EQ(js[0]["ok"], true) << js[0].dump();
  EXPECT_EQ(js[0]["table"], nodeStreamBits(stream, n));
  // A value the stream cannot hold as the table does (a float -0.0 would come back as 0): none.
  json negative_zero = small;
  negative_zero["translation"][0][0] = -0.0;
  EXPECT_TRUE(encodeNodeStream(negative_zero).empty());
  json not_a_table = small;
  not_a_table["mesh"][3] = "x";
  EXPECT_TRUE(encodeNodeStream(not_a_table).empty());
}

TEST(MepackExtension, HostileNodeStreamsFailWithOneLineErrors) {
  GltfDocument good = placedPlainDocument();
  good.json["nodes"][1]["name"] = "Riser 2";
  good.json["meshes"][0]["name"] = "Riser";
  MepackEncodeOptions own_view;  // the stream after the property stream: NodeStreamAfterThePropertyStream...
  own_view.node_stream_in_properties = false;
  ASSERT_TRUE(encodeMepack(good, own_view).ok());
  ASSERT_TRUE(good.json["extensions"][kMepackNodes].contains("bufferView"));
  auto nodes = [](GltfDocument& d) -> json& { return d.json["extensions"][kMepackNodes]; };
  auto expectError = [](GltfDocument bad, const std::string& what) {
    Status s = decodeMepack(bad);
    ASSERT_FALSE(s.ok()) << what;
    EXPECT_EQ(s.message().rfind("MEPACK_nodes: ", 0), 0u) << what << ": " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  };
  std::vector<std::pair<std::string, std::function<void(GltfDocument&)>>> cases = {
      {"count + 1", [&](GltfDocument& d) { nodes(d)["count"] = nodes(d)["count"].get<size_t>() + 1; }},
      {"byteLength + 1", [&](GltfDocument& d) { nodes(d)["byteLength"] = nodes(d)["byteLength"].get<size_t>() + 1; }},
      {"byteLength 2^40", [&](GltfDocument& d) { nodes(d)["byteLength"] = size_t(1) << 40; }},
      {"compression", [&](GltfDocument& d) { nodes(d)["compression"] = "brotli"; }},
      {"bufferView", [&](GltfDocument& d) { nodes(d)["bufferView"] = 999; }},
      {"bufferView -1", [&](GltfDocument& d) { nodes(d)["bufferView"] = -1; }},
      {"nodes too", [&](GltfDocument& d) { d.json["nodes"] = json::array({json::object()}); }},
      {"mesh named twice", [&](GltfDocument& d) { d.json["meshes"][0]["name"] = "again"; }},
  };
  for (auto& [what, change] : cases) {
    GltfDocument bad = good;
    change(bad);
    expectError(bad, what);
  }
  // The stream itself, stored uncompressed: every truncation fails, every flipped bit fails or
  // gives a table that expandNodeTable checks like any other; never a crash.
  const json table = good.json["extensions"][kMepackNodes];
  GltfDocument probe = good;
  ASSERT_TRUE(expandMepackTables(probe).ok());
  const json expanded = probe.json;
  GltfDocument json_doc = placedPlainDocument();
  json_doc.json["nodes"][1]["name"] = "Riser 2";
  MepackEncodeOptions json_table;
  json_table.node_stream = false;
  ASSERT_TRUE(encodeMepack(json_doc, json_table).ok());
  const std::vector<uint8_t> stream = encodeNodeStream(json_doc.json["extensions"][kMepackNodes]);
  ASSERT_FALSE(stream.empty());
  auto withStream = [&](const std::vector<uint8_t>& bytes) {
    GltfDocument d = json_doc;  // its meshes are JSON, as the stream (without a mesh table) needs
    nodes(d) = {{"count", table["count"]}, {"bufferView", appendBufferView(d, bytes.data(), bytes.size())},
                {"byteLength", bytes.size()}};
    return d;
  };
  {
    GltfDocument d = withStream(stream);
    ASSERT_TRUE(decodeMepack(d).ok());
  }
  for (size_t cut = 0; cut < stream.size(); ++cut) {
    expectError(withStream(std::vector<uint8_t>(stream.begin(), stream.begin() + long(cut))), "cut " + std::to_string(cut));
  }
  const std::vector<std::vector<uint8_t>> flipped = expectBitFlipsFailCleanly(stream, 5, 300, withStream);
  // Hand-made headers: another version, unknown flags, counts far beyond the bytes, bad UTF-8,
  // a name past the string table, an exponent beyond 22, a non-finite number.
  auto header = [](std::vector<uint8_t> bytes) { return bytes; };
  const size_t n = table["count"].get<size_t>();
  const uint8_t c = uint8_t(n);
  std::vector<std::vector<uint8_t>> crafted = {
      header({2, c, 1, 0, 0}),
      header({1, c, 1, 0, 8}),
      header({1, c, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F, 0, 0}),
      header({1, c, 1, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F, 0}),
      header({1, c, 1, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01, 0}),
  };
  {  // one string "\xC0\xAF" (overlong '/'), then nodes naming it
    std::vector<uint8_t> b = {1, c, 1, 1, 1, 2, 0xC0, 0xAF};
    for (size_t i = 0; i < n * 12 + 20; ++i) b.push_back(1);
    crafted.push_back(b);
  }
  {  // a valid node part but name 5 of a 1-string table
    std::vector<uint8_t> b = {1, c, 1, 1, 1, 1, 'a'};
    for (size_t i = 0; i < n; ++i) b.push_back(5);
    for (size_t i = 0; i < 2 * n + 9 * 2 + 3 * n * 2; ++i) b.push_back(1);
    crafted.push_back(b);
  }
  {  // exponent code 1 + zigzag(23) = 47, then non-finite 64-bit numbers
    std::vector<uint8_t> b = {1, c, 1, 0, 0};
    for (size_t i = 0; i < 2 * n; ++i) b.push_back(1);
    b.push_back(47);
    b.push_back(2);
    for (int k = 0; k < 8 + 3 * int(n); ++k) b.push_back(1), b.push_back(2);
    crafted.push_back(b);
    std::vector<uint8_t> inf = {1, c, 1, 0, 0};
    for (size_t i = 0; i < 2 * n; ++i) inf.push_back(1);
    inf.push_back(0);
    for (uint8_t x : {0, 0, 0, 0, 0, 0, 0xF0, 0x7F}) inf.push_back(x);
    for (int k = 0; k < 8 + 3 * int(n); ++k) inf.push_back(1), inf.push_back(2);
    crafted.push_back(inf);
  }
  for (size_t k = 0; k < crafted.size(); ++k) expectError(withStream(crafted[k]), "crafted " + std::to_string(k));
  // The JavaScript decoder refuses what the C++ decoder refuses (cleanly) and decodes the rest
  // to the same values: the crafted streams, truncations and bit flips.
  std::vector<std::vector<uint8_t>> probes = crafted;
  probes.push_back(stream);
  for (size_t cut = 1; cut < stream.size(); cut += 3) probes.emplace_back(stream.begin(), stream.begin() + long(cut));
  probes.insert(probes.end(), flipped.begin(), flipped.begin() + 60);
  EXPECT_GE(expectJsDecodesNodeStreamsAsCpp(probes, n), 1u);
  EXPECT_EQ(expanded["nodes"].size(), n);
}

// The mesh table (docs/extensions/MEPACK_nodes.md "Mesh table"), in its JSON form and in the
// stream: hostile rows fail with one line, truncations and crafted counts too, and the
// JavaScript decoder accepts and refuses the same streams as the C++ decoder.
TEST(MepackExtension, HostileMeshTablesFailWithOneLineErrors) {
  GltfDocument json_doc = placedPlainDocument();
  MepackEncodeOptions json_table;
  json_table.node_stream = false;
  ASSERT_TRUE(encodeMepack(json_doc, json_table).ok());
  json table = json_doc.json["extensions"][kMepackNodes];
  json without_table = json_doc.json;
  without_table.erase("extensions");
  table["meshes"] = meshTableOf(without_table);
  ASSERT_TRUE(table["meshes"].is_array());
  ASSERT_EQ(table["meshes"].size(), json_doc.json["meshes"].size());
  GltfDocument good = json_doc;
  good.json.erase("meshes");
  good.json.erase("accessors");
  good.json["extensions"][kMepackNodes] = table;
  {
    GltfDocument a = good, b = json_doc;
    ASSERT_TRUE(decodeMepack(a).ok());
    ASSERT_TRUE(decodeMepack(b).ok());
    EXPECT_EQ(a.json["meshes"], b.json["meshes"]);
    EXPECT_EQ(a.json["accessors"], b.json["accessors"]);
  }
  auto rows = [](GltfDocument& d) -> json& { return d.json["extensions"][kMepackNodes]["meshes"]; };
  std::vector<std::pair<std::string, std::function<void(GltfDocument&)>>> cases = {
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[0][0]["material"] = 5; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[0][0]["vertices"] = uint64_t(1) << 32; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[0][0]["vertices"] = -3; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[0][0].erase("vertices"); }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[0][0]["indices"] = "many"; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[0][0]["texcoord"] = 1; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[0][0]["normal"] = true; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d)[1] = 7; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d) = "meshes"; }},
      {"MEPACK_nodes", [&](GltfDocument& d) { rows(d).erase(1); }},  // node 1 names mesh 1
      {"MEPACK_nodes", [&](GltfDocument& d) { d.json["accessors"] = json::array({json::object()}); }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { rows(d)[0][0]["vertices"] = rows(d)[0][0]["vertices"].get<size_t>() + 1; }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { rows(d)[0][0]["indices"] = 3; }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { rows(d)[0][0]["stream"] = 9; }},
      {"MEPACK_mesh_compression", [&](GltfDocument& d) { rows(d)[0][0]["texcoord"] = true; }},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    GltfDocument bad = good;
    cases[i].second(bad);
    Status s = decodeMepack(bad);
    ASSERT_FALSE(s.ok()) << "case " << i;
    EXPECT_EQ(s.message().rfind(cases[i].first + ": ", 0), 0u) << "case " << i << ": " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }
  // The stream form: the same table, stored uncompressed.
  const std::vector<uint8_t> stream = encodeNodeStream(table);
  ASSERT_FALSE(stream.empty());
  const size_t n = table["count"].get<size_t>();
  auto withStream = [&](const std::vector<uint8_t>& bytes) {
    GltfDocument d = good;
    d.json["extensions"][kMepackNodes] = {{"count", n}, {"bufferView", appendBufferView(d, bytes.data(), bytes.size())},
                                          {"byteLength", bytes.size()}};
    return d;
  };
  {
    GltfDocument d = withStream(stream);
    ASSERT_TRUE(decodeMepack(d).ok());
  }
  std::vector<std::vector<uint8_t>> probes = {stream};
  for (size_t cut = 0; cut < stream.size(); ++cut) {
    std::vector<uint8_t> part(stream.begin(), stream.begin() + long(cut));
    GltfDocument d = withStream(part);
    Status s = decodeMepack(d);
    ASSERT_FALSE(s.ok()) << "cut " << cut;
    EXPECT_EQ(s.message().rfind("MEPACK_nodes: ", 0), 0u) << s.message();
    probes.push_back(std::move(part));
  }
  const std::vector<std::vector<uint8_t>> flipped = expectBitFlipsFailCleanly(stream, 11, 200, withStream);
  probes.insert(probes.end(), flipped.begin(), flipped.begin() + 60);
  // Crafted: header (version 1, n nodes, no bases, no strings, flag 4), then the mesh table.
  const uint8_t c = uint8_t(n);
  auto crafted = [&](std::vector<uint8_t> table_bytes) {
    std::vector<uint8_t> b = {1, c, 0, 0, 4};
    for (uint8_t x : table_bytes) b.push_back(x);
    for (size_t i = 0; i < n * 8; ++i) b.push_back(0);
    return b;
  };
  const std::vector<std::vector<uint8_t>> hand = {
      crafted({0xFF, 0xFF, 0xFF, 0xFF, 0x0F}),        // 2^32 meshes
      crafted({1, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F}),     // a mesh of 2^32 primitives
      crafted({1, 1, 32, 3}),                         // unknown primitive bits
      crafted({1, 1, 1, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01}),  // 2^63 vertices
  };
  for (size_t k = 0; k < hand.size(); ++k) {
    GltfDocument d = withStream(hand[k]);
    Status s = decodeMepack(d);
    ASSERT_FALSE(s.ok()) << "crafted " << k;
    EXPECT_EQ(s.message().rfind("MEPACK_nodes: ", 0), 0u) << s.message();
    probes.push_back(hand[k]);
  }
  EXPECT_GE(expectJsDecodesNodeStreamsAsCpp(probes, n), 1u);
  EXPECT_TRUE(nodeStreamBits(stream, n)["meshes"].is_array());
}

TEST(MepackExtension, OlderFilesWithLocationsInEveryPrimitiveStillDecode) {
  // The layout written before the tables (compact_json off writes it, as fallback mode does).
  GltfDocument original = placedPlainDocument();
  GltfDocument doc = original;
  MepackEncodeOptions options;
  options.compact_json = false;
  ASSERT_TRUE(encodeMepack(doc, options).ok());
  const json& ext = doc.json["meshes"][0]["primitives"][0]["extensions"][kMepackMeshCompression];
  for (const char* key : {"bufferView", "blockLength", "byteOffset", "byteLength"}) EXPECT_TRUE(ext.contains(key)) << key;
  EXPECT_TRUE(doc.json["meshes"][0]["primitives"][0]["attributes"].contains("NORMAL"));
  ASSERT_TRUE(decodeMepack(doc).ok());
  EXPECT_EQ(doc.json["nodes"].size(), 3u);
  EXPECT_EQ(doc.json["nodes"][1]["extras"], original.json["nodes"][1]["extras"]);
}

// compactDocument renumbers "bufferView" keys inside extensions; extras are application data and
// must come out of the Draco and meshopt paths unchanged, whatever keys they use.
TEST(StandardCompression, ExtrasThatUseTheKeyBufferViewSurviveDracoAndMeshoptUnchanged) {
  const json extras = {{"bufferView", 1}, {"nested", json::array({{{"bufferView", 0}}, {{"bufferView", 7}}})}};
  {
    GltfDocument doc = plainDocument();
    doc.json["nodes"][1]["extras"] = extras;
    doc.json["asset"]["extras"] = extras;
    ASSERT_TRUE(encodeDraco(doc, {}).ok());
    EXPECT_EQ(doc.json["nodes"][1]["extras"], extras);
    ASSERT_TRUE(decodeDraco(doc).ok());
    EXPECT_EQ(doc.json["nodes"][1]["extras"], extras);
    EXPECT_EQ(doc.json["asset"]["extras"], extras);
  }
  {
    GltfDocument doc = plainDocument();
    doc.json["nodes"][1]["extras"] = extras;
    doc.json["meshes"][0]["extras"] = extras;
    ASSERT_TRUE(quantizeMeshes(doc, {}).ok());
    ASSERT_TRUE(compressMeshopt(doc).ok());
    ASSERT_TRUE(decodeMeshopt(doc).ok());
    EXPECT_EQ(doc.json["nodes"][1]["extras"], extras);
    EXPECT_EQ(doc.json["meshes"][0]["extras"], extras);
  }
}

// Required mode of a real IFC model has the node table (every component a plain node): three.js
// with our plugins must build the same nodes (extras, meshes) and geometry as the C++ decoder.
TEST(MepackExtension, ThreeJsLoadsTheNodeTableOfAnIfcModelAsTheCppDecoderDecodesIt) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "eneff-bim/4.1_AHUheating_VDI6020.ifc");
  if (test::runCommand("test -x /usr/bin/chromium") != 0) GTEST_SKIP() << "/usr/bin/chromium not installed";
  test::TempDir dir;
  Result<Model> model = readModel(path);
  ASSERT_TRUE(model.ok()) << model.error();
  Result<GltfDocument> doc = buildGltfDocument(model.value(), WriteOptions{}, GltfWriteHooks{}, "", false);
  ASSERT_TRUE(doc.ok()) << doc.error();
  MepackEncodeStats stats;
  ASSERT_TRUE(encodeMepack(doc.value(), {}, &stats).ok());
  EXPECT_EQ(stats.table_nodes, model.value().components.size());
  ASSERT_TRUE(writeGltfDocument(doc.value(), dir.file("encoded.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("encoded.glb"), &report), 0) << report;
  ASSERT_TRUE(decodeFile(dir.file("encoded.glb"), dir.file("plain.glb")).ok());
  GltfDocument plain = readGltfDocument(dir.file("plain.glb")).take();
  EXPECT_EQ(plain.json["nodes"].size(), model.value().components.size());
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/browser_test.mjs' '" + dir.file("encoded.glb") +
                        "' '" + dir.file("plain.glb") + "'";
  EXPECT_EQ(test::runCommand(command), 0) << command;
}

// Two meshes with the same geometry in accessors of their own: the stream is stored once, and in
// the stream table the second primitive names it; both decode to the same geometry.
TEST(MepackExtension, AStreamStoredOnceIsNamedByTheSecondPrimitiveInTheStreamTable) {
  GltfDocument doc = plainDocument();
  const Primitive p = test::openTube(0.05f, 3.0f, 16);
  json attributes = json::object();
  addFloats(doc, attributes, "POSITION", p.positions, "VEC3", p.vertexCount(), true);
  addFloats(doc, attributes, "NORMAL", p.normals, "VEC3", p.vertexCount(), false);
  std::vector<uint16_t> idx(p.indices.begin(), p.indices.end());
  int view = appendBufferView(doc, idx.data(), idx.size() * 2, 34963);
  int ia = appendAccessor(doc, {{"bufferView", view}, {"componentType", 5123}, {"count", idx.size()}, {"type", "SCALAR"}});
  doc.json["meshes"].push_back({{"primitives", json::array({{{"attributes", attributes}, {"indices", ia}}})}});
  doc.json["nodes"][2]["mesh"] = 2;
  GltfDocument original = doc, with_mesh_table = doc;
  MepackEncodeOptions json_meshes;  // the primitives' extension objects stay JSON, to be looked at
  json_meshes.mesh_table = false;
  ASSERT_TRUE(encodeMepack(doc, json_meshes).ok());
  ASSERT_TRUE(encodeMepack(with_mesh_table, {}).ok());
  EXPECT_FALSE(with_mesh_table.json.contains("meshes"));
  const json& root = doc.json["extensions"][kMepackMeshCompression];
  EXPECT_EQ(root["blocks"][0]["streams"], 2);  // three primitives, two stored streams
  EXPECT_EQ(doc.json["meshes"][0]["primitives"][0]["extensions"][kMepackMeshCompression], json::object());
  EXPECT_EQ(doc.json["meshes"][1]["primitives"][0]["extensions"][kMepackMeshCompression], json::object());
  EXPECT_EQ(doc.json["meshes"][2]["primitives"][0]["extensions"][kMepackMeshCompression], json({{"stream", 0}}));
  ASSERT_TRUE(decodeMepack(doc).ok());
  const json& a = doc.json["meshes"][0]["primitives"][0];
  const json& c = doc.json["meshes"][2]["primitives"][0];
  EXPECT_EQ(accessorFloats(doc, a["attributes"]["POSITION"]), accessorFloats(doc, c["attributes"]["POSITION"]));
  EXPECT_EQ(readAccessor(doc, a["indices"]).take().values, readAccessor(doc, c["indices"]).take().values);
  EXPECT_NE(accessorFloats(doc, doc.json["meshes"][1]["primitives"][0]["attributes"]["POSITION"]),
            accessorFloats(doc, a["attributes"]["POSITION"]));
  // The mesh table names the stream the same way: the same decoded document.
  ASSERT_TRUE(decodeMepack(with_mesh_table).ok());
  EXPECT_EQ(with_mesh_table.json["meshes"], doc.json["meshes"]);
  EXPECT_EQ(with_mesh_table.json["accessors"], doc.json["accessors"]);
  EXPECT_EQ(with_mesh_table.bin, doc.bin);
}

// ---- node stream version 2: numbered names ----

namespace {

// A node table named as Revit names its components ("Family:Type:ElementId", ids in creation
// order, some types repeated, a few without a name or with a name used twice), meshes named by type.
json numberedNameTable() {
  const char* types[3] = {"Pipe Types:Kupfer - Hartgel\xC3\xB6tet:", "Bogen Kupfer:Allgemein:", "Valve:DN15:"};
  const size_t n = 90;
  json table = {{"count", n}, {"mesh", json::array()}, {"basisIndex", json::array()}, {"name", json::array()},
                {"basis", {{1, 0, 0, 0, 1, 0, 0, 0, 1}}}, {"translation", json::array({json::array(), json::array(), json::array()})}};
  uint64_t id = 912404;
  for (size_t i = 0; i < n; ++i) {
    id += 1 + (i * 7) % 3;
    const size_t t = (i * i + i / 3) % 3;
    table["mesh"].push_back(int64_t(t));
    table["basisIndex"].push_back(0);
    table["name"].push_back(i % 17 == 5 ? json(nullptr) : i % 13 == 7 ? table["name"][i - 2] : json(types[t] + std::to_string(id)));
    for (size_t a = 0; a < 3; ++a) table["translation"][a].push_back(i % 4 ? json(double(i % 10) * 0.25 + double(a) + 0.125) : json(a));
  }
  // Suffixes that do not print back as a number stay text: a leading zero, 16 digits; "0" and a
  // name that is only digits are numbers.
  table["meshName"] = {"Pipe Types:007", "Bogen:1234567890123456", "0", "42", nullptr};
  return table;
}

// A version-2 stream: one node named by string code `name_code`, S strings of text "a" with
// suffix codes `suffix_codes` (0: none).
std::vector<uint8_t> craftedNameStream(const std::vector<uint8_t>& suffix_codes, uint8_t name_code) {
  std::vector<uint8_t> b = {2, 1, 0, uint8_t(suffix_codes.size()), 1};
  for (uint8_t z : suffix_codes) {
    b.push_back(1);
    b.push_back('a');
    b.push_back(z);
  }
  b.push_back(name_code);
  for (int k = 0; k < 8; ++k) b.push_back(k < 2 ? 1 : 0);  // mesh 0, basis 0, three numbers 0e0
  b.resize(b.size() - 6);
  for (int k = 0; k < 3; ++k) {
    b.push_back(1);
    b.push_back(0);
  }
  return b;
}

}  // namespace

TEST(MepackExtension, NodeStreamVersionTwoCodesNumberedNamesInFewerBytesAndVersionOneStillDecodes) {
  const json table = numberedNameTable();
  const size_t n = table["count"].get<size_t>();
  const std::vector<uint8_t> v1 = encodeNodeStream(table, 1), v2 = encodeNodeStream(table);
  ASSERT_FALSE(v1.empty());
  ASSERT_FALSE(v2.empty());
  EXPECT_EQ(v1[0], 1);
  EXPECT_EQ(v2[0], 2);
  for (const auto* stream : {&v1, &v2}) {
    Result<json> back = decodeNodeStream(stream->data(), stream->size(), n);
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_EQ(back.value().dump(), table.dump());
  }
  EXPECT_LT(lzmaBytes(v2.data(), v2.size()).size() + 40, lzmaBytes(v1.data(), v1.size()).size());
  EXPECT_EQ(encodeNodeStream(table, 3), std::vector<uint8_t>());
  // Hand-made version-2 streams: string "a" + suffix 5 (code 1 + zigzag(5)), then "a" + 5 - 2.
  Result<json> ok = decodeNodeStream(craftedNameStream({11, 4}, 3).data(), craftedNameStream({11, 4}, 3).size(), 1);
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(ok.value()["name"][0], "a3");
  std::vector<std::vector<uint8_t>> probes = {v1, v2, craftedNameStream({11, 4}, 3), craftedNameStream({0}, 1)};
  for (const auto& bad : std::vector<std::vector<uint8_t>>{
           craftedNameStream({2}, 1),        // suffix -1
           craftedNameStream({11, 12}, 1),   // 5, then 5 - 6
           craftedNameStream({0}, 3),        // string 1 of one
           craftedNameStream({}, 1),         // the next new string of none
       }) {
    Result<json> back = decodeNodeStream(bad.data(), bad.size(), 1);
    ASSERT_FALSE(back.ok());
    EXPECT_EQ(back.error().rfind("MEPACK_nodes: node stream ", 0), 0u) << back.error();
    EXPECT_EQ(back.error().find('\n'), std::string::npos);
    probes.push_back(bad);
  }
  // The JavaScript decoder agrees on all of them (values, names and failures).
  EXPECT_EQ(expectJsDecodesNodeStreamsAsCpp({v1, v2}, n), 2u);
  EXPECT_EQ(expectJsDecodesNodeStreamsAsCpp({probes.begin() + 2, probes.end()}, 1), 2u);
}

// Session 8: the node stream compressed after the property stream (MEPACK_nodes "compression":
// "properties", MEPACK_properties "tailLength"). The decoded document equals the one of the
// separate streams; hostile combinations of the two extensions fail with one MEPACK_nodes line;
// the JavaScript decoder gives the same nodes and properties and refuses the same files.
TEST(MepackExtension, NodeStreamAfterThePropertyStreamDecodesToTheSameDocument) {
  test::TempDir dir;
  GltfDocument joint = placedPlainDocument(), apart = placedPlainDocument();
  MepackEncodeStats stats, apart_stats;
  ASSERT_TRUE(encodeMepack(joint, {}, &stats).ok());
  MepackEncodeOptions own_view;
  own_view.node_stream_in_properties = false;
  ASSERT_TRUE(encodeMepack(apart, own_view, &apart_stats).ok());
  EXPECT_TRUE(stats.node_stream_in_properties);
  EXPECT_FALSE(apart_stats.node_stream_in_properties);
  const json& nodes = joint.json["extensions"][kMepackNodes];
  EXPECT_EQ(nodes, json({{"count", 3}, {"compression", "properties"}}));
  const json& props = joint.json["asset"]["extensions"][kMepackProperties];
  ASSERT_TRUE(props.contains("tailLength"));
  EXPECT_EQ(props["tailLength"], apart.json["extensions"][kMepackNodes]["byteLength"]);
  EXPECT_EQ(props["byteLength"], apart.json["asset"]["extensions"][kMepackProperties]["byteLength"]);
  EXPECT_EQ(joint.json["bufferViews"].size() + 1, apart.json["bufferViews"].size());  // one view fewer
  EXPECT_LT(stats.property_bytes, apart_stats.property_bytes + apart_stats.node_stream_bytes);
  ASSERT_TRUE(writeGltfDocument(joint, dir.file("joint.glb")).ok());
  std::string report;
  EXPECT_EQ(khronosErrors(dir.file("joint.glb"), &report), 0) << report;

  GltfDocument a = readGltfDocument(dir.file("joint.glb")).take(), b = apart;
  ASSERT_TRUE(decodeMepack(a).ok());
  ASSERT_TRUE(decodeMepack(b).ok());
  EXPECT_EQ(a.json.dump(), b.json.dump());  // nodes, names, extras, meshes: all of it
  EXPECT_EQ(a.bin, b.bin);
  EXPECT_FALSE(usesMepack(a));
  {  // expandMepackTables alone makes the nodes too
    GltfDocument t = joint;
    ASSERT_TRUE(expandMepackTables(t).ok());
    EXPECT_EQ(t.json["nodes"].size(), 3u);
  }

  auto expectError = [](GltfDocument bad, const std::string& what) {
    Status s = decodeMepack(bad);
    ASSERT_FALSE(s.ok()) << what;
    EXPECT_EQ(s.message().rfind("MEPACK_nodes: ", 0), 0u) << what << ": " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  };
  auto p = [](GltfDocument& d) -> json& { return d.json["asset"]["extensions"][kMepackProperties]; };
  auto n = [](GltfDocument& d) -> json& { return d.json["extensions"][kMepackNodes]; };
  std::vector<std::pair<std::string, std::function<void(GltfDocument&)>>> cases = {
      {"tailLength + 1", [&](GltfDocument& d) { p(d)["tailLength"] = p(d)["tailLength"].get<size_t>() + 1; }},
      {"tailLength - 1", [&](GltfDocument& d) { p(d)["tailLength"] = p(d)["tailLength"].get<size_t>() - 1; }},
      {"tailLength 2^40", [&](GltfDocument& d) { p(d)["tailLength"] = size_t(1) << 40; }},
      {"tailLength -1", [&](GltfDocument& d) { p(d)["tailLength"] = -1; }},
      {"no tailLength", [&](GltfDocument& d) { p(d).erase("tailLength"); }},
      {"byteLength + 1", [&](GltfDocument& d) { p(d)["byteLength"] = p(d)["byteLength"].get<size_t>() + 1; }},
      {"no MEPACK_properties", [&](GltfDocument& d) { d.json["asset"].erase("extensions"); }},
      {"properties not an object", [&](GltfDocument& d) { p(d) = 5; }},
      {"another dictionary", [&](GltfDocument& d) { p(d)["dictionaryHash"] = "crc32:00000000"; }},
      {"property bufferView 999", [&](GltfDocument& d) { p(d)["bufferView"] = 999; }},
      {"a bufferView too", [&](GltfDocument& d) { n(d)["bufferView"] = 1; }},
      {"a byteLength too", [&](GltfDocument& d) { n(d)["byteLength"] = p(d)["tailLength"]; }},
      {"count + 1", [&](GltfDocument& d) { n(d)["count"] = 4; }},
  };
  for (auto& [what, change] : cases) {
    GltfDocument bad = joint;
    change(bad);
    expectError(bad, what);
  }
  {  // a decoder with another dictionary cannot make the nodes either
    PropertyDictionary other = parsePropertyDictionary("# id: mepack-properties-v0\nproperties\nmepack\n").take();
    GltfDocument d = joint;
    Status s = decodeMepack(d, nullptr, other);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.message().rfind("MEPACK_nodes: MEPACK_properties: made with dictionary", 0), 0u) << s.message();
  }
  // Every truncation of the compressed bytes fails cleanly.
  const size_t view = p(joint)["bufferView"].get<size_t>();
  const json v = joint.json["bufferViews"][view];
  const std::vector<uint8_t> stored(joint.bin.begin() + long(v.value("byteOffset", size_t(0))),
                                    joint.bin.begin() + long(v.value("byteOffset", size_t(0)) + v["byteLength"].get<size_t>()));
  for (size_t cut = 0; cut < stored.size(); ++cut) {
    GltfDocument d = joint;
    p(d)["bufferView"] = appendBufferView(d, stored.data(), cut);
    expectError(d, "cut " + std::to_string(cut));
  }
  // The JavaScript decoder: the same nodes and properties as the C++ decoder, and the hostile
  // cases of formats/js/tests/roundtrip.mjs for this form.
  ASSERT_TRUE(decodeFile(dir.file("joint.glb"), dir.file("plain.glb")).ok());
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/roundtrip.mjs' '" + dir.file("joint.glb") +
                        "' '" + dir.file("plain.glb") + "'";
  EXPECT_EQ(test::runCommand(command), 0) << command;
}

// Session 8: the writer tries triangle order variants per primitive and keeps the one that adds
// the fewest bytes to the LZMA block. The geometry stays within the tolerance, the result is the
// same on every run, and one try gives the input order's streams.
TEST(MepackExtension, TriangleOrderSearchKeepsTheGeometryAndIsDeterministic) {
  GltfDocument original = plainDocument();
  auto encoded = [&](int tries) {
    GltfDocument doc = original;
    MepackEncodeOptions options;
    options.mesh.triangle_order_tries = tries;
    MepackEncodeStats stats;
    EXPECT_TRUE(encodeMepack(doc, options, &stats).ok());
    EXPECT_LE(stats.max_position_error, 0.0005);
    return serializeGlb(doc);
  };
  const std::vector<uint8_t> searched = encoded(kTriangleOrderVariants), again = encoded(kTriangleOrderVariants);
  EXPECT_EQ(searched, again);
  const std::vector<uint8_t> input_order = encoded(1);
  EXPECT_NE(searched, input_order);  // the tubes' second halves start the traversal better
  for (const std::vector<uint8_t>* glb : {&searched, &input_order}) {
    GltfDocument doc = parseGlb(glb->data(), glb->size()).take();
    ASSERT_TRUE(decodeMepack(doc).ok());
    for (size_t m = 0; m < 2; ++m) {
      const json& a = original.json["meshes"][m]["primitives"][0];
      const json& b = doc.json["meshes"][m]["primitives"][0];
      std::vector<float> pa = accessorFloats(original, a["attributes"]["POSITION"]);
      std::vector<float> pb = accessorFloats(doc, b["attributes"]["POSITION"]);
      EXPECT_EQ(readAccessor(doc, b["indices"]).value().count, readAccessor(original, a["indices"]).value().count);
      for (size_t i = 0; i < pb.size() / 3; ++i) {
        double best = 1e9;
        for (size_t j = 0; j < pa.size() / 3; ++j) {
          double d = 0;
          for (int k = 0; k < 3; ++k) d += std::pow(pa[j * 3 + k] - pb[i * 3 + k], 2);
          best = std::min(best, std::sqrt(d));
        }
        EXPECT_LE(best, 0.0005 + 1e-6);
      }
    }
  }
}
