// The WebAssembly decoder (formats/wasm/, formats/js/mepack_wasm.js), when CMake built it
// (MEPACK_WASM_DECODER_PATH): node loads build/wasm/mepack_decoder.wasm and its geometry must
// equal the JS decoder's and the C++ decoder's bit for bit; hostile input gives an Error.
//
// Fixtures: this file puts MEPACK_WASM_DECODER into the environment of the whole test binary at
// start-up, so the node scripts that the JS-vs-C++ tests run (formats/js/tests/mesh_streams.mjs,
// lzma_blocks.mjs: every fixture and corrupted stream of mesh_stream_codec_connectivity_test,
// mesh_stream_clustered_normals_test and lzma_stream_test) decode everything with the wasm too
// and fail on any difference from the JS decoder, which those tests hold equal to the C++ one.
// Real models: the CLI's default output of a few of ../shared/models (skipped when absent).
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/test_support.h"

#ifndef MEPACK_WASM_DECODER_PATH
#define MEPACK_WASM_DECODER_PATH ""
#endif

namespace mepack {
namespace {

const std::string kWasm = MEPACK_WASM_DECODER_PATH;

// Before main(): the node scripts started by any test of this binary see the wasm.
const bool kWasmInEnvironment = [] {
  if (!kWasm.empty() && std::filesystem::exists(kWasm)) setenv("MEPACK_WASM_DECODER", kWasm.c_str(), 0);
  return true;
}();

TEST(WasmDecoder, RealModelsDecodeAsTheJsAndCppDecodersAndHostileInputFails) {
  if (kWasm.empty()) GTEST_SKIP() << "the WebAssembly decoder is not built (no wasm32-wasi toolchain)";
  ASSERT_TRUE(std::filesystem::exists(kWasm)) << kWasm;
  if (test::runCommand("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  // An IFC model and the glTF engine (many primitives, clustered normals); Duplex goes through
  // the wasm in Chromium (BrowserDefaultOutput), a zlib block too (MepackExtension's browser test).
  const char* models[] = {"bim2sim/Elektro_080729.ifc", "gltf-2cylinderengine/2CylinderEngine.gltf"};
  test::TempDir dir;
  std::string args;
  for (const char* relative : models) {
    const std::string path = test::sharedModel(relative);
    if (path.empty()) continue;
    const std::string name = std::filesystem::path(path).stem().string();
    const std::string encoded = dir.file(name + ".glb"), plain = dir.file(name + ".plain.glb");
    test::CommandOutput run = test::runCli("optimize -i " + test::shellQuote(path) + " -o " + test::shellQuote(encoded));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    run = test::runCli("decode " + test::shellQuote(encoded) + " -o " + test::shellQuote(plain));
    ASSERT_EQ(run.exit_code, 0) << run.output;
    args += " " + test::shellQuote(encoded) + " " + test::shellQuote(plain);
  }
  if (args.empty()) GTEST_SKIP() << "shared models not found under " << test::modelsDir();
  const std::string command = "node " + test::shellQuote(test::sourceDir() + "/formats/js/tests/wasm_documents.mjs") + " " +
                              test::shellQuote(kWasm) + args;
  EXPECT_EQ(test::runCommand(command), 0) << command;
}

}  // namespace
}  // namespace mepack
