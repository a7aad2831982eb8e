// The default `mepack optimize` output of real IFC models in the browser: three.js GLTFLoader with
// our plugin (formats/js/) in headless Chromium decodes the same geometry and node extras as
// `mepack decode`. The 2CylinderEngine browser test (mepack_extension_test.cpp) writes a
// zlib-deflated block; the IFC models' smaller blocks are written with LZMA (docs/codecs.md), so
// this covers the JavaScript LZMA decoder, the stream table, MEPACK_nodes and the property stream
// as the CLI writes them.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/gltf_document.h"
#include "test_support.h"

namespace mepack {
namespace {

TEST(BrowserDefaultOutput, ThreeJsDecodesTheCliOutputOfIfcModelsAsTheCppDecoderDoes) {
  if (test::sharedModel("bim2sim/Elektro_080729.ifc").empty()) GTEST_SKIP() << "shared models not found";
  if (test::runCommand("test -x /usr/bin/chromium") != 0) GTEST_SKIP() << "/usr/bin/chromium not installed";
  size_t lzma_blocks = 0;
  for (const char* relative : {"bim2sim/Elektro_080729.ifc", "buildingsmart-duplex/Duplex_Electrical_20121207.ifc"}) {
    MEPACK_REQUIRE_SHARED_MODEL(path, relative);
    SCOPED_TRACE(relative);
    test::TempDir dir;
    const std::string encoded = dir.file("optimized.glb"), plain = dir.file("plain.glb");
    test::CommandOutput run = test::runCli("optimize -i " + test::shellQuote(path) + " -o " + test::shellQuote(encoded));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    run = test::runCli("decode " + test::shellQuote(encoded) + " -o " + test::shellQuote(plain));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    Result<GltfDocument> doc = readGltfDocument(encoded);
    ASSERT_TRUE(doc.ok()) << doc.error();
    const nlohmann::json& mesh = doc.value().json["extensions"]["MEPACK_mesh_compression"];
    if (mesh.value("compression", "") == "lzma") ++lzma_blocks;
    const std::string command = "node " + test::shellQuote(test::sourceDir() + "/formats/js/tests/browser_test.mjs") + " " +
                                test::shellQuote(encoded) + " " + test::shellQuote(plain);
    EXPECT_EQ(test::runCommand(command), 0) << command;
  }
  // The point of this test beyond the engine's: if the CLI stops writing LZMA here, say so.
  EXPECT_GE(lzma_blocks, 1u) << "neither model's default output used an LZMA block";
}

}  // namespace
}  // namespace mepack
