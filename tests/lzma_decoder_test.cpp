// Our LZMA decoder (formats/lzma_decoder.h, used by the WebAssembly decoder) against liblzma
// (formats/lzma_stream.h): the same bytes from every stream liblzma accepts, and an error for
// every stream it refuses (truncations, flipped bytes, wrong sizes, bad properties).
#include "formats/lzma_decoder.h"

#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "formats/lzma_stream.h"
#include "formats/zlib_stream.h"
#include "mesh_stream_fixtures.h"
#include "tests/test_support.h"

using namespace mepack;

namespace {

// Both decoders on one block: same verdict, same bytes. Returns whether it decoded.
bool agree(const std::vector<uint8_t>& x, size_t size, const std::string& what) {
  Result<std::vector<uint8_t>> ref = unlzmaBytes(x.data(), x.size(), size);
  Result<std::vector<uint8_t>> ours = lzmaDecodeBlock(x.data(), x.size(), size);
  EXPECT_EQ(ref.ok(), ours.ok()) << what << ": liblzma " << (ref.ok() ? "ok" : ref.error()) << " / ours "
                                 << (ours.ok() ? "ok" : ours.error());
  if (ref.ok() && ours.ok()) {
    EXPECT_TRUE(ref.value() == ours.value()) << what << " decodes differently";
  }
  return ref.ok() && ours.ok();
}

std::vector<std::vector<uint8_t>> inputs() {
  std::mt19937 rng(11);
  std::vector<std::vector<uint8_t>> in;
  in.push_back(test::tubeBlock());
  std::vector<uint8_t> noise(20000);
  for (uint8_t& b : noise) b = uint8_t(rng());
  in.push_back(noise);
  std::vector<uint8_t> runs;  // long matches, overlapping copies (distance 0 and 1)
  for (int i = 0; i < 200; ++i) runs.insert(runs.end(), size_t(1 + rng() % 400), uint8_t(rng() % 3));
  in.push_back(runs);
  std::vector<uint8_t> small_alphabet(30000);
  for (uint8_t& b : small_alphabet) b = uint8_t("abcab"[rng() % 5] + (rng() % 50 == 0));
  in.push_back(small_alphabet);
  in.push_back({});
  in.push_back({42});
  // Real data: the start of a real IFC model (text, long repeats far apart) when present.
  const std::string model = test::sharedModel("bim2sim/Elektro_080729.ifc");
  if (!model.empty()) {
    std::ifstream f(model, std::ios::binary);
    std::vector<uint8_t> text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    text.resize(std::min<size_t>(text.size(), 300000));
    in.push_back(text);
  }
  return in;
}

}  // namespace

TEST(LzmaDecoder, DecodesWhatLiblzmaDecodesWithEveryPropertyByte) {
  const std::vector<std::vector<uint8_t>> in = inputs();
  for (size_t i = 0; i < in.size(); ++i) {
    EXPECT_TRUE(agree(lzmaBytes(in[i].data(), in[i].size()), in[i].size(), "input " + std::to_string(i)));
    for (uint32_t lc : {0u, 3u, 4u}) {
      for (uint32_t lp : {0u, 1u}) {
        for (uint32_t pb : {0u, 2u, 4u}) {
          if (lc + lp > 4 || in[i].size() > 40000) continue;
          const std::string what = "input " + std::to_string(i) + " lc " + std::to_string(lc) + " lp " + std::to_string(lp) +
                                   " pb " + std::to_string(pb);
          EXPECT_TRUE(agree(lzmaBytesWith(in[i].data(), in[i].size(), lc, lp, pb), in[i].size(), what));
        }
      }
    }
  }
}

TEST(LzmaDecoder, RefusesWhatLiblzmaRefuses) {
  std::mt19937 rng(5);
  const std::vector<std::vector<uint8_t>> in = inputs();
  for (size_t i = 0; i < 4; ++i) {
    const std::vector<uint8_t> x = lzmaBytes(in[i].data(), in[i].size());
    const size_t n = in[i].size();
    EXPECT_FALSE(agree(x, n - 1, "shorter size"));
    EXPECT_FALSE(agree(x, n + 1, "longer size"));
    EXPECT_FALSE(lzmaDecodeBlock(x.data(), x.size(), kMaxInflatedBytes + 1).ok());
    for (size_t cut = 0; cut < x.size(); cut += 1 + x.size() / 97) {
      EXPECT_FALSE(agree(std::vector<uint8_t>(x.begin(), x.begin() + std::ptrdiff_t(cut)), n, "cut " + std::to_string(cut)));
    }
    std::vector<uint8_t> trailing = x;
    trailing.push_back(0);
    EXPECT_FALSE(agree(trailing, n, "trailing byte"));
    for (int trial = 0; trial < 150; ++trial) {
      std::vector<uint8_t> bad = x;
      for (int k = 0; k < 1 + trial % 4; ++k) bad[rng() % bad.size()] = uint8_t(rng());
      agree(bad, n, "input " + std::to_string(i) + " trial " + std::to_string(trial));
    }
  }
  for (int props = 0; props < 256; props += 7) {
    std::vector<uint8_t> x = lzmaBytes(in[0].data(), in[0].size());
    x[0] = uint8_t(props);
    agree(x, in[0].size(), "properties " + std::to_string(props));
  }
  // Pure noise after each properties byte: refused (or, rarely, the same bytes) by both.
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> noise(1 + rng() % 64);
    for (uint8_t& b : noise) b = uint8_t(rng());
    noise[0] = uint8_t(rng() % 225);
    if (noise.size() > 1) noise[1] = 0;
    agree(noise, rng() % 100, "noise " + std::to_string(trial));
  }
}

TEST(LzmaDecoder, PresetDictionaryStreamsDecodeAsWithLiblzma) {
  const std::vector<std::vector<uint8_t>> in = inputs();
  const std::string preset(reinterpret_cast<const char*>(in[3].data()), 5000);
  std::mt19937 rng(3);
  for (size_t i : {size_t(0), size_t(3)}) {
    const std::vector<uint8_t>& data = in[i];
    const std::vector<uint8_t> x = lzmaBytesWithPreset(data.data(), data.size(), preset, 3);
    for (int trial = -1; trial < 60; ++trial) {
      std::vector<uint8_t> bad = x;
      if (trial >= 0) bad[rng() % bad.size()] = uint8_t(rng());
      Result<std::vector<uint8_t>> ref = unlzmaBytesWithPreset(bad.data(), bad.size(), data.size(), preset);
      Result<std::vector<uint8_t>> ours = lzmaDecodeWithPreset(bad.data(), bad.size(), data.size(),
                                                               reinterpret_cast<const uint8_t*>(preset.data()), preset.size());
      ASSERT_EQ(ref.ok(), ours.ok()) << "trial " << trial << ": " << (ref.ok() ? "ok" : ref.error()) << " / "
                                     << (ours.ok() ? "ok" : ours.error());
      if (ref.ok()) {
        EXPECT_TRUE(ref.value() == ours.value()) << "trial " << trial;
        if (trial < 0) {
          EXPECT_TRUE(ours.value() == data);
        }
      }
    }
  }
}
