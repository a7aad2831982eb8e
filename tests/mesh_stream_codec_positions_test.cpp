#include "formats/mesh_stream_codec_positions.h"

#include <random>

#include <gtest/gtest.h>

#include "formats/byte_io.h"
#include "formats/mesh_stream_codec.h"
#include "primitive_fixtures.h"

using namespace mepack;

namespace {

constexpr uint8_t kPositionCopiesFlag = 64;

MeshStreamOptions sentNormals(bool copies) {
  MeshStreamOptions o;
  o.regenerate_normals = false;  // the caps' rims then repeat the tube's ring positions
  o.position_copies = copies;
  return o;
}

// A tube with caps, turned and shifted so that no axis is flat and the rims predict poorly.
Primitive tiltedCappedTube(int segments) {
  Primitive p = test::cappedTube(0.07f, 1.3f, segments);
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    float* q = &p.positions[v * 3];
    const float x = q[0], y = q[1];
    q[0] = 0.8f * x - 0.6f * y + 2.f;
    q[1] = 0.6f * x + 0.8f * y - 1.f;
    q[2] += 0.5f;
  }
  return p;
}

std::vector<uint8_t> copyBytes(const std::vector<uint32_t>& varints) {
  ByteWriter w;
  for (uint32_t v : varints) w.varint(v);
  return std::move(w.bytes());
}

}  // namespace

TEST(MeshStreamPositions, RepeatedPositionsAreSentAsCopiesAndDecodeToTheSamePositions) {
  const Primitive p = tiltedCappedTube(24);
  MeshStreamStats with_stats, without_stats;
  const std::vector<uint8_t> with = encodeMeshStream(p, sentNormals(true), &with_stats);
  const std::vector<uint8_t> without = encodeMeshStream(p, sentNormals(false), &without_stats);
  ASSERT_EQ(with_stats.version, 3);
  EXPECT_TRUE(with[5] & kPositionCopiesFlag);
  EXPECT_FALSE(without[5] & kPositionCopiesFlag);
  EXPECT_LT(with.size(), without.size());
  Result<Primitive> a = decodeMeshStream(with.data(), with.size());
  Result<Primitive> b = decodeMeshStream(without.data(), without.size());
  ASSERT_TRUE(a.ok()) << a.error();
  ASSERT_TRUE(b.ok()) << b.error();
  EXPECT_EQ(a.value().positions, b.value().positions);
  EXPECT_EQ(a.value().normals, b.value().normals);
  EXPECT_EQ(a.value().indices, b.value().indices);
  EXPECT_EQ(with_stats.max_position_error, without_stats.max_position_error);
}

TEST(MeshStreamPositions, StreamsWithoutRepeatedPositionsStayByteIdentical) {
  const Primitive p = test::openTube(0.05f, 1.f, 16);
  EXPECT_EQ(encodeMeshStream(p, sentNormals(true)), encodeMeshStream(p, sentNormals(false)));
}

TEST(MeshStreamPositions, ChosenCopiesReferToAnEarlierVertexWithTheSameCodes) {
  // Vertices 0..5 on one axis: 3 repeats 1, 4 repeats 0, 5 repeats 0 (and 4); 2 is new.
  const std::vector<std::vector<uint32_t>> codes = {{7, 9, 8, 9, 7, 7}, {1, 2, 3, 2, 1, 1}, {0, 0, 0, 0, 0, 0}};
  const std::vector<std::vector<uint32_t>> residual = {{1, 1, 1, 1, 1, 0}, {0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}};
  const std::vector<uint32_t> source = choosePositionCopies(codes, residual, 1);
  EXPECT_EQ(source, (std::vector<uint32_t>{kNotCopied, kNotCopied, kNotCopied, 1, 0, kNotCopied}));
  uint32_t count = 0;
  const std::vector<uint8_t> bytes = writePositionCopies(source, count);
  EXPECT_EQ(count, 2u);
  std::vector<uint32_t> read;
  ASSERT_TRUE(readPositionCopies(bytes.data(), bytes.size(), count, 6, read).ok());
  EXPECT_EQ(read, source);
}

TEST(MeshStreamPositions, HostileCopyListsFailWithAMessage) {
  std::vector<uint32_t> source;
  // (gap, zigzag(source - expected)): vertex 2 copying vertex 0 is fine.
  std::vector<uint8_t> good = copyBytes({2, 0});
  ASSERT_TRUE(readPositionCopies(good.data(), good.size(), 1, 3, source).ok());
  EXPECT_EQ(source[2], 0u);
  struct Case {
    std::vector<uint8_t> bytes;
    uint32_t count, vertices;
  };
  const std::vector<Case> bad = {
      {copyBytes({0, 0}), 1, 3},             // vertex 0 copies vertex 0
      {copyBytes({1, 2}), 1, 3},             // vertex 1 copies vertex 1
      {copyBytes({3, 0}), 1, 3},             // vertex 3 of 3
      {copyBytes({2, 1}), 1, 3},             // vertex 2 copies vertex -1
      {copyBytes({2, 0, 0}), 1, 3},          // trailing byte
      {copyBytes({2, 0}), 2, 3},             // truncated
      {copyBytes({1, 0, 0, 0}), 2, 1},       // more copies than vertices
      {{0xff, 0xff, 0xff, 0xff, 0xff, 0x01}, 1, 3},  // overlong varint
      {copyBytes({1, 0, 0, 0x7fffffff}), 2, 3},      // second copy far before vertex 0
  };
  for (size_t i = 0; i < bad.size(); ++i) {
    const Status st = readPositionCopies(bad[i].bytes.data(), bad[i].bytes.size(), bad[i].count, bad[i].vertices, source);
    EXPECT_FALSE(st.ok()) << "case " << i;
    if (!st.ok()) {
      EXPECT_EQ(st.message().find('\n'), std::string::npos);
    }
  }
}

TEST(MeshStreamPositions, EveryTruncationAndCorruptionOfAStreamWithCopiesFailsOrDecodesInRange) {
  const std::vector<uint8_t> bytes = encodeMeshStream(tiltedCappedTube(12), sentNormals(true));
  ASSERT_TRUE(bytes[5] & kPositionCopiesFlag);
  ASSERT_TRUE(decodeMeshStream(bytes.data(), bytes.size()).ok());
  for (size_t n = 0; n < bytes.size(); ++n) EXPECT_FALSE(decodeMeshStream(bytes.data(), n).ok()) << n;
  std::mt19937 rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> bad = bytes;
    bad[rng() % bad.size()] = uint8_t(rng());
    Result<Primitive> r = decodeMeshStream(bad.data(), bad.size());
    if (!r.ok()) continue;
    for (uint32_t i : r.value().indices) ASSERT_LT(i, r.value().vertexCount());
  }
}

TEST(MeshStreamPositions, CopiesAreNotWrittenForVersion4) {
  MeshStreamOptions o = sentNormals(true);
  o.stream_version = 4;
  MeshStreamStats stats;
  const std::vector<uint8_t> bytes = encodeMeshStream(tiltedCappedTube(24), o, &stats);
  ASSERT_EQ(stats.version, 4);
  EXPECT_FALSE(bytes[5] & kPositionCopiesFlag);
  EXPECT_TRUE(decodeMeshStream(bytes.data(), bytes.size()).ok());
}
