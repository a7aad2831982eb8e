#include "formats/lzma_stream.h"

#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "formats/zlib_stream.h"
#include "mesh_stream_fixtures.h"
#include "tests/test_support.h"

using namespace mepack;

namespace {

// Geometry streams of a few tubes, concatenated as the extension puts them in a block.
std::string readFile(const std::string& path) { return test::readText(path, "(missing)"); }

void writeFile(const std::string& path, const void* data, size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_TRUE(f) << path;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
}

}  // namespace

TEST(LzmaStream, GeometryBlockRoundTripsExactlyAndIsSmallerThanDeflate) {
  std::vector<uint8_t> block = test::tubeBlock();
  std::vector<uint8_t> x = lzmaBytes(block.data(), block.size());
  ASSERT_FALSE(x.empty());
  Result<std::vector<uint8_t>> back = unlzmaBytes(x.data(), x.size(), block.size());
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back.value(), block);
  EXPECT_LT(x.size(), deflateBytes(block.data(), block.size(), 9).size());
}

TEST(LzmaStream, OtherDeclaredSizesTruncationsAndTrailingBytesFail) {
  std::vector<uint8_t> block = test::tubeBlock();
  std::vector<uint8_t> x = lzmaBytes(block.data(), block.size());
  Result<std::vector<uint8_t>> more = unlzmaBytes(x.data(), x.size(), block.size() - 1);
  ASSERT_FALSE(more.ok());
  EXPECT_NE(more.error().find("more than"), std::string::npos) << more.error();
  EXPECT_FALSE(unlzmaBytes(x.data(), x.size(), block.size() + 1).ok());
  EXPECT_FALSE(unlzmaBytes(x.data(), x.size(), kMaxInflatedBytes + 1).ok());
  for (size_t n = 0; n < x.size(); n += 7) EXPECT_FALSE(unlzmaBytes(x.data(), n, block.size()).ok()) << n;
  std::vector<uint8_t> longer = x;
  longer.push_back(0);
  EXPECT_FALSE(unlzmaBytes(longer.data(), longer.size(), block.size()).ok());
  std::vector<uint8_t> bad_props = x;
  bad_props[0] = 225;
  EXPECT_FALSE(unlzmaBytes(bad_props.data(), bad_props.size(), block.size()).ok());
}

TEST(LzmaStream, JavaScriptDecoderEqualsLiblzmaOnBlocksAndCorruptedBlocks) {
  if (test::runCommand("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  std::mt19937 rng(7);
  struct Case {
    std::vector<uint8_t> bytes;
    size_t size;
  };
  std::vector<Case> cases;
  std::vector<uint8_t> block = test::tubeBlock();
  std::vector<uint8_t> text;
  for (int i = 0; i < 3000; ++i) text.push_back(uint8_t("MEPACK pipe segment "[i % 20] ^ (i % 97 == 0 ? 1 : 0)));
  std::vector<uint8_t> noise(5000);
  for (uint8_t& b : noise) b = uint8_t(rng());
  for (const std::vector<uint8_t>* input : {&block, &text, &noise}) {
    std::vector<uint8_t> x = lzmaBytes(input->data(), input->size());
    cases.push_back({x, input->size()});
    cases.push_back({x, input->size() - 1});
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<uint8_t> bad = x;
      for (int k = 0; k < 1 + trial % 3; ++k) bad[1 + rng() % (bad.size() - 1)] = uint8_t(rng());
      cases.push_back({bad, input->size()});
    }
  }
  std::vector<uint8_t> empty_input;
  cases.push_back({lzmaBytes(empty_input.data(), 0), 0});
  test::TempDir dir;
  for (size_t i = 0; i < cases.size(); ++i) {
    writeFile(dir.file("b" + std::to_string(i) + ".lzma"), cases[i].bytes.data(), cases[i].bytes.size());
    const std::string size = std::to_string(cases[i].size);
    writeFile(dir.file("b" + std::to_string(i) + ".size"), size.data(), size.size());
  }
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/lzma_blocks.mjs' '" + dir.path() + "'";
  ASSERT_EQ(test::runCommand(command), 0) << command;
  size_t decoded = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    Result<std::vector<uint8_t>> cpp = unlzmaBytes(cases[i].bytes.data(), cases[i].bytes.size(), cases[i].size);
    const std::string js = readFile(dir.file("b" + std::to_string(i) + ".lzma.js.out"));
    const bool js_error = js.rfind("error: ", 0) == 0;
    ASSERT_EQ(!cpp.ok(), js_error) << "case " << i << ": C++ " << (cpp.ok() ? "ok" : cpp.error()) << " / JS " << js.substr(0, 120);
    if (cpp.ok()) {
      ++decoded;
      ASSERT_TRUE(std::string(cpp.value().begin(), cpp.value().end()) == js) << "case " << i << " decodes differently";
    }
  }
  EXPECT_GE(decoded, 4u);
}
