#include "formats/mesh_stream_codec_decimal.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "formats/mesh_stream_codec.h"
#include "primitive_fixtures.h"

using namespace mepack;

namespace {

// A box of CAD-like coordinates under float noise (as a rotation or an instance transform leaves
// them): the bounds are short decimals up to 1e-7.
Primitive noisyBox() {
  Primitive p = test::boxes(1);
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    float* q = &p.positions[v * 3];
    q[0] = q[0] > 0.25f ? 0.7750001f : -0.0399997f;
    q[1] = q[1] > 0.15f ? 0.3048f : 1.7e-7f;
    q[2] = q[2] > 1.f ? 0.1f : -0.1f;
  }
  return p;
}

double maxError(const Primitive& input, const Primitive& decoded) {
  // Every input position's distance to the nearest decoded one (the encoder reorders vertices).
  double worst = 0;
  for (size_t v = 0; v < input.vertexCount(); ++v) {
    double best = 1e30;
    for (size_t u = 0; u < decoded.vertexCount(); ++u) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) {
        const double d = double(input.positions[v * 3 + a]) - double(decoded.positions[u * 3 + a]);
        d2 += d * d;
      }
      best = std::min(best, d2);
    }
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

}  // namespace

TEST(MeshStreamDecimal, NearestShortDecimalTakesTheFewestDigitsWithinDelta) {
  int64_t k = 0;
  int d = -1;
  ASSERT_TRUE(nearestShortDecimal(-0.0399997, 1e-5, k, d));
  EXPECT_EQ(k, -4);
  EXPECT_EQ(d, 2);
  ASSERT_TRUE(nearestShortDecimal(1.7e-7, 1e-5, k, d));
  EXPECT_EQ(k, 0);
  EXPECT_EQ(d, 0);
  ASSERT_TRUE(nearestShortDecimal(0.0762, 1e-9, k, d));  // 3 inches
  EXPECT_EQ(k, 762);
  EXPECT_EQ(d, 4);
  EXPECT_FALSE(nearestShortDecimal(1e15, 1e-6, k, d));  // no mantissa below 2^48 gets that close
  EXPECT_FALSE(nearestShortDecimal(std::nan(""), 1, k, d));
}

TEST(MeshStreamDecimal, AxisGridCoversTheBoundsWithinTheMove) {
  const double lo = -0.0399997, hi = 0.7750001;
  const uint32_t intervals = 1023;
  const double step = (hi - lo) / intervals, delta = step / 4;
  const DecimalAxis axis = decimalAxis(lo, hi, intervals, delta);
  ASSERT_GE(axis.lo_d, 0);
  EXPECT_LE(std::fabs(axis.lo() - lo), delta);
  EXPECT_LE(std::fabs(axis.lo() + axis.step() * intervals - hi), 2 * delta + 1e-15);
  EXPECT_EQ(axis.lo_k, -4);  // -0.04
  EXPECT_EQ(axis.lo_d, 2);
  EXPECT_EQ(axis.extent_k, 815);  // 0.815
  EXPECT_EQ(axis.extent_d, 3);
}

TEST(MeshStreamDecimal, Version6IsTheDefaultSmallerThanVersions5And3AndWithinTheTolerance) {
  const Primitive box = noisyBox();
  MeshStreamOptions o;
  MeshStreamStats stats;
  const std::vector<uint8_t> v6 = encodeMeshStream(box, o, &stats);
  ASSERT_EQ(v6[4], 6);
  EXPECT_EQ(stats.version, 6);
  o.stream_version = 5;
  const std::vector<uint8_t> v5 = encodeMeshStream(box, o, &stats);
  ASSERT_EQ(v5[4], 5);
  EXPECT_EQ(stats.version, 5);
  // No index count (1 byte) and the z axis (-0.1 .. 0.1) centred: no lower bound (1 byte).
  EXPECT_EQ(v6.size() + 2, v5.size());
  o.stream_version = 3;
  const std::vector<uint8_t> v3 = encodeMeshStream(box, o);
  ASSERT_EQ(v3[4], 3);
  EXPECT_LT(v5.size() + 20, v3.size());  // 13 bytes of counts and padding, 24 of floats
  for (const std::vector<uint8_t>* s : {&v6, &v5, &v3}) {
    Result<Primitive> d = decodeMeshStream(s->data(), s->size());
    ASSERT_TRUE(d.ok()) << d.error();
    EXPECT_EQ(d.value().triangleCount(), box.triangleCount());
    EXPECT_LE(maxError(box, d.value()), o.position_tolerance);
  }
}

TEST(MeshStreamDecimal, MeasuredErrorStaysWithinTheToleranceOnRandomParts) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> offset(-30.f, 30.f);
  for (int trial = 0; trial < 12; ++trial) {
    Primitive p = test::cappedTube(0.01f + 0.02f * float(trial), 0.3f + float(trial), 6 + trial);
    const float shift[3] = {offset(rng), offset(rng), offset(rng)};
    for (size_t v = 0; v < p.vertexCount(); ++v) {
      for (int a = 0; a < 3; ++a) p.positions[v * 3 + a] += shift[a];
    }
    MeshStreamOptions o;
    o.position_tolerance = trial % 2 ? 0.0005 : 0.0001;
    o.regenerate_normals = false;
    MeshStreamStats stats;
    const std::vector<uint8_t> s = encodeMeshStream(p, o, &stats);
    EXPECT_EQ(s[4], 6);
    Result<Primitive> d = decodeMeshStream(s.data(), s.size());
    ASSERT_TRUE(d.ok()) << d.error();
    EXPECT_LE(stats.max_position_error, o.position_tolerance);
    EXPECT_LE(maxError(p, d.value()), o.position_tolerance * (1 + 1e-6)) << "trial " << trial;
  }
}

class MeshStreamDecimalHostile : public ::testing::TestWithParam<int> {};

TEST_P(MeshStreamDecimalHostile, GridsAndCountsAreRejected) {
  const int version = GetParam();
  const Primitive box = noisyBox();
  MeshStreamOptions o;
  o.stream_version = version;
  const std::vector<uint8_t> good = encodeMeshStream(box, o);
  ASSERT_EQ(good[4], version);
  ASSERT_TRUE(decodeMeshStream(good.data(), good.size()).ok());
  // Header: magic, version, flags, codec, V and (version 5) I, one byte each here; bits at 9..11
  // (version 6: 8..10); then the x axis: lower bound, extent, interval gap.
  ASSERT_LT(good[7], 128);
  ASSERT_LT(good[8], 128);
  const size_t bits_at = version == 6 ? 8 : 9;
  const size_t x_lo = bits_at + 3;
  ASSERT_EQ(good[bits_at] & 0x80, 0);  // the x axis is not centred
  auto decodeError = [](std::vector<uint8_t> s) {
    Result<Primitive> d = decodeMeshStream(s.data(), s.size());
    return d.ok() ? std::string("ok") : d.error();
  };
  {  // a lower bound of 2^56
    std::vector<uint8_t> s(good.begin(), good.begin() + x_lo);
    for (int i = 0; i < 8; ++i) s.push_back(0x80);
    s.push_back(0x01);
    s.insert(s.end(), good.begin() + x_lo + 1, good.end());
    ASSERT_EQ(good[x_lo] & 0x80, 0);  // the box's lower bound (-0.04) is one byte
    EXPECT_EQ(decodeError(s), "mesh stream: position grid value above 2^53");
  }
  {  // an interval gap that leaves no interval (x axis, good[9] bits)
    size_t pos = x_lo + 1;
    while (good[pos] & 0x80) ++pos;  // the extent
    const size_t gap = ++pos;
    while (good[pos] & 0x80) ++pos;  // the gap
    std::vector<uint8_t> bad(good.begin(), good.begin() + long(gap));
    uint64_t top = (uint64_t(1) << good[bits_at]) - 1;
    while (top >= 0x80) {
      bad.push_back(uint8_t(top | 0x80));
      top >>= 7;
    }
    bad.push_back(uint8_t(top));
    bad.insert(bad.end(), good.begin() + long(pos) + 1, good.end());
    EXPECT_EQ(decodeError(bad), "mesh stream: position grid with no interval");
  }
  {  // a vertex count of 2^35
    std::vector<uint8_t> s(good.begin(), good.begin() + 7);
    for (int i = 0; i < 5; ++i) s.push_back(0x80);
    s.push_back(0x01);
    s.insert(s.end(), good.begin() + 8, good.end());
    EXPECT_EQ(decodeError(s), "mesh stream: count above 2^32");
  }
  if (version == 6) {
    auto withBits = [&](size_t axis, uint8_t value) {
      std::vector<uint8_t> s = good;
      s[bits_at + axis] = value;
      return decodeError(s);
    };
    EXPECT_EQ(withBits(0, uint8_t(good[bits_at] | 0x20)), "mesh stream: reserved position bits set");
    EXPECT_EQ(withBits(0, uint8_t(good[bits_at] | 0x40)), "mesh stream: reserved position bits set");
    EXPECT_EQ(withBits(0, 25), "mesh stream: position bits above 24");
    EXPECT_EQ(withBits(0, 0x80), "mesh stream: centred axis without bits");
    ASSERT_EQ(good[bits_at + 2] & 0x80, 0x80);  // z (-0.1 .. 0.1) is centred
    // Centring x as well makes its lower bound the extent: the grid no longer parses as written.
    EXPECT_NE(withBits(0, uint8_t(good[bits_at] | 0x80)), "ok");
  }
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<uint8_t> cut(good.begin(), good.begin() + long(n));
    EXPECT_FALSE(decodeMeshStream(cut.data(), cut.size()).ok()) << n << " bytes";
  }
  std::mt19937 rng(5);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> s = good;
    s[5 + rng() % std::min<size_t>(30, s.size() - 5)] = uint8_t(rng());
    Result<Primitive> d = decodeMeshStream(s.data(), s.size());
    if (d.ok()) {
      for (uint32_t i : d.value().indices) ASSERT_LT(i, d.value().vertexCount());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Versions5And6, MeshStreamDecimalHostile, ::testing::Values(5, 6));

TEST(MeshStreamDecimal, CentredDecimalsAreExactRationals) {
  DecimalAxis a;
  a.intervals = 7;
  a.lo_k = -39, a.lo_d = 3, a.extent_k = 78, a.extent_d = 3;  // -0.039, 0.078
  EXPECT_TRUE(centeredDecimal(a));
  a.lo_k = -395, a.lo_d = 4, a.extent_k = 79;  // -0.0395, 0.079
  EXPECT_TRUE(centeredDecimal(a));
  a.centered = true;
  EXPECT_EQ(a.lo(), decimalValue(-395, 4));  // the same double either way
  a.lo_k = -394;
  EXPECT_FALSE(centeredDecimal(a));
  a.lo_k = 0, a.extent_k = 0;  // not centred: lower bound 0
  EXPECT_FALSE(centeredDecimal(a));
  a.lo_k = -(int64_t(1) << 47), a.lo_d = 0, a.extent_k = 1, a.extent_d = 15;  // no overflow
  EXPECT_FALSE(centeredDecimal(a));
}

TEST(MeshStreamDecimal, Version6DecodesToExactlyWhatVersion5Decodes) {
  // Same grid, same traversal and residuals: only the header differs, so the decoded primitives
  // are equal bit for bit (centred axes included: -extent / 2 is the decimal lower bound's double).
  std::vector<Primitive> shapes = {noisyBox(), test::cappedTube(0.05f, 2.f, 16), test::boxes(7)};
  for (int trial = 0; trial < 3; ++trial) {
    Primitive p = test::cappedTube(0.0125f * float(trial + 1), 0.4f, 8 + 4 * trial);
    for (size_t v = 0; v < p.vertexCount(); ++v) p.positions[v * 3 + 2] -= 0.2f;  // centred along its axis
    shapes.push_back(p);
  }
  int centred = 0;
  for (const Primitive& p : shapes) {
    MeshStreamOptions o;
    o.regenerate_normals = false;
    const std::vector<uint8_t> v6 = encodeMeshStream(p, o);
    o.stream_version = 5;
    const std::vector<uint8_t> v5 = encodeMeshStream(p, o);
    ASSERT_EQ(v6[4], 6);
    ASSERT_EQ(v5[4], 5);
    EXPECT_LT(v6.size(), v5.size());
    const size_t bits_at = (v6[7] & 0x80) ? 9 : 8;  // after V (one or two bytes here)
    for (size_t a = 0; a < 3; ++a) centred += (v6[bits_at + a] & 0x80) ? 1 : 0;
    Result<Primitive> d6 = decodeMeshStream(v6.data(), v6.size()), d5 = decodeMeshStream(v5.data(), v5.size());
    ASSERT_TRUE(d6.ok()) << d6.error();
    ASSERT_TRUE(d5.ok()) << d5.error();
    EXPECT_EQ(d6.value().positions, d5.value().positions);
    EXPECT_EQ(d6.value().normals, d5.value().normals);
    EXPECT_EQ(d6.value().indices, d5.value().indices);
  }
  EXPECT_GE(centred, 3);
}

TEST(MeshStreamDecimal, Version3StreamsStillDecodeAlike) {
  // The same primitive written as version 3 on the float grid: older files keep decoding.
  Primitive p = test::cappedTube(0.05f, 2.f, 16);
  MeshStreamOptions o;
  o.stream_version = 3;
  o.regenerate_normals = false;
  MeshStreamStats stats;
  const std::vector<uint8_t> s = encodeMeshStream(p, o, &stats);
  ASSERT_EQ(s[4], 3);
  Result<Primitive> d = decodeMeshStream(s.data(), s.size());
  ASSERT_TRUE(d.ok()) << d.error();
  EXPECT_LE(maxError(p, d.value()), o.position_tolerance * (1 + 1e-6));
}
