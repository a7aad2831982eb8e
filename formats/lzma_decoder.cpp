#include "formats/lzma_decoder.h"

#include <cstring>
#include <string>

#include "formats/zlib_stream.h"

namespace mepack {
namespace {

constexpr uint32_t kTop = uint32_t(1) << 24;
constexpr uint32_t kNumStates = 12, kPosBitsMax = 4;
constexpr uint32_t kEndPosModelIndex = 14, kNumFullDistances = 128, kNumAlignBits = 4, kMatchMinLen = 2;

// Model offsets inside one array of probabilities (the layout of formats/js/mepack_lzma.js).
constexpr uint32_t kIsMatch = 0;
constexpr uint32_t kIsRep = kIsMatch + (kNumStates << kPosBitsMax);
constexpr uint32_t kIsRepG0 = kIsRep + kNumStates, kIsRepG1 = kIsRepG0 + kNumStates, kIsRepG2 = kIsRepG1 + kNumStates;
constexpr uint32_t kIsRep0Long = kIsRepG2 + kNumStates;
constexpr uint32_t kPosSlot = kIsRep0Long + (kNumStates << kPosBitsMax);  // 4 trees of 6 bits
constexpr uint32_t kSpecPos = kPosSlot + 4 * 64;
constexpr uint32_t kAlign = kSpecPos + 1 + kNumFullDistances - kEndPosModelIndex;
constexpr uint32_t kLen = kAlign + 16;  // choice, choice2, low[16][8], mid[16][8], high[256]
constexpr uint32_t kLenSize = 2 + 2 * (16 << 3) + 256;
constexpr uint32_t kRepLen = kLen + kLenSize;
constexpr uint32_t kLiteral = kRepLen + kLenSize;

// The range decoder over the untrusted input; `failed` is set (and zeros fed) once it runs out,
// so the caller's loop stays bounded and checks it where a decision depends on the data.
struct RangeDecoder {
  const uint8_t* in;
  const uint8_t* end;
  uint32_t range = 0xffffffffu, code = 0;
  bool truncated = false;

  uint8_t next() {
    if (in >= end) {
      truncated = true;
      return 0;
    }
    return *in++;
  }
  void normalize() {
    if (range < kTop) {
      range <<= 8;
      code = (code << 8) | next();
    }
  }
  uint32_t bit(uint16_t* p) {
    const uint32_t prob = *p;
    const uint32_t bound = (range >> 11) * prob;
    uint32_t b;
    if (code < bound) {
      range = bound;
      *p = uint16_t(prob + ((2048 - prob) >> 5));
      b = 0;
    } else {
      code -= bound;
      range -= bound;
      *p = uint16_t(prob - (prob >> 5));
      b = 1;
    }
    normalize();
    return b;
  }
  uint32_t direct(uint32_t count) {
    uint32_t v = 0;
    for (uint32_t i = 0; i < count; ++i) {
      range >>= 1;
      uint32_t b = 0;
      if (code >= range) {
        code -= range;
        b = 1;
      }
      v = (v << 1) | b;
      normalize();
    }
    return v;
  }
  uint32_t tree(uint16_t* probs, uint32_t levels) {
    uint32_t m = 1;
    for (uint32_t i = 0; i < levels; ++i) m = (m << 1) | bit(probs + m);
    return m - (uint32_t(1) << levels);
  }
  uint32_t reverseTree(uint16_t* probs, uint32_t levels) {
    uint32_t m = 1, symbol = 0;
    for (uint32_t i = 0; i < levels; ++i) {
      const uint32_t b = bit(probs + m);
      m = (m << 1) | b;
      symbol |= b << i;
    }
    return symbol;
  }
  uint32_t length(uint16_t* base, uint32_t pos_state) {
    if (!bit(base)) return tree(base + 2 + (pos_state << 3), 3);
    if (!bit(base + 1)) return 8 + tree(base + 2 + (16 << 3) + (pos_state << 3), 3);
    return 16 + tree(base + 2 + 2 * (16 << 3), 8);
  }
};

// Decodes into window[start, start + expected) (window[0, start) holds the preset). `what` names
// the stream in messages, as the liblzma-based decoder does ("lzma block", "lzma stream").
Status decodeInto(const uint8_t* data, size_t size, uint8_t* window, size_t limit, size_t start, uint32_t lc, uint32_t lp,
                  uint32_t pb, const std::string& what) {
  const size_t expected = limit - start;
  auto fail = [&](const std::string& message) { return Status::error(what + " " + message); };
  std::vector<uint16_t> probs(kLiteral + (size_t(0x300) << (lc + lp)), uint16_t(1024));
  RangeDecoder rc{data + 1, data + size};
  if (rc.next() != 0) return rc.truncated ? fail("is truncated") : fail("is corrupt");
  for (int i = 0; i < 4; ++i) rc.code = (rc.code << 8) | rc.next();
  if (rc.truncated) return fail("is truncated");

  uint8_t* out = window;
  uint16_t* p = probs.data();
  const size_t pb_mask = (size_t(1) << pb) - 1, lp_mask = (size_t(1) << lp) - 1;
  uint32_t state = 0, rep0 = 0, rep1 = 0, rep2 = 0, rep3 = 0;
  size_t pos = start;
  for (;;) {
    // Every symbol makes at least one byte or ends the stream, and a truncated input stops it at
    // the next symbol: the loop runs at most expected + 1 times.
    if (rc.truncated) return fail("is truncated");
    const uint32_t pos_state = uint32_t(pos & pb_mask);
    if (!rc.bit(p + kIsMatch + (state << kPosBitsMax) + pos_state)) {
      if (pos >= limit) return fail("decodes to more than its declared size");
      const uint32_t prev = pos > 0 ? out[pos - 1] : 0;
      uint16_t* base = p + kLiteral + 0x300 * ((uint32_t(pos & lp_mask) << lc) + (prev >> (8 - lc)));
      uint32_t symbol = 1;
      if (state >= 7) {
        uint32_t match_byte = out[pos - rep0 - 1];
        do {
          const uint32_t match_bit = (match_byte >> 7) & 1;
          match_byte <<= 1;
          const uint32_t b = rc.bit(base + ((1 + match_bit) << 8) + symbol);
          symbol = (symbol << 1) | b;
          if (match_bit != b) break;
        } while (symbol < 0x100);
      }
      while (symbol < 0x100) symbol = (symbol << 1) | rc.bit(base + symbol);
      out[pos++] = uint8_t(symbol - 0x100);
      state = state < 4 ? 0 : state < 10 ? state - 3 : state - 6;
      continue;
    }
    uint32_t len;
    if (rc.bit(p + kIsRep + state)) {
      if (pos >= limit) return fail("decodes to more than its declared size");
      if (pos == 0) return fail("is corrupt (a repeated match at the start)");
      if (!rc.bit(p + kIsRepG0 + state)) {
        if (!rc.bit(p + kIsRep0Long + (state << kPosBitsMax) + pos_state)) {
          state = state < 7 ? 9 : 11;
          out[pos] = out[pos - rep0 - 1];
          pos++;
          continue;
        }
      } else {
        uint32_t dist;
        if (!rc.bit(p + kIsRepG1 + state)) {
          dist = rep1;
        } else {
          if (!rc.bit(p + kIsRepG2 + state)) {
            dist = rep2;
          } else {
            dist = rep3;
            rep3 = rep2;
          }
          rep2 = rep1;
        }
        rep1 = rep0;
        rep0 = dist;
      }
      len = rc.length(p + kRepLen, pos_state);
      state = state < 7 ? 8 : 11;
    } else {
      rep3 = rep2;
      rep2 = rep1;
      rep1 = rep0;
      len = rc.length(p + kLen, pos_state);
      state = state < 7 ? 7 : 10;
      // The distance: a 6-bit slot under the length, then its low bits.
      const uint32_t slot = rc.tree(p + kPosSlot + (std::min<uint32_t>(len, 3) << 6), 6);
      if (slot < 4) {
        rep0 = slot;
      } else {
        const uint32_t direct_bits = (slot >> 1) - 1;
        uint32_t dist = (2 | (slot & 1)) << direct_bits;
        if (slot < kEndPosModelIndex) {
          dist += rc.reverseTree(p + kSpecPos + dist - slot, direct_bits);
        } else {
          dist += rc.direct(direct_bits - kNumAlignBits) << kNumAlignBits;
          dist += rc.reverseTree(p + kAlign, kNumAlignBits);
        }
        rep0 = dist;
      }
      if (rep0 == 0xffffffffu) {
        // End-of-payload marker: the block must be complete and the coder flushed.
        if (rc.truncated) return fail("is truncated");
        if (pos != limit) {
          return fail("decodes to " + std::to_string(pos - start) + " bytes, not the declared " + std::to_string(expected));
        }
        if (rc.code != 0) return fail("is corrupt (end marker)");
        if (rc.in != rc.end) return fail("has trailing bytes after its end marker");
        return Status();
      }
      if (pos >= limit) return fail("decodes to more than its declared size");
      if (rep0 >= pos) return fail("is corrupt (a match before the start)");
    }
    len += kMatchMinLen;
    if (len > limit - pos) return fail("decodes to more than its declared size");
    const uint8_t* from = out + (pos - rep0 - 1);
    uint8_t* to = out + pos;
    // Byte by byte: a match may overlap the bytes it makes (distance < length).
    if (rep0 + 1 >= len) {
      std::memcpy(to, from, len);
    } else {
      for (uint32_t i = 0; i < len; ++i) to[i] = from[i];
    }
    pos += len;
  }
}

}  // namespace

Result<std::vector<uint8_t>> lzmaDecodeBlock(const uint8_t* data, size_t size, size_t expected_size) {
  if (expected_size > kMaxInflatedBytes) return lzmaDecodeBlockInto(data, size, nullptr, expected_size);
  std::vector<uint8_t> out(expected_size);
  MEPACK_RETURN_IF_ERROR(lzmaDecodeBlockInto(data, size, out.data(), expected_size));
  return out;
}

Result<LzmaProperties> checkLzmaBlockHeader(const uint8_t* data, size_t size, size_t expected_size) {
  if (expected_size > kMaxInflatedBytes) {
    return Status::error("compressed block declares " + std::to_string(expected_size) +
                         " bytes, more than the 1 GiB limit");
  }
  if (size < 1) return Status::error("lzma block is empty");
  const uint32_t props = data[0];
  const LzmaProperties p{props % 9, props / 9 % 5, props / 45};
  if (props >= 9 * 5 * 5 || p.lc + p.lp > 4) return Status::error("lzma block has bad properties");
  return p;
}

Result<LzmaProperties> checkLzmaPresetHeader(const uint8_t* data, size_t size, size_t expected_size,
                                             size_t preset_size) {
  if (expected_size > kMaxInflatedBytes) {
    return Status::error("lzma stream declares " + std::to_string(expected_size) + " bytes, more than the 1 GiB limit");
  }
  if (preset_size > kMaxInflatedBytes) return Status::error("lzma preset dictionary too large");
  if (size < 1) return Status::error("lzma stream is empty");
  const uint32_t props = data[0];
  if (props > 4) return Status::error("lzma stream with a preset dictionary has bad properties (lc > 4, lp or pb not 0)");
  return LzmaProperties{props, 0, 0};
}

Status lzmaDecodeBlockInto(const uint8_t* data, size_t size, uint8_t* out, size_t expected_size) {
  Result<LzmaProperties> p = checkLzmaBlockHeader(data, size, expected_size);
  if (!p.ok()) return p.status();
  return decodeInto(data, size, out, expected_size, 0, p.value().lc, p.value().lp, p.value().pb, "lzma block");
}

Result<std::vector<uint8_t>> lzmaDecodeWithPreset(const uint8_t* data, size_t size, size_t expected_size,
                                                  const uint8_t* preset, size_t preset_size) {
  Result<LzmaProperties> p = checkLzmaPresetHeader(data, size, expected_size, preset_size);
  if (!p.ok()) return p.status();
  std::vector<uint8_t> window(preset_size + expected_size);
  if (preset_size) std::memcpy(window.data(), preset, preset_size);
  MEPACK_RETURN_IF_ERROR(lzmaDecodeWithPresetInto(data, size, window.data(), preset_size, expected_size));
  if (preset_size) window.erase(window.begin(), window.begin() + std::ptrdiff_t(preset_size));
  return window;
}

Status lzmaDecodeWithPresetInto(const uint8_t* data, size_t size, uint8_t* window, size_t preset_size,
                                size_t expected_size) {
  Result<LzmaProperties> p = checkLzmaPresetHeader(data, size, expected_size, preset_size);
  if (!p.ok()) return p.status();
  return decodeInto(data, size, window, preset_size + expected_size, preset_size, p.value().lc, 0, 0, "lzma stream");
}

}  // namespace mepack
