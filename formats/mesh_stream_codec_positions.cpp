#include "formats/mesh_stream_codec_positions.h"

#include <cstdlib>
#include <unordered_map>

#include "formats/byte_io.h"
#include "formats/mesh_stream_codec_varint.h"

namespace mepack {
namespace {

int significantBits(uint32_t v) {
  int n = 0;
  while (v) {
    ++n;
    v >>= 1;
  }
  return n;
}

}  // namespace

std::vector<uint32_t> choosePositionCopies(const std::vector<std::vector<uint32_t>>& codes,
                                           const std::vector<std::vector<uint32_t>>& residual, int min_bits) {
  const size_t vertex_count = codes[0].size();
  std::vector<uint32_t> source(vertex_count, kNotCopied);
  // Codes are below 2^24 an axis: the three fit one 72-bit key; two 64-bit halves are enough
  // with the z axis split between them.
  struct Key {
    uint64_t hi, lo;
    bool operator==(const Key& o) const { return hi == o.hi && lo == o.lo; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const { return size_t(k.hi * 0x9E3779B97F4A7C15ull ^ k.lo); }
  };
  // Every earlier vertex of each position, as a linked list through `earlier` (latest first).
  std::unordered_map<Key, uint32_t, KeyHash> latest;
  latest.reserve(vertex_count);
  std::vector<uint32_t> earlier(vertex_count, kNotCopied);
  int64_t expected = 0;  // as writePositionCopies codes the source: one past the previous copy's
  for (size_t v = 0; v < vertex_count; ++v) {
    const Key key{(uint64_t(codes[0][v]) << 32) | codes[1][v], codes[2][v]};
    auto it = latest.find(key);
    if (it != latest.end()) {
      int bits = 0;
      for (const std::vector<uint32_t>& axis : residual) bits += significantBits(axis[v]);
      if (bits >= min_bits) {
        // The earlier vertex nearest to the expected source (cheapest to code); a bounded walk.
        uint32_t best = it->second;
        int walked = 0;
        for (uint32_t u = it->second; u != kNotCopied && walked < 64; u = earlier[u], ++walked) {
          if (std::llabs(int64_t(u) - expected) < std::llabs(int64_t(best) - expected)) best = u;
        }
        source[v] = best;
        expected = int64_t(best) + 1;
      }
      earlier[v] = it->second;
      it->second = uint32_t(v);
    } else {
      latest.emplace(key, uint32_t(v));
    }
  }
  return source;
}

std::vector<uint8_t> writePositionCopies(const std::vector<uint32_t>& source, uint32_t& count) {
  ByteWriter w;
  count = 0;
  uint32_t next = 0;      // one past the previous copied vertex
  int64_t expected = 0;  // one past the previous copy's source
  for (uint32_t v = 0; v < source.size(); ++v) {
    if (source[v] == kNotCopied) continue;
    w.varint(v - next);
    const int64_t d = int64_t(source[v]) - expected;
    w.varint(d >= 0 ? uint64_t(d) * 2 : uint64_t(-d) * 2 - 1);
    next = v + 1;
    expected = int64_t(source[v]) + 1;
    ++count;
  }
  return std::move(w.bytes());
}

Status readPositionCopies(const uint8_t* data, size_t size, uint32_t count, uint32_t vertex_count,
                          std::vector<uint32_t>& source) {
  VarintReader varints{data, size};
  if (count > vertex_count) return Status::error("mesh stream: more position copies than vertices");
  if (uint64_t(count) * 2 > size) return Status::error("mesh stream: position copies past the end");
  source.assign(vertex_count, kNotCopied);
  uint64_t v = 0;
  int64_t expected = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t gap = varints.next(), code = varints.next();
    if (varints.failed) return Status::error("mesh stream: truncated or overlong position copy");
    v += gap;
    if (v >= vertex_count) return Status::error("mesh stream: position copy past the last vertex");
    const int64_t from = expected + ((code & 1) ? -int64_t((uint64_t(code) + 1) >> 1) : int64_t(code >> 1));
    if (from < 0 || uint64_t(from) >= v) return Status::error("mesh stream: position copy of a vertex not yet decoded");
    source[v] = uint32_t(from);
    expected = from + 1;
    ++v;
  }
  if (varints.pos != size) return Status::error("mesh stream: trailing bytes after the position copies");
  return {};
}

}  // namespace mepack
