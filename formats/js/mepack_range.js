// Adaptive binary range decoder of geometry stream version 4, bit-exact with
// formats/mesh_stream_codec_entropy.h (LZMA's range coder; 16-bit probabilities whose learning
// rate is 1/(n + 2) after n events, down to 1/kRateLimit). All arithmetic stays below 2^32, so
// plain numbers with `>>> 0` reproduce the C++ uint32 results. The probability models of one
// stream live in one typed array; `V4` gives each model family's offset in it
// (formats/mesh_stream_codec.cpp, V4Models).
const kRateLimit = 40;
const kRates = Uint32Array.from({ length: kRateLimit - 1 }, (_, n) => Math.floor(65536 / (n + 2)));
const kTop = 1 << 24;

// Offsets of the model families: symbols[11] (4-level trees, 16 models each), operands and
// extras (8-level trees), positions[2][5] and normals[2][5] (numbers: a 5-level length tree
// and 32 models for the second bit), floats[4] (8-level trees).
export const V4 = (() => {
  const symbols = 0, operands = symbols + 11 * 16, extras = operands + 256, positions = extras + 256;
  const normals = positions + 10 * 64, floats = normals + 10 * 64, size = floats + 4 * 256;
  return { symbols, operands, extras, positions, normals, floats, size };
})();

export class RangeDecoder {
  constructor(bytes, modelCount) {
    this.bytes = bytes;
    this.pos = 0;
    this.range = 0xffffffff;
    this.code = 0;
    this.p = new Uint16Array(modelCount).fill(32768);
    this.n = new Uint8Array(modelCount);
    for (let i = 0; i < 4; i++) this.code = ((this.code << 8) | this.next()) >>> 0;
  }
  // Bytes past the end read as 0 (the encoder drops trailing zero bytes).
  next() {
    return this.pos < this.bytes.length ? this.bytes[this.pos++] : 0;
  }
  allConsumed() {
    return this.pos === this.bytes.length;
  }
  bit(i) {
    const p = this.p[i], n = this.n[i];
    const bound = (this.range >>> 16) * p;
    const rate = kRates[n];
    if (n < kRateLimit - 2) this.n[i] = n + 1;
    let b;
    if (this.code < bound) {
      this.range = bound;
      this.p[i] = p + (((65536 - p) * rate) >>> 16);
      b = 0;
    } else {
      this.code -= bound;
      this.range -= bound;
      this.p[i] = p - ((p * rate) >>> 16);
      b = 1;
    }
    while (this.range < kTop) {
      this.range = (this.range * 256) >>> 0;
      this.code = ((this.code << 8) | this.next()) >>> 0;
    }
    return b;
  }
  direct(count) {
    let v = 0;
    for (let i = 0; i < count; i++) {
      this.range = this.range >>> 1;
      let b = 0;
      if (this.code >= this.range) {
        this.code -= this.range;
        b = 1;
      }
      v = (v << 1) | b;
      while (this.range < kTop) {
        this.range = (this.range * 256) >>> 0;
        this.code = ((this.code << 8) | this.next()) >>> 0;
      }
    }
    return v;
  }
  // A bit tree of `levels` levels whose models start at `offset` (node 1 is the root).
  tree(offset, levels) {
    let m = 1;
    for (let i = 0; i < levels; i++) m = (m << 1) | this.bit(offset + m);
    return m - (1 << levels);
  }
  // A number of the model at `offset`: its bit length, the bit below the leading one, the rest
  // raw. Returns -1 when the length exceeds maxBits.
  number(offset, maxBits) {
    const n = this.tree(offset, 5);
    if (n > maxBits) return -1;
    if (n < 2) return n;
    let v = (2 | this.bit(offset + 32 + n)) << (n - 2);
    if (n > 2) v |= this.direct(n - 2);
    return v;
  }
}

// Bit length of v (0 for 0) and its context class 0..4 (formats/mesh_stream_codec_entropy.h).
export function bitLength(v) {
  return v === 0 ? 0 : 32 - Math.clz32(v);
}
export function lengthClass(n) {
  return n === 0 ? 0 : n <= 1 ? 1 : n <= 3 ? 2 : n <= 6 ? 3 : 4;
}
