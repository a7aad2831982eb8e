// Entropy coder of geometry stream version 4 (MEPACK_mesh_compression): an adaptive binary
// range coder in integer arithmetic, so that the JavaScript decoder (formats/js/mepack_range.js)
// reproduces it bit for bit.
//
// Deflate, which versions 1-3 rely on, codes bytes with one Huffman table per block and finds
// repeated strings; prediction residuals and traversal symbols are neither byte-aligned nor
// repeated strings, but skewed distributions that depend on their neighbours. Here every
// decision is a binary event with its own adaptive probability (LZMA's range coder, with a
// count-based learning rate that starts at 1/2 and settles at 1/kRateLimit, so that the few
// hundred events of a small primitive are already coded near their empirical entropy), and
// numbers are coded as their bit length (a 5-level bit tree under a context) plus the bits below
// the leading one (the first adaptive, the others raw). Byte layout and decoding steps:
// docs/extensions/MEPACK_mesh_compression.md, "Bit-stream layout (version 4)".
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace mepack {

constexpr int kRangeProbBits = 16;
constexpr uint32_t kRangeTop = uint32_t(1) << 24;
// Learning rate 1/(n + 2) after n events, down to 1/kRateLimit.
constexpr uint32_t kRateLimit = 40;

struct BitModel {
  uint16_t p = 1u << (kRangeProbBits - 1);  // probability of a 0, in 1/65536
  uint8_t n = 0;                            // events seen, capped at kRateLimit - 2
  void update(int bit) {
    const uint32_t rate = 65536u / (uint32_t(n) + 2);
    if (n < kRateLimit - 2) ++n;
    if (bit) p = uint16_t(p - ((uint32_t(p) * rate) >> 16));
    else p = uint16_t(p + (((65536u - p) * rate) >> 16));
  }
};

class RangeEncoder {
 public:
  void bit(BitModel& m, int b) {
    const uint32_t bound = (range_ >> kRangeProbBits) * m.p;
    if (b) {
      low_ += bound;
      range_ -= bound;
    } else {
      range_ = bound;
    }
    m.update(b);
    while (range_ < kRangeTop) {
      range_ <<= 8;
      shiftLow();
    }
  }
  // `count` (<= 24) raw bits of value, most significant first, each at probability 1/2.
  void direct(uint32_t value, int count) {
    for (int i = count - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1) low_ += range_;
      while (range_ < kRangeTop) {
        range_ <<= 8;
        shiftLow();
      }
    }
  }
  // Flushes and returns the bytes: the final number is chosen in the last interval with as many
  // trailing zero bits as possible, trailing zero bytes are dropped (the decoder reads zeros past
  // the end), and so is the first byte of LZMA's layout (always 0).
  std::vector<uint8_t> finish();

 private:
  void shiftLow();
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  std::vector<uint8_t> out_;
};

// Decoder over untrusted bytes: reads past the end return 0 (the encoder drops trailing zero
// bytes); the caller checks allConsumed() once everything is decoded, so that no byte is left.
// The work is bounded by the number of decisions the caller asks for, not by the bytes.
class RangeDecoder {
 public:
  RangeDecoder(const uint8_t* data, size_t size) : data_(data), size_(size) {
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next();
  }
  int bit(BitModel& m) {
    const uint32_t bound = (range_ >> kRangeProbBits) * m.p;
    int b;
    if (code_ < bound) {
      range_ = bound;
      b = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      b = 1;
    }
    m.update(b);
    while (range_ < kRangeTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
    return b;
  }
  uint32_t direct(int count) {
    uint32_t v = 0;
    for (int i = 0; i < count; ++i) {
      range_ >>= 1;
      uint32_t b = 0;
      if (code_ >= range_) {
        code_ -= range_;
        b = 1;
      }
      v = (v << 1) | b;
      while (range_ < kRangeTop) {
        range_ <<= 8;
        code_ = (code_ << 8) | next();
      }
    }
    return v;
  }
  bool allConsumed() const { return pos_ == size_; }

 private:
  uint32_t next() { return pos_ < size_ ? data_[pos_++] : 0; }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_ = 0;
};

// A bit tree of `levels` levels (values 0 .. 2^levels - 1), most significant bit first.
template <int Levels>
struct BitTree {
  BitModel node[1 << Levels];
  void encode(RangeEncoder& rc, uint32_t value) {
    uint32_t m = 1;
    for (int i = Levels - 1; i >= 0; --i) {
      const int b = (value >> i) & 1;
      rc.bit(node[m], b);
      m = (m << 1) | uint32_t(b);
    }
  }
  uint32_t decode(RangeDecoder& rc) {
    uint32_t m = 1;
    for (int i = 0; i < Levels; ++i) m = (m << 1) | uint32_t(rc.bit(node[m]));
    return m - (1u << Levels);
  }
};

// Numbers below 2^24 as bit length n (5-level tree), then, for n >= 2, the bit below the leading
// one (adaptive, one model per n) and the n - 2 bits under it (raw).
struct NumberModel {
  BitTree<5> length;
  BitModel second[32];
  void encode(RangeEncoder& rc, uint32_t value);
  // Returns false when the length exceeds max_bits (the value would not fit).
  bool decode(RangeDecoder& rc, int max_bits, uint32_t& value);
};

// Bit length of v (0 for 0).
inline int bitLength(uint32_t v) {
  int n = 0;
  while (v) {
    ++n;
    v >>= 1;
  }
  return n;
}

// Context class of a bit length, 0..4 (how large the neighbouring residuals were).
inline int lengthClass(int n) { return n == 0 ? 0 : n <= 1 ? 1 : n <= 3 ? 2 : n <= 6 ? 3 : 4; }

}  // namespace mepack
