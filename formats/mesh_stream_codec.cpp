#include "formats/mesh_stream_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <meshoptimizer.h>

#include "formats/byte_io.h"

namespace mepack {
namespace {

constexpr char kMagic[4] = {'M', 'P', 'K', 'M'};
constexpr uint8_t kHasNormals = 1, kHasUvs = 2, kHasColors = 4;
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

int bitsForExtent(double extent, double axis_tolerance) {
  if (!(extent > 0)) return 0;
  if (!(axis_tolerance > 0)) return kMaxPositionBits;
  double levels = extent / (2 * axis_tolerance) + 1;
  int bits = int(std::ceil(std::log2(levels)));
  return std::max(1, std::min(kMaxPositionBits, bits));
}

}  // namespace

std::vector<uint8_t> encodeMeshStream(const Primitive& input, const MeshStreamOptions& options,
                                      MeshStreamStats* stats) {
  Primitive prim = input;
  size_t vertex_count = prim.vertexCount();
  const bool has_normals = options.keep_normals && prim.normals.size() == vertex_count * 3 && vertex_count;
  const bool has_uvs = prim.uvs.size() == vertex_count * 2 && vertex_count;
  const bool has_colors = prim.colors.size() == vertex_count * 4 && vertex_count;

  // Reorder for locality: cache order for triangles, then vertices in first-use order, so that
  // index codes and attribute deltas are small.
  if (options.reorder && !prim.indices.empty()) {
    meshopt_optimizeVertexCache(prim.indices.data(), prim.indices.data(), prim.indices.size(), vertex_count);
    std::vector<unsigned int> remap(vertex_count);
    size_t unique = meshopt_optimizeVertexFetchRemap(remap.data(), prim.indices.data(), prim.indices.size(),
                                                     vertex_count);
    meshopt_remapIndexBuffer(prim.indices.data(), prim.indices.data(), prim.indices.size(), remap.data());
    auto remapChannel = [&](std::vector<float>& data, size_t width) {
      if (data.size() != vertex_count * width) return;
      std::vector<float> out(unique * width);
      meshopt_remapVertexBuffer(out.data(), data.data(), vertex_count, width * sizeof(float), remap.data());
      data.swap(out);
    };
    remapChannel(prim.positions, 3);
    remapChannel(prim.normals, 3);
    remapChannel(prim.uvs, 2);
    remapChannel(prim.colors, 4);
    vertex_count = unique;
  }

  ByteWriter w;
  w.raw(kMagic, 4);
  w.u8(kMeshStreamVersion);
  w.u8(uint8_t((has_normals ? kHasNormals : 0) | (has_uvs ? kHasUvs : 0) | (has_colors ? kHasColors : 0)));
  w.u8(uint8_t(options.normal_codec));
  w.u8(0);
  w.u32(uint32_t(vertex_count));
  w.u32(uint32_t(prim.indices.size()));

  // Positions: per axis the fewest bits within tolerance (Euclidean, so tolerance / sqrt 3 an axis).
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (size_t v = 0; v < vertex_count; ++v) {
    for (int a = 0; a < 3; ++a) {
      float x = prim.positions[v * 3 + a];
      if (v == 0 || x < lo[a]) lo[a] = x;
      if (v == 0 || x > hi[a]) hi[a] = x;
    }
  }
  int bits[3];
  float step[3];
  for (int a = 0; a < 3; ++a) {
    double extent = double(hi[a]) - double(lo[a]);
    bits[a] = options.position_bits > 0 ? std::min(kMaxPositionBits, options.position_bits)
                                        : bitsForExtent(extent, options.position_tolerance / std::sqrt(3.0));
    if (!(extent > 0)) bits[a] = 0;
    step[a] = bits[a] ? float(extent / double((1u << bits[a]) - 1)) : 0.f;
    w.u8(uint8_t(bits[a]));
  }
  w.u8(0);
  for (float x : lo) w.f32(x);
  for (float s : step) w.f32(s);
  double max_error2 = 0;
  std::vector<std::vector<uint32_t>> q(3, std::vector<uint32_t>(vertex_count));
  for (size_t v = 0; v < vertex_count; ++v) {
    double err2 = 0;
    for (int a = 0; a < 3; ++a) {
      double x = prim.positions[v * 3 + a];
      uint32_t code = 0;
      if (bits[a]) {
        double c = std::round((x - lo[a]) / double(step[a]));
        code = uint32_t(std::max(0.0, std::min(double((1u << bits[a]) - 1), c)));
      }
      q[a][v] = code;
      float decoded = float(double(lo[a]) + double(code) * double(step[a]));
      err2 += (decoded - x) * (decoded - x);
    }
    max_error2 = std::max(max_error2, err2);
  }
  for (int a = 0; a < 3; ++a) writeDeltaPlanes(w, q[a], bits[a]);

  if (has_normals) {
    int nb = normalCodecBits(options.normal_codec);
    std::vector<uint32_t> us(vertex_count), vs(vertex_count);
    for (size_t v = 0; v < vertex_count; ++v) encodeNormal(options.normal_codec, &prim.normals[v * 3], us[v], vs[v]);
    writeDeltaPlanes(w, us, nb);
    writeDeltaPlanes(w, vs, nb);
  }
  if (has_uvs) {
    for (size_t c = 0; c < 2; ++c) writeFloatPlanes(w, prim.uvs.data(), vertex_count, 2, c);
  }
  if (has_colors) {
    for (size_t c = 0; c < 4; ++c) writeFloatPlanes(w, prim.colors.data(), vertex_count, 4, c);
  }

  // Indices: zigzag(next - index) as varints, where next is one past the highest index so far.
  ByteWriter iw;
  uint64_t next = 0;
  for (uint32_t idx : prim.indices) {
    int64_t s = int64_t(next) - int64_t(idx);
    iw.varint(s >= 0 ? uint64_t(s) * 2 : uint64_t(-s) * 2 - 1);
    next = std::max<uint64_t>(next, uint64_t(idx) + 1);
  }
  w.u32(uint32_t(iw.size()));
  w.raw(iw.bytes().data(), iw.size());

  if (stats) {
    stats->vertices = vertex_count;
    stats->triangles = prim.indices.size() / 3;
    for (int a = 0; a < 3; ++a) stats->position_bits[a] = bits[a];
    stats->max_position_error = std::sqrt(max_error2);
    stats->bytes = w.size();
  }
  return std::move(w.bytes());
}

Result<Primitive> decodeMeshStream(const uint8_t* data, size_t size) {
  ByteReader r(data, size);
  const uint8_t* magic = r.take(4);
  if (!magic || std::memcmp(magic, kMagic, 4) != 0) return Status::error("mesh stream: bad magic (not MPKM)");
  uint8_t version = r.u8();
  if (version != kMeshStreamVersion) {
    return Status::error("mesh stream: unsupported version " + std::to_string(version));
  }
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
  for (int a = 0; a < 3; ++a) {
    bits[a] = r.u8();
    if (bits[a] > kMaxPositionBits) return Status::error("mesh stream: position bits above 24");
  }
  r.u8();
  float lo[3], step[3];
  for (float& x : lo) x = r.f32();
  for (float& s : step) s = r.f32();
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
  if (has_normals) {
    int nb = normalCodecBits(normal_codec);
    std::vector<uint32_t> us;
    if (!readDeltaPlanes(r, vertex_count, nb, us) || !readDeltaPlanes(r, vertex_count, nb, values)) {
      return Status::error("mesh stream: truncated normals");
    }
    prim.normals.resize(size_t(vertex_count) * 3);
    for (size_t v = 0; v < vertex_count; ++v) decodeNormal(normal_codec, us[v], values[v], &prim.normals[v * 3]);
  }
  if (has_uvs) {
    prim.uvs.resize(size_t(vertex_count) * 2);
    for (size_t c = 0; c < 2; ++c) {
      if (!readFloatPlanes(r, vertex_count, 2, c, prim.uvs)) return Status::error("mesh stream: truncated uvs");
    }
  }
  if (has_colors) {
    prim.colors.resize(size_t(vertex_count) * 4);
    for (size_t c = 0; c < 4; ++c) {
      if (!readFloatPlanes(r, vertex_count, 4, c, prim.colors)) return Status::error("mesh stream: truncated colors");
    }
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

}  // namespace mepack
