// Encoded geometry for the codec tests, and the C++ decoder's output in the form the node scripts
// (formats/js/tests/mesh_streams.mjs) write, so that the JS-vs-C++ tests compare bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/mesh_stream_codec.h"
#include "primitive_fixtures.h"

namespace mepack::test {

// A geometry block (several streams back to back) for the block-compression tests (the LZMA
// wrapper and our own LZMA decoder): six open tubes of growing radius, length and segment count, each encoded with default options.
inline std::vector<uint8_t> tubeBlock() {
  std::vector<uint8_t> block;
  for (int k = 0; k < 6; ++k) {
    Primitive p = openTube(0.02f + 0.01f * float(k), 1.0f + float(k), 12 + 4 * k);
    std::vector<uint8_t> s = encodeMeshStream(p, {});
    block.insert(block.end(), s.begin(), s.end());
  }
  return block;
}

// What mesh_streams.mjs writes for a stream: positions, normals, uvs, colors (float32) and indices
// (uint32), one after the other, or "error: <message>".
inline std::string cppDecoded(const std::vector<uint8_t>& bytes) {
  Result<Primitive> r = decodeMeshStream(bytes.data(), bytes.size());
  if (!r.ok()) return "error: " + r.error();
  const Primitive& p = r.value();
  std::string out;
  auto add = [&](const void* data, size_t n) { out.append(static_cast<const char*>(data), n); };
  add(p.positions.data(), p.positions.size() * 4);
  add(p.normals.data(), p.normals.size() * 4);
  add(p.uvs.data(), p.uvs.size() * 4);
  add(p.colors.data(), p.colors.size() * 4);
  add(p.indices.data(), p.indices.size() * 4);
  return out;
}

}  // namespace mepack::test
