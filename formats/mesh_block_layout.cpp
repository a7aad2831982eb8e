#include "formats/mesh_block_layout.h"

#include <string>

#include "formats/mesh_stream_codec.h"

namespace mepack {

namespace {

// The parts in their part-major order; the vertex data (body) last, per stream.
constexpr int kParts = 6;
uint64_t partLength(const MeshStreamParts& p, int k) {
  const uint64_t lengths[kParts] = {p.header, p.symbols, p.operands, p.extras, p.copies, p.body};
  return lengths[k];
}

}  // namespace

Result<std::vector<uint8_t>> partMajorBlock(const std::vector<uint8_t>& block, const std::vector<size_t>& lengths) {
  std::vector<MeshStreamParts> parts;
  std::vector<size_t> starts;
  size_t offset = 0;
  for (size_t length : lengths) {
    if (length > block.size() - offset) return Status::error("mesh block: stream past the end of its block");
    Result<MeshStreamParts> p = meshStreamParts(block.data() + offset, length);
    if (!p.ok()) return p.status();
    if (p.value().total() != length) return Status::error("mesh block: a stream's header does not state its length");
    parts.push_back(p.value());
    starts.push_back(offset);
    offset += length;
  }
  if (offset != block.size()) return Status::error("mesh block: bytes after the last stream");
  std::vector<uint8_t> out;
  out.reserve(block.size());
  for (int k = 0; k < kParts; ++k) {
    for (size_t s = 0; s < parts.size(); ++s) {
      uint64_t at = starts[s];
      for (int j = 0; j < k; ++j) at += partLength(parts[s], j);
      const uint8_t* from = block.data() + at;
      out.insert(out.end(), from, from + partLength(parts[s], k));
    }
  }
  return out;
}

Status streamsOfPartMajorBlock(const uint8_t* block, size_t size, size_t count, std::vector<uint8_t>& streams,
                               std::vector<std::pair<size_t, size_t>>& locations) {
  streams.clear();
  locations.clear();
  if (count > size) return Status::error("mesh block: more streams than bytes");
  // The headers come first, back to back: each states its own length and those of its parts.
  std::vector<MeshStreamParts> parts;  // at most one per 18 header bytes: no reserve(count)
  uint64_t region[kParts] = {0, 0, 0, 0, 0, 0};  // total length of each part over the streams
  for (size_t s = 0; s < count; ++s) {
    if (region[0] > size) return Status::error("mesh block: headers past the end of the block");
    Result<MeshStreamParts> p = meshStreamParts(block + region[0], size - size_t(region[0]));
    if (!p.ok()) return Status::error(p.error() + " (stream " + std::to_string(s) + " of its block)");
    parts.push_back(p.value());
    for (int k = 0; k < kParts; ++k) {
      region[k] += partLength(p.value(), k);
      if (region[k] > size) return Status::error("mesh block: the streams' parts do not fill their block");
    }
  }
  uint64_t total = 0;
  for (uint64_t r : region) total += r;
  if (total != size) return Status::error("mesh block: the streams' parts do not fill their block");
  // Cursor of each part's region, then the streams put back together.
  uint64_t cursor[kParts];
  for (int k = 0; k < kParts; ++k) cursor[k] = k ? cursor[k - 1] + region[k - 1] : 0;
  streams.reserve(size);
  locations.reserve(parts.size());
  for (const MeshStreamParts& p : parts) {
    const size_t start = streams.size();
    for (int k = 0; k < kParts; ++k) {
      const uint64_t n = partLength(p, k);
      streams.insert(streams.end(), block + cursor[k], block + cursor[k] + n);
      cursor[k] += n;
    }
    locations.emplace_back(start, streams.size() - start);
  }
  return {};
}

}  // namespace mepack
