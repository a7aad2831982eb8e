#include "formats/normal_codec.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

using namespace mepack;

namespace {

std::vector<float> randomUnitNormals(size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.f, 1.f);
  std::vector<float> n;
  while (n.size() < count * 3) {
    float x = g(rng), y = g(rng), z = g(rng);
    float l = std::sqrt(x * x + y * y + z * z);
    if (l < 1e-3f) continue;
    n.insert(n.end(), {x / l, y / l, z / l});
  }
  return n;
}

}  // namespace

TEST(NormalCodec, AxisNormalsAreExactInOctahedralMappings) {
  const float axes[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (NormalCodec codec : {NormalCodec::Oct8, NormalCodec::Oct12}) {
    for (const auto& a : axes) {
      uint32_t u, v;
      encodeNormal(codec, a, u, v);
      float r[3];
      decodeNormal(codec, u, v, r);
      EXPECT_FLOAT_EQ(r[0], a[0]);
      EXPECT_FLOAT_EQ(r[1], a[1]);
      EXPECT_FLOAT_EQ(r[2], a[2]);
    }
  }
}

TEST(NormalCodec, SphericalMapsThePolesToTheFirstAndLastRow) {
  const float up[3] = {0, 1, 0}, down[3] = {0, -1, 0};
  uint32_t u, v;
  encodeNormal(NormalCodec::Spherical8, up, u, v);
  EXPECT_EQ(v, 0u);
  encodeNormal(NormalCodec::Spherical8, down, u, v);
  EXPECT_EQ(v, 255u);
}

TEST(NormalCodec, ErrorsOnRandomNormalsStayWithinEachMappingsBound) {
  std::vector<float> n = randomUnitNormals(20000, 7);
  NormalErrorStats sph = measureNormalError(NormalCodec::Spherical8, n.data(), n.size() / 3);
  NormalErrorStats oct8 = measureNormalError(NormalCodec::Oct8, n.data(), n.size() / 3);
  NormalErrorStats oct12 = measureNormalError(NormalCodec::Oct12, n.data(), n.size() / 3);
  EXPECT_EQ(sph.count, 20000u);
  // Spherical: half a step of 360/255 degrees in longitude and 180/255 in latitude.
  EXPECT_LT(sph.max_degrees, 0.8);
  EXPECT_LT(oct8.max_degrees, 0.9);
  EXPECT_LT(oct12.max_degrees, 0.06);
  EXPECT_LT(oct8.mean_degrees, sph.mean_degrees * 1.2);
  EXPECT_LT(oct12.mean_degrees, oct8.mean_degrees / 10);
}

TEST(NormalCodec, CodesStayWithinTheirBitWidth) {
  std::vector<float> n = randomUnitNormals(5000, 3);
  for (NormalCodec codec : {NormalCodec::Spherical8, NormalCodec::Oct8, NormalCodec::Oct12}) {
    uint32_t limit = 1u << normalCodecBits(codec);
    for (size_t i = 0; i < n.size() / 3; ++i) {
      uint32_t u, v;
      encodeNormal(codec, &n[i * 3], u, v);
      ASSERT_LT(u, limit);
      ASSERT_LT(v, limit);
    }
  }
}

TEST(NormalCodec, ZeroAndNonFiniteNormalsEncodeWithoutFailing) {
  const float bad[2][3] = {{0, 0, 0}, {NAN, 1, INFINITY}};
  for (const auto& b : bad) {
    uint32_t u, v;
    encodeNormal(NormalCodec::Oct12, b, u, v);
    float r[3];
    decodeNormal(NormalCodec::Oct12, u, v, r);
    EXPECT_NEAR(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], 1.0, 1e-5);
  }
}

TEST(NormalCodec, GarbageCodesDecodeToUnitVectors) {
  for (uint32_t u : {0u, 4094u, 4095u, 0xFFFFFFFFu}) {
    float r[3];
    decodeNormal(NormalCodec::Oct12, u, 0xFFFFu, r);
    EXPECT_NEAR(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], 1.0, 1e-5);
  }
}

TEST(NormalCodec, NamesParseBack) {
  NormalCodec c;
  ASSERT_TRUE(parseNormalCodec("oct8", c));
  EXPECT_EQ(c, NormalCodec::Oct8);
  EXPECT_FALSE(parseNormalCodec("octo", c));
}
