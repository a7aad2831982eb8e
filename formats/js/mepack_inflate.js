// zlib (RFC 1950/1951) inflate for MEPACK_* streams, with a preset dictionary and a hard output
// limit: the caller states the exact inflated size (from the glTF JSON) and anything else is an
// error, so a decompression bomb costs no more memory than the declared size.
// inflateAsync() uses the browser's native DecompressionStream('deflate') when there is one and
// no preset dictionary; inflateSync() is the small pure-JS decoder (after Mark Adler's puff.c).

const kMaxInflatedBytes = 1 << 30;
const kLengthBase = [3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258];
const kLengthExtra = [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0];
const kDistBase = [1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577];
const kDistExtra = [0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13];
const kCodeLengthOrder = [16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15];

export function adler32(bytes) {
  let a = 1, b = 0;
  for (let i = 0; i < bytes.length; ) {
    const end = Math.min(bytes.length, i + 3800);
    for (; i < end; i++) {
      a += bytes[i];
      b += a;
    }
    a %= 65521;
    b %= 65521;
  }
  return ((b << 16) | a) >>> 0;
}

// Canonical Huffman table: counts per length and symbols in code order (puff.c's construct()).
function huffman(lengths, offset, n) {
  const count = new Uint16Array(16), offs = new Uint16Array(16), symbol = new Uint16Array(n);
  for (let i = 0; i < n; i++) count[lengths[offset + i]]++;
  count[0] = 0;
  let left = 1;
  for (let len = 1; len < 16; len++) {
    left = (left << 1) - count[len];
    if (left < 0) throw new Error('inflate: over-subscribed Huffman code');
  }
  for (let len = 1; len < 15; len++) offs[len + 1] = offs[len] + count[len];
  for (let s = 0; s < n; s++) if (lengths[offset + s]) symbol[offs[lengths[offset + s]]++] = s;
  return { count, symbol };
}

let fixedTables = null;
function fixed() {
  if (!fixedTables) {
    const l = new Uint8Array(320);
    for (let i = 0; i < 288; i++) l[i] = i < 144 ? 8 : i < 256 ? 9 : i < 280 ? 7 : 8;
    for (let i = 288; i < 318; i++) l[i] = 5;
    fixedTables = { lit: huffman(l, 0, 288), dist: huffman(l, 288, 30) };
  }
  return fixedTables;
}

// Inflates a zlib stream that must decode to exactly expectedLength bytes.
export function inflateSync(data, expectedLength, dictionary = null) {
  if (!(expectedLength >= 0) || expectedLength > kMaxInflatedBytes) throw new Error('inflate: declared size over the 1 GiB limit');
  if (data.length < 2) throw new Error('inflate: truncated zlib header');
  const cmf = data[0], flg = data[1];
  if ((cmf & 15) !== 8 || ((cmf << 8) | flg) % 31 !== 0) throw new Error('inflate: not a zlib stream');
  let pos = 2, start = 0;
  if (flg & 0x20) {
    if (!dictionary) throw new Error('inflate: stream needs a preset dictionary that was not given');
    if (data.length < 6) throw new Error('inflate: truncated zlib header');
    const want = ((data[2] << 24) | (data[3] << 16) | (data[4] << 8) | data[5]) >>> 0;
    if (adler32(dictionary) !== want) throw new Error('inflate: stream was made with a different preset dictionary');
    pos = 6;
    start = dictionary.length;
  }
  const out = new Uint8Array(start + expectedLength);
  if (start) out.set(dictionary, 0);
  let outPos = start, bitBuf = 0, bitCnt = 0;
  const bits = (n) => {
    while (bitCnt < n) {
      if (pos >= data.length) throw new Error('inflate: stream is truncated');
      bitBuf |= data[pos++] << bitCnt;
      bitCnt += 8;
    }
    const v = bitBuf & ((1 << n) - 1);
    bitBuf >>>= n;
    bitCnt -= n;
    return v;
  };
  const decode = (h) => {
    let code = 0, first = 0, index = 0;
    for (let len = 1; len < 16; len++) {
      code |= bits(1);
      const c = h.count[len];
      if (code - c < first) return h.symbol[index + (code - first)];
      index += c;
      first = (first + c) << 1;
      code <<= 1;
    }
    throw new Error('inflate: invalid Huffman code');
  };
  let last = 0;
  while (!last) {
    last = bits(1);
    const type = bits(2);
    if (type === 0) {
      bitBuf = 0;
      bitCnt = 0;
      if (pos + 4 > data.length) throw new Error('inflate: stream is truncated');
      const len = data[pos] | (data[pos + 1] << 8), nlen = data[pos + 2] | (data[pos + 3] << 8);
      pos += 4;
      if (len !== (~nlen & 0xffff)) throw new Error('inflate: bad stored block length');
      if (pos + len > data.length) throw new Error('inflate: stream is truncated');
      if (outPos + len > out.length) throw new Error('inflate: stream inflates to more than its declared size');
      out.set(data.subarray(pos, pos + len), outPos);
      pos += len;
      outPos += len;
      continue;
    }
    let lit, dist;
    if (type === 1) {
      ({ lit, dist } = fixed());
    } else if (type === 2) {
      const nlen = bits(5) + 257, ndist = bits(5) + 1, ncode = bits(4) + 4;
      if (nlen > 286 || ndist > 30) throw new Error('inflate: bad dynamic block counts');
      const lengths = new Uint8Array(320);
      for (let i = 0; i < ncode; i++) lengths[kCodeLengthOrder[i]] = bits(3);
      const lencode = huffman(lengths, 0, 19);
      lengths.fill(0);
      for (let i = 0; i < nlen + ndist; ) {
        let sym = decode(lencode);
        if (sym < 16) {
          lengths[i++] = sym;
          continue;
        }
        let value = 0, repeat;
        if (sym === 16) {
          if (i === 0) throw new Error('inflate: repeat with no first length');
          value = lengths[i - 1];
          repeat = 3 + bits(2);
        } else if (sym === 17) repeat = 3 + bits(3);
        else repeat = 11 + bits(7);
        if (i + repeat > nlen + ndist) throw new Error('inflate: too many code lengths');
        while (repeat--) lengths[i++] = value;
      }
      if (lengths[256] === 0) throw new Error('inflate: no end-of-block code');
      lit = huffman(lengths, 0, nlen);
      dist = huffman(lengths, nlen, ndist);
    } else {
      throw new Error('inflate: invalid block type');
    }
    for (;;) {
      let sym = decode(lit);
      if (sym < 256) {
        if (outPos >= out.length) throw new Error('inflate: stream inflates to more than its declared size');
        out[outPos++] = sym;
      } else if (sym === 256) {
        break;
      } else {
        sym -= 257;
        if (sym >= 29) throw new Error('inflate: invalid length code');
        const len = kLengthBase[sym] + bits(kLengthExtra[sym]);
        const ds = decode(dist);
        if (ds >= 30) throw new Error('inflate: invalid distance code');
        const d = kDistBase[ds] + bits(kDistExtra[ds]);
        if (d > outPos) throw new Error('inflate: distance past the start of the data');
        if (outPos + len > out.length) throw new Error('inflate: stream inflates to more than its declared size');
        for (let k = 0; k < len; k++, outPos++) out[outPos] = out[outPos - d];
      }
    }
  }
  if (outPos !== out.length) throw new Error(`inflate: stream inflates to ${outPos - start} bytes, not the declared ${expectedLength}`);
  const result = start ? out.subarray(start) : out;
  if (pos + 4 <= data.length) {
    const want = ((data[pos] << 24) | (data[pos + 1] << 16) | (data[pos + 2] << 8) | data[pos + 3]) >>> 0;
    if (adler32(result) !== want) throw new Error('inflate: checksum mismatch');
  } else {
    throw new Error('inflate: stream is truncated (no checksum)');
  }
  return result;
}

// Native inflation when available (fast), the pure-JS one otherwise or with a preset dictionary.
export async function inflateAsync(data, expectedLength, dictionary = null) {
  if (dictionary || typeof DecompressionStream === 'undefined') return inflateSync(data, expectedLength, dictionary);
  if (!(expectedLength >= 0) || expectedLength > kMaxInflatedBytes) throw new Error('inflate: declared size over the 1 GiB limit');
  const out = new Uint8Array(expectedLength);
  let outPos = 0;
  const stream = new Blob([data]).stream().pipeThrough(new DecompressionStream('deflate'));
  const reader = stream.getReader();
  try {
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      if (outPos + value.length > out.length) {
        reader.cancel().catch(() => {});
        throw new Error('inflate: stream inflates to more than its declared size');
      }
      out.set(value, outPos);
      outPos += value.length;
    }
  } catch (e) {
    if (String(e.message).startsWith('inflate:')) throw e;
    throw new Error('inflate: stream is corrupt or truncated (' + e.message + ')');
  }
  if (outPos !== expectedLength) throw new Error(`inflate: stream inflates to ${outPos} bytes, not the declared ${expectedLength}`);
  return out;
}
