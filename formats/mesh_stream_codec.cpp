#include "formats/mesh_stream_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <unordered_map>

#include <meshoptimizer.h>

#include "formats/byte_io.h"
#include "formats/mesh_stream_codec_connectivity.h"
#include "formats/mesh_stream_codec_entropy.h"
#include "formats/mesh_stream_codec_normals.h"
#include "formats/mesh_stream_codec_positions.h"

namespace mepack {
namespace {

constexpr char kMagic[4] = {'M', 'P', 'K', 'M'};
constexpr uint8_t kHasNormals = 1, kHasUvs = 2, kHasColors = 4, kRegenerateNormals = 8;
// Version 3: the normal codes are residuals against predictNormalCodes (octahedral codecs only).
constexpr uint8_t kPredictNormals = 16;
// Version 3: some vertices copy an earlier vertex's position (formats/mesh_stream_codec_positions.h).
constexpr uint8_t kPositionCopies = 64;
// A repeated position is copied unless its residuals are all 0 (measured on 2CylinderEngine,
// Duplex, hvac and AC11: thresholds of 4, 12 and 18 bits gave larger blocks, docs/codecs.md).
constexpr int kMinCopyBits = 1;
constexpr int kMaxPositionBits = 24;

uint32_t zigzagWrap(uint32_t value, uint32_t previous, int bits) {
  // Delta modulo 2^bits, read as a signed bits-wide number, zigzagged into bits bits.
  uint32_t mask = bits >= 32 ? ~0u : (1u << bits) - 1;
  uint32_t d = (value - previous) & mask;
  if (bits == 0) return 0;
  uint32_t half = 1u << (bits - 1);
  int64_t s = d >= half ? int64_t(d) - (int64_t(1) << bits) : int64_t(d);
  return uint32_t(s >= 0 ? uint64_t(s) * 2 : uint64_t(-s) * 2 - 1) & mask;
}

uint32_t unzigzagWrap(uint32_t code, uint32_t previous, int bits) {
  uint32_t mask = bits >= 32 ? ~0u : (1u << bits) - 1;
  if (bits == 0) return 0;
  int64_t s = (code & 1) ? -int64_t((code + 1) >> 1) : int64_t(code >> 1);
  return uint32_t(int64_t(previous) + s) & mask;
}

int planesFor(int bits) { return (bits + 7) / 8; }

// Writes values (each < 2^bits) delta-coded along the array as byte planes, low byte first.
void writeDeltaPlanes(ByteWriter& w, const std::vector<uint32_t>& values, int bits) {
  std::vector<uint32_t> codes(values.size());
  uint32_t prev = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    codes[i] = zigzagWrap(values[i], prev, bits);
    prev = values[i];
  }
  for (int p = 0; p < planesFor(bits); ++p) {
    for (uint32_t c : codes) w.u8(uint8_t(c >> (8 * p)));
  }
}

bool readDeltaPlanes(ByteReader& r, size_t count, int bits, std::vector<uint32_t>& values) {
  values.assign(count, 0);
  for (int p = 0; p < planesFor(bits); ++p) {
    const uint8_t* plane = r.take(count);
    if (!plane) return false;
    for (size_t i = 0; i < count; ++i) values[i] |= uint32_t(plane[i]) << (8 * p);
  }
  uint32_t prev = 0;
  for (size_t i = 0; i < count; ++i) {
    values[i] = unzigzagWrap(values[i], prev, bits);
    prev = values[i];
  }
  return true;
}

// Raw float channel as four byte planes (lossless).
void writeFloatPlanes(ByteWriter& w, const float* data, size_t count, size_t stride, size_t channel) {
  for (int p = 0; p < 4; ++p) {
    for (size_t i = 0; i < count; ++i) {
      uint32_t bits;
      std::memcpy(&bits, &data[i * stride + channel], 4);
      w.u8(uint8_t(bits >> (8 * p)));
    }
  }
}

bool readFloatPlanes(ByteReader& r, size_t count, size_t stride, size_t channel, std::vector<float>& out) {
  std::vector<uint32_t> bits(count, 0);
  for (int p = 0; p < 4; ++p) {
    const uint8_t* plane = r.take(count);
    if (!plane) return false;
    for (size_t i = 0; i < count; ++i) bits[i] |= uint32_t(plane[i]) << (8 * p);
  }
  for (size_t i = 0; i < count; ++i) std::memcpy(&out[i * stride + channel], &bits[i], 4);
  return true;
}

bool readPlanes(ByteReader& r, size_t count, int bits, std::vector<uint32_t>& codes);

// The position quantization of the header, alike in stream versions 1 and 2: bits per axis, a
// padding byte, the lower bounds and the steps. The caller checks r.failed() afterwards.
Status readPositionQuantization(ByteReader& r, int bits[3], float lo[3], float step[3]) {
  for (int a = 0; a < 3; ++a) {
    bits[a] = r.u8();
    if (bits[a] > kMaxPositionBits) return Status::error("mesh stream: position bits above 24");
  }
  r.u8();
  for (int a = 0; a < 3; ++a) lo[a] = r.f32();
  for (int a = 0; a < 3; ++a) step[a] = r.f32();
  return {};
}

// The attributes after the positions (normals, uvs, colours), laid out alike in stream versions
// 1 and 2. `normal_codec` is null when the stream has no normals.
Status readVertexAttributes(ByteReader& r, size_t vertex_count, const NormalCodec* normal_codec, bool has_uvs,
                            bool has_colors, Primitive& prim, bool predicted_normals = false) {
  if (normal_codec) {
    int nb = normalCodecBits(*normal_codec);
    std::vector<uint32_t> us, vs;
    if (predicted_normals) {
      // Version 3: residuals against the prediction from the decoded triangles.
      std::vector<uint32_t> pu, pv;
      if (r.remaining() < 2 * vertex_count * size_t(planesFor(nb))) return Status::error("mesh stream: truncated normals");
      predictNormalCodes(prim.positions, prim.indices, nb, pu, pv);
      if (!readPlanes(r, vertex_count, nb, us) || !readPlanes(r, vertex_count, nb, vs)) {
        return Status::error("mesh stream: truncated normals");
      }
      for (size_t v = 0; v < vertex_count; ++v) {
        us[v] = unzigzagWrap(us[v], pu[v], nb);
        vs[v] = unzigzagWrap(vs[v], pv[v], nb);
      }
    } else if (!readDeltaPlanes(r, vertex_count, nb, us) || !readDeltaPlanes(r, vertex_count, nb, vs)) {
      return Status::error("mesh stream: truncated normals");
    }
    prim.normals.resize(vertex_count * 3);
    for (size_t v = 0; v < vertex_count; ++v) decodeNormal(*normal_codec, us[v], vs[v], &prim.normals[v * 3]);
  }
  if (has_uvs) {
    prim.uvs.resize(vertex_count * 2);
    for (size_t c = 0; c < 2; ++c) {
      if (!readFloatPlanes(r, vertex_count, 2, c, prim.uvs)) return Status::error("mesh stream: truncated uvs");
    }
  }
  if (has_colors) {
    prim.colors.resize(vertex_count * 4);
    for (size_t c = 0; c < 4; ++c) {
      if (!readFloatPlanes(r, vertex_count, 4, c, prim.colors)) return Status::error("mesh stream: truncated colors");
    }
  }
  return {};
}

int bitsForExtent(double extent, double axis_tolerance) {
  if (!(extent > 0)) return 0;
  if (!(axis_tolerance > 0)) return kMaxPositionBits;
  double levels = extent / (2 * axis_tolerance) + 1;
  int bits = int(std::ceil(std::log2(levels)));
  return std::max(1, std::min(kMaxPositionBits, bits));
}

// Version 1 (session 1 files): positions delta-coded along the vertex order, indices last.
Result<Primitive> decodeMeshStreamV1(ByteReader& r) {
  uint8_t flags = r.u8();
  uint8_t codec = r.u8();
  r.u8();
  uint32_t vertex_count = r.u32();
  uint32_t index_count = r.u32();
  if (r.failed()) return Status::error("mesh stream: truncated header");
  if (flags & ~uint8_t(kHasNormals | kHasUvs | kHasColors)) return Status::error("mesh stream: unknown flags");
  if (codec > uint8_t(NormalCodec::Oct12)) return Status::error("mesh stream: unknown normal codec");
  if (index_count % 3) return Status::error("mesh stream: index count is not a multiple of 3");
  int bits[3];
  float lo[3], step[3];
  if (Status st = readPositionQuantization(r, bits, lo, step); !st.ok()) return st;
  if (r.failed()) return Status::error("mesh stream: truncated header");

  // Every vertex costs at least one byte per plane; check the whole vertex block fits before
  // allocating anything proportional to vertex_count.
  const bool has_normals = flags & kHasNormals, has_uvs = flags & kHasUvs, has_colors = flags & kHasColors;
  const NormalCodec normal_codec = NormalCodec(codec);
  uint64_t planes = uint64_t(planesFor(bits[0]) + planesFor(bits[1]) + planesFor(bits[2]));
  if (has_normals) planes += 2 * uint64_t(planesFor(normalCodecBits(normal_codec)));
  if (has_uvs) planes += 8;
  if (has_colors) planes += 16;
  if (uint64_t(vertex_count) * planes + 4 > r.remaining()) {
    return Status::error("mesh stream: " + std::to_string(vertex_count) + " vertices do not fit in the stream");
  }
  // A varint index takes at least one byte.
  if (uint64_t(index_count) > r.remaining()) return Status::error("mesh stream: index count past the end");
  // With zero-bit positions a vertex costs no stream bytes: bound the count by the indices (every
  // vertex an encoder keeps is referenced), so memory stays proportional to the input.
  if (planes == 0 && vertex_count > index_count) return Status::error("mesh stream: more vertices than indices");

  Primitive prim;
  prim.positions.resize(size_t(vertex_count) * 3);
  std::vector<uint32_t> values;
  for (int a = 0; a < 3; ++a) {
    if (!readDeltaPlanes(r, vertex_count, bits[a], values)) return Status::error("mesh stream: truncated positions");
    for (size_t v = 0; v < vertex_count; ++v) {
      prim.positions[v * 3 + a] = float(double(lo[a]) + double(values[v]) * double(step[a]));
    }
  }
  if (Status st = readVertexAttributes(r, vertex_count, has_normals ? &normal_codec : nullptr, has_uvs, has_colors, prim);
      !st.ok()) {
    return st;
  }
  uint32_t index_bytes = r.u32();
  if (r.failed() || index_bytes != r.remaining()) return Status::error("mesh stream: index block length mismatch");
  if (index_count > index_bytes) return Status::error("mesh stream: index count past the end");
  prim.indices.resize(index_count);
  uint64_t next = 0;
  for (uint32_t i = 0; i < index_count; ++i) {
    uint64_t code = r.varint();
    if (r.failed()) return Status::error("mesh stream: truncated or overlong index code");
    if ((code >> 1) > (uint64_t(1) << 33)) return Status::error("mesh stream: index out of range");
    int64_t s = (code & 1) ? -int64_t((code >> 1) + 1) : int64_t(code >> 1);
    int64_t idx = int64_t(next) - s;
    if (idx < 0 || idx >= int64_t(vertex_count)) return Status::error("mesh stream: index out of range");
    prim.indices[i] = uint32_t(idx);
    next = std::max<uint64_t>(next, uint64_t(idx) + 1);
  }
  if (r.remaining() != 0) return Status::error("mesh stream: trailing bytes after indices");
  return prim;
}

// Visits the vertices of an indexed triangle list in decoding order (version 2): triangles in
// order, each corner whose vertex is not yet visited, then never-referenced vertices in index
// order. For each it reports the predictor: kind 0 nothing (predict 0), kind 1 vertex a,
// kind 2 the parallelogram a + b - c (c the far vertex of an earlier triangle on edge a-b).
constexpr uint32_t kMaxV2Vertices = uint32_t(1) << 26;

template <class Visit>
void traversePrediction(const std::vector<uint32_t>& indices, size_t vertex_count, Visit&& visit) {
  std::vector<uint8_t> seen(vertex_count, 0);
  std::unordered_map<uint64_t, uint32_t> far;  // edge (min, max) -> third vertex of its first triangle
  far.reserve(indices.size());
  auto key = [](uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; };
  bool have_last = false;
  uint32_t last = 0;
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = indices[t + k];
      if (seen[v]) continue;
      const uint32_t a = indices[t + (k + 1) % 3], b = indices[t + (k + 2) % 3];
      auto it = seen[a] && seen[b] ? far.find(key(a, b)) : far.end();
      if (it != far.end()) visit(v, 2, a, b, it->second);
      else if (seen[a]) visit(v, 1, a, 0, 0);
      else if (seen[b]) visit(v, 1, b, 0, 0);
      else if (have_last) visit(v, 1, last, 0, 0);
      else visit(v, 0, 0, 0, 0);
      seen[v] = 1;
      have_last = true;
      last = v;
    }
    for (int k = 0; k < 3; ++k) {
      far.emplace(key(indices[t + k], indices[t + (k + 1) % 3]), indices[t + (k + 2) % 3]);
    }
  }
  for (uint32_t v = 0; v < vertex_count; ++v) {
    if (seen[v]) continue;
    if (have_last) visit(v, 1, last, 0, 0);
    else visit(v, 0, 0, 0, 0);
    have_last = true;
    last = v;
  }
}

uint32_t predictAxis(const std::vector<uint32_t>& q, int kind, uint32_t a, uint32_t b, uint32_t c, int bits) {
  if (kind == 0) return 0;
  if (kind == 1) return q[a];
  int64_t p = int64_t(q[a]) + int64_t(q[b]) - int64_t(q[c]);
  int64_t top = bits ? (int64_t(1) << bits) - 1 : 0;
  return uint32_t(std::max<int64_t>(0, std::min(top, p)));
}

void writePlanes(ByteWriter& w, const std::vector<uint32_t>& codes, int bits) {
  for (int p = 0; p < planesFor(bits); ++p) {
    for (uint32_t c : codes) w.u8(uint8_t(c >> (8 * p)));
  }
}

bool readPlanes(ByteReader& r, size_t count, int bits, std::vector<uint32_t>& codes) {
  codes.assign(count, 0);
  for (int p = 0; p < planesFor(bits); ++p) {
    const uint8_t* plane = r.take(count);
    if (!plane) return false;
    for (size_t i = 0; i < count; ++i) codes[i] |= uint32_t(plane[i]) << (8 * p);
  }
  return true;
}

// The most corners any position has (the regeneration's valence bound applies to it).
uint32_t maxValence(const std::vector<uint32_t>& indices, size_t vertex_count) {
  std::vector<uint32_t> count(vertex_count + 1, 0);
  for (uint32_t v : indices) ++count[v];
  return *std::max_element(count.begin(), count.end());
}

// Primitives up to this many triangles try every crease angle when those the input allows fail.
constexpr size_t kTryAllCreasesUpToTriangles = 2048;
// Crease angles tried, widest first, for regenerated normals (cosines as stored in the stream).
const float kCreaseCandidates[] = {0.5f /* 60 deg */, 0.70710678f /* 45 */, 0.8660254f /* 30 */,
                                   0.9659258f /* 15 */, 0.99619470f /* 5 */};

bool unitFaceNormal(const float* p0, const float* p1, const float* p2, double n[3]) {
  double ax = double(p1[0]) - p0[0], ay = double(p1[1]) - p0[1], az = double(p1[2]) - p0[2];
  double bx = double(p2[0]) - p0[0], by = double(p2[1]) - p0[1], bz = double(p2[2]) - p0[2];
  n[0] = ay * bz - az * by;
  n[1] = az * bx - ax * bz;
  n[2] = ax * by - ay * bx;
  double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(l > 0)) return false;
  for (int a = 0; a < 3; ++a) n[a] /= l;
  return true;
}

double angleBetween(const double a[3], const double b[3]) {
  return std::acos(std::max(-1.0, std::min(1.0, a[0] * b[0] + a[1] * b[1] + a[2] * b[2])));
}

// The crease angles worth trying, widest first, read off the input instead of trying all five
// (each try regenerates every normal): two corners at one welded position whose input normals
// agree (within 0.5 degrees) smooth across their faces, so the crease must be wider than the
// angle between those faces; two whose normals differ by more than twice the tolerance plus
// 2 degrees sit on a crease, so it must be narrower. Only triangles that quantisation turned
// by less than a degree count (a sliver's face says nothing). Candidates outside the interval
// would fail the check; an empty interval means the normals are sent.
std::vector<float> creaseCandidates(const Primitive& input, const std::vector<uint32_t>& welded_indices,
                                    size_t welded_count, const std::vector<double>& faces,
                                    const std::vector<double>& allowance, double tolerance) {
  std::vector<uint32_t> start(welded_count + 1, 0);
  for (uint32_t v : welded_indices) ++start[v + 1];
  for (size_t v = 0; v < welded_count; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> fan(welded_indices.size());
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t c = 0; c < welded_indices.size(); ++c) fan[fill[welded_indices[c]]++] = uint32_t(c);
  }
  const double kSmooth = std::cos(0.5 * M_PI / 180), kHard = std::cos(2 * tolerance + 2 * M_PI / 180);
  const double kTurn = 1.0 * M_PI / 180;
  double cos_max = 2, cos_min = -2;
  auto unitNormal = [&](uint32_t corner, double n[3]) {
    const float* m = &input.normals[size_t(input.indices[corner]) * 3];
    double l = std::sqrt(double(m[0]) * m[0] + double(m[1]) * m[1] + double(m[2]) * m[2]);
    if (!(l > 0)) return false;
    for (int a = 0; a < 3; ++a) n[a] = m[a] / l;
    return true;
  };
  for (size_t v = 0; v < welded_count; ++v) {
    const uint32_t b = start[v], e = start[v + 1];
    if (e - b > 64) continue;  // quadratic in the valence; the check itself still runs
    for (uint32_t i = b; i < e; ++i) {
      const uint32_t ci = fan[i], ti = ci / 3;
      double ni[3];
      if (allowance[ti] < 0 || allowance[ti] - tolerance > kTurn || !unitNormal(ci, ni)) continue;
      for (uint32_t j = i + 1; j < e; ++j) {
        const uint32_t cj = fan[j], tj = cj / 3;
        double nj[3];
        if (tj == ti || allowance[tj] < 0 || allowance[tj] - tolerance > kTurn || !unitNormal(cj, nj)) continue;
        const double sent = ni[0] * nj[0] + ni[1] * nj[1] + ni[2] * nj[2];
        const double face = faces[ti * 3] * faces[tj * 3] + faces[ti * 3 + 1] * faces[tj * 3 + 1] +
                            faces[ti * 3 + 2] * faces[tj * 3 + 2];
        if (sent >= kSmooth) cos_max = std::min(cos_max, face);
        else if (sent <= kHard) cos_min = std::max(cos_min, face);
      }
    }
  }
  std::vector<float> out;
  for (float c : kCreaseCandidates) {
    if (double(c) > cos_min && double(c) <= cos_max) out.push_back(c);
  }
  return out;
}

// ---- version 4: the contents of version 3, entropy-coded (formats/mesh_stream_codec_entropy.h) ----

// Counts in a version-4 header are bounded by the payload they are coded in (a decision costs
// at least a few millionths of a bit, so without a bound a few bytes could declare a billion
// vertices): at most this many plus this many per payload byte. The encoder writes version 3
// for the (never seen) primitives that would exceed it.
constexpr uint64_t kV4CountSlack = 4096;
constexpr uint64_t kV4CountPerByte = 64;

struct V4Models {
  BitTree<4> symbols[11];  // context: the previous symbol (10 before the first)
  BitTree<8> operands, extras;
  NumberModel positions[2][5];  // [parallelogram or not][length class of the neighbouring residuals]
  NumberModel normals[2][5];    // [u or v][length class of the previous u, or of this vertex's u]
  BitTree<8> floats[4];         // [byte plane]
};

struct V4Content {
  uint8_t flags = 0, codec = 0;
  uint32_t vertex_count = 0, index_count = 0;
  int bits[3] = {0, 0, 0};
  float lo[3] = {0, 0, 0}, step[3] = {0, 0, 0};
  float crease_cos = 0;
  const ConnectivityStreams* connectivity = nullptr;
  const std::vector<VertexPredictor>* predictors = nullptr;
  const std::vector<uint32_t>* residual[3] = {nullptr, nullptr, nullptr};
  int normal_bits = 0;  // 0: no normals
  const std::vector<uint32_t>* us = nullptr;
  const std::vector<uint32_t>* vs = nullptr;
  const std::vector<float>* uvs = nullptr;
  const std::vector<float>* colors = nullptr;
};

// Position residuals of vertex v in the order the decoder reads them: the axes with bits, each
// under the length class of the largest earlier residual of this vertex (the first: of the
// previous vertex). `code` reads or writes one residual; returns false to stop.
template <class Code>
bool visitPositionResiduals(const std::vector<VertexPredictor>& predictors, uint32_t vertex_count, const int bits[3],
                            V4Models& m, Code&& code) {
  int previous = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    NumberModel* group = m.positions[predictors[v].kind == 2 ? 0 : 1];
    int largest = 0, context = lengthClass(previous);
    for (int a = 0; a < 3; ++a) {
      if (!bits[a]) continue;
      int n = 0;
      if (!code(group[context], v, a, n)) return false;
      largest = std::max(largest, n);
      context = lengthClass(largest);
    }
    previous = largest;
  }
  return true;
}

template <class Code>
bool visitNormalResiduals(uint32_t vertex_count, V4Models& m, Code&& code) {
  int previous = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    int nu = 0, nv = 0;
    if (!code(m.normals[0][lengthClass(previous)], v, 0, nu)) return false;
    if (!code(m.normals[1][lengthClass(nu)], v, 1, nv)) return false;
    previous = nu;
  }
  return true;
}

std::vector<uint8_t> writeV4(const V4Content& c) {
  auto m = std::make_unique<V4Models>();
  RangeEncoder rc;
  const ConnectivityStreams& cs = *c.connectivity;
  uint32_t previous = 10;
  for (uint8_t s : cs.symbols) {
    m->symbols[previous].encode(rc, s);
    previous = s;
  }
  for (uint8_t b : cs.operands) m->operands.encode(rc, b);
  for (uint8_t b : cs.extras) m->extras.encode(rc, b);
  visitPositionResiduals(*c.predictors, c.vertex_count, c.bits, *m, [&](NumberModel& model, uint32_t v, int a, int& n) {
    const uint32_t value = (*c.residual[a])[v];
    model.encode(rc, value);
    n = bitLength(value);
    return true;
  });
  if (c.normal_bits) {
    visitNormalResiduals(c.vertex_count, *m, [&](NumberModel& model, uint32_t v, int k, int& n) {
      const uint32_t value = (k ? *c.vs : *c.us)[v];
      model.encode(rc, value);
      n = bitLength(value);
      return true;
    });
  }
  for (const std::vector<float>* channel : {c.uvs, c.colors}) {
    if (!channel) continue;
    const size_t stride = channel->size() / std::max<size_t>(1, c.vertex_count);
    for (size_t k = 0; k < stride; ++k) {
      for (int p = 0; p < 4; ++p) {
        for (size_t v = 0; v < c.vertex_count; ++v) {
          uint32_t word;
          std::memcpy(&word, &(*channel)[v * stride + k], 4);
          m->floats[p].encode(rc, (word >> (8 * p)) & 0xFF);
        }
      }
    }
  }
  std::vector<uint8_t> payload = rc.finish();
  const uint64_t limit = kV4CountSlack + kV4CountPerByte * payload.size();
  if (cs.symbols.size() > limit || cs.operands.size() > limit || cs.extras.size() > limit || c.vertex_count > limit) {
    return {};
  }
  ByteWriter w;
  w.raw(kMagic, 4);
  w.u8(4);
  w.u8(c.flags);
  w.u8(c.codec);
  w.varint(c.vertex_count);
  w.varint(c.index_count);
  for (int a = 0; a < 3; ++a) w.u8(uint8_t(c.bits[a]));
  for (int a = 0; a < 3; ++a) w.f32(c.lo[a]);
  for (int a = 0; a < 3; ++a) {
    if (c.bits[a]) w.f32(c.step[a]);
  }
  if (c.flags & kRegenerateNormals) w.f32(c.crease_cos);
  w.varint(cs.symbols.size());
  w.varint(cs.operands.size());
  w.varint(cs.extra_triangles);
  w.varint(cs.extras.size());
  w.varint(payload.size());
  w.raw(payload.data(), payload.size());
  return std::move(w.bytes());
}

Result<Primitive> decodeMeshStreamV4(ByteReader& r) {
  const uint8_t flags = r.u8(), codec = r.u8();
  const uint64_t vertex_count64 = r.varint(), index_count64 = r.varint();
  int bits[3];
  float lo[3], step[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) bits[a] = r.u8();
  for (int a = 0; a < 3; ++a) lo[a] = r.f32();
  for (int a = 0; a < 3; ++a) {
    if (bits[a]) step[a] = r.f32();
  }
  const bool regenerate = flags & kRegenerateNormals;
  const float crease_cos = regenerate ? r.f32() : 0.f;
  const uint64_t symbol_count = r.varint(), operand_bytes = r.varint(), extra_triangles = r.varint(),
                 extra_bytes = r.varint(), payload_bytes = r.varint();
  if (r.failed()) return Status::error("mesh stream: truncated header");
  if (flags & ~uint8_t(kHasNormals | kHasUvs | kHasColors | kRegenerateNormals | kPredictNormals)) {
    return Status::error("mesh stream: unknown flags");
  }
  const bool predicted_normals = flags & kPredictNormals;
  if (predicted_normals && (!(flags & kHasNormals) || codec == uint8_t(NormalCodec::Spherical8))) {
    return Status::error("mesh stream: predicted normals need octahedral normals");
  }
  if (regenerate && (flags & (kHasNormals | kHasUvs | kHasColors))) {
    return Status::error("mesh stream: regenerated normals with other attributes");
  }
  if (codec > uint8_t(NormalCodec::Oct12)) return Status::error("mesh stream: unknown normal codec");
  for (int a = 0; a < 3; ++a) {
    if (bits[a] > kMaxPositionBits) return Status::error("mesh stream: position bits above 24");
  }
  if (!std::isfinite(crease_cos)) return Status::error("mesh stream: crease cosine is not finite");
  if (payload_bytes != r.remaining()) return Status::error("mesh stream: payload length does not match the stream");
  const uint64_t limit = kV4CountSlack + kV4CountPerByte * payload_bytes;
  if (vertex_count64 > limit || symbol_count > limit || operand_bytes > limit || extra_bytes > limit ||
      index_count64 > 0xFFFFFFFFu || extra_triangles > 0xFFFFFFFFu) {
    return Status::error("mesh stream: counts exceed what the payload can code");
  }
  if (vertex_count64 > kMaxV2Vertices) return Status::error("mesh stream: more than 2^26 vertices");
  // The payload-relative bound allows 64 bytes of symbols per payload byte; also cap them
  // absolutely (4 x the vertex cap), so a bomb-sized block cannot ask for tens of GiB.
  if (symbol_count > 4 * uint64_t(kMaxV2Vertices) || operand_bytes > 4 * uint64_t(kMaxV2Vertices) ||
      extra_bytes > 4 * uint64_t(kMaxV2Vertices)) {
    return Status::error("mesh stream: more than 2^28 symbols or operand bytes");
  }
  const uint32_t vertex_count = uint32_t(vertex_count64), index_count = uint32_t(index_count64);
  if (index_count % 3) return Status::error("mesh stream: index count is not a multiple of 3");

  auto m = std::make_unique<V4Models>();
  RangeDecoder rc(r.take(size_t(payload_bytes)), size_t(payload_bytes));
  std::vector<uint8_t> symbols(symbol_count), operands(operand_bytes), extras(extra_bytes);
  uint32_t previous = 10;
  for (uint8_t& s : symbols) {
    const uint32_t symbol = m->symbols[previous].decode(rc);
    if (symbol > kSymbolCCopy) return Status::error("mesh stream: unknown connectivity symbol");
    s = uint8_t(symbol);
    previous = symbol;
  }
  for (uint8_t& b : operands) b = uint8_t(m->operands.decode(rc));
  for (uint8_t& b : extras) b = uint8_t(m->extras.decode(rc));
  DecodedConnectivity dc;
  if (Status st = decodeConnectivity(symbols.data(), symbols.size(), operands.data(), operands.size(), extras.data(),
                                     extras.size(), uint32_t(extra_triangles), vertex_count, index_count, dc);
      !st.ok()) {
    return st;
  }
  std::vector<std::vector<uint32_t>> q(3, std::vector<uint32_t>(vertex_count, 0));
  const bool fits = visitPositionResiduals(dc.predictors, vertex_count, bits, *m, [&](NumberModel& model, uint32_t v, int a, int& n) {
    uint32_t value = 0;
    if (!model.decode(rc, bits[a], value)) return false;
    q[a][v] = value;
    n = bitLength(value);
    return true;
  });
  if (!fits) return Status::error("mesh stream: position residual wider than its axis");
  for (size_t v = 0; v < vertex_count; ++v) {
    const VertexPredictor& p = dc.predictors[v];
    for (int x = 0; x < 3; ++x) q[x][v] = unzigzagWrap(q[x][v], predictAxis(q[x], p.kind, p.a, p.b, p.c, bits[x]), bits[x]);
  }
  Primitive prim;
  prim.positions.resize(size_t(vertex_count) * 3);
  for (int a = 0; a < 3; ++a) {
    for (size_t v = 0; v < vertex_count; ++v) {
      prim.positions[v * 3 + a] = float(double(lo[a]) + double(q[a][v]) * double(step[a]));
    }
  }
  auto finished = [&]() { return rc.allConsumed(); };
  if (regenerate) {
    if (!finished()) return Status::error("mesh stream: payload length does not match its contents");
    return regenerateStreamNormals(prim.positions, dc.indices, crease_cos);
  }
  prim.indices = std::move(dc.indices);
  if (flags & kHasNormals) {
    const NormalCodec normal_codec = NormalCodec(codec);
    const int nb = normalCodecBits(normal_codec);
    std::vector<uint32_t> us(vertex_count), vs(vertex_count);
    const bool normals_fit = visitNormalResiduals(vertex_count, *m, [&](NumberModel& model, uint32_t v, int k, int& n) {
      uint32_t value = 0;
      if (!model.decode(rc, nb, value)) return false;
      (k ? vs : us)[v] = value;
      n = bitLength(value);
      return true;
    });
    if (!normals_fit) return Status::error("mesh stream: normal residual wider than its codec");
    if (predicted_normals) {
      std::vector<uint32_t> pu, pv;
      predictNormalCodes(prim.positions, prim.indices, nb, pu, pv);
      for (size_t v = 0; v < vertex_count; ++v) {
        us[v] = unzigzagWrap(us[v], pu[v], nb);
        vs[v] = unzigzagWrap(vs[v], pv[v], nb);
      }
    } else {
      uint32_t pu = 0, pv = 0;
      for (size_t v = 0; v < vertex_count; ++v) {
        pu = us[v] = unzigzagWrap(us[v], pu, nb);
        pv = vs[v] = unzigzagWrap(vs[v], pv, nb);
      }
    }
    prim.normals.resize(size_t(vertex_count) * 3);
    for (size_t v = 0; v < vertex_count; ++v) decodeNormal(normal_codec, us[v], vs[v], &prim.normals[v * 3]);
  }
  for (int which = 0; which < 2; ++which) {
    if (!(flags & (which ? kHasColors : kHasUvs))) continue;
    const size_t stride = which ? 4 : 2;
    std::vector<float>& out = which ? prim.colors : prim.uvs;
    std::vector<uint32_t> words(size_t(vertex_count) * stride, 0);
    for (size_t k = 0; k < stride; ++k) {
      for (int p = 0; p < 4; ++p) {
        for (size_t v = 0; v < vertex_count; ++v) words[v * stride + k] |= m->floats[p].decode(rc) << (8 * p);
      }
    }
    out.resize(words.size());
    std::memcpy(out.data(), words.data(), words.size() * 4);
  }
  if (!finished()) return Status::error("mesh stream: payload length does not match its contents");
  return prim;
}

}  // namespace

std::vector<uint8_t> encodeMeshStream(const Primitive& input, const MeshStreamOptions& options,
                                      MeshStreamStats* stats) {
  size_t vertex_count = input.vertexCount();
  bool has_normals = options.keep_normals && input.normals.size() == vertex_count * 3 && vertex_count;
  const bool has_uvs = input.uvs.size() == vertex_count * 2 && vertex_count;
  const bool has_colors = input.colors.size() == vertex_count * 4 && vertex_count;

  // Positions: per axis the fewest bits within tolerance (Euclidean, so tolerance / sqrt 3 an
  // axis), inside the bounds of the referenced vertices.
  std::vector<uint8_t> used(vertex_count, input.indices.empty() ? 1 : 0);
  for (uint32_t i : input.indices) used[i] = 1;
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool first = true;
  for (size_t v = 0; v < vertex_count; ++v) {
    if (!used[v]) continue;
    for (int a = 0; a < 3; ++a) {
      float x = input.positions[v * 3 + a];
      if (first || x < lo[a]) lo[a] = x;
      if (first || x > hi[a]) hi[a] = x;
    }
    first = false;
  }
  int bits[3];
  float step[3];
  for (int a = 0; a < 3; ++a) {
    double extent = double(hi[a]) - double(lo[a]);
    bits[a] = options.position_bits > 0 ? std::min(kMaxPositionBits, options.position_bits)
                                        : bitsForExtent(extent, options.position_tolerance / std::sqrt(3.0));
    if (!(extent > 0)) bits[a] = 0;
    step[a] = bits[a] ? float(extent / double((1u << bits[a]) - 1)) : 0.f;
  }
  auto decodeAxis = [&](uint32_t code, int a) { return float(double(lo[a]) + double(code) * double(step[a])); };
  double max_error2 = 0;
  std::vector<std::vector<uint32_t>> q(3, std::vector<uint32_t>(vertex_count));
  for (size_t v = 0; v < vertex_count; ++v) {
    double err2 = 0;
    for (int a = 0; a < 3; ++a) {
      double x = input.positions[v * 3 + a];
      uint32_t code = 0;
      if (bits[a]) {
        double c = std::round((x - lo[a]) / double(step[a]));
        code = uint32_t(std::max(0.0, std::min(double((1u << bits[a]) - 1), c)));
      }
      q[a][v] = code;
      double d = double(decodeAxis(code, a)) - x;
      err2 += d * d;
    }
    if (used[v]) max_error2 = std::max(max_error2, err2);
  }

  // The vertex data to send: per vertex the codes and the attributes (index into the input).
  std::vector<uint32_t> indices = input.indices;
  std::vector<uint32_t> source(vertex_count);  // stream vertex -> input vertex
  for (size_t v = 0; v < vertex_count; ++v) source[v] = uint32_t(v);
  float crease_cos = 0;
  bool regenerate = false;
  // Version 3 (traversal-coded connectivity) unless the caller keeps the vertex order.
  bool v3 = options.reorder && options.stream_version >= 3 && !input.indices.empty();
  EncodedConnectivity conn;
  bool have_conn = false;
  if (has_normals && !has_uvs && !has_colors && options.regenerate_normals && !input.indices.empty()) {
    // Weld equal codes (exact, after quantisation), then see whether the decoder's regenerated
    // normals reproduce the sent ones within the tolerance at every corner.
    std::vector<uint32_t> order(vertex_count);
    for (size_t v = 0; v < vertex_count; ++v) order[v] = uint32_t(v);
    std::sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) {
      for (int a = 0; a < 3; ++a) {
        if (q[a][x] != q[a][y]) return q[a][x] < q[a][y];
      }
      return x < y;
    });
    std::vector<uint32_t> weld(vertex_count);
    std::vector<uint32_t> welded_source;
    for (size_t i = 0; i < order.size(); ++i) {
      uint32_t v = order[i];
      bool same = i > 0 && q[0][v] == q[0][order[i - 1]] && q[1][v] == q[1][order[i - 1]] && q[2][v] == q[2][order[i - 1]];
      if (!same) welded_source.push_back(v);
      weld[v] = uint32_t(welded_source.size() - 1);
    }
    std::vector<uint32_t> welded_indices(indices.size());
    for (size_t c = 0; c < indices.size(); ++c) welded_indices[c] = weld[indices[c]];
    if (maxValence(welded_indices, welded_source.size()) <= kMaxRegenerationValence) {
      std::vector<float> welded_positions(welded_source.size() * 3);
      for (size_t w = 0; w < welded_source.size(); ++w) {
        for (int a = 0; a < 3; ++a) welded_positions[w * 3 + a] = decodeAxis(q[a][welded_source[w]], a);
      }
      // A corner may deviate by the tolerance plus what quantisation already did to its
      // triangle: the face of a small triangle turns when its corners move by up to the position
      // tolerance, whatever the normals do, and that turn is within the geometric error budget.
      const double tolerance = options.normal_regeneration_tolerance_degrees * M_PI / 180.0;
      const size_t triangles = indices.size() / 3;
      std::vector<double> allowance(triangles, -1);  // radians; negative: nothing to match
      std::vector<double> faces(triangles * 3, 0.0);  // unit normals of the quantised triangles
      for (size_t t = 0; t < triangles; ++t) {
        double before[3], after[3];
        const uint32_t* tri = &indices[t * 3];
        const uint32_t* wtri = &welded_indices[t * 3];
        if (!unitFaceNormal(&input.positions[size_t(tri[0]) * 3], &input.positions[size_t(tri[1]) * 3],
                            &input.positions[size_t(tri[2]) * 3], before) ||
            !unitFaceNormal(&welded_positions[size_t(wtri[0]) * 3], &welded_positions[size_t(wtri[1]) * 3],
                            &welded_positions[size_t(wtri[2]) * 3], after)) {
          continue;
        }
        allowance[t] = tolerance + angleBetween(before, after);
        for (int a = 0; a < 3; ++a) faces[t * 3 + a] = after[a];
      }
      // Does the decoder's regeneration on (positions, tris) reproduce every input normal?
      // corner_of maps a corner of tris to the input corner (null: the same index).
      auto reproduces = [&](const std::vector<float>& positions, const std::vector<uint32_t>& tris,
                            const std::vector<uint32_t>* corner_of, float candidate) {
        Result<Primitive> regen = regenerateStreamNormals(positions, tris, candidate);
        if (!regen.ok()) return false;
        const Primitive& g = regen.value();
        for (size_t c = 0; c < tris.size(); ++c) {
          const size_t ic = corner_of ? (*corner_of)[c] : c;
          if (allowance[ic / 3] < 0) continue;
          const float* m = &input.normals[size_t(input.indices[ic]) * 3];
          const float* n = &g.normals[size_t(g.indices[c]) * 3];
          double ml = std::sqrt(double(m[0]) * m[0] + double(m[1]) * m[1] + double(m[2]) * m[2]);
          if (!(ml > 0)) continue;  // no normal to reproduce
          const double sent[3] = {m[0] / ml, m[1] / ml, m[2] / ml}, made[3] = {n[0], n[1], n[2]};
          if (angleBetween(sent, made) > allowance[ic / 3]) return false;
        }
        return true;
      };
      std::vector<float> candidates =
          creaseCandidates(input, welded_indices, welded_source.size(), faces, allowance, tolerance);
      // The interval is read off the input heuristically: small primitives, where a try is cheap,
      // also try the other angles afterwards (widest first); large ones, where the tries cost
      // most of the encode time, do not.
      if (triangles <= kTryAllCreasesUpToTriangles) {
        for (float c : kCreaseCandidates) {
          if (std::find(candidates.begin(), candidates.end(), c) == candidates.end()) candidates.push_back(c);
        }
      }
      if (!candidates.empty()) {
        if (v3 && encodeConnectivity(welded_indices, welded_source.size(), conn)) {
          std::vector<float> decoded_positions(conn.vertex_source.size() * 3);
          for (size_t v = 0; v < conn.vertex_source.size(); ++v) {
            for (int a = 0; a < 3; ++a) decoded_positions[v * 3 + a] = welded_positions[size_t(conn.vertex_source[v]) * 3 + a];
          }
          for (float candidate : candidates) {
            if (reproduces(decoded_positions, conn.decoded.indices, &conn.corner_source, candidate)) {
              regenerate = true;
              crease_cos = candidate;
              have_conn = true;
              break;
            }
          }
        } else {
          v3 = false;
          for (float candidate : candidates) {
            if (reproduces(welded_positions, welded_indices, nullptr, candidate)) {
              regenerate = true;
              crease_cos = candidate;
              break;
            }
          }
        }
      }
    }
    if (regenerate) {
      indices = welded_indices;
      source = welded_source;
      vertex_count = welded_source.size();
      has_normals = false;
    }
  }
  if (v3 && !have_conn) v3 = encodeConnectivity(indices, vertex_count, conn);

  if (v3) {
    std::vector<uint32_t> stream_source(conn.vertex_source.size());
    for (size_t v = 0; v < stream_source.size(); ++v) stream_source[v] = source[conn.vertex_source[v]];
    source.swap(stream_source);
    vertex_count = source.size();
    indices = conn.decoded.indices;
  } else if (options.reorder && !indices.empty()) {
    // Version 2: cache order for triangles, then vertices in first-use order, so that index
    // codes are small and neighbours predict each other.
    meshopt_optimizeVertexCache(indices.data(), indices.data(), indices.size(), vertex_count);
    std::vector<unsigned int> remap(vertex_count);
    size_t unique = meshopt_optimizeVertexFetchRemap(remap.data(), indices.data(), indices.size(), vertex_count);
    meshopt_remapIndexBuffer(indices.data(), indices.data(), indices.size(), remap.data());
    std::vector<uint32_t> new_source(unique);
    for (size_t v = 0; v < vertex_count; ++v) {
      if (remap[v] != ~0u) new_source[remap[v]] = source[v];
    }
    source.swap(new_source);
    vertex_count = unique;
  }

  ByteWriter w;
  w.raw(kMagic, 4);
  w.u8(v3 ? 3 : 2);
  const bool predict_normals = v3 && has_normals && options.normal_codec != NormalCodec::Spherical8;
  w.u8(uint8_t((has_normals ? kHasNormals : 0) | (has_uvs ? kHasUvs : 0) | (has_colors ? kHasColors : 0) |
               (regenerate ? kRegenerateNormals : 0) | (predict_normals ? kPredictNormals : 0)));
  w.u8(uint8_t(options.normal_codec));
  w.u8(0);
  w.u32(uint32_t(vertex_count));
  w.u32(uint32_t(indices.size()));
  for (int a = 0; a < 3; ++a) w.u8(uint8_t(bits[a]));
  w.u8(0);
  for (float x : lo) w.f32(x);
  for (float s : step) w.f32(s);
  if (regenerate) w.f32(crease_cos);

  std::vector<std::vector<uint32_t>> sq(3, std::vector<uint32_t>(vertex_count));
  for (int a = 0; a < 3; ++a) {
    for (size_t v = 0; v < vertex_count; ++v) sq[a][v] = q[a][source[v]];
  }
  std::vector<std::vector<uint32_t>> residual(3, std::vector<uint32_t>(vertex_count));
  std::vector<uint32_t> copied;  // version 3 with copies: per vertex the copied vertex or kNotCopied
  if (v3) {
    // Connectivity: symbols, operands, extra triangles; then the positions predicted as the
    // connectivity decoder says (vertex order = creation order).
    for (size_t v = 0; v < vertex_count; ++v) {
      const VertexPredictor& p = conn.decoded.predictors[v];
      for (int x = 0; x < 3; ++x) {
        residual[x][v] = zigzagWrap(sq[x][v], predictAxis(sq[x], p.kind, p.a, p.b, p.c, bits[x]), bits[x]);
      }
    }
    // Repeated positions as copies (version 3 only: version 4 codes every residual).
    uint32_t copy_count = 0;
    std::vector<uint8_t> copy_bytes;
    if (options.position_copies && options.stream_version == 3 && vertex_count > 0) {
      copied = choosePositionCopies(sq, residual, kMinCopyBits);
      copy_bytes = writePositionCopies(copied, copy_count);
      if (copy_count == 0) copied.clear();
    }
    if (copy_count) w.bytes()[5] |= kPositionCopies;
    const ConnectivityStreams& cs = conn.streams;
    w.u32(uint32_t(cs.symbols.size()));
    w.u32(uint32_t(cs.operands.size()));
    w.u32(cs.extra_triangles);
    w.u32(uint32_t(cs.extras.size()));
    if (copy_count) {
      w.u32(copy_count);
      w.u32(uint32_t(copy_bytes.size()));
    }
    w.raw(cs.symbols.data(), cs.symbols.size());
    w.raw(cs.operands.data(), cs.operands.size());
    w.raw(cs.extras.data(), cs.extras.size());
    w.raw(copy_bytes.data(), copy_bytes.size());
  } else {
    // Indices: zigzag(next - index) as varints, where next is one past the highest index so far.
    ByteWriter iw;
    uint64_t next = 0;
    for (uint32_t idx : indices) {
      int64_t s = int64_t(next) - int64_t(idx);
      iw.varint(s >= 0 ? uint64_t(s) * 2 : uint64_t(-s) * 2 - 1);
      next = std::max<uint64_t>(next, uint64_t(idx) + 1);
    }
    w.u32(uint32_t(iw.size()));
    w.raw(iw.bytes().data(), iw.size());
    // Positions: residuals against the parallelogram / neighbour prediction.
    traversePrediction(indices, vertex_count, [&](uint32_t v, int kind, uint32_t a, uint32_t b, uint32_t c) {
      for (int x = 0; x < 3; ++x) residual[x][v] = zigzagWrap(sq[x][v], predictAxis(sq[x], kind, a, b, c, bits[x]), bits[x]);
    });
  }
  if (!copied.empty()) {
    // The planes hold the vertices that are not copies.
    for (int a = 0; a < 3; ++a) {
      std::vector<uint32_t> sent;
      sent.reserve(vertex_count);
      for (size_t v = 0; v < vertex_count; ++v) {
        if (copied[v] == kNotCopied) sent.push_back(residual[a][v]);
      }
      writePlanes(w, sent, bits[a]);
    }
  } else {
    for (int a = 0; a < 3; ++a) writePlanes(w, residual[a], bits[a]);
  }

  std::vector<uint32_t> us, vs;  // normal codes as sent (residuals or zigzag deltas)
  std::vector<float> uvs, colors;
  if (has_normals) {
    int nb = normalCodecBits(options.normal_codec);
    us.resize(vertex_count);
    vs.resize(vertex_count);
    for (size_t v = 0; v < vertex_count; ++v) encodeNormal(options.normal_codec, &input.normals[size_t(source[v]) * 3], us[v], vs[v]);
    if (predict_normals) {
      // The decoder predicts each normal from its decoded triangles (the pipeline's normals are
      // angle-weighted averages of a vertex's triangles): send the difference of the codes.
      std::vector<float> decoded(vertex_count * 3);
      for (size_t v = 0; v < vertex_count; ++v) {
        for (int a = 0; a < 3; ++a) decoded[v * 3 + a] = decodeAxis(sq[a][v], a);
      }
      std::vector<uint32_t> pu, pv;
      predictNormalCodes(decoded, indices, nb, pu, pv);
      for (size_t v = 0; v < vertex_count; ++v) {
        us[v] = zigzagWrap(us[v], pu[v], nb);
        vs[v] = zigzagWrap(vs[v], pv[v], nb);
      }
      writePlanes(w, us, nb);
      writePlanes(w, vs, nb);
    } else {
      writeDeltaPlanes(w, us, nb);
      writeDeltaPlanes(w, vs, nb);
      uint32_t pu = 0, pv = 0;
      for (size_t v = 0; v < vertex_count; ++v) {
        const uint32_t u = us[v], x = vs[v];
        us[v] = zigzagWrap(u, pu, nb);
        vs[v] = zigzagWrap(x, pv, nb);
        pu = u;
        pv = x;
      }
    }
  }
  if (has_uvs || has_colors) {
    for (uint32_t s : source) {
      if (has_uvs) uvs.insert(uvs.end(), input.uvs.begin() + s * 2, input.uvs.begin() + s * 2 + 2);
      if (has_colors) colors.insert(colors.end(), input.colors.begin() + s * 4, input.colors.begin() + s * 4 + 4);
    }
    for (size_t c = 0; has_uvs && c < 2; ++c) writeFloatPlanes(w, uvs.data(), vertex_count, 2, c);
    for (size_t c = 0; has_colors && c < 4; ++c) writeFloatPlanes(w, colors.data(), vertex_count, 4, c);
  }

  int version = v3 ? 3 : 2;
  if (v3 && options.stream_version >= 4) {
    V4Content c;
    c.flags = w.bytes()[5];
    c.codec = uint8_t(options.normal_codec);
    c.vertex_count = uint32_t(vertex_count);
    c.index_count = uint32_t(indices.size());
    for (int a = 0; a < 3; ++a) {
      c.bits[a] = bits[a];
      c.lo[a] = lo[a];
      c.step[a] = step[a];
    }
    c.crease_cos = crease_cos;
    c.connectivity = &conn.streams;
    c.predictors = &conn.decoded.predictors;
    for (int a = 0; a < 3; ++a) c.residual[a] = &residual[a];
    c.normal_bits = has_normals ? normalCodecBits(options.normal_codec) : 0;
    c.us = &us;
    c.vs = &vs;
    c.uvs = has_uvs ? &uvs : nullptr;
    c.colors = has_colors ? &colors : nullptr;
    std::vector<uint8_t> v4 = writeV4(c);
    if (!v4.empty()) {
      w.bytes().swap(v4);
      version = 4;
    }
  }

  if (stats) {
    stats->vertices = vertex_count;
    stats->triangles = indices.size() / 3;
    for (int a = 0; a < 3; ++a) stats->position_bits[a] = bits[a];
    stats->max_position_error = std::sqrt(max_error2);
    stats->bytes = w.size();
    stats->regenerated_normals = regenerate;
    stats->version = version;
  }
  return std::move(w.bytes());
}

Result<Primitive> decodeMeshStream(const uint8_t* data, size_t size) {
  ByteReader r(data, size);
  const uint8_t* magic = r.take(4);
  if (!magic || std::memcmp(magic, kMagic, 4) != 0) return Status::error("mesh stream: bad magic (not MPKM)");
  uint8_t version = r.u8();
  if (version == 1) return decodeMeshStreamV1(r);
  if (version == 4) return decodeMeshStreamV4(r);
  if (version != 2 && version != 3) {
    return Status::error("mesh stream: unsupported version " + std::to_string(version));
  }
  uint8_t flags = r.u8();
  uint8_t codec = r.u8();
  r.u8();
  uint32_t vertex_count = r.u32();
  uint32_t index_count = r.u32();
  if (r.failed()) return Status::error("mesh stream: truncated header");
  const uint8_t known = uint8_t(kHasNormals | kHasUvs | kHasColors | kRegenerateNormals |
                                (version == 3 ? kPredictNormals | kPositionCopies : 0));
  if (flags & ~known) return Status::error("mesh stream: unknown flags");
  const bool predicted_normals = flags & kPredictNormals;
  if (predicted_normals && (!(flags & kHasNormals) || codec == uint8_t(NormalCodec::Spherical8))) {
    return Status::error("mesh stream: predicted normals need octahedral normals");
  }
  const bool regenerate = flags & kRegenerateNormals;
  if (regenerate && (flags & (kHasNormals | kHasUvs | kHasColors))) {
    return Status::error("mesh stream: regenerated normals with other attributes");
  }
  if (codec > uint8_t(NormalCodec::Oct12)) return Status::error("mesh stream: unknown normal codec");
  if (index_count % 3) return Status::error("mesh stream: index count is not a multiple of 3");
  int bits[3];
  float lo[3], step[3];
  if (Status st = readPositionQuantization(r, bits, lo, step); !st.ok()) return st;
  float crease_cos = regenerate ? r.f32() : 0.f;
  if (r.failed()) return Status::error("mesh stream: truncated header");
  if (!std::isfinite(crease_cos)) return Status::error("mesh stream: crease cosine is not finite");

  const bool has_normals = flags & kHasNormals, has_uvs = flags & kHasUvs, has_colors = flags & kHasColors;
  const NormalCodec normal_codec = NormalCodec(codec);
  const uint64_t position_planes = uint64_t(planesFor(bits[0]) + planesFor(bits[1]) + planesFor(bits[2]));
  uint64_t planes = position_planes;
  if (has_normals) planes += 2 * uint64_t(planesFor(normalCodecBits(normal_codec)));
  if (has_uvs) planes += 8;
  if (has_colors) planes += 16;
  std::vector<uint32_t> indices;
  std::vector<std::vector<uint32_t>> q(3);
  if (version == 3) {
    const uint32_t symbol_count = r.u32(), operand_bytes = r.u32(), extra_triangles = r.u32(), extra_bytes = r.u32();
    const bool copies = flags & kPositionCopies;
    const uint32_t copy_count = copies ? r.u32() : 0, copy_bytes = copies ? r.u32() : 0;
    if (r.failed()) return Status::error("mesh stream: truncated connectivity header");
    if (copies && (copy_count == 0 || copy_count > vertex_count)) {
      return Status::error("mesh stream: position copy count outside 1..vertices");
    }
    const uint64_t connectivity = uint64_t(symbol_count) + operand_bytes + extra_bytes + copy_bytes;
    if (connectivity > r.remaining()) return Status::error("mesh stream: connectivity past the end");
    // The vertex block after the connectivity has a fixed size: check it before allocating.
    if (uint64_t(vertex_count) * planes - uint64_t(copy_count) * position_planes != r.remaining() - connectivity) {
      return Status::error("mesh stream: " + std::to_string(vertex_count) + " vertices do not fit in the stream");
    }
    if (vertex_count > kMaxV2Vertices) return Status::error("mesh stream: more than 2^26 vertices");
    const uint8_t* symbols = r.take(symbol_count);
    const uint8_t* operands = r.take(operand_bytes);
    const uint8_t* extras = r.take(extra_bytes);
    const uint8_t* copy_data = r.take(copy_bytes);
    DecodedConnectivity dc;
    if (Status st = decodeConnectivity(symbols, symbol_count, operands, operand_bytes, extras, extra_bytes,
                                       extra_triangles, vertex_count, index_count, dc);
        !st.ok()) {
      return st;
    }
    std::vector<uint32_t> copied;
    if (copies) {
      if (Status st = readPositionCopies(copy_data, copy_bytes, copy_count, vertex_count, copied); !st.ok()) return st;
    }
    const uint32_t sent = vertex_count - copy_count;
    for (int a = 0; a < 3; ++a) {
      if (!readPlanes(r, sent, bits[a], q[a])) return Status::error("mesh stream: truncated positions");
      q[a].resize(vertex_count);
    }
    if (copies) {
      // Spread the sent residuals to their vertices (backwards: vertex v's residual is at or
      // before index v), then copies take their source's decoded codes in vertex order.
      size_t next = sent;
      for (size_t v = vertex_count; v-- > 0;) {
        if (copied[v] != kNotCopied) continue;
        --next;
        for (int x = 0; x < 3; ++x) q[x][v] = q[x][next];
      }
    }
    for (size_t v = 0; v < vertex_count; ++v) {
      if (copies && copied[v] != kNotCopied) {
        for (int x = 0; x < 3; ++x) q[x][v] = q[x][copied[v]];
        continue;
      }
      const VertexPredictor& p = dc.predictors[v];
      for (int x = 0; x < 3; ++x) q[x][v] = unzigzagWrap(q[x][v], predictAxis(q[x], p.kind, p.a, p.b, p.c, bits[x]), bits[x]);
    }
    indices = std::move(dc.indices);
  } else {  // version 2: varint indices, then positions predicted along them
    uint32_t index_bytes = r.u32();
    if (r.failed() || index_bytes > r.remaining()) return Status::error("mesh stream: index block past the end");
    if (index_count > index_bytes) return Status::error("mesh stream: index count past the end");
    // The vertex block after the indices has a fixed size: check it before allocating anything
    // proportional to vertex_count.
    if (uint64_t(vertex_count) * planes != r.remaining() - index_bytes) {
      return Status::error("mesh stream: " + std::to_string(vertex_count) + " vertices do not fit in the stream");
    }
    // With zero-bit positions a vertex costs no stream bytes: bound the count by the indices (every
    // vertex an encoder keeps is referenced), so memory stays proportional to the input.
    if (planes == 0 && vertex_count > index_count) return Status::error("mesh stream: more vertices than indices");
    if (vertex_count > kMaxV2Vertices) return Status::error("mesh stream: more than 2^26 vertices");

    indices.resize(index_count);
    {
      ByteReader ir(r.take(index_bytes), index_bytes);
      uint64_t next = 0;
      for (uint32_t i = 0; i < index_count; ++i) {
        uint64_t code = ir.varint();
        if (ir.failed()) return Status::error("mesh stream: truncated or overlong index code");
        if ((code >> 1) > (uint64_t(1) << 33)) return Status::error("mesh stream: index out of range");
        int64_t s = (code & 1) ? -int64_t((code >> 1) + 1) : int64_t(code >> 1);
        int64_t idx = int64_t(next) - s;
        if (idx < 0 || idx >= int64_t(vertex_count)) return Status::error("mesh stream: index out of range");
        indices[i] = uint32_t(idx);
        next = std::max<uint64_t>(next, uint64_t(idx) + 1);
      }
      if (ir.remaining() != 0) return Status::error("mesh stream: trailing bytes after indices");
    }

    for (int a = 0; a < 3; ++a) {
      if (!readPlanes(r, vertex_count, bits[a], q[a])) return Status::error("mesh stream: truncated positions");
    }
    traversePrediction(indices, vertex_count, [&](uint32_t v, int kind, uint32_t a, uint32_t b, uint32_t c) {
      for (int x = 0; x < 3; ++x) q[x][v] = unzigzagWrap(q[x][v], predictAxis(q[x], kind, a, b, c, bits[x]), bits[x]);
    });
  }
  Primitive prim;
  prim.positions.resize(size_t(vertex_count) * 3);
  for (int a = 0; a < 3; ++a) {
    for (size_t v = 0; v < vertex_count; ++v) {
      prim.positions[v * 3 + a] = float(double(lo[a]) + double(q[a][v]) * double(step[a]));
    }
  }
  if (regenerate) return regenerateStreamNormals(prim.positions, indices, crease_cos);
  prim.indices = std::move(indices);
  if (Status st = readVertexAttributes(r, vertex_count, has_normals ? &normal_codec : nullptr, has_uvs, has_colors, prim,
                                       predicted_normals);
      !st.ok()) {
    return st;
  }
  if (r.remaining() != 0) return Status::error("mesh stream: trailing bytes after the vertices");
  return prim;
}

}  // namespace mepack
