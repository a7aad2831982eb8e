#include "formats/mesh_stream_codec_connectivity.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "formats/mesh_stream_codec.h"
#include "mesh_stream_fixtures.h"
#include "tests/test_support.h"

using namespace mepack;

namespace {

using Triangle = std::array<uint32_t, 3>;

// A triangle up to rotation (orientation kept): smallest vertex first.
Triangle canonical(uint32_t a, uint32_t b, uint32_t c) {
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}

std::vector<Triangle> triangles(const std::vector<uint32_t>& indices, const std::vector<uint32_t>* map = nullptr) {
  std::vector<Triangle> out;
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    uint32_t v[3];
    for (int k = 0; k < 3; ++k) v[k] = map ? (*map)[indices[t + k]] : indices[t + k];
    out.push_back(canonical(v[0], v[1], v[2]));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Encodes, checks that the decoder's triangles are the input's (same vertices, same
// orientation, as a multiset) and returns the symbols.
std::vector<uint8_t> roundTrip(const std::vector<uint32_t>& indices, size_t vertex_count) {
  EncodedConnectivity enc;
  EXPECT_TRUE(encodeConnectivity(indices, vertex_count, enc));
  const ConnectivityStreams& s = enc.streams;
  DecodedConnectivity dec;
  Status st = decodeConnectivity(s.symbols.data(), s.symbols.size(), s.operands.data(), s.operands.size(), s.extras.data(),
                                 s.extras.size(), s.extra_triangles, uint32_t(enc.vertex_source.size()),
                                 uint32_t(enc.corner_source.size()), dec);
  EXPECT_TRUE(st.ok()) << st.message();
  // Exact repeats of a triangle are dropped; everything else comes back.
  std::vector<Triangle> expected = triangles(indices);
  expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
  EXPECT_EQ(triangles(dec.indices, &enc.vertex_source), expected);
  // Each input vertex that a triangle uses gets one id (split fans are copies, not new vertices).
  std::vector<uint32_t> sources = enc.vertex_source;
  std::sort(sources.begin(), sources.end());
  EXPECT_TRUE(std::adjacent_find(sources.begin(), sources.end()) == sources.end());
  for (size_t v = 0; v < dec.predictors.size(); ++v) {
    const VertexPredictor& p = dec.predictors[v];
    if (p.kind >= 1) {
      EXPECT_LT(p.a, v);
    }
    if (p.kind == 2) {
      EXPECT_LT(p.b, v);
      EXPECT_LT(p.c, v);
    }
  }
  return s.symbols;
}

size_t countSymbol(const std::vector<uint8_t>& symbols, uint8_t s) { return size_t(std::count(symbols.begin(), symbols.end(), s)); }

// A closed torus of n x m quads (genus 1: the traversal needs a merge of two loops).
std::vector<uint32_t> torus(uint32_t n, uint32_t m) {
  std::vector<uint32_t> idx;
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < m; ++j) {
      uint32_t a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + (j + 1) % m, d = i * m + (j + 1) % m;
      idx.insert(idx.end(), {a, b, c, a, c, d});
    }
  }
  return idx;
}

// A square grid of n x n quads (a disk: one border loop).
std::vector<uint32_t> grid(uint32_t n) {
  std::vector<uint32_t> idx;
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < n; ++j) {
      uint32_t a = i * (n + 1) + j, b = a + 1, c = a + n + 2, d = a + n + 1;
      idx.insert(idx.end(), {a, b, c, a, c, d});
    }
  }
  return idx;
}

}  // namespace

TEST(MeshStreamConnectivity, ClosedTorusNeedsAMergeAndRoundTrips) {
  std::vector<uint8_t> symbols = roundTrip(torus(8, 6), 48);
  EXPECT_EQ(symbols.size(), 96u);
  EXPECT_EQ(countSymbol(symbols, kSymbolN), 1u);
  EXPECT_GE(countSymbol(symbols, kSymbolM), 1u);
  EXPECT_EQ(countSymbol(symbols, kSymbolD), 0u);  // closed: no border to fill
}

TEST(MeshStreamConnectivity, GridWithABorderIsClosedByADummyVertex) {
  std::vector<uint8_t> symbols = roundTrip(grid(5), 36);
  EXPECT_EQ(countSymbol(symbols, kSymbolD), 1u);
  // Mostly C and R: far fewer symbols other than C, R, L than triangles.
  EXPECT_LT(countSymbol(symbols, kSymbolS) + countSymbol(symbols, kSymbolM), symbols.size() / 4);
}

TEST(MeshStreamConnectivity, NonManifoldDegenerateAndDuplicateTrianglesRoundTrip) {
  std::vector<uint32_t> idx = {
      0, 1, 2, 1, 0, 3, 0, 1, 4,  // three triangles on edge 0-1
      5, 6, 7, 5, 8, 9,           // two triangles touching at vertex 5 (bowtie)
      10, 11, 12, 10, 11, 12,     // the same triangle twice
      13, 13, 14, 15, 15, 15,     // degenerate triangles, 15 used by nothing else
      2, 1, 16, 16, 1, 17,        // more on vertex 1, one flipped against its neighbour
  };
  std::vector<uint8_t> symbols = roundTrip(idx, 20);  // 18, 19: never referenced
  EXPECT_GE(symbols.size(), idx.size() / 3 - 2);  // every triangle but the two degenerate ones
}

TEST(MeshStreamConnectivity, RandomTriangleSoupsRoundTrip) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const uint32_t n = 2 + rng() % 6;
    std::vector<uint32_t> all = rng() % 2 ? grid(n) : torus(n + 1, n + 2);
    std::vector<uint32_t> idx;
    for (size_t t = 0; t < all.size(); t += 3) {
      if (rng() % 5 == 0) continue;  // holes
      uint32_t a = all[t], b = all[t + 1], c = all[t + 2];
      if (rng() % 17 == 0) std::swap(b, c);  // flipped
      if (rng() % 23 == 0) c = a;            // degenerate
      idx.insert(idx.end(), {a, b, c});
      if (rng() % 29 == 0) idx.insert(idx.end(), {a, b, c});  // duplicate
    }
    if (rng() % 3 == 0) {  // glue two copies at a few vertices (non-manifold vertices)
      const size_t size = idx.size();
      for (size_t i = 0; i < size; ++i) idx.push_back(idx[i] % 3 == 0 ? idx[i] : idx[i] + 1000);
    }
    uint32_t vertex_count = 0;
    for (uint32_t v : idx) vertex_count = std::max(vertex_count, v + 1);
    roundTrip(idx, vertex_count);
    if (HasFailure()) break;
  }
}

TEST(MeshStreamConnectivity, HostileSymbolsFailWithAMessage) {
  struct Case {
    std::vector<uint8_t> symbols, operands;
    const char* what;
  };
  const std::vector<Case> cases = {
      {{kSymbolC}, {}, "outside a loop"},
      {{kSymbolN, kSymbolN}, {}, "inside a loop"},
      {{kSymbolN, kSymbolL}, {}, "loop of three"},
      {{kSymbolN, kSymbolC}, {}, "ends inside a loop"},
      {{kSymbolN, kSymbolC, kSymbolE}, {}, "longer than three"},
      {{kSymbolN, kSymbolC, kSymbolC, kSymbolS}, {0x7f}, "split offset outside"},
      {{kSymbolN, kSymbolC, kSymbolC, kSymbolS}, {}, "truncated connectivity operands"},
      {{kSymbolN, kSymbolM}, {0, 0}, "not on the stack"},
      {{kSymbolN, 10}, {}, "unknown connectivity symbol"},
      {{kSymbolN, kSymbolCCopy}, {9}, "vertex copy out of range"},
      {{kSymbolNCopy}, {0}, "bad copy mask"},
      {{kSymbolN, kSymbolE}, {5}, "trailing connectivity operands"},
  };
  for (const Case& c : cases) {
    DecodedConnectivity out;
    Status st = decodeConnectivity(c.symbols.data(), c.symbols.size(), c.operands.data(), c.operands.size(), nullptr, 0, 0,
                                   uint32_t(3 * c.symbols.size()), uint32_t(3 * c.symbols.size()), out);
    ASSERT_FALSE(st.ok()) << c.what;
    EXPECT_NE(st.message().find(c.what), std::string::npos) << st.message();
  }
  // Counts the symbols cannot make are refused before anything is allocated.
  const uint8_t n = kSymbolN;
  DecodedConnectivity out;
  EXPECT_FALSE(decodeConnectivity(&n, 1, nullptr, 0, nullptr, 0, 0, 4, 3, out).ok());
  EXPECT_FALSE(decodeConnectivity(&n, 1, nullptr, 0, nullptr, 0, 0, 3, 0xFFFFFFFF, out).ok());
  EXPECT_FALSE(decodeConnectivity(&n, 1, nullptr, 0, nullptr, 0, 1000, 3, 3, out).ok());
}

TEST(MeshStreamConnectivity, StreamsOfVersion3RoundTripAndVersion2IsStillWritten) {
  Primitive p = test::openTube(0.05f, 3.0f, 24);
  for (int version : {2, 3}) {
    MeshStreamOptions options;
    options.stream_version = version;
    options.regenerate_normals = version == 3;
    MeshStreamStats stats;
    std::vector<uint8_t> bytes = encodeMeshStream(p, options, &stats);
    EXPECT_EQ(stats.version, version);
    EXPECT_EQ(bytes[4], version);
    Result<Primitive> d = decodeMeshStream(bytes.data(), bytes.size());
    ASSERT_TRUE(d.ok()) << d.error();
    EXPECT_EQ(d.value().triangleCount(), p.triangleCount());
  }
}

TEST(MeshStreamConnectivity, Version3IsSmallerThanVersion2OnASmoothTorus) {
  // A torus of 48 x 24 quads with analytic normals: regenerated normals in both versions, so the
  // difference is the connectivity.
  Primitive p;
  const uint32_t n = 48, m = 24;
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < m; ++j) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / m;
      const double cx = std::cos(u), cz = std::sin(u);
      p.positions.insert(p.positions.end(), {float((0.3 + 0.1 * std::cos(v)) * cx), float(0.1 * std::sin(v)),
                                             float((0.3 + 0.1 * std::cos(v)) * cz)});
      p.normals.insert(p.normals.end(), {float(std::cos(v) * cx), float(std::sin(v)), float(std::cos(v) * cz)});
    }
  }
  p.indices = torus(n, m);
  for (size_t t = 0; t < p.indices.size(); t += 3) std::swap(p.indices[t + 1], p.indices[t + 2]);  // outward
  size_t size[2];
  for (int version : {2, 3}) {
    MeshStreamOptions options;
    options.stream_version = version;
    MeshStreamStats stats;
    std::vector<uint8_t> bytes = encodeMeshStream(p, options, &stats);
    EXPECT_EQ(stats.version, version);
    EXPECT_TRUE(stats.regenerated_normals);
    size[version - 2] = bytes.size();
    Primitive d = decodeMeshStream(bytes.data(), bytes.size()).take();
    EXPECT_EQ(d.triangleCount(), p.triangleCount());
  }
  EXPECT_LT(size[1], size[0]);
}

namespace {

std::string readFile(const std::string& path) { return test::readText(path, "(missing)"); }

}  // namespace

TEST(MeshStreamConnectivity, JavaScriptDecoderEqualsTheCppDecoderOnVersion3To6Streams) {
  if (test::runCommand("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  // Meshes that exercise every symbol: a torus (merge), soups with borders, flips, repeats,
  // degenerate triangles and parts touching at points (copies); with sent and regenerated
  // normals, uvs; then corrupted copies, which both decoders must refuse or decode alike.
  std::mt19937 rng(3);
  std::vector<std::vector<uint8_t>> streams;
  for (int shape = 0; shape < 12; ++shape) {
    const uint32_t n = 3 + shape;
    std::vector<uint32_t> all = shape % 2 ? grid(n) : torus(n + 1, n + 2);
    Primitive p;
    std::vector<uint32_t> idx;
    for (size_t t = 0; t < all.size(); t += 3) {
      if (shape > 1 && rng() % 6 == 0) continue;
      uint32_t a = all[t], b = all[t + 1], c = all[t + 2];
      if (shape > 3 && rng() % 19 == 0) std::swap(b, c);
      if (shape > 3 && rng() % 31 == 0) c = a;
      idx.insert(idx.end(), {a, b, c});
      if (shape > 5 && rng() % 37 == 0) idx.insert(idx.end(), {a, b, c});
    }
    if (shape > 7) {
      const size_t size = idx.size();
      for (size_t i = 0; i < size; ++i) idx.push_back(idx[i] % 4 == 0 ? idx[i] : idx[i] + 500);
    }
    uint32_t vertex_count = 0;
    for (uint32_t v : idx) vertex_count = std::max(vertex_count, v + 1);
    for (uint32_t v = 0; v < vertex_count; ++v) {
      const double u = 0.37 * v, w = 0.11 * v;
      p.positions.insert(p.positions.end(), {float(std::cos(u) * (1 + 0.2 * std::cos(w))), float(std::sin(w)), float(std::sin(u))});
      p.normals.insert(p.normals.end(), {float(std::cos(u)), 0.f, float(std::sin(u))});
      if (shape % 4 == 3) p.uvs.insert(p.uvs.end(), {float(v) * 0.01f, 0.5f});
    }
    p.indices = idx;
    for (int version : {3, 4, 5, 6}) {
      for (bool regenerate : {false, true}) {
        MeshStreamOptions options;
        options.stream_version = version;
        options.regenerate_normals = regenerate;
        options.normal_codec = shape % 3 == 0 ? NormalCodec::Oct8 : shape % 5 == 1 ? NormalCodec::Spherical8 : NormalCodec::Oct12;
        if (shape % 4 == 1) {
          for (uint32_t v = 0; v < vertex_count; ++v) p.colors.insert(p.colors.end(), {0.5f, float(v) / 256, 1.f, 1.f});
        }
        MeshStreamStats stats;
        streams.push_back(encodeMeshStream(p, options, &stats));
        EXPECT_EQ(stats.version, version);
        p.colors.clear();
      }
    }
    // A smooth version whose normals the decoder regenerates (positions on a sphere).
    Primitive s = p;
    for (uint32_t v = 0; v < vertex_count; ++v) {
      float* q = &s.positions[v * 3];
      const double l = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2]);
      for (int k = 0; k < 3; ++k) s.normals[v * 3 + k] = float(q[k] / l);
    }
    s.uvs.clear();
    streams.push_back(encodeMeshStream(s, {}));
    MeshStreamOptions v4;
    v4.stream_version = 4;
    streams.push_back(encodeMeshStream(s, v4));
  }
  // Capped tubes whose rims repeat the ring positions: version 3 with position copies (flag 6).
  for (int segments : {5, 12, 33}) {
    Primitive c = test::cappedTube(0.07f, 1.3f, segments);
    for (size_t v = 0; v < c.vertexCount(); ++v) {
      float* q = &c.positions[v * 3];
      const float x = q[0], y = q[1];
      q[0] = 0.8f * x - 0.6f * y + 2.f;
      q[1] = 0.6f * x + 0.8f * y - 1.f;
    }
    MeshStreamOptions options;
    options.regenerate_normals = false;
    streams.push_back(encodeMeshStream(c, options));
    EXPECT_TRUE(streams.back()[5] & 64) << segments << " segments: no position copies";
  }
  // Boxes: version 3 with position predictor modes (flag 7); with normals sent and each top face
  // on vertices of its own (a crease), also with position copies (flags 6 and 7).
  bool modes_and_copies = false;
  for (int count : {5, 12, 30}) {
    const Primitive b = test::boxes(count);
    streams.push_back(encodeMeshStream(b, {}));
    EXPECT_TRUE(streams.back()[5] & 128) << count << " boxes: no predictor modes";
    Primitive creased = b;
    for (int box = 0; box < count; ++box) {
      const uint32_t base = uint32_t(box) * 8, top = uint32_t(creased.vertexCount());
      for (uint32_t k = 4; k < 8; ++k) {
        const float* q = &b.positions[size_t(base + k) * 3];
        creased.positions.insert(creased.positions.end(), q, q + 3);
      }
      for (size_t t = size_t(box) * 36; t < size_t(box) * 36 + 36; t += 3) {
        const bool top_face = b.indices[t] >= base + 4 && b.indices[t + 1] >= base + 4 && b.indices[t + 2] >= base + 4;
        for (int k = 0; top_face && k < 3; ++k) creased.indices[t + k] = top + (b.indices[t + k] - base - 4);
      }
    }
    for (size_t v = 0; v < creased.vertexCount(); ++v) {
      const bool top = v >= b.vertexCount();
      const float* q = &creased.positions[v * 3];
      const float n[3] = {top ? 0.f : q[0] - 1.3f * float(v / 8) - 0.3f, top ? 0.f : 0.6f, 1.f};
      const float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      creased.normals.insert(creased.normals.end(), {n[0] / l, n[1] / l, n[2] / l});
    }
    MeshStreamOptions sent;
    sent.regenerate_normals = false;
    streams.push_back(encodeMeshStream(creased, sent));
    modes_and_copies = modes_and_copies || (streams.back()[5] & (64 | 128)) == (64 | 128);
  }
  EXPECT_TRUE(modes_and_copies);
  const size_t clean = streams.size();
  for (size_t i = 0; i < clean; ++i) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<uint8_t> bad = streams[i];
      // Past the header (version 3: 60 bytes; version 4: at least 36): the connectivity and the
      // vertex data.
      const size_t header = std::min<size_t>(bad[4] == 4 ? 36 : bad[4] >= 5 ? 20 : 60, bad.size() - 1);
      for (int k = 0; k < 2; ++k) bad[header + rng() % (bad.size() - header)] = uint8_t(rng());
      streams.push_back(bad);
      if (streams[i][4] >= 5 && trial < 10) {
        // Version 5's and 6's varint header (counts, decimal grid, centred axes, presets): one
        // byte of its first 30 changed.
        std::vector<uint8_t> head = streams[i];
        head[5 + rng() % std::min<size_t>(30, head.size() - 5)] = uint8_t(rng());
        streams.push_back(head);
      }
    }
  }
  test::TempDir dir;
  for (size_t i = 0; i < streams.size(); ++i) {
    std::FILE* f = std::fopen(dir.file("s" + std::to_string(i) + ".bin").c_str(), "wb");
    ASSERT_TRUE(f);
    std::fwrite(streams[i].data(), 1, streams[i].size(), f);
    std::fclose(f);
  }
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/mesh_streams.mjs' '" + dir.path() + "'";
  ASSERT_EQ(test::runCommand(command), 0) << command;
  size_t decoded = 0;
  for (size_t i = 0; i < streams.size(); ++i) {
    const std::string cpp = test::cppDecoded(streams[i]);
    const std::string js = readFile(dir.file("s" + std::to_string(i) + ".bin.js.out"));
    const bool cpp_error = cpp.rfind("error: ", 0) == 0, js_error = js.rfind("error: ", 0) == 0;
    ASSERT_EQ(cpp_error, js_error) << "stream " << i << ": C++ " << cpp.substr(0, 120) << " / JS " << js.substr(0, 120);
    if (!cpp_error) {
      ++decoded;
      ASSERT_TRUE(cpp == js) << "stream " << i << " decodes differently";
    }
  }
  EXPECT_GE(decoded, clean);
}
