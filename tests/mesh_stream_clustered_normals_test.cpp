// Stream flag bit 5, "clustered normals": the decoder makes the pipeline's normals again from the
// decoded positions (formats/mesh_stream_codec_clustered_normals.h).
#include "formats/mesh_stream_codec_clustered_normals.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "formats/gltf_decode.h"
#include "formats/gltf_document.h"
#include "formats/gltf_writer.h"
#include "formats/mepack_extension.h"
#include "formats/mesh_stream_codec.h"
#include "formats/mesh_stream_codec_normals.h"
#include "pipeline/mesh_geometry.h"
#include "pipeline/regenerate_normals.h"
#include "mesh_stream_fixtures.h"
#include "tests/test_support.h"

namespace mepack {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A closed cylinder along +X, `segments` around: smooth sides, sharp rims (what IFC pipes are).
Primitive cappedCylinder(float r, float len, int segments, float wobble = 0.f) {
  Primitive p;
  for (int ring = 0; ring < 2; ++ring) {
    for (int s = 0; s < segments; ++s) {
      const float a = float(2 * M_PI * s / segments);
      const float rr = r * (1.f + wobble * float((s * 7 + ring * 3) % 5) / 5.f);
      p.positions.insert(p.positions.end(), {ring * len, rr * std::cos(a), rr * std::sin(a)});
    }
  }
  p.positions.insert(p.positions.end(), {0.f, 0.f, 0.f, len, 0.f, 0.f});
  const uint32_t c0 = uint32_t(2 * segments), c1 = c0 + 1;
  for (int s = 0; s < segments; ++s) {
    const uint32_t a = uint32_t(s), b = uint32_t((s + 1) % segments), c = a + uint32_t(segments), d = b + uint32_t(segments);
    p.indices.insert(p.indices.end(), {a, b, d, a, d, c, c0, b, a, c1, c, d});
  }
  return p;
}

// A UV sphere (smooth everywhere, poles of high valence).
Primitive sphere(float r, int rings, int segments) {
  Primitive p;
  for (int i = 0; i <= rings; ++i) {
    const double t = M_PI * i / rings;
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      p.positions.insert(p.positions.end(), {float(r * std::sin(t) * std::cos(a)), float(r * std::cos(t)),
                                             float(r * std::sin(t) * std::sin(a))});
    }
  }
  for (int i = 0; i < rings; ++i) {
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = uint32_t(i * segments + s), b = uint32_t(i * segments + (s + 1) % segments);
      const uint32_t c = a + uint32_t(segments), d = b + uint32_t(segments);
      p.indices.insert(p.indices.end(), {a, c, d, a, d, b});  // pole rows give degenerate triangles
    }
  }
  return p;
}

// A cone with its apex at +Y and no base, its rim radius alternating by `zigzag` (so that
// neighbouring sides bend enough for the pipeline to regenerate): the apex's fan has `segments`
// distinct directions, so above kMaxKMeansDirections (k-means) or kMaxCompleteLinkageDirections
// (one pass) it takes the leader clustering.
Primitive cone(float r, float h, int segments, float zigzag) {
  Primitive p;
  for (int s = 0; s < segments; ++s) {
    const double a = 2 * M_PI * s / segments, rr = r * (1 + zigzag * (s % 2));
    p.positions.insert(p.positions.end(), {float(rr * std::cos(a)), 0.f, float(rr * std::sin(a))});
  }
  p.positions.insert(p.positions.end(), {0.f, h, 0.f});
  for (int s = 0; s < segments; ++s) {
    p.indices.insert(p.indices.end(), {uint32_t(segments), uint32_t((s + 1) % segments), uint32_t(s)});
  }
  return p;
}

// A box of 12 triangles (the pipeline's skip step leaves it faceted: method Flat).
Primitive box(float x, float y, float z) {
  Primitive p;
  for (int i = 0; i < 8; ++i) p.positions.insert(p.positions.end(), {i & 1 ? x : 0.f, i & 2 ? y : 0.f, i & 4 ? z : 0.f});
  p.indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  return p;
}

// The primitive after the pipeline's normal stage (input without normals).
Primitive pipelineNormals(const Primitive& input, const NormalOptions& options) {
  Model model;
  Mesh mesh;
  mesh.primitives.push_back(input);
  model.meshes.push_back(mesh);
  Component c;
  c.mesh = 0;
  model.components.push_back(c);
  regenerateNormals(model, options);
  return model.meshes[0].primitives[0];
}

MeshStreamOptions madeBy(const NormalOptions& options, int version) {
  MeshStreamOptions o;
  o.made_normals = options;
  o.stream_version = version;
  o.reorder = version >= 3;
  return o;
}

NormalOptions method(NormalMethod m, double degrees = 60.0) {
  NormalOptions o;
  o.method = m;
  o.angle_degrees = degrees;
  return o;
}

// Corner c's normal of p.
Vec3 cornerNormal(const Primitive& p, size_t c) {
  const float* n = &p.normals[size_t(p.indices[c]) * 3];
  return {n[0], n[1], n[2]};
}

// Offset of the clustered-normals parameters in a version 2 or 3 stream without the crease flag.
constexpr size_t kClusteredParamsOffset = 44;

}  // namespace

TEST(ClusteredNormals, PipelineNormalsAreNotSentAndTheDecoderMakesThemAgainOnTheDecodedPositions) {
  for (NormalMethod m : {NormalMethod::KMeans, NormalMethod::OnePass, NormalMethod::Crease}) {
    const NormalOptions options = method(m);
    const Primitive made = pipelineNormals(cappedCylinder(0.05f, 1.f, 24), options);
    ASSERT_FALSE(made.normals.empty());
    MeshStreamStats stats;
    const std::vector<uint8_t> stream = encodeMeshStream(made, madeBy(options, 3), &stats);
    EXPECT_TRUE(stats.clustered_normals) << normalMethodName(m);
    Result<Primitive> decoded = decodeMeshStream(stream.data(), stream.size());
    ASSERT_TRUE(decoded.ok()) << decoded.error();
    const Primitive& d = decoded.value();
    // The pipeline's own stage on the decoded positions (welded, without normals) gives the same
    // normals at every corner: the same clustering; only the corner weights differ (atan2 there,
    // the fixed polynomial here, 1e-5 rad apart).
    Primitive bare;
    bare.positions = d.positions;
    bare.indices = d.indices;
    NormalOptions again = options;
    again.skip_accurate_meshes = false;
    const Primitive expected = pipelineNormals(bare, again);
    ASSERT_EQ(expected.indices.size(), d.indices.size());
    EXPECT_EQ(expected.vertexCount(), d.vertexCount()) << normalMethodName(m);
    for (size_t c = 0; c < d.indices.size(); ++c) {
      EXPECT_LT(angleBetween(cornerNormal(expected, c), cornerNormal(d, c)), 1e-4) << normalMethodName(m) << " corner " << c;
    }
    // Sides smooth (one normal per side position), rims sharp: 24 * 2 side + 2 * 24 cap + 2 centre.
    EXPECT_EQ(d.vertexCount(), size_t(24 * 4 + 2)) << normalMethodName(m);
  }
}

TEST(ClusteredNormals, AFacetedBoxIsRecognisedAsFlatAndKeepsItsFaceNormals) {
  const NormalOptions options = method(NormalMethod::KMeans);
  const Primitive made = pipelineNormals(box(1, 2, 3), options);
  MeshStreamStats stats;
  const std::vector<uint8_t> stream = encodeMeshStream(made, madeBy(options, 3), &stats);
  ASSERT_TRUE(stats.clustered_normals);
  Result<Primitive> decoded = decodeMeshStream(stream.data(), stream.size());
  ASSERT_TRUE(decoded.ok());
  const Primitive& d = decoded.value();
  EXPECT_EQ(d.vertexCount(), 24u);  // 6 faces x 4 corners
  // Every corner shows its triangle's face (the stream reorders triangles: compare with the
  // decoded faces).
  const std::vector<Vec3> faces = faceNormals(d);
  for (size_t c = 0; c < d.indices.size(); ++c) {
    EXPECT_LT(angleBetween(faces[c / 3], cornerNormal(d, c)), 1e-6) << "corner " << c;
  }
}

TEST(ClusteredNormals, AuthorNormalsThatNoMethodMakesAreSent) {
  Primitive p = cappedCylinder(0.05f, 1.f, 24);
  // Normals tilted 20 degrees off every face: neither the pipeline's method nor Flat makes them.
  p.normals.clear();
  for (size_t v = 0; v < p.vertexCount(); ++v) p.normals.insert(p.normals.end(), {0.342f, 0.f, 0.940f});
  MeshStreamStats stats;
  const std::vector<uint8_t> stream = encodeMeshStream(p, madeBy(method(NormalMethod::KMeans), 3), &stats);
  EXPECT_FALSE(stats.clustered_normals);
  Result<Primitive> decoded = decodeMeshStream(stream.data(), stream.size());
  ASSERT_TRUE(decoded.ok());
  EXPECT_NEAR(decoded.value().normals[2], 0.940f, 0.01f);
}

TEST(ClusteredNormals, WithoutTheOptionTheStreamIsAsBefore) {
  const NormalOptions options = method(NormalMethod::KMeans);
  const Primitive made = pipelineNormals(cappedCylinder(0.05f, 1.f, 24), options);
  MeshStreamStats stats;
  encodeMeshStream(made, MeshStreamOptions{}, &stats);
  EXPECT_FALSE(stats.clustered_normals);
}

TEST(ClusteredNormals, StreamsAreSmallerThanWithSentNormals) {
  const NormalOptions options = method(NormalMethod::KMeans);
  const Primitive made = pipelineNormals(cappedCylinder(0.05f, 1.f, 48, 0.02f), options);
  MeshStreamOptions plain;
  plain.regenerate_normals = false;
  const size_t sent = encodeMeshStream(made, plain).size();
  const size_t clustered = encodeMeshStream(made, madeBy(options, 3)).size();
  EXPECT_LT(clustered * 2, sent) << clustered << " vs " << sent;
}

TEST(ClusteredNormals, EveryTruncationFailsCleanly) {
  const NormalOptions options = method(NormalMethod::KMeans);
  const Primitive made = pipelineNormals(cappedCylinder(0.05f, 1.f, 12), options);
  for (int version : {2, 3, 4, 6}) {
    MeshStreamStats stats;
    const std::vector<uint8_t> stream = encodeMeshStream(made, madeBy(options, version), &stats);
    ASSERT_TRUE(stats.clustered_normals);
    ASSERT_EQ(stats.version, version);
    for (size_t n = 0; n < stream.size(); ++n) {
      EXPECT_FALSE(decodeMeshStream(stream.data(), n).ok()) << "version " << version << " length " << n;
    }
  }
}

TEST(ClusteredNormals, HostileParametersAreRejectedWithAMessage) {
  const NormalOptions options = method(NormalMethod::KMeans);
  const Primitive made = pipelineNormals(cappedCylinder(0.05f, 1.f, 12), options);
  const std::vector<uint8_t> stream = encodeMeshStream(made, madeBy(options, 3));
  ASSERT_EQ(stream[4], 3);
  ASSERT_EQ(stream[5] & ~128, 32);  // flag 7 (position predictor modes) may come with it
  auto decodeWith = [&](size_t offset, std::vector<uint8_t> bytes) {
    std::vector<uint8_t> bad = stream;
    std::copy(bytes.begin(), bytes.end(), bad.begin() + long(offset));
    Result<Primitive> r = decodeMeshStream(bad.data(), bad.size());
    return r.ok() ? std::string("ok") : r.error();
  };
  EXPECT_EQ(decodeWith(kClusteredParamsOffset, {3}), "mesh stream: unknown normal regeneration method");
  EXPECT_EQ(decodeWith(kClusteredParamsOffset + 1, {65}), "mesh stream: more than 64 k-means iterations");
  EXPECT_EQ(decodeWith(kClusteredParamsOffset + 2, {0, 0, 0, 0, 0, 0, 0xF8, 0x7F}), "mesh stream: cos beta outside [-1, 1]");
  EXPECT_EQ(decodeWith(kClusteredParamsOffset + 2, {0, 0, 0, 0, 0, 0, 0x00, 0x40}), "mesh stream: cos beta outside [-1, 1]");
  // With sent normals or the crease flag besides.
  EXPECT_EQ(decodeWith(5, {32 | 1}), "mesh stream: clustered normals with other attributes");
  EXPECT_EQ(decodeWith(5, {32 | 8}), "mesh stream: clustered normals with other attributes");
  EXPECT_EQ(decodeWith(kClusteredParamsOffset, {0}), "ok");
}

// Offset of the clustered-normals field in a version 6 stream without the crease flag: after
// magic, version, flags, codec, V, the bits bytes and the decimal grid (varints).
size_t clusteredOffsetV6(const std::vector<uint8_t>& s) {
  size_t pos = 7;
  auto skipVarint = [&]() {
    while (s[pos] & 0x80) ++pos;
    ++pos;
  };
  skipVarint();  // V
  const size_t bits_at = pos;
  pos += 3;
  for (size_t a = 0; a < 3; ++a) {
    const int bits = s[bits_at + a] & 0x1f;
    const bool centred = s[bits_at + a] & 0x80;
    for (int k = centred ? 1 : 0; k < (bits ? 3 : 1); ++k) skipVarint();
  }
  return pos;
}

TEST(ClusteredNormals, Version6SendsThePipelinesParametersAsAPresetByte) {
  // The pipeline's default (k-means, 32 iterations, 60 degrees) and its flat method (a faceted
  // box) are one byte each; other parameters keep version 5's ten bytes.
  struct Case {
    NormalOptions options;
    Primitive shape;
    uint8_t code;
  };
  const Case cases[] = {{method(NormalMethod::KMeans), cappedCylinder(0.05f, 1.f, 12), 3},
                        {method(NormalMethod::Flat), box(1, 2, 3), 4},
                        {method(NormalMethod::KMeans, 20.0), cappedCylinder(0.05f, 1.f, 12), 0}};
  for (const Case& c : cases) {
    const Primitive made = pipelineNormals(c.shape, c.options);
    MeshStreamStats s6, s5;
    const std::vector<uint8_t> v6 = encodeMeshStream(made, madeBy(c.options, 6), &s6);
    const std::vector<uint8_t> v5 = encodeMeshStream(made, madeBy(c.options, 5), &s5);
    ASSERT_TRUE(s6.clustered_normals && s5.clustered_normals);
    ASSERT_EQ(s6.version, 6);
    ASSERT_EQ(v6[5] & 32, 32);
    const size_t at = clusteredOffsetV6(v6);
    EXPECT_EQ(v6[at], c.code);
    Result<Primitive> d6 = decodeMeshStream(v6.data(), v6.size()), d5 = decodeMeshStream(v5.data(), v5.size());
    ASSERT_TRUE(d6.ok()) << d6.error();
    ASSERT_TRUE(d5.ok()) << d5.error();
    EXPECT_EQ(d6.value().normals, d5.value().normals);
    EXPECT_EQ(d6.value().positions, d5.value().positions);
    if (c.code == 3) {
      auto withCode = [&](uint8_t code) {
        std::vector<uint8_t> bad = v6;
        bad[at] = code;
        Result<Primitive> r = decodeMeshStream(bad.data(), bad.size());
        return r.ok() ? std::string("ok") : r.error();
      };
      EXPECT_EQ(withCode(5), "mesh stream: unknown normal regeneration method");
      EXPECT_EQ(withCode(255), "mesh stream: unknown normal regeneration method");
      EXPECT_EQ(withCode(4), "ok");  // the other preset: the same triangles, other normals
      EXPECT_NE(withCode(0), "ok");  // explicit: nine more bytes than there are
    }
  }
}

TEST(ClusteredNormals, FansTooCostlyToClusterEndInAnErrorAndTheEncoderSendsTheirNormals) {
  // Cones of 64 facets whose apex fans k-means must split into 64 clusters (beta = 0): far more
  // work per corner than the decoder allows.
  Primitive cones;
  for (int k = 0; k < 16; ++k) {
    const uint32_t base = uint32_t(cones.vertexCount());
    cones.positions.insert(cones.positions.end(), {0.2f, float(k), 0.f});  // apex
    for (int s = 0; s < 64; ++s) {
      const float a = float(2 * M_PI * s / 64);
      cones.positions.insert(cones.positions.end(), {0.f, float(k) + 0.05f * std::cos(a), 0.05f * std::sin(a)});
    }
    for (uint32_t s = 0; s < 64; ++s) cones.indices.insert(cones.indices.end(), {base + 1 + s, base + 1 + (s + 1) % 64, base});
  }
  NormalOptions wide = method(NormalMethod::KMeans, 60.0);
  const Primitive made = pipelineNormals(cones, wide);
  const std::vector<uint8_t> cheap = encodeMeshStream(made, madeBy(wide, 3));
  ASSERT_EQ(cheap[5] & ~128, 32);  // flag 7 (position predictor modes) may come with it
  ASSERT_TRUE(decodeMeshStream(cheap.data(), cheap.size()).ok());
  // The same stream asking for beta = 0 (cos 1): the decoder refuses.
  std::vector<uint8_t> costly = cheap;
  const double one = 1.0;
  std::memcpy(&costly[kClusteredParamsOffset + 2], &one, 8);
  Result<Primitive> r = decodeMeshStream(costly.data(), costly.size());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("regenerating its normals would take more than"), std::string::npos) << r.error();
  // An encoder asked for such normals sends them instead.
  NormalOptions narrow = method(NormalMethod::KMeans, 0.0);
  const Primitive made_narrow = pipelineNormals(cones, narrow);
  MeshStreamStats stats;
  const std::vector<uint8_t> sent = encodeMeshStream(made_narrow, madeBy(narrow, 3), &stats);
  EXPECT_FALSE(stats.clustered_normals);
  EXPECT_TRUE(decodeMeshStream(sent.data(), sent.size()).ok());
}

TEST(ClusteredNormals, FallbackAccessorsCarryTheNormalsADecoderMakes) {
  const NormalOptions options = method(NormalMethod::KMeans);
  Model model;
  Mesh mesh;
  mesh.primitives.push_back(pipelineNormals(cappedCylinder(0.05f, 1.f, 32, 0.03f), options));
  model.meshes.push_back(mesh);
  Component c;
  c.mesh = 0;
  c.name = "pipe";
  model.components.push_back(c);
  Result<GltfDocument> built = buildGltfDocument(model, WriteOptions{}, GltfWriteHooks{}, "", false);
  ASSERT_TRUE(built.ok()) << built.error();
  GltfDocument doc = built.take();
  MepackEncodeOptions encode;
  encode.fallback = true;
  encode.mesh.made_normals = options;
  MepackEncodeStats stats;
  Status encoded = encodeMepack(doc, encode, &stats);
  ASSERT_TRUE(encoded.ok()) << encoded.message();
  EXPECT_EQ(stats.regenerated_normal_primitives, 1u);
  // What a decoder that knows the extension shows.
  GltfDocument decoded = doc;
  ASSERT_TRUE(decodeMepack(decoded).ok());
  const nlohmann::json& a = doc.json["meshes"][0]["primitives"][0]["attributes"];
  const nlohmann::json& b = decoded.json["meshes"][0]["primitives"][0]["attributes"];
  ASSERT_TRUE(a.contains("NORMAL"));
  const AccessorData fallback_normals = readAccessor(doc, a["NORMAL"]).take();
  const AccessorData decoded_normals = readAccessor(decoded, b["NORMAL"]).take();
  EXPECT_EQ(fallback_normals.values, decoded_normals.values);
  // And it is the clustering of the decoded positions, not the pipeline's normals before
  // quantisation (those differ in the last bits).
  const AccessorData positions = readAccessor(decoded, b["POSITION"]).take();
  const AccessorData indices = readAccessor(decoded, decoded.json["meshes"][0]["primitives"][0]["indices"]).take();
  // Weld the split vertices back (exact positions; per-corner results do not depend on the
  // vertex numbering), cluster, and compare corner by corner.
  std::map<std::array<float, 3>, uint32_t> ids;
  std::vector<float> welded;
  std::vector<uint32_t> idx;
  for (double i : indices.values) {
    const size_t v = size_t(i);
    const std::array<float, 3> key = {float(positions.values[v * 3]), float(positions.values[v * 3 + 1]),
                                      float(positions.values[v * 3 + 2])};
    auto [it, inserted] = ids.emplace(key, uint32_t(ids.size()));
    if (inserted) welded.insert(welded.end(), key.begin(), key.end());
    idx.push_back(it->second);
  }
  ClusteredNormalsParams params;
  params.cos_beta = std::cos(60 * kDeg);
  Result<Primitive> again = regenerateClusteredNormals(welded, idx, params);
  ASSERT_TRUE(again.ok());
  const Primitive& g = again.value();
  size_t differing = 0;
  for (size_t c = 0; c < idx.size(); ++c) {
    const size_t v = size_t(indices.values[c]);
    for (int k = 0; k < 3; ++k) {
      if (float(fallback_normals.values[v * 3 + size_t(k)]) != g.normals[size_t(g.indices[c]) * 3 + size_t(k)]) ++differing;
    }
  }
  EXPECT_EQ(differing, 0u);
}

// The decoder's regeneration done the plain way: every fan built and clustered by clusterFanCos
// (the decoder's shortcuts, startFan in formats/mesh_stream_codec_clustered_normals.cpp, skip
// that for fans of one cluster and hand k-means its directions). Normals and work must match.
struct PlainRegeneration {
  std::vector<float> normals;  // per corner
  uint64_t work = 0;
};
PlainRegeneration plainRegeneration(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                    const ClusteredNormalsParams& params) {
  std::vector<double> unit, angle;
  streamFacesAndCornerAngles(positions, indices, unit, angle);
  const size_t vertex_count = positions.size() / 3;
  std::vector<std::vector<uint32_t>> fans(vertex_count);
  for (size_t c = 0; c < indices.size(); ++c) {
    const size_t t = c / 3;
    if (unit[t * 3] != 0 || unit[t * 3 + 1] != 0 || unit[t * 3 + 2] != 0) fans[indices[c]].push_back(uint32_t(c));
  }
  const NormalMethod m = params.method == StreamNormalMethod::KMeans    ? NormalMethod::KMeans
                         : params.method == StreamNormalMethod::Crease  ? NormalMethod::Crease
                                                                        : NormalMethod::OnePass;
  PlainRegeneration out;
  out.normals.assign(indices.size() * 3, 0.f);
  std::vector<Vec3> main(vertex_count, Vec3{0, 0, 1});
  std::vector<char> covered(indices.size(), 0);
  FanClusterStats stats;
  for (size_t v = 0; v < vertex_count; ++v) {
    if (fans[v].empty()) continue;
    Fan fan;
    for (uint32_t c : fans[v]) {
      const size_t t = c / 3, k = c % 3;
      fan.normals.push_back({unit[t * 3], unit[t * 3 + 1], unit[t * 3 + 2]});
      fan.weights.push_back(std::max(angle[c], 1e-12));
      fan.others.push_back({indices[t * 3 + (k + 1) % 3], indices[t * 3 + (k + 2) % 3]});
    }
    std::vector<int> labels;
    const int count = clusterFanCos(m, fan, params.cos_beta, params.max_iterations, labels, stats);
    std::vector<Vec3> normals;
    const int heaviest = fanClusterNormals(fan, labels, count, normals);
    main[v] = normals[size_t(heaviest)];
    for (size_t i = 0; i < fans[v].size(); ++i) {
      for (int a = 0; a < 3; ++a) out.normals[fans[v][i] * 3 + size_t(a)] = float(normals[size_t(labels[i])][size_t(a)]);
      covered[fans[v][i]] = 1;
    }
  }
  for (size_t c = 0; c < indices.size(); ++c) {
    if (covered[c]) continue;
    for (int a = 0; a < 3; ++a) out.normals[c * 3 + size_t(a)] = float(main[indices[c]][size_t(a)]);
  }
  out.work = stats.work;
  return out;
}

TEST(ClusteredNormals, TheDecodersShortcutsGiveThePlainClusteringsNormalsAndWork) {
  std::mt19937 rng(5);
  std::vector<Primitive> shapes = {cappedCylinder(0.05f, 1.f, 24), cappedCylinder(0.1f, 0.5f, 40, 0.05f),
                                   sphere(0.3f, 12, 20), box(1, 2, 3), cone(0.1f, 0.5f, 100, 0.f),
                                   cone(0.1f, 0.3f, 300, 0.1f)};
  // A bumpy grid: fans of one direction (flat cells), of several within beta and beyond it.
  Primitive grid;
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 12; ++x) {
      const float z = (x % 4 == 0 || y % 5 == 0) ? 0.f : float(rng() % 5) * 0.03f;
      grid.positions.insert(grid.positions.end(), {float(x) * 0.1f, float(y) * 0.1f, z});
    }
  }
  for (uint32_t y = 0; y + 1 < 12; ++y) {
    for (uint32_t x = 0; x + 1 < 12; ++x) {
      const uint32_t a = y * 12 + x;
      grid.indices.insert(grid.indices.end(), {a, a + 1, a + 13, a, a + 13, a + 12});
    }
  }
  grid.indices.insert(grid.indices.end(), {0, 0, 1});  // a degenerate triangle
  shapes.push_back(grid);
  size_t compared = 0;
  for (const Primitive& shape : shapes) {
    for (StreamNormalMethod m : {StreamNormalMethod::KMeans, StreamNormalMethod::OnePass, StreamNormalMethod::Crease}) {
      for (double cos_beta : {0.5, 0.94, 0.9999, 1.0, -1.0}) {
        for (int iterations : {0, 1, 2, 32}) {
          ClusteredNormalsParams params;
          params.method = m;
          params.cos_beta = cos_beta;
          params.max_iterations = iterations;
          uint64_t work = 0;
          Result<Primitive> r = regenerateClusteredNormals(shape.positions, shape.indices, params, &work);
          const PlainRegeneration plain = plainRegeneration(shape.positions, shape.indices, params);
          if (!r.ok()) {  // too costly: so must the plain way be
            EXPECT_GT(plain.work, kClusterWorkBase + kClusterWorkPerCorner * shape.indices.size()) << r.error();
            continue;
          }
          EXPECT_EQ(work, plain.work) << int(m) << " " << cos_beta << " " << iterations;
          const Primitive& p = r.value();
          ASSERT_EQ(p.indices.size(), shape.indices.size());
          for (size_t c = 0; c < p.indices.size(); ++c) {
            for (int a = 0; a < 3; ++a) {
              ASSERT_EQ(p.normals[size_t(p.indices[c]) * 3 + size_t(a)], plain.normals[c * 3 + size_t(a)])
                  << int(m) << " " << cos_beta << " " << iterations << " corner " << c;
            }
          }
          ++compared;
        }
      }
    }
  }
  EXPECT_GE(compared, shapes.size() * 3 * 5 * 4 * 3 / 4);
}

TEST(ClusteredNormals, JavaScriptDecoderEqualsTheCppDecoder) {
  if (test::runCommand("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  std::mt19937 rng(11);
  std::vector<std::vector<uint8_t>> streams;
  std::vector<Primitive> shapes = {cappedCylinder(0.05f, 1.f, 24), cappedCylinder(0.1f, 0.5f, 40, 0.05f),
                                   sphere(0.3f, 12, 20), box(1, 2, 3), cone(0.1f, 0.5f, 100, 0.f),
                                   cone(0.1f, 0.3f, 300, 0.1f)};
  // A soup with random triangles, repeated and degenerate ones.
  Primitive soup;
  for (int v = 0; v < 60; ++v) {
    soup.positions.insert(soup.positions.end(), {float(rng() % 100) / 50.f, float(rng() % 100) / 50.f, float(rng() % 7) / 5.f});
  }
  for (int t = 0; t < 150; ++t) {
    uint32_t a = rng() % 60, b = rng() % 60, c = rng() % 60;
    if (t % 17 == 0) c = a;
    soup.indices.insert(soup.indices.end(), {a, b, c});
  }
  shapes.push_back(soup);
  size_t clustered = 0;
  for (const Primitive& shape : shapes) {
    for (NormalMethod m : {NormalMethod::KMeans, NormalMethod::OnePass, NormalMethod::Crease}) {
      for (double degrees : {20.0, 60.0}) {
        NormalOptions options = method(m, degrees);
        const Primitive made = pipelineNormals(shape, options);
        for (int version : {2, 3, 4, 6}) {
          MeshStreamStats stats;
          streams.push_back(encodeMeshStream(made, madeBy(options, version), &stats));
          if (stats.clustered_normals) ++clustered;
        }
      }
    }
  }
  EXPECT_GE(clustered, streams.size() * 3 / 4);
  const size_t clean = streams.size();
  for (size_t i = 0; i < clean; ++i) {
    for (int trial = 0; trial < 8; ++trial) {
      std::vector<uint8_t> bad = streams[i];
      const size_t header = std::min<size_t>(36, bad.size() - 1);
      for (int k = 0; k < 2; ++k) bad[header + rng() % (bad.size() - header)] = uint8_t(rng());
      streams.push_back(bad);
    }
  }
  test::TempDir dir;
  for (size_t i = 0; i < streams.size(); ++i) {
    std::FILE* f = std::fopen(dir.file("s" + std::to_string(i) + ".bin").c_str(), "wb");
    ASSERT_TRUE(f);
    std::fwrite(streams[i].data(), 1, streams[i].size(), f);
    std::fclose(f);
  }
  const std::string command = "node '" + test::sourceDir() + "/formats/js/tests/mesh_streams.mjs' '" + dir.path() + "'";
  ASSERT_EQ(test::runCommand(command), 0) << command;
  size_t decoded = 0;
  for (size_t i = 0; i < streams.size(); ++i) {
    const std::string cpp = test::cppDecoded(streams[i]);
    const std::string js = test::readText(dir.file("s" + std::to_string(i) + ".bin.js.out"), "(missing)");
    const bool cpp_error = cpp.rfind("error: ", 0) == 0, js_error = js.rfind("error: ", 0) == 0;
    ASSERT_EQ(cpp_error, js_error) << "stream " << i << ": C++ " << cpp.substr(0, 120) << " / JS " << js.substr(0, 120);
    if (!cpp_error) {
      ++decoded;
      ASSERT_TRUE(cpp == js) << "stream " << i << " decodes differently";
    }
  }
  EXPECT_GE(decoded, clean);
}

}  // namespace mepack
