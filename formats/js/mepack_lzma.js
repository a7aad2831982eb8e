// Decoder of MEPACK_mesh_compression blocks with "compression": "lzma" (formats/lzma_stream.h):
// one properties byte (lc + 9 lp + 45 pb), then raw LZMA1 data (Igor Pavlov's LZ77 + range
// coder, as in the LZMA SDK's reference decoder LzmaSpec.cpp) that must end with the
// end-of-payload marker exactly when `expectedSize` bytes have been made. Untrusted input: the
// output is allocated once at the declared size (at most 1 GiB, as for inflate), every match
// distance is checked against the bytes made so far, and reading past the input is an error.
const kMaxBlockBytes = 2 ** 30;
const kTop = 1 << 24;
const kNumStates = 12, kPosBitsMax = 4;
const kEndPosModelIndex = 14, kNumFullDistances = 128, kNumAlignBits = 4, kMatchMinLen = 2;

// Model offsets inside one Uint16Array of probabilities.
const IS_MATCH = 0;
const IS_REP = IS_MATCH + (kNumStates << kPosBitsMax);
const IS_REP_G0 = IS_REP + kNumStates, IS_REP_G1 = IS_REP_G0 + kNumStates, IS_REP_G2 = IS_REP_G1 + kNumStates;
const IS_REP0_LONG = IS_REP_G2 + kNumStates;
const POS_SLOT = IS_REP0_LONG + (kNumStates << kPosBitsMax);  // 4 trees of 6 bits
const SPEC_POS = POS_SLOT + 4 * 64;
const ALIGN = SPEC_POS + 1 + kNumFullDistances - kEndPosModelIndex;
const LEN = ALIGN + 16;  // choice, choice2, low[16][8], mid[16][8], high[256]
const kLenSize = 2 + 2 * (16 << 3) + 256;
const REP_LEN = LEN + kLenSize;
const LITERAL = REP_LEN + kLenSize;

function fail(message) {
  throw new Error(`MEPACK_mesh_compression: lzma block ${message}`);
}

// `preset` (optional, MEPACK_properties "compression": "lzma"; formats/lzma_stream.h
// lzmaBytesWithPreset): a Uint8Array the window starts with, so matches may reach into it; the
// properties byte must then have lp = pb = 0. The result holds only the decoded bytes.
export function unlzma(bytes, expectedSize, preset = null) {
  if (!Number.isInteger(expectedSize) || expectedSize < 0 || expectedSize > kMaxBlockBytes) fail('declares too many bytes');
  if (bytes.length < 1) fail('is empty');
  const props = bytes[0];
  const lc = props % 9, lp = Math.floor(props / 9) % 5, pb = Math.floor(props / 45);
  if (props >= 225 || lc + lp > 4) fail('has bad properties');
  if (preset && props > 4) fail('with a preset dictionary has position bits');
  const probs = new Uint16Array(LITERAL + (0x300 << (lc + lp))).fill(1024);
  // With a preset the window is preset + output: `pos` counts from the preset's start, and
  // `limit` is where the declared output ends.
  const start = preset ? preset.length : 0;
  const limit = start + expectedSize;
  const out = new Uint8Array(limit);
  if (preset) out.set(preset);
  const end = bytes.length;
  let inPos = 1;
  const next = () => {
    if (inPos >= end) fail('is truncated');
    return bytes[inPos++];
  };
  if (next() !== 0) fail('is corrupt');
  let range = 0xffffffff, code = 0;
  for (let i = 0; i < 4; i++) code = ((code << 8) | next()) >>> 0;

  const bit = (i) => {
    const p = probs[i];
    const bound = (range >>> 11) * p;
    let b;
    if (code < bound) {
      range = bound;
      probs[i] = p + ((2048 - p) >>> 5);
      b = 0;
    } else {
      code -= bound;
      range -= bound;
      probs[i] = p - (p >>> 5);
      b = 1;
    }
    if (range < kTop) {
      range = (range * 256) >>> 0;
      code = ((code << 8) | next()) >>> 0;
    }
    return b;
  };
  const direct = (count) => {
    let v = 0;
    for (let i = 0; i < count; i++) {
      range = range >>> 1;
      let b = 0;
      if (code >= range) {
        code -= range;
        b = 1;
      }
      v = v * 2 + b;
      if (range < kTop) {
        range = (range * 256) >>> 0;
        code = ((code << 8) | next()) >>> 0;
      }
    }
    return v;
  };
  const tree = (offset, levels) => {
    let m = 1;
    for (let i = 0; i < levels; i++) m = (m << 1) | bit(offset + m);
    return m - (1 << levels);
  };
  const reverseTree = (offset, levels) => {
    let m = 1, symbol = 0;
    for (let i = 0; i < levels; i++) {
      const b = bit(offset + m);
      m = (m << 1) | b;
      symbol |= b << i;
    }
    return symbol;
  };
  const length = (base, posState) => {
    if (!bit(base)) return tree(base + 2 + (posState << 3), 3);
    if (!bit(base + 1)) return 8 + tree(base + 2 + (16 << 3) + (posState << 3), 3);
    return 16 + tree(base + 2 + 2 * (16 << 3), 8);
  };

  const pbMask = (1 << pb) - 1, lpMask = (1 << lp) - 1;
  let state = 0, rep0 = 0, rep1 = 0, rep2 = 0, rep3 = 0, pos = start;
  for (;;) {
    const posState = pos & pbMask;
    if (!bit(IS_MATCH + (state << kPosBitsMax) + posState)) {
      if (pos >= limit) fail('decodes to more than its declared size');
      const prev = pos > 0 ? out[pos - 1] : 0;
      const base = LITERAL + 0x300 * (((pos & lpMask) << lc) + (prev >>> (8 - lc)));
      let symbol = 1;
      if (state >= 7) {
        let matchByte = out[pos - rep0 - 1];
        do {
          const matchBit = (matchByte >>> 7) & 1;
          matchByte <<= 1;
          const b = bit(base + ((1 + matchBit) << 8) + symbol);
          symbol = (symbol << 1) | b;
          if (matchBit !== b) break;
        } while (symbol < 0x100);
      }
      // The hot loop: bit() written out (the literal's remaining bits under their prefix).
      while (symbol < 0x100) {
        const i = base + symbol, p = probs[i];
        const bound = (range >>> 11) * p;
        if (code < bound) {
          range = bound;
          probs[i] = p + ((2048 - p) >>> 5);
          symbol <<= 1;
        } else {
          code -= bound;
          range -= bound;
          probs[i] = p - (p >>> 5);
          symbol = (symbol << 1) | 1;
        }
        if (range < kTop) {
          if (inPos >= end) fail('is truncated');
          range = (range * 256) >>> 0;
          code = ((code << 8) | bytes[inPos++]) >>> 0;
        }
      }
      out[pos++] = symbol - 0x100;
      state = state < 4 ? 0 : state < 10 ? state - 3 : state - 6;
      continue;
    }
    let len;
    if (bit(IS_REP + state)) {
      if (pos >= limit) fail('decodes to more than its declared size');
      if (pos === 0) fail('is corrupt (a repeated match at the start)');
      if (!bit(IS_REP_G0 + state)) {
        if (!bit(IS_REP0_LONG + (state << kPosBitsMax) + posState)) {
          state = state < 7 ? 9 : 11;
          out[pos] = out[pos - rep0 - 1];
          pos++;
          continue;
        }
      } else {
        let dist;
        if (!bit(IS_REP_G1 + state)) {
          dist = rep1;
        } else {
          if (!bit(IS_REP_G2 + state)) {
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
      len = length(REP_LEN, posState);
      state = state < 7 ? 8 : 11;
    } else {
      rep3 = rep2;
      rep2 = rep1;
      rep1 = rep0;
      len = length(LEN, posState);
      state = state < 7 ? 7 : 10;
      // The distance: a 6-bit slot under the length, then its low bits.
      const slot = tree(POS_SLOT + (Math.min(len, 3) << 6), 6);
      if (slot < 4) {
        rep0 = slot;
      } else {
        const directBits = (slot >>> 1) - 1;
        let dist = (2 | (slot & 1)) * 2 ** directBits;
        if (slot < kEndPosModelIndex) {
          dist += reverseTree(SPEC_POS + dist - slot, directBits);
        } else {
          dist += direct(directBits - kNumAlignBits) * 16;
          dist += reverseTree(ALIGN, kNumAlignBits);
        }
        rep0 = dist;
      }
      if (rep0 === 0xffffffff) {
        // End-of-payload marker: the block must be complete and the coder flushed.
        if (pos !== limit) fail(`decodes to ${pos - start} bytes, not the declared ${expectedSize}`);
        if (code !== 0) fail('is corrupt (end marker)');
        if (inPos !== end) fail('has trailing bytes after its end marker');
        return start ? out.subarray(start) : out;
      }
      if (pos >= limit) fail('decodes to more than its declared size');
      if (rep0 >= pos) fail('is corrupt (a match before the start)');
    }
    len += kMatchMinLen;
    if (len > limit - pos) fail('decodes to more than its declared size');
    const from = pos - rep0 - 1;
    for (let i = 0; i < len; i++) out[pos + i] = out[from + i];
    pos += len;
  }
}
