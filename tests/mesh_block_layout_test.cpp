#include "formats/mesh_block_layout.h"

#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "formats/mesh_stream_codec.h"
#include "primitive_fixtures.h"
#include "tests/test_support.h"

using namespace mepack;

namespace {

// A block of streams of versions 6 and 5 (tubes, boxes; sent normals, with copies and modes).
std::vector<uint8_t> sampleBlock(std::vector<size_t>& lengths) {
  std::vector<uint8_t> block;
  lengths.clear();
  int k = 0;
  for (const Primitive& p : {test::cappedTube(0.05f, 2.f, 16), test::boxes(3), test::cappedTube(0.02f, 0.3f, 7), test::boxes(1)}) {
    MeshStreamOptions o;
    o.regenerate_normals = k % 2 == 0;
    o.stream_version = k == 3 ? 5 : 6;
    const std::vector<uint8_t> s = encodeMeshStream(p, o);
    EXPECT_EQ(s[4], o.stream_version);
    block.insert(block.end(), s.begin(), s.end());
    lengths.push_back(s.size());
    ++k;
  }
  return block;
}

}  // namespace

TEST(MeshBlockLayout, PartMajorBlocksComeBackStreamByStream) {
  std::vector<size_t> lengths;
  const std::vector<uint8_t> block = sampleBlock(lengths);
  Result<std::vector<uint8_t>> parts = partMajorBlock(block, lengths);
  ASSERT_TRUE(parts.ok()) << parts.error();
  ASSERT_EQ(parts.value().size(), block.size());
  EXPECT_NE(parts.value(), block);
  EXPECT_EQ(std::vector<uint8_t>(parts.value().begin(), parts.value().begin() + 4), std::vector<uint8_t>({'M', 'P', 'K', 'M'}));
  std::vector<uint8_t> streams;
  std::vector<std::pair<size_t, size_t>> locations;
  ASSERT_TRUE(streamsOfPartMajorBlock(parts.value().data(), parts.value().size(), lengths.size(), streams, locations).ok());
  EXPECT_EQ(streams, block);
  ASSERT_EQ(locations.size(), lengths.size());
  size_t offset = 0;
  for (size_t k = 0; k < lengths.size(); ++k) {
    EXPECT_EQ(locations[k].first, offset);
    EXPECT_EQ(locations[k].second, lengths[k]);
    MeshStreamParts p = meshStreamParts(block.data() + offset, lengths[k]).value();
    EXPECT_EQ(p.total(), lengths[k]);
    offset += lengths[k];
  }
}

TEST(MeshBlockLayout, OnlyStreamsWhoseHeadersStateTheirLengthsArePartMajor) {
  MeshStreamOptions o;
  o.stream_version = 3;
  const std::vector<uint8_t> v3 = encodeMeshStream(test::boxes(2), o);
  ASSERT_EQ(v3[4], 3);
  EXPECT_FALSE(partMajorBlock(v3, {v3.size()}).ok());
  std::vector<size_t> lengths;
  std::vector<uint8_t> block = sampleBlock(lengths);
  lengths.back() -= 1;  // a length the header does not state
  block.pop_back();
  EXPECT_FALSE(partMajorBlock(block, lengths).ok());
}

TEST(MeshBlockLayout, HostileBlocksFailWithAMessage) {
  std::vector<size_t> lengths;
  const std::vector<uint8_t> parts = partMajorBlock(sampleBlock(lengths), lengths).value();
  std::vector<uint8_t> streams;
  std::vector<std::pair<size_t, size_t>> locations;
  auto error = [&](const std::vector<uint8_t>& b, size_t count) {
    Status s = streamsOfPartMajorBlock(b.data(), b.size(), count, streams, locations);
    return s.ok() ? std::string("ok") : s.message();
  };
  EXPECT_EQ(error(parts, lengths.size()), "ok");
  EXPECT_EQ(error(parts, lengths.size() - 1), "mesh block: the streams' parts do not fill their block");
  EXPECT_NE(error(parts, lengths.size() + 1), "ok");
  EXPECT_EQ(error(parts, parts.size() + 1), "mesh block: more streams than bytes");
  EXPECT_EQ(error({}, 0), "ok");
  for (size_t n = 0; n < parts.size(); ++n) {
    EXPECT_NE(error(std::vector<uint8_t>(parts.begin(), parts.begin() + long(n)), lengths.size()), "ok") << n;
  }
  // Corrupted bytes: refused, or streams of the same total size that the stream decoder checks.
  std::mt19937 rng(8);
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<uint8_t> bad = parts;
    bad[rng() % std::min<size_t>(bad.size(), 160)] = uint8_t(rng());
    if (error(bad, lengths.size()) == "ok") {
      ASSERT_EQ(streams.size(), bad.size());
      for (const auto& [offset, length] : locations) {
        ASSERT_LE(offset + length, streams.size());
        Result<Primitive> d = decodeMeshStream(streams.data() + offset, length);
        if (d.ok()) {
          for (uint32_t i : d.value().indices) ASSERT_LT(i, d.value().vertexCount());
        }
      }
    }
  }
}

TEST(MeshBlockLayout, JavaScriptDecoderPutsBlocksBackTogetherAsTheCppDecoderDoes) {
  if (test::runCommand("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  std::vector<size_t> lengths;
  const std::vector<uint8_t> parts = partMajorBlock(sampleBlock(lengths), lengths).value();
  std::vector<std::pair<std::vector<uint8_t>, size_t>> blocks = {{parts, lengths.size()}, {parts, lengths.size() - 1}};
  std::mt19937 rng(21);
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<uint8_t> bad = parts;
    bad[rng() % std::min<size_t>(bad.size(), 160)] = uint8_t(rng());
    blocks.push_back({bad, lengths.size()});
    blocks.push_back({std::vector<uint8_t>(parts.begin(), parts.begin() + long(rng() % parts.size())), lengths.size()});
  }
  test::TempDir dir;
  auto name = [&](size_t i) { return dir.file("b" + std::to_string(i) + "-" + std::to_string(blocks[i].second) + ".blk"); };
  for (size_t i = 0; i < blocks.size(); ++i) {
    std::FILE* f = std::fopen(name(i).c_str(), "wb");
    ASSERT_TRUE(f);
    if (!blocks[i].first.empty()) std::fwrite(blocks[i].first.data(), 1, blocks[i].first.size(), f);
    std::fclose(f);
  }
  const std::string command = "node '" + test::sourceDir() + "/formats/js/tests/part_major_blocks.mjs' '" + dir.path() + "'";
  ASSERT_EQ(test::runCommand(command), 0) << command;
  size_t decoded = 0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    std::vector<uint8_t> streams;
    std::vector<std::pair<size_t, size_t>> locations;
    Status s = streamsOfPartMajorBlock(blocks[i].first.data(), blocks[i].first.size(), blocks[i].second, streams, locations);
    std::string cpp = s.ok() ? std::string(streams.begin(), streams.end()) : "error: " + s.message();
    if (s.ok()) {
      ++decoded;
      for (const auto& [offset, length] : locations) {
        const uint32_t pair[2] = {uint32_t(offset), uint32_t(length)};
        cpp.append(reinterpret_cast<const char*>(pair), 8);
      }
    }
    const std::string js = test::readText(name(i) + ".js.out", "(missing)");
    ASSERT_EQ(cpp, js) << "block " << i;
  }
  EXPECT_GE(decoded, 1u);
}
