#include "formats/mesh_stream_codec_positions.h"

#include <random>

#include <gtest/gtest.h>

#include "formats/byte_io.h"
#include "formats/mesh_stream_codec.h"
#include "formats/zlib_stream.h"
#include "primitive_fixtures.h"

using namespace mepack;

namespace {

constexpr uint8_t kPositionCopiesFlag = 64;
constexpr uint8_t kPositionModesFlag = 128;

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

// Offset of the predictor modes (u16) of a version-3 stream with flag 7 (after the header, the
// crease cosine or clustered parameters, the four connectivity counts and the copy counts).
size_t modesOffset(const std::vector<uint8_t>& s) {
  return 44 + ((s[5] & 8) ? 4 : 0) + ((s[5] & 32) ? 10 : 0) + 16 + ((s[5] & kPositionCopiesFlag) ? 8 : 0);
}

size_t deflated(const std::vector<uint8_t>& s) { return deflateBytes(s.data(), s.size(), 9).size(); }

// Both streams decode, to the same positions, normals and triangles.
void expectSameDecoding(const std::vector<uint8_t>& x, const std::vector<uint8_t>& y) {
  Result<Primitive> a = decodeMeshStream(x.data(), x.size());
  Result<Primitive> b = decodeMeshStream(y.data(), y.size());
  ASSERT_TRUE(a.ok()) << a.error();
  ASSERT_TRUE(b.ok()) << b.error();
  EXPECT_EQ(a.value().positions, b.value().positions);
  EXPECT_EQ(a.value().normals, b.value().normals);
  EXPECT_EQ(a.value().indices, b.value().indices);
}

}  // namespace

TEST(MeshStreamPositions, BoxesArePredictedFromAGateVertexAndDecodeToTheSamePositions) {
  const Primitive p = test::boxes(12);
  MeshStreamOptions with, without;
  with.stream_version = without.stream_version = 3;  // modesOffset reads version 3's header
  without.position_modes = false;
  MeshStreamStats with_stats, without_stats;
  const std::vector<uint8_t> a = encodeMeshStream(p, with, &with_stats);
  const std::vector<uint8_t> b = encodeMeshStream(p, without, &without_stats);
  ASSERT_EQ(with_stats.version, 3);
  ASSERT_TRUE(a[5] & kPositionModesFlag);
  EXPECT_FALSE(b[5] & kPositionModesFlag);
  EXPECT_NE(a[modesOffset(a)] | a[modesOffset(a) + 1], 0);
  EXPECT_LT(deflated(a), deflated(b));
  expectSameDecoding(a, b);
  EXPECT_EQ(with_stats.max_position_error, without_stats.max_position_error);
}

TEST(MeshStreamPositions, PredictorModesAreNotWrittenForVersion4) {
  MeshStreamOptions o;
  o.stream_version = 4;
  MeshStreamStats stats;
  const std::vector<uint8_t> bytes = encodeMeshStream(test::boxes(12), o, &stats);
  ASSERT_EQ(stats.version, 4);
  EXPECT_FALSE(bytes[5] & kPositionModesFlag);
  EXPECT_TRUE(decodeMeshStream(bytes.data(), bytes.size()).ok());
}

TEST(MeshStreamPositions, HostilePredictorModesFailWithAMessage) {
  MeshStreamOptions v3;
  v3.stream_version = 3;  // modesOffset reads version 3's header (version 5: JS == C++ test)
  const std::vector<uint8_t> bytes = encodeMeshStream(test::boxes(6), v3);
  ASSERT_TRUE(bytes[5] & kPositionModesFlag);
  const size_t at = modesOffset(bytes);
  // Bits 12-15, or the reserved choice 3 of an axis's a == b != c class.
  for (int reserved : {0x1000, 0x8000, 0x000c, 0x00c0, 0x0c00}) {
    std::vector<uint8_t> bad = bytes;
    bad[at] |= uint8_t(reserved & 0xff);
    bad[at + 1] |= uint8_t(reserved >> 8);
    Result<Primitive> r = decodeMeshStream(bad.data(), bad.size());
    ASSERT_FALSE(r.ok()) << reserved;
    EXPECT_EQ(r.error(), "mesh stream: reserved position predictor mode bits set");
  }
  // Flag 7 belongs to version 3.
  MeshStreamOptions v2;
  v2.stream_version = 2;
  std::vector<uint8_t> old = encodeMeshStream(test::boxes(6), v2);
  ASSERT_EQ(old[4], 2);
  old[5] |= kPositionModesFlag;
  Result<Primitive> r = decodeMeshStream(old.data(), old.size());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "mesh stream: unknown flags");
  // Every truncation fails; any other valid mode decodes (other positions, same triangles).
  for (size_t n = 0; n < bytes.size(); ++n) EXPECT_FALSE(decodeMeshStream(bytes.data(), n).ok()) << n;
  for (int axis = 0; axis < 3; ++axis) {
    for (int mode = 0; mode < 12; ++mode) {
      std::vector<uint8_t> other = bytes;
      const int modes = mode << (4 * axis);
      other[at] = uint8_t(modes & 0xff);
      other[at + 1] = uint8_t(modes >> 8);
      Result<Primitive> d = decodeMeshStream(other.data(), other.size());
      ASSERT_TRUE(d.ok()) << modes << ": " << d.error();
      EXPECT_EQ(d.value().indices.size(), test::boxes(6).indices.size());
    }
  }
}

TEST(MeshStreamPositions, RepeatedPositionsAreSentAsCopiesAndDecodeToTheSamePositions) {
  const Primitive p = tiltedCappedTube(24);
  MeshStreamStats with_stats, without_stats;
  const std::vector<uint8_t> with = encodeMeshStream(p, sentNormals(true), &with_stats);
  const std::vector<uint8_t> without = encodeMeshStream(p, sentNormals(false), &without_stats);
  ASSERT_EQ(with_stats.version, 6);  // version 3's body with the compact header
  EXPECT_TRUE(with[5] & kPositionCopiesFlag);
  EXPECT_FALSE(without[5] & kPositionCopiesFlag);
  EXPECT_LT(with.size(), without.size());
  expectSameDecoding(with, without);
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
