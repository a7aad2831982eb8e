#include "formats/mesh_stream_codec.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "formats/byte_io.h"
#include "formats/mesh_stream_codec_normals.h"
#include "formats/zlib_stream.h"
#include "primitive_fixtures.h"

using namespace mepack;

namespace {


// Maps each decoded triangle back to the input by nearest positions: the codec reorders vertices.
double maxPositionDistance(const Primitive& a, const Primitive& b) {
  double worst = 0;
  for (size_t i = 0; i < b.vertexCount(); ++i) {
    double best = 1e30;
    for (size_t j = 0; j < a.vertexCount(); ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += std::pow(double(a.positions[j * 3 + k]) - b.positions[i * 3 + k], 2);
      best = std::min(best, d);
    }
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

// A primitive's triangles as position triples, each rotated to start at its smallest corner
// (orientation kept), sorted: equal for two primitives that draw the same oriented surface.
std::vector<std::array<float, 9>> orientedTriangles(const Primitive& p) {
  std::vector<std::array<float, 9>> out;
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    std::array<std::array<float, 3>, 3> c;
    for (int k = 0; k < 3; ++k) {
      for (int a = 0; a < 3; ++a) c[size_t(k)][size_t(a)] = p.positions[size_t(p.indices[t * 3 + size_t(k)]) * 3 + size_t(a)];
    }
    const size_t first = size_t(std::min_element(c.begin(), c.end()) - c.begin());
    std::array<float, 9> tri;
    for (size_t k = 0; k < 3; ++k) {
      for (size_t a = 0; a < 3; ++a) tri[k * 3 + a] = c[(first + k) % 3][a];
    }
    out.push_back(tri);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(MeshStreamCodec, PipeRoundTripsWithinTheToleranceAndKeepsTriangleCount) {
  Primitive p = test::openTube(0.05f, 3.0f, 24);
  MeshStreamOptions options;
  MeshStreamStats stats;
  std::vector<uint8_t> bytes = encodeMeshStream(p, options, &stats);
  Result<Primitive> decoded = decodeMeshStream(bytes.data(), bytes.size());
  ASSERT_TRUE(decoded.ok()) << decoded.error();
  EXPECT_EQ(decoded.value().triangleCount(), p.triangleCount());
  EXPECT_EQ(decoded.value().vertexCount(), p.vertexCount());
  EXPECT_LE(stats.max_position_error, options.position_tolerance);
  EXPECT_LE(maxPositionDistance(p, decoded.value()), options.position_tolerance + 1e-6);
  // The long axis needs more bits than the short ones.
  EXPECT_GT(stats.position_bits[0], stats.position_bits[1]);
  ASSERT_EQ(decoded.value().normals.size(), p.normals.size());
}

TEST(MeshStreamCodec, DecodedTrianglesMatchTheInputTrianglesUpToVertexOrder) {
  Primitive p = test::openTube(0.1f, 1.0f, 8);
  MeshStreamOptions options;
  options.position_bits = 16;
  std::vector<uint8_t> bytes = encodeMeshStream(p, options);
  Primitive d = decodeMeshStream(bytes.data(), bytes.size()).take();
  // Every decoded triangle's corners are within tolerance of some input triangle's corners.
  size_t matched = 0;
  for (size_t t = 0; t < d.triangleCount(); ++t) {
    for (size_t s = 0; s < p.triangleCount(); ++s) {
      bool all = true;
      for (int c = 0; c < 3 && all; ++c) {
        bool any = false;
        for (int e = 0; e < 3; ++e) {
          double dist = 0;
          for (int k = 0; k < 3; ++k) {
            dist += std::fabs(d.positions[d.indices[t * 3 + c] * 3 + k] - p.positions[p.indices[s * 3 + e] * 3 + k]);
          }
          any = any || dist < 1e-4;
        }
        all = any;
      }
      if (all) {
        ++matched;
        break;
      }
    }
  }
  EXPECT_EQ(matched, d.triangleCount());
}

TEST(MeshStreamCodec, ExplicitBitsWithoutReorderKeepVertexOrder) {
  Primitive p = test::openTube(0.2f, 2.0f, 6);
  MeshStreamOptions options;
  options.position_bits = 12;
  options.reorder = false;
  std::vector<uint8_t> bytes = encodeMeshStream(p, options);
  Primitive d = decodeMeshStream(bytes.data(), bytes.size()).take();
  EXPECT_EQ(d.indices, p.indices);
  for (size_t i = 0; i < p.positions.size(); ++i) EXPECT_NEAR(d.positions[i], p.positions[i], 2.0 / 4095);
}

TEST(MeshStreamCodec, UvsAndColorsRoundTripExactly) {
  Primitive p = test::openTube(0.2f, 2.0f, 6);
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    p.uvs.insert(p.uvs.end(), {float(v) * 0.1f, 1.f / float(v + 1)});
    p.colors.insert(p.colors.end(), {0.1f, 0.2f, float(v) / 12.f, 1.f});
  }
  MeshStreamOptions options;
  options.reorder = false;
  std::vector<uint8_t> bytes = encodeMeshStream(p, options);
  Primitive d = decodeMeshStream(bytes.data(), bytes.size()).take();
  EXPECT_EQ(d.uvs, p.uvs);
  EXPECT_EQ(d.colors, p.colors);
}

TEST(MeshStreamCodec, FlatMeshUsesZeroBitsOnItsFlatAxis) {
  Primitive p;
  p.positions = {0, 0, 0, 1, 0, 0, 0, 0, 1};
  p.indices = {0, 1, 2};
  MeshStreamStats stats;
  std::vector<uint8_t> bytes = encodeMeshStream(p, {}, &stats);
  EXPECT_EQ(stats.position_bits[1], 0);
  Primitive d = decodeMeshStream(bytes.data(), bytes.size()).take();
  for (size_t v = 0; v < 3; ++v) EXPECT_EQ(d.positions[v * 3 + 1], 0.f);
}

TEST(MeshStreamCodec, EveryTruncationFailsCleanly) {
  Primitive p = test::openTube(0.05f, 3.0f, 12);
  std::vector<uint8_t> bytes = encodeMeshStream(p, {});
  for (size_t n = 0; n < bytes.size(); ++n) {
    Result<Primitive> r = decodeMeshStream(bytes.data(), n);
    EXPECT_FALSE(r.ok()) << "prefix of " << n << " bytes decoded";
  }
}

TEST(MeshStreamCodec, RandomCorruptionNeverCrashesOrIndexesOutOfRange) {
  Primitive p = test::openTube(0.05f, 3.0f, 12);
  std::vector<uint8_t> bytes = encodeMeshStream(p, {});
  std::mt19937 rng(1);
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<uint8_t> bad = bytes;
    for (int k = 0; k < 3; ++k) bad[rng() % bad.size()] = uint8_t(rng());
    Result<Primitive> r = decodeMeshStream(bad.data(), bad.size());
    if (r.ok()) {
      for (uint32_t i : r.value().indices) ASSERT_LT(i, r.value().vertexCount());
    }
  }
}

TEST(MeshStreamCodec, HugeDeclaredVertexCountIsRejectedBeforeAllocating) {
  Primitive p = test::openTube(0.05f, 3.0f, 12);
  MeshStreamOptions options;
  options.stream_version = 3;  // fixed-width counts at bytes 8..11
  std::vector<uint8_t> bytes = encodeMeshStream(p, options);
  bytes[8] = bytes[9] = bytes[10] = bytes[11] = 0xFF;  // vertex count 2^32 - 1
  Result<Primitive> r = decodeMeshStream(bytes.data(), bytes.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("do not fit"), std::string::npos) << r.error();
}

TEST(ZlibStream, InflateRejectsSizesOtherThanDeclared) {
  std::vector<uint8_t> data(10000, 7);
  std::vector<uint8_t> z = deflateBytes(data.data(), data.size());
  EXPECT_TRUE(inflateBytes(z.data(), z.size(), data.size()).ok());
  Result<std::vector<uint8_t>> small = inflateBytes(z.data(), z.size(), 100);  // a "bomb" past the cap
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.error().find("more than"), std::string::npos) << small.error();
  EXPECT_FALSE(inflateBytes(z.data(), z.size(), 20000).ok());
  EXPECT_FALSE(inflateBytes(z.data(), z.size() / 2, data.size()).ok());
  EXPECT_FALSE(inflateBytes(z.data(), z.size(), kMaxInflatedBytes + 1).ok());
}

TEST(ZlibStream, PresetDictionaryIsRequiredToInflate) {
  std::string dict = "Pset_PipeSegmentTypeCommon NominalDiameter";
  std::string text = "Pset_PipeSegmentTypeCommon/NominalDiameter=0.05";
  auto z = deflateBytes(reinterpret_cast<const uint8_t*>(text.data()), text.size(), 9, dict);
  EXPECT_TRUE(inflateBytes(z.data(), z.size(), text.size(), dict).ok());
  Result<std::vector<uint8_t>> none = inflateBytes(z.data(), z.size(), text.size());
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().find("preset dictionary"), std::string::npos);
  EXPECT_FALSE(inflateBytes(z.data(), z.size(), text.size(), "other").ok());
}

TEST(MeshStreamCodec, ZeroBitStreamWithHugeVertexCountIsRejected) {
  // Found by fuzz_mesh_stream: all-zero position bits made vertices free in the stream, so a
  // declared count of 2^32 - 1 passed the size check and allocated 48 GiB.
  Primitive p;
  p.positions = {1, 1, 1, 1, 1, 1, 1, 1, 1};  // one point three times: zero extent on every axis
  p.indices = {0, 1, 2};
  MeshStreamOptions options;
  options.reorder = false;
  std::vector<uint8_t> bytes = encodeMeshStream(p, options);
  ASSERT_TRUE(decodeMeshStream(bytes.data(), bytes.size()).ok());
  bytes[8] = bytes[9] = bytes[10] = bytes[11] = 0xFF;
  Result<Primitive> r = decodeMeshStream(bytes.data(), bytes.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("more vertices than indices"), std::string::npos) << r.error();
}

namespace {

// A box of 12 triangles with flat (per-face) normals: 24 vertices, 8 positions.
Primitive flatBox(float sx, float sy, float sz) {
  Primitive p;
  const float n[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int f = 0; f < 6; ++f) {
    int axis = f / 2;
    float sign = f % 2 ? -1.f : 1.f;
    int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    uint32_t base = uint32_t(p.vertexCount());
    for (const auto& c : corners) {
      float pos[3];
      pos[axis] = sign;
      pos[u] = c[0] * sign;
      pos[v] = c[1];
      p.positions.insert(p.positions.end(), {pos[0] * sx, pos[1] * sy, pos[2] * sz});
      p.normals.insert(p.normals.end(), {n[f][0], n[f][1], n[f][2]});
    }
    p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  return p;
}

double angleDegrees(const float* a, const float* b) {
  double d = 0, la = 0, lb = 0;
  for (int k = 0; k < 3; ++k) {
    d += double(a[k]) * b[k];
    la += double(a[k]) * a[k];
    lb += double(b[k]) * b[k];
  }
  return std::acos(std::max(-1.0, std::min(1.0, d / std::sqrt(la * lb)))) * 180 / M_PI;
}

// For every decoded triangle corner, the angle to the input normal at the nearest input corner
// of the same triangle (triangles keep their corner positions up to quantisation).
double worstNormalAngle(const Primitive& input, const Primitive& decoded) {
  double worst = 0;
  for (size_t c = 0; c < decoded.indices.size(); ++c) {
    const float* p = &decoded.positions[decoded.indices[c] * 3];
    double best_d = 1e30;
    double angle = 0;
    for (size_t i = 0; i < input.indices.size(); ++i) {
      const float* q = &input.positions[input.indices[i] * 3];
      double d = 0;
      for (int k = 0; k < 3; ++k) d += std::pow(double(p[k]) - q[k], 2);
      double a = angleDegrees(&decoded.normals[decoded.indices[c] * 3], &input.normals[input.indices[i] * 3]);
      // Among input corners at this position, the one whose normal fits best (a position on a
      // crease has several).
      if (d < best_d - 1e-12 || (std::abs(d - best_d) <= 1e-12 && a < angle)) {
        best_d = d;
        angle = a;
      }
    }
    worst = std::max(worst, angle);
  }
  return worst;
}

}  // namespace

TEST(MeshStreamCodec, FlatBoxSendsEightPositionsAndTheDecoderRegeneratesItsFaceNormals) {
  Primitive box = flatBox(0.5f, 0.2f, 0.1f);
  MeshStreamStats stats;
  std::vector<uint8_t> bytes = encodeMeshStream(box, {}, &stats);
  EXPECT_TRUE(stats.regenerated_normals);
  EXPECT_EQ(stats.vertices, 8u);
  Result<Primitive> decoded = decodeMeshStream(bytes.data(), bytes.size());
  ASSERT_TRUE(decoded.ok()) << decoded.error();
  EXPECT_EQ(decoded.value().vertexCount(), 24u);  // split again by face
  EXPECT_EQ(decoded.value().indices.size(), box.indices.size());
  EXPECT_LT(worstNormalAngle(box, decoded.value()), 0.01);
  EXPECT_LE(maxPositionDistance(box, decoded.value()), 0.0005);
}

TEST(MeshStreamCodec, SmoothPipeNormalsAreRegeneratedWithinTheTolerance) {
  Primitive p = test::openTube(0.05f, 3.0f, 16);
  MeshStreamOptions options;
  MeshStreamStats stats;
  std::vector<uint8_t> bytes = encodeMeshStream(p, options, &stats);
  EXPECT_TRUE(stats.regenerated_normals);
  Primitive d = decodeMeshStream(bytes.data(), bytes.size()).take();
  EXPECT_EQ(d.vertexCount(), p.vertexCount());  // smooth: one normal per position
  EXPECT_LE(worstNormalAngle(p, d), options.normal_regeneration_tolerance_degrees + 0.5);
}

TEST(MeshStreamCodec, NormalsTheDecoderCannotRegenerateAreSent) {
  Primitive box = flatBox(0.5f, 0.2f, 0.1f);
  for (size_t v = 0; v < box.vertexCount(); ++v) {  // every normal tilted by about 20 degrees
    box.normals[v * 3] += 0.35f;
  }
  MeshStreamStats stats;
  std::vector<uint8_t> bytes = encodeMeshStream(box, {}, &stats);
  EXPECT_FALSE(stats.regenerated_normals);
  Primitive d = decodeMeshStream(bytes.data(), bytes.size()).take();
  ASSERT_EQ(d.normals.size(), d.positions.size());
  EXPECT_LT(worstNormalAngle(box, d), 0.1);
}

TEST(MeshStreamCodec, OptingOutOfRegenerationKeepsTheNormals) {
  MeshStreamOptions options;
  options.regenerate_normals = false;
  MeshStreamStats stats;
  std::vector<uint8_t> bytes = encodeMeshStream(flatBox(1, 1, 1), options, &stats);
  EXPECT_FALSE(stats.regenerated_normals);
  EXPECT_EQ(stats.vertices, 24u);
}

TEST(MeshStreamCodec, PositionsAboveTheValenceBoundKeepTheirNormalsAndDecode) {
  // A disc of 600 triangles around one centre: the centre's valence is above the bound, so the
  // encoder must not ask the decoder to regenerate.
  Primitive p;
  const int n = 600;
  p.positions = {0, 0, 0};
  p.normals = {0, 0, 1};
  for (int i = 0; i < n; ++i) {
    float a = float(2 * M_PI * i / n);
    p.positions.insert(p.positions.end(), {std::cos(a), std::sin(a), 0});
    p.normals.insert(p.normals.end(), {0, 0, 1});
  }
  for (int i = 0; i < n; ++i) p.indices.insert(p.indices.end(), {0u, uint32_t(1 + i), uint32_t(1 + (i + 1) % n)});
  MeshStreamStats stats;
  std::vector<uint8_t> bytes = encodeMeshStream(p, {}, &stats);
  EXPECT_FALSE(stats.regenerated_normals);
  EXPECT_TRUE(decodeMeshStream(bytes.data(), bytes.size()).ok());
  // Forcing the regeneration flag on such a stream fails with a clear message.
  std::vector<float> positions(p.positions.begin(), p.positions.end());
  Result<Primitive> forced = regenerateStreamNormals(positions, p.indices, 0.5f);
  ASSERT_FALSE(forced.ok());
  EXPECT_NE(forced.error().find("corners"), std::string::npos) << forced.error();
}

TEST(MeshStreamCodec, EveryTruncationOfARegeneratedStreamFailsCleanly) {
  std::vector<uint8_t> bytes = encodeMeshStream(flatBox(0.5f, 0.2f, 0.1f), {});
  ASSERT_TRUE(decodeMeshStream(bytes.data(), bytes.size()).ok());
  for (size_t n = 0; n < bytes.size(); ++n) EXPECT_FALSE(decodeMeshStream(bytes.data(), n).ok()) << n;
}

namespace {

// A version-4 stream by hand: header fields as given, then `payload` zero bytes.
std::vector<uint8_t> handMadeV4(uint64_t vertices, uint64_t indices, uint64_t symbols, size_t payload) {
  ByteWriter w;
  w.raw("MPKM", 4);
  w.u8(4);
  w.u8(0);  // flags: positions only
  w.u8(2);  // codec
  w.varint(vertices);
  w.varint(indices);
  for (int a = 0; a < 3; ++a) w.u8(8);
  for (int a = 0; a < 6; ++a) w.f32(a < 3 ? 0.f : 0.01f);
  w.varint(symbols);
  w.varint(0);  // operand bytes
  w.varint(0);  // extra triangles
  w.varint(0);  // extra bytes
  w.varint(payload);
  for (size_t i = 0; i < payload; ++i) w.u8(0);
  return std::move(w.bytes());
}

}  // namespace

TEST(MeshStreamCodec, Version4StreamIsSmallerThanVersion3Stream) {
  Primitive p = test::openTube(0.05f, 3.0f, 48);
  size_t size[2];
  for (int version : {3, 4}) {
    MeshStreamOptions options;
    options.stream_version = version;
    MeshStreamStats stats;
    std::vector<uint8_t> bytes = encodeMeshStream(p, options, &stats);
    EXPECT_EQ(stats.version, version);
    EXPECT_EQ(bytes[4], version);
    size[version - 3] = bytes.size();
  }
  EXPECT_LT(size[1], size[0]);
}

TEST(MeshStreamCodec, Version4DecodesToExactlyWhatVersion3Decodes) {
  // Version 4 codes the same contents as version 3: the decoded primitives must be equal bit for
  // bit, with sent normals of every codec (predicted and delta-coded), regenerated normals, uvs
  // and colours.
  std::vector<Primitive> shapes;
  shapes.push_back(test::openTube(0.05f, 3.0f, 24));
  shapes.push_back(flatBox(1.f, 0.5f, 0.25f));
  Primitive uv = test::openTube(0.2f, 1.0f, 16);
  for (size_t v = 0; v < uv.vertexCount(); ++v) uv.uvs.insert(uv.uvs.end(), {float(v) * 0.01f, 0.25f});
  shapes.push_back(uv);
  Primitive colored = test::openTube(0.1f, 2.0f, 10);
  for (size_t v = 0; v < colored.vertexCount(); ++v) colored.colors.insert(colored.colors.end(), {1.f, 0.5f, float(v) / 64, 1.f});
  shapes.push_back(colored);
  size_t compared = 0;
  for (const Primitive& p : shapes) {
    for (NormalCodec codec : {NormalCodec::Spherical8, NormalCodec::Oct8, NormalCodec::Oct12}) {
      for (bool regenerate : {false, true}) {
        Primitive d[2];
        for (int version : {3, 4}) {
          MeshStreamOptions options;
          options.stream_version = version;
          options.normal_codec = codec;
          options.regenerate_normals = regenerate;
          MeshStreamStats stats;
          std::vector<uint8_t> bytes = encodeMeshStream(p, options, &stats);
          ASSERT_EQ(stats.version, version);
          Result<Primitive> r = decodeMeshStream(bytes.data(), bytes.size());
          ASSERT_TRUE(r.ok()) << r.error();
          d[version - 3] = r.take();
        }
        EXPECT_EQ(d[0].positions, d[1].positions);
        EXPECT_EQ(d[0].normals, d[1].normals);
        EXPECT_EQ(d[0].uvs, d[1].uvs);
        EXPECT_EQ(d[0].colors, d[1].colors);
        EXPECT_EQ(d[0].indices, d[1].indices);
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 24u);
}

TEST(MeshStreamCodec, Version4CountsBeyondWhatThePayloadCanCodeAreRejected) {
  // A range-coded decision can cost far less than a bit, so the byte count alone does not bound
  // a declared count: 2^26 vertices in a payload of 8 bytes must be refused before allocating.
  std::vector<uint8_t> many_vertices = handMadeV4(uint64_t(1) << 26, 3, 1, 8);
  Result<Primitive> r = decodeMeshStream(many_vertices.data(), many_vertices.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("exceed"), std::string::npos) << r.error();
  std::vector<uint8_t> many_symbols = handMadeV4(3, 3, 1u << 20, 8);
  r = decodeMeshStream(many_symbols.data(), many_symbols.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("exceed"), std::string::npos) << r.error();
  // Within the bound, zero bytes decode to something or fail, but never crash.
  std::vector<uint8_t> zeros = handMadeV4(3, 3, 1, 8);
  r = decodeMeshStream(zeros.data(), zeros.size());
  if (r.ok()) {
    for (uint32_t i : r.value().indices) EXPECT_LT(i, r.value().vertexCount());
  }
}

TEST(MeshStreamCodec, Version4PayloadLengthMustMatchTheStream) {
  Primitive p = test::openTube(0.05f, 3.0f, 12);
  MeshStreamOptions options;
  options.stream_version = 4;
  std::vector<uint8_t> bytes = encodeMeshStream(p, options);
  ASSERT_EQ(bytes[4], 4);
  bytes.push_back(0);
  Result<Primitive> r = decodeMeshStream(bytes.data(), bytes.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("payload length"), std::string::npos) << r.error();
}

// Session 8: the encoder may permute the triangle list before the traversal (corner rotation,
// another start); every variant must decode to the same oriented surface, and they must differ as
// streams (else the writer's search would try nothing).
TEST(MeshStreamCodec, EveryTriangleOrderVariantDecodesToTheSameOrientedSurface) {
  for (const Primitive& p : {test::cappedTube(0.05f, 0.4f, 16), test::boxes(3)}) {
    MeshStreamOptions options;
    options.exact_step = false;  // one grid for every variant, so the decoded positions are equal
    std::vector<uint8_t> first;
    std::vector<std::array<float, 9>> surface;
    bool some_differ = false;
    for (int k = 0; k < kTriangleOrderVariants; ++k) {
      options.triangle_order_variant = k;
      MeshStreamStats stats;
      std::vector<uint8_t> bytes = encodeMeshStream(p, options, &stats);
      Result<Primitive> decoded = decodeMeshStream(bytes.data(), bytes.size());
      ASSERT_TRUE(decoded.ok()) << "variant " << k << ": " << decoded.error();
      EXPECT_EQ(decoded.value().triangleCount(), p.triangleCount()) << "variant " << k;
      EXPECT_EQ(decoded.value().vertexCount(), p.vertexCount()) << "variant " << k;
      EXPECT_LE(stats.max_position_error, options.position_tolerance) << "variant " << k;
      if (k == 0) {
        first = bytes;
        surface = orientedTriangles(decoded.value());
      } else {
        EXPECT_EQ(orientedTriangles(decoded.value()), surface) << "variant " << k;
        some_differ = some_differ || bytes != first;
      }
    }
    EXPECT_TRUE(some_differ);
    // Variant numbers wrap (the writer's tries are bounded by kTriangleOrderVariants).
    options.triangle_order_variant = kTriangleOrderVariants;
    EXPECT_EQ(encodeMeshStream(p, options), first);
  }
}
