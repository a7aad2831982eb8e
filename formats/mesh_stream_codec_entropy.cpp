#include "formats/mesh_stream_codec_entropy.h"

#include <cstddef>

namespace mepack {

void RangeEncoder::shiftLow() {
  // LZMA's carry handling: a byte is held back (cache_) while a carry may still reach it.
  if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
    const uint8_t carry = uint8_t(low_ >> 32);
    uint8_t temp = cache_;
    do {
      out_.push_back(uint8_t(temp + carry));
      temp = 0xFF;
    } while (--cache_size_ != 0);
    cache_ = uint8_t(low_ >> 24);
  }
  ++cache_size_;
  low_ = (low_ & 0x00FFFFFFu) << 8;
}

std::vector<uint8_t> RangeEncoder::finish() {
  // Any number in [low, low + range) decodes alike: take the one with the most trailing zero
  // bits (range >= 2^24, so at least 24), whose zero bytes need not be sent.
  for (int k = 32; k >= 0; --k) {
    const uint64_t x = (low_ + range_ - 1) & ~((uint64_t(1) << k) - 1);
    if (x >= low_) {
      low_ = x;
      break;
    }
  }
  for (int i = 0; i < 5; ++i) shiftLow();
  // The first byte is the top of a number below the initial range 2^32: always 0.
  size_t end = out_.size();
  while (end > 1 && out_[end - 1] == 0) --end;
  return std::vector<uint8_t>(out_.begin() + 1, out_.begin() + std::ptrdiff_t(end));
}

void NumberModel::encode(RangeEncoder& rc, uint32_t value) {
  const int n = bitLength(value);
  length.encode(rc, uint32_t(n));
  if (n >= 2) {
    rc.bit(second[n], int((value >> (n - 2)) & 1));
    if (n > 2) rc.direct(value & ((1u << (n - 2)) - 1), n - 2);
  }
}

bool NumberModel::decode(RangeDecoder& rc, int max_bits, uint32_t& value) {
  const int n = int(length.decode(rc));
  if (n > max_bits) return false;
  if (n == 0) {
    value = 0;
  } else if (n == 1) {
    value = 1;
  } else {
    value = (2u | uint32_t(rc.bit(second[n]))) << (n - 2);
    if (n > 2) value |= rc.direct(n - 2);
  }
  return true;
}

}  // namespace mepack
