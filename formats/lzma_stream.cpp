#include "formats/lzma_stream.h"

#include <algorithm>
#include <string>

#include <lzma.h>

#include "formats/lzma_decoder.h"
#include "formats/zlib_stream.h"

namespace mepack {
namespace {

constexpr uint32_t kLiteralContextBits = 2, kLiteralPositionBits = 0, kPositionBits = 0;

lzma_options_lzma blockOptions(uint32_t lc, uint32_t lp, uint32_t pb, size_t size) {
  lzma_options_lzma opt;
  lzma_lzma_preset(&opt, 9 | LZMA_PRESET_EXTREME);
  opt.lc = lc;
  opt.lp = lp;
  opt.pb = pb;
  // The whole block fits the dictionary, so every earlier byte may be matched.
  opt.dict_size = uint32_t(std::max<size_t>(LZMA_DICT_SIZE_MIN, std::min<size_t>(size, kMaxInflatedBytes)));
  return opt;
}

// Raw LZMA1 encoding of data with `opt`, after one leading byte (the properties the decoder
// needs); empty on failure.
std::vector<uint8_t> encodeRaw(const uint8_t* data, size_t size, const lzma_options_lzma& options, uint8_t first_byte) {
  lzma_options_lzma opt = options;
  lzma_filter filters[2] = {{LZMA_FILTER_LZMA1, &opt}, {LZMA_VLI_UNKNOWN, nullptr}};
  lzma_stream strm = LZMA_STREAM_INIT;
  std::vector<uint8_t> out;
  if (lzma_raw_encoder(&strm, filters) != LZMA_OK) return out;
  out.resize(1 + size + size / 4 + 4096);
  out[0] = first_byte;
  strm.next_in = data;
  strm.avail_in = size;
  strm.next_out = out.data() + 1;
  strm.avail_out = out.size() - 1;
  lzma_ret ret;
  while ((ret = lzma_code(&strm, LZMA_FINISH)) == LZMA_OK) {
    if (strm.avail_out == 0) {  // incompressible input: grow
      const size_t used = out.size();
      out.resize(used * 2);
      strm.next_out = out.data() + used;
      strm.avail_out = out.size() - used;
    }
  }
  const size_t produced = 1 + size_t(strm.total_out);
  lzma_end(&strm);
  if (ret != LZMA_STREAM_END) return {};
  out.resize(produced);
  return out;
}

// Decodes the raw LZMA1 data after the leading byte into exactly expected_size bytes. Untrusted:
// the output buffer is bounded by the declared size (the caller checked it against the limit).
// `sized` names the data in the size errors ("compressed block"), `coded` in the others
// ("lzma block").
Result<std::vector<uint8_t>> decodeRaw(const uint8_t* data, size_t size, size_t expected_size,
                                       const lzma_options_lzma& options, const char* sized, const char* coded) {
  lzma_options_lzma opt = options;
  lzma_filter filters[2] = {{LZMA_FILTER_LZMA1, &opt}, {LZMA_VLI_UNKNOWN, nullptr}};
  lzma_stream strm = LZMA_STREAM_INIT;
  if (lzma_raw_decoder(&strm, filters) != LZMA_OK) return Status::error("lzma: cannot initialise the decoder");
  // One byte more than declared: data that decodes to more than its size fills it.
  std::vector<uint8_t> out(expected_size + 1);
  strm.next_in = data + 1;
  strm.avail_in = size - 1;
  strm.next_out = out.data();
  strm.avail_out = out.size();
  lzma_ret ret;
  do {
    ret = lzma_code(&strm, LZMA_FINISH);
  } while (ret == LZMA_OK && strm.avail_out > 0);  // liblzma answers LZMA_BUF_ERROR once stuck
  const size_t produced = size_t(strm.total_out);
  const size_t left = strm.avail_in;
  lzma_end(&strm);
  const std::string declared = std::to_string(expected_size);
  if (produced > expected_size) {
    return Status::error(std::string(sized) + " decodes to more than its declared " + declared + " bytes");
  }
  if (ret != LZMA_STREAM_END) {
    return Status::error(std::string(coded) + " is corrupt or truncated (liblzma error " + std::to_string(int(ret)) + ")");
  }
  if (produced != expected_size) {
    return Status::error(std::string(sized) + " decodes to " + std::to_string(produced) + " bytes, not the declared " + declared);
  }
  if (left != 0) return Status::error(std::string(coded) + " has trailing bytes after its end marker");
  out.resize(expected_size);
  return out;
}

}  // namespace

std::vector<uint8_t> lzmaBytes(const uint8_t* data, size_t size) {
  return lzmaBytesWith(data, size, kLiteralContextBits, kLiteralPositionBits, kPositionBits);
}

std::vector<uint8_t> lzmaBytesWith(const uint8_t* data, size_t size, uint32_t lc, uint32_t lp, uint32_t pb) {
  if (lc + lp > 4 || pb > 4) return {};
  return encodeRaw(data, size, blockOptions(lc, lp, pb, size), uint8_t(lc + 9 * lp + 45 * pb));
}

Result<std::vector<uint8_t>> unlzmaBytes(const uint8_t* data, size_t size, size_t expected_size) {
  Result<LzmaProperties> p = checkLzmaBlockHeader(data, size, expected_size);
  if (!p.ok()) return p.status();
  return decodeRaw(data, size, expected_size, blockOptions(p.value().lc, p.value().lp, p.value().pb, expected_size),
                   "compressed block", "lzma block");
}

// ---- with a preset dictionary (MEPACK_properties "compression": "lzma"): lp = pb = 0 ----

std::vector<uint8_t> lzmaBytesWithPreset(const uint8_t* data, size_t size, const std::string& preset,
                                         uint32_t literal_context_bits) {
  const uint32_t lc = std::min<uint32_t>(literal_context_bits, 4);
  // The window holds the preset and the whole stream, so every earlier byte may be matched.
  lzma_options_lzma opt = blockOptions(lc, 0, 0, size + preset.size());
  if (!preset.empty()) {
    opt.preset_dict = reinterpret_cast<const uint8_t*>(preset.data());
    opt.preset_dict_size = uint32_t(preset.size());
  }
  return encodeRaw(data, size, opt, uint8_t(lc));
}

Result<std::vector<uint8_t>> unlzmaBytesWithPreset(const uint8_t* data, size_t size, size_t expected_size,
                                                   const std::string& preset) {
  Result<LzmaProperties> p = checkLzmaPresetHeader(data, size, expected_size, preset.size());
  if (!p.ok()) return p.status();
  const uint32_t props = p.value().lc;
  lzma_options_lzma opt = blockOptions(props, 0, 0, expected_size + preset.size());
  if (!preset.empty()) {
    opt.preset_dict = reinterpret_cast<const uint8_t*>(preset.data());
    opt.preset_dict_size = uint32_t(preset.size());
  }
  return decodeRaw(data, size, expected_size, opt, "lzma stream", "lzma stream");
}

}  // namespace mepack
