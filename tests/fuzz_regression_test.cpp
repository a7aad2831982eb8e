// Fuzz regressions (issue 9, docs/hardening.md): every input in tests/fuzz/regressions (named
// <target>-<what>.bin) and every seed in tests/fuzz/corpus/<target>/ runs through the same
// LLVMFuzzerTestOneInput body as the fuzzer, so a crash the fuzzers once found stays fixed in the
// normal suite, and under ASan/UBSan in tests/run_sanitizers.sh.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_support.h"

// Each target file defines LLVMFuzzerTestOneInput; renamed here so all of them link into one binary.
#define LLVMFuzzerTestOneInput mepackFuzzMeshStream
#include "tests/fuzz/fuzz_mesh_stream.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput mepackFuzzPropertyStream
#include "tests/fuzz/fuzz_property_stream.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput mepackFuzzGltfDecode
#include "tests/fuzz/fuzz_gltf_decode.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput mepackFuzzLzmaDecoder
#include "tests/fuzz/fuzz_lzma_decoder.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput mepackFuzzGltfReader
#include "tests/fuzz/fuzz_gltf_reader.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput mepackFuzzObjReader
#include "tests/fuzz/fuzz_obj_reader.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput mepackFuzzIfcReader
#include "tests/fuzz/fuzz_ifc_reader.cpp"
#undef LLVMFuzzerTestOneInput

namespace {

using FuzzTarget = int (*)(const uint8_t*, size_t);

const std::map<std::string, FuzzTarget>& targets() {
  static const std::map<std::string, FuzzTarget> kTargets = {
      {"mesh_stream", &mepackFuzzMeshStream}, {"property_stream", &mepackFuzzPropertyStream},
      {"gltf_decode", &mepackFuzzGltfDecode}, {"lzma_decoder", &mepackFuzzLzmaDecoder},
      {"gltf_reader", &mepackFuzzGltfReader},
      {"obj_reader", &mepackFuzzObjReader},   {"ifc_reader", &mepackFuzzIfcReader}};
  return kTargets;
}

std::vector<uint8_t> readBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<std::filesystem::path> filesIn(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::is_directory(dir)) return files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

TEST(FuzzRegressions, EveryRegressionInputNamesAKnownTargetAndRunsCleanly) {
  std::vector<std::filesystem::path> files = filesIn(mepack::test::sourceDir() + "/tests/fuzz/regressions");
  ASSERT_FALSE(files.empty()) << "no regression inputs found";
  for (const auto& file : files) {
    std::string leaf = file.filename().string();
    std::string target = leaf.substr(0, leaf.find('-'));
    auto it = targets().find(target);
    ASSERT_NE(it, targets().end()) << leaf << ": name must start with a fuzz target (<target>-<what>.bin)";
    std::vector<uint8_t> bytes = readBytes(file);
    SCOPED_TRACE(leaf);
    EXPECT_EQ(it->second(bytes.data(), bytes.size()), 0);
  }
}

TEST(FuzzRegressions, EveryCheckedInSeedRunsCleanlyThroughItsTarget) {
  size_t seeds = 0;
  for (const auto& [name, target] : targets()) {
    for (const auto& file : filesIn(mepack::test::sourceDir() + "/tests/fuzz/corpus/" + name)) {
      std::vector<uint8_t> bytes = readBytes(file);
      SCOPED_TRACE(file.string());
      EXPECT_EQ(target(bytes.data(), bytes.size()), 0);
      ++seeds;
    }
  }
  EXPECT_GE(seeds, 3u) << "the reader seed corpora are missing";
}
