#include "formats/zlib_stream.h"

#include <zlib.h>

namespace mepack {

std::vector<uint8_t> deflateBytes(const uint8_t* data, size_t size, int level,
                                  const std::string& dictionary) {
  z_stream zs{};
  deflateInit2(&zs, level, Z_DEFLATED, 15, 9, Z_DEFAULT_STRATEGY);
  if (!dictionary.empty()) {
    deflateSetDictionary(&zs, reinterpret_cast<const Bytef*>(dictionary.data()), uInt(dictionary.size()));
  }
  std::vector<uint8_t> out(deflateBound(&zs, uLong(size)) + 16);
  zs.next_in = const_cast<Bytef*>(data);
  zs.avail_in = uInt(size);
  zs.next_out = out.data();
  zs.avail_out = uInt(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

Result<std::vector<uint8_t>> inflateBytes(const uint8_t* data, size_t size, size_t expected_size,
                                          const std::string& dictionary) {
  if (expected_size > kMaxInflatedBytes) {
    return Status::error("compressed block declares " + std::to_string(expected_size) +
                         " bytes, more than the 1 GiB limit");
  }
  if (size > 0xFFFFFFFFu) return Status::error("compressed block too large");
  std::vector<uint8_t> out(expected_size);
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) return Status::error("zlib: cannot initialise inflate");
  zs.next_in = const_cast<Bytef*>(data);
  zs.avail_in = uInt(size);
  zs.next_out = out.data();
  zs.avail_out = uInt(out.size());
  int rc = inflate(&zs, Z_FINISH);
  if (rc == Z_NEED_DICT) {
    if (dictionary.empty()) {
      inflateEnd(&zs);
      return Status::error("compressed block needs a preset dictionary that was not given");
    }
    if (inflateSetDictionary(&zs, reinterpret_cast<const Bytef*>(dictionary.data()),
                             uInt(dictionary.size())) != Z_OK) {
      inflateEnd(&zs);
      return Status::error("compressed block was made with a different preset dictionary");
    }
    rc = inflate(&zs, Z_FINISH);
  }
  size_t produced = zs.total_out;
  std::string zmsg = zs.msg ? zs.msg : "error " + std::to_string(rc);
  inflateEnd(&zs);
  if (rc == Z_BUF_ERROR && produced == expected_size) {
    return Status::error("compressed block inflates to more than its declared " +
                         std::to_string(expected_size) + " bytes");
  }
  if (rc != Z_STREAM_END) {
    return Status::error(std::string("compressed block is corrupt or truncated (zlib: ") +
                         zmsg + ")");
  }
  if (produced != expected_size) {
    return Status::error("compressed block inflates to " + std::to_string(produced) +
                         " bytes, not the declared " + std::to_string(expected_size));
  }
  return out;
}

}  // namespace mepack
