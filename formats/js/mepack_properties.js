// Decoder of the MEPACK_properties stream (docs/extensions/MEPACK_properties.md), mirroring
// formats/property_dictionary.cpp: the dictionary helpers, the record decoder and the document
// step that turns the stream back into node/asset extras. Split out of mepack_decoder.js (which
// re-exports everything here) so the mesh and the property decoders evolve independently.
// Untrusted input: every count is checked against the bytes left before anything proportional to
// it is allocated; every failure throws an Error whose message starts with the stream's name.
import { inflateAsync } from './mepack_inflate.js';
import { unlzma } from './mepack_lzma.js';
import { Reader } from './mepack_reader.js';

// ---- properties (formats/property_dictionary.cpp) ----

let crcTable = null;
export function crc32(bytes) {
  if (!crcTable) {
    crcTable = new Uint32Array(256);
    for (let n = 0; n < 256; n++) {
      let c = n;
      for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[n] = c >>> 0;
    }
  }
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = crcTable[(c ^ bytes[i]) & 255] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// A dictionary object from its id and entries (formats/js/mepack_dictionary_v2.js).
export function makeDictionary(id, entries) {
  const text = new TextEncoder().encode(entries.join('\n'));
  const hash = 'crc32:' + crc32(text).toString(16).padStart(8, '0');
  return { id, entries, hash };
}

// The zlib preset dictionary of a dictionary (most frequent entries last, at most 32 KiB).
// Made once per dictionary object (0.1 ms each time, a tenth of a small model's whole decode);
// callers only read it.
const presetCache = new WeakMap();
export function presetDictionaryBytes(dictionary) {
  let bytes = presetCache.get(dictionary);
  if (bytes === undefined || bytes.entries !== dictionary.entries) {
    bytes = { entries: dictionary.entries, bytes: makePresetBytes(dictionary) };
    presetCache.set(dictionary, bytes);
  }
  return bytes.bytes;
}
function makePresetBytes(dictionary) {
  let text = '';
  for (let i = dictionary.entries.length - 1; i >= 0; i--) text += dictionary.entries[i] + '\n';
  const bytes = new TextEncoder().encode(text);
  return bytes.length > 32768 ? bytes.subarray(bytes.length - 32768) : bytes;
}

const kMaxDepth = 64;
// An own property even for the key "__proto__" (as JSON.parse does); plain assignment otherwise
// (defineProperty on every key made decoding several times slower).
function setOwn(o, key, value) {
  if (key === '__proto__') Object.defineProperty(o, key, { value, enumerable: true, writable: true, configurable: true });
  else o[key] = value;
}
const kMaxDecodedStringBytes = 256 << 20;

// Decodes the token stream: [{target, value}] (target 0 the asset, k + 1 node k).
export function decodePropertyRecords(bytes, dictionary) {
  const r = new Reader(bytes, 'property stream');
  const magic = r.take(4, 'bad magic (not MPKP)');
  if (String.fromCharCode(...magic) !== 'MPKP') r.fail('bad magic (not MPKP)');
  const version = r.u8();
  if (version >= 2 && version <= 8) return decodePropertyColumns(bytes.subarray(5), dictionary, version);
  if (version !== 1) r.fail(`unsupported version ${version}`);
  const entries = r.varint();
  if (entries !== dictionary.entries.length) {
    r.fail(`made with a dictionary of ${entries} entries, but '${dictionary.id}' has ${dictionary.entries.length}`);
  }
  const count = r.varint();
  if (count > r.remaining() / 2) r.fail('record count past the end');
  const local = [];
  const decoder = new TextDecoder('utf-8');
  let decodedBytes = 0;
  const readString = (token) => {
    let s;
    if (token === 0) {
      const length = r.varint();
      if (length > r.remaining()) r.fail('string literal past the end');
      s = decoder.decode(r.take(length));
      local.push(s);
      decodedBytes += length;
    } else if (token - 1 < entries) {
      s = dictionary.entries[token - 1];
      decodedBytes += s.length;
    } else if (token - 1 - entries < local.length) {
      s = local[token - 1 - entries];
      decodedBytes += s.length;
    } else {
      r.fail(`string reference ${token} past the dictionary and the local table`);
    }
    if (decodedBytes > kMaxDecodedStringBytes) r.fail('decoded text exceeds 256 MiB');
    return s;
  };
  const kAbsent = {};
  // inTable: a table cell, where the absent marker (9) is allowed.
  const readValue = (depth, inTable = false) => {
    if (depth > kMaxDepth) r.fail('values nested deeper than 64 levels');
    const tag = r.varint('truncated value');
    if (tag === 9) {
      if (!inTable) r.fail('absent marker outside a table');
      return kAbsent;
    }
    switch (tag) {
      case 0: return null;
      case 1: return false;
      case 2: return true;
      case 3: {
        const z = r.varint();
        return z % 2 ? -(Math.floor(z / 2) + 1) : z / 2;
      }
      case 4: return r.varint();
      case 5: return r.f64();
      case 6: {
        const n = r.varint();
        if (n > r.remaining()) r.fail('array count past the end');
        const a = [];
        for (let i = 0; i < n; i++) a.push(readValue(depth + 1));
        return a;
      }
      case 7: {
        const n = r.varint();
        if (n > r.remaining() / 2) r.fail('object count past the end');
        const o = {};
        for (let i = 0; i < n; i++) {
          const key = readString(r.varint('truncated key'));
          setOwn(o, key, readValue(depth + 1));
        }
        return o;
      }
      case 8: {
        const rows = r.varint(), keyCount = r.varint();
        if (rows > r.remaining() || keyCount > r.remaining() || (keyCount && rows > r.remaining() / keyCount)) {
          r.fail('table size past the end');
        }
        const keys = [];
        for (let i = 0; i < keyCount; i++) keys.push(readString(r.varint('truncated key')));
        const out = [];
        for (let i = 0; i < rows; i++) out.push({});
        for (const k of keys) {
          for (let i = 0; i < rows; i++) {
            const v = readValue(depth + 1, true);
            if (v !== kAbsent) setOwn(out[i], k, v);
          }
        }
        return out;
      }
      default:
        return readString(tag - 10);
    }
  };
  const records = [];
  let target = 0;
  for (let i = 0; i < count; i++) {
    target += r.varint('bad record target');
    if (target > 0xffffffff) r.fail('bad record target');
    records.push({ target, value: readValue(0) });
  }
  if (r.remaining() !== 0) r.fail('trailing bytes');
  return records;
}


// ---- versions 2 to 8: typed columns (formats/property_dictionary_columns.cpp) ----

const kFieldKeys = ['id', 'class', 'predefinedType', 'objectType', 'typeName', 'storey'];
// Sections: structure, generic, definitions, definition set/name/unit/type, layouts, the six
// fields, systems, (version 3) the literal text, the decimals' varints, the ids' bytes; then one
// value column per definition.
const S = { structure: 0, generic: 1, definitions: 2, dset: 3, dname: 4, dunit: 5, dtype: 6, layouts: 7, fields: 8, systems: 14, text: 15, numbers: 16, ids: 17, idBits: 18 };
const fixedSections = (version) => (version >= 8 ? 19 : version >= 3 ? 18 : 15);
const kMaxPermutedLayout = 64;  // version 4: longer layouts are not sent as permutations
const kMaxNoisyStepDigits = 18;
const kMaxDecimalScale = 64;
const kMaxRowsPerByte = 32, kMinRowBudget = 1 << 16;
const kGlobalIdAlphabet = '0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$';
const kHexUpper = '0123456789ABCDEF', kHexLower = '0123456789abcdef';

// 16 bytes at b[o..] XOR `last` (version 3: the column's previous value; zeros in version 2).
function unxor(b, o, last) {
  const out = new Uint8Array(16);
  for (let i = 0; i < 16; i++) out[i] = b[o + i] ^ last[i];
  return out;
}

// The 16 bytes of a version-4 id from its 122 free bits: top2 (2 bits), then b[o..o+15) (120
// bits), most significant first. The id is free bits 0-47, the version nibble 0100, free bits
// 48-59, the variant bits 10, free bits 60-121 (formats/property_dictionary_columns.cpp,
// version4FromFreeBits). Byte arithmetic: the BigInt version cost a third of a decode of
// AC11's 700 GlobalIds, most of it in the garbage collector.
function version4Id(top2, b, o) {
  // f[k]: free bits 8k to 8k + 7 (f[15] holds the last two in its top bits).
  const f = new Uint8Array(16);
  f[0] = (top2 << 6) | (b[o] >> 2);
  for (let k = 1; k < 15; k++) f[k] = ((b[o + k - 1] & 3) << 6) | (b[o + k] >> 2);
  f[15] = (b[o + 14] & 3) << 6;
  const id = new Uint8Array(16);
  for (let k = 0; k < 6; k++) id[k] = f[k];
  id[6] = 0x40 | (f[6] >> 4);
  id[7] = ((f[6] & 15) << 4) | (f[7] >> 4);
  id[8] = 0x80 | ((f[7] & 15) << 2) | (f[8] >> 6);
  for (let k = 9; k < 16; k++) id[k] = ((f[k - 1] & 63) << 2) | (f[k] >> 6);
  return id;
}

function unpackGlobalId(b, o) {
  let s = kGlobalIdAlphabet[b[o] >> 6];
  // 21 characters of 6 bits each from bit 2 on, most significant first.
  for (let i = 0, bit = 2; i < 21; i++, bit += 6) {
    const byte = bit >> 3, shift = bit & 7;
    const word = (b[o + byte] << 8) | (byte + 1 < 16 ? b[o + byte + 1] : 0);
    s += kGlobalIdAlphabet[(word >> (10 - shift)) & 63];
  }
  return s;
}

function unpackUuid(b, o, digits) {
  let s = '';
  for (let i = 0; i < 16; i++) {
    if (i === 4 || i === 6 || i === 8 || i === 10) s += '-';
    s += digits[b[o + i] >> 4] + digits[b[o + i] & 15];
  }
  return s;
}

function formatDecimal(scale, negative, magnitude) {
  let digits = String(magnitude);
  if (scale > 0) {
    if (digits.length < scale + 1) digits = '0'.repeat(scale + 1 - digits.length) + digits;
    digits = digits.slice(0, digits.length - scale) + '.' + digits.slice(digits.length - scale);
  }
  return negative ? '-' + digits : digits;
}

const utf8 = new TextDecoder('utf-8');
function decodeText(bytes, begin, end) {
  if (end - begin < 48) {
    let ascii = true;
    for (let i = begin; i < end; i++) if (bytes[i] >= 0x80) { ascii = false; break; }
    if (ascii) return String.fromCharCode.apply(null, bytes.subarray(begin, end));
  }
  return utf8.decode(bytes.subarray(begin, end));
}

// A section: its bytes, a read position and its table of distinct strings.
class Column {
  constructor(bytes, begin, end) {
    this.b = bytes;
    this.pos = begin;
    this.end = end;
    this.seen = [];
    this.recent = [];  // version 5: seen indices of the latest strings, latest first
    this.lastEntry = 0;  // version 6: successor of the previous dictionary entry
  }
}

// Version 5: back-references name one of the kRecentStrings latest strings first, then the seen
// table (formats/property_dictionary_columns.cpp, touchRecent).
const kRecentStrings = 8;
function touchRecent(c, j) {
  const r = c.recent;
  let at = r.indexOf(j);
  if (at < 0) {
    if (r.length < kRecentStrings) r.push(0);
    at = r.length - 1;
  }
  for (; at > 0; at--) r[at] = r[at - 1];
  r[0] = j;
}

function fail(message) {
  throw new Error(`property stream: ${message}`);
}

function colVarint(c, message) {
  let v = 0, scale = 1;
  for (let i = 0; i < 10; i++) {
    if (c.pos >= c.end) fail(message);
    const b = c.b[c.pos++];
    // As the C++ ByteReader: a tenth byte may only hold bit 63 (a corrupted stream found this).
    if (i === 9 && (b & 0x7e)) fail('overlong varint');
    v += (b & 0x7f) * scale;
    if (!(b & 0x80)) return v;
    scale *= 128;
  }
  fail('overlong varint');
}

// Decodes the stream after magic and version.
function decodePropertyColumns(bytes, dictionary, version) {
  const kFixedSections = fixedSections(version);
  const backBase = version >= 7 ? 14 : version >= 3 ? 13 : 7;
  // Version 7: typeName first; the type's previous record predicts the other fields and values.
  const fieldOrder = version >= 7 ? [4, 0, 1, 2, 3, 5] : [0, 1, 2, 3, 4, 5];
  const types = new Map();
  const top = new Reader(bytes, 'property stream');
  const entries = top.varint('truncated header');
  if (entries !== dictionary.entries.length) {
    top.fail(`made with a dictionary of ${entries} entries, but '${dictionary.id}' has ${dictionary.entries.length}`);
  }
  const recordCount = top.varint('truncated header'), sectionCount = top.varint('truncated header');
  if (sectionCount < kFixedSections || sectionCount > top.remaining()) top.fail('bad section count');
  const lengths = [];
  for (let i = 0; i < sectionCount; i++) lengths.push(top.varint('truncated section table'));
  let total = 0;
  for (const length of lengths) {
    if (length > top.remaining() - total) top.fail('section past the end');
    total += length;
  }
  if (total !== top.remaining()) top.fail('trailing bytes after the sections');
  const columns = [];
  let at = top.pos;
  for (const length of lengths) {
    const c = new Column(bytes, at, at + length);
    if (version >= 3) {
      c.lastId = new Uint8Array(16);
      c.lastUuid = new Uint8Array(16);
    }
    columns.push(c);
    at += length;
  }
  const text = version >= 3 ? columns[S.text] : null;
  const numbersOf = (c) => (version >= 3 ? columns[S.numbers] : c);
  const idsOf = (c) => (version >= 3 ? columns[S.ids] : c);
  let recordStrings = null;  // version 3: the current component record's strings
  let idBitsRead = 0, idBitsByte = 0;  // version 8: GlobalId bit pairs read, and their byte
  const structure = columns[S.structure];
  if (recordCount > (structure.end - structure.pos) / 2) fail('record count past the end');
  const dictEntries = dictionary.entries;
  const literals = [];
  let decoded = 0;
  let rowsLeft = Math.max(kMinRowBudget, bytes.length * kMaxRowsPerByte);
  const counted = (s) => {
    decoded += s.length;
    if (decoded > kMaxDecodedStringBytes) fail('decoded text exceeds 256 MiB');
    return s;
  };
  const u8 = (c, message) => {
    if (c.pos >= c.end) fail(message);
    return c.b[c.pos++];
  };
  // predicted (version 7): the slot's value in the type's previous record, or undefined.
  const readString = (c, inRecord, predicted) => {
    const s = readStringCode(c, inRecord, predicted);
    if (inRecord && version >= 3) recordStrings.push(s);
    return s;
  };
  const readStringCode = (c, inRecord, predicted) => {
    const code = colVarint(c, 'truncated string');
    let s;
    if (version >= 7 && code === 13) {
      if (predicted === undefined) fail("same-as-type reference without a value of the type's previous record");
      return counted(predicted);
    }
    if (version >= 3 && code === 7) {
      const d = colVarint(c, 'same-record reference past the record');
      if (!inRecord || d === 0 || d > recordStrings.length) fail('same-record reference past the record');
      s = recordStrings[recordStrings.length - d];
      join(c, s);
      return counted(s);
    }
    if (version >= 3 && code >= 9 && code < (version >= 8 ? 10 : 13)) {
      // A version-4 GlobalId: 2 bits in the code (version 8: in the id-bits section), 120 in 15
      // bytes; the version nibble (4) and the variant bits (10) put back.
      const ids = idsOf(c);
      if (15 > ids.end - ids.pos) fail('truncated GlobalId');
      let top2 = code - 9;
      if (version >= 8) {
        const top = columns[S.idBits];
        if (idBitsRead % 4 === 0) idBitsByte = u8(top, 'truncated GlobalId bits');
        top2 = (idBitsByte >> (6 - 2 * (idBitsRead % 4))) & 3;
        idBitsRead++;
      }
      c.lastId = version4Id(top2, ids.b, ids.pos);
      ids.pos += 15;
      s = unpackGlobalId(c.lastId, 0);
      join(c, s);
      return counted(s);
    }
    if (version >= 3 && code === 8) {
      const n = numbersOf(c);
      const heads = version >= 5 ? c : n;  // version 5: scale and step digits in the column
      const head = colVarint(heads, 'truncated decimal'), k = colVarint(heads, 'truncated decimal');
      const q = colVarint(n, 'truncated decimal'), z = colVarint(n, 'truncated decimal');
      const scale = Math.floor(head / 2);
      if (scale > kMaxDecimalScale || k >= scale || scale - k > kMaxNoisyStepDigits || q > Number.MAX_SAFE_INTEGER) fail('bad decimal');
      // magnitude = q * 10^(scale - k) + r (zigzag r), exactly, in [0, 2^53).
      const zb = BigInt(z);
      const r = zb % 2n ? -(zb / 2n) - 1n : zb / 2n;
      const m = BigInt(q) * 10n ** BigInt(scale - k) + r;
      if (m < 0n || m > BigInt(Number.MAX_SAFE_INTEGER) || (head % 2 && m === 0n)) fail('bad decimal');
      s = formatDecimal(scale, head % 2 === 1, Number(m));
      join(c, s);
      return counted(s);
    }
    switch (code) {
      case 0: {
        const length = colVarint(c, 'string literal past the end');
        const t = text || c;
        if (length > t.end - t.pos) fail('string literal past the end');
        s = decodeText(t.b, t.pos, t.pos + length);
        t.pos += length;
        literals.push(s);
        break;
      }
      case 1: {
        let i = colVarint(c, 'dictionary id past the dictionary');
        if (version >= 6) {
          // Version 6: zigzag distance from the successor of the column's previous entry.
          const odd = i % 2 === 1, d = Math.floor(i / 2) + (odd ? 1 : 0);
          if (odd ? d > c.lastEntry : d >= dictEntries.length - Math.min(c.lastEntry, dictEntries.length)) {
            fail('dictionary id past the dictionary');
          }
          i = odd ? c.lastEntry - d : c.lastEntry + d;
          c.lastEntry = i + 1;
        }
        if (i >= dictEntries.length) fail('dictionary id past the dictionary');
        s = dictEntries[i];
        break;
      }
      case 2: {
        const i = colVarint(c, 'literal reference past the literal table');
        if (i >= literals.length) fail('literal reference past the literal table');
        s = literals[i];
        break;
      }
      case 3: case 5: case 6: {
        const ids = idsOf(c);
        if (16 > ids.end - ids.pos) fail('truncated GlobalId or UUID');
        if (version >= 3) {
          const bytes = unxor(ids.b, ids.pos, code === 3 ? c.lastId : c.lastUuid);
          if (code === 3) c.lastId = bytes;
          else c.lastUuid = bytes;
          s = code === 3 ? unpackGlobalId(bytes, 0) : unpackUuid(bytes, 0, code === 5 ? kHexUpper : kHexLower);
        } else {
          s = code === 3 ? unpackGlobalId(ids.b, ids.pos) : unpackUuid(ids.b, ids.pos, code === 5 ? kHexUpper : kHexLower);
        }
        ids.pos += 16;
        break;
      }
      case 4: {
        const n = numbersOf(c);
        const scale = colVarint(version >= 5 ? c : n, 'truncated decimal'), magnitude = colVarint(n, 'truncated decimal');
        if (Math.floor(scale / 2) > kMaxDecimalScale || magnitude > Number.MAX_SAFE_INTEGER || (scale % 2 && magnitude === 0)) {
          fail('bad decimal');
        }
        s = formatDecimal(Math.floor(scale / 2), scale % 2 === 1, magnitude);
        break;
      }
      default: {
        let i = code - backBase;
        if (version >= 5) {
          if (i < kRecentStrings) {
            if (i >= c.recent.length) fail('back-reference past the column');
            i = c.recent[i];
          } else {
            i -= kRecentStrings;
          }
        }
        if (i >= c.seen.length) fail('back-reference past the column');
        if (version >= 5) touchRecent(c, i);
        return counted(c.seen[i]);
      }
    }
    join(c, s);
    return counted(s);
  };
  const join = (c, s) => {
    c.seen.push(s);
    if (version >= 5) touchRecent(c, c.seen.length - 1);
  };

  // Definitions: the rows without their values.
  const defs = columns[S.definitions];
  const defCount = colVarint(defs, 'truncated definitions');
  if (defCount !== sectionCount - kFixedSections) fail('definition count does not match the value columns');
  const templates = new Array(defCount);
  for (let d = 0; d < defCount; d++) {
    const flags = u8(defs, 'bad definition flags');
    if (flags > 3) fail('bad definition flags');
    const set = readString(columns[S.dset]), name = readString(columns[S.dname]);
    const unit = flags & 1 ? readString(columns[S.dunit]) : undefined;
    const type = flags & 2 ? readString(columns[S.dtype]) : undefined;
    templates[d] = { set, name, unit, type };
  }
  const lay = columns[S.layouts];
  const layoutCount = colVarint(lay, 'layout count past the end');
  if (layoutCount > lay.end - lay.pos) fail('layout count past the end');
  const layouts = new Array(layoutCount), groups = new Array(layoutCount);
  for (let l = 0; l < layoutCount; l++) {
    let k = colVarint(lay, 'layout size past the end');
    if (version >= 4) {
      // Header 2k (a layout of k definitions) or 2 dist + 1 (a permutation of the layout dist
      // places back: k - 1 indices into its not yet used definitions).
      if (k % 2) {
        const dist = (k - 1) / 2;
        if (dist === 0 || dist > l) fail('layout permutes a layout past the table');
        const ref = layouts[l - dist];
        if (ref.length > kMaxPermutedLayout) fail('layout permutes a layout longer than 64');
        const left = ref.slice(), layout = [];
        while (left.length > 1) {
          const i = colVarint(lay, 'layout permutation index past the end');
          if (i >= left.length) fail('layout permutation index past the end');
          layout.push(left[i]);
          left.splice(i, 1);
        }
        layout.push(left[0]);
        layouts[l] = layout;
        groups[l] = [];
        continue;
      }
      k /= 2;
    }
    if (k === 0 || k > lay.end - lay.pos) fail('layout size past the end');
    const layout = new Array(k);
    let next = 0;
    for (let i = 0; i < k; i++) {
      const z = colVarint(lay, 'layout names a definition past the table');
      const half = Math.floor(z / 2);
      const d = z % 2 ? next - 1 - half : next + half;
      if (!(d >= 0 && d < defCount)) fail('layout names a definition past the table');
      layout[i] = d;
      next = d + 1;
    }
    layouts[l] = layout;
    groups[l] = [];
  }

  const rowOf = (t, value) => {
    // Keys in the C++ decoder's (sorted) order.
    if (t.unit === undefined) return t.type === undefined ? { name: t.name, set: t.set, value } : { name: t.name, set: t.set, type: t.type, value };
    return t.type === undefined ? { name: t.name, set: t.set, unit: t.unit, value } : { name: t.name, set: t.set, type: t.type, unit: t.unit, value };
  };
  // Version 7 row occurrences per definition (see component()).
  const occurrences = new Int32Array(defCount), occurrenceRecord = new Int32Array(defCount);
  let recordSerial = 0;
  const appendRows = (layout, values, rows) => {
    if (layout.length > rowsLeft) fail("rows exceed the stream's bound");
    rowsLeft -= layout.length;
    for (let i = 0; i < layout.length; i++) rows.push(rowOf(templates[layout[i]], values[i]));
  };

  const component = () => {
    const mask = u8(structure, 'truncated record');
    const m = {};
    recordStrings = [];
    const byType = version >= 7;
    // Version 7: what this record leaves for its type's next record (formats/property_dictionary_columns.cpp,
    // TypeRecord); groups as flat (layout, index) pairs.
    const current = { fields: [], systems: [], groups: [], values: new Map() };
    let ref = byType && !(mask & 16) ? types.get('N') : undefined;
    for (let i = 0; i < 6; i++) {
      const f = fieldOrder[i];
      if (!(mask & (1 << f))) continue;
      const v = readString(columns[S.fields + f], true, ref !== undefined && i > 0 ? ref.fields[f] : undefined);
      m[kFieldKeys[f]] = v;
      current.fields[f] = v;
      if (byType && i === 0) ref = types.get('T' + v);
    }
    if (mask & 64) {
      const sys = columns[S.systems];
      const n = colVarint(structure, 'systems count past the end');
      if (n > sys.end - sys.pos) fail('systems count past the end');
      const a = new Array(n);
      for (let i = 0; i < n; i++) {
        a[i] = readString(sys, true, ref !== undefined ? ref.systems[i] : undefined);
        current.systems.push(a[i]);
      }
      m.systems = a;
    }
    if (mask & 128) {
      let groupCount = colVarint(structure, 'group count past the end');
      // Version 7: 0 is "the groups of the type's previous record", n + 1 is n groups.
      const asType = byType && groupCount === 0;
      if (asType && ref === undefined) fail("groups of a type without a previous record");
      if (byType && !asType) groupCount--;
      if (!asType && groupCount > (structure.end - structure.pos) / 2) fail('group count past the end');
      // Group codes as flat (layout, repeat) pairs; index loops, not for-of and destructuring
      // (the iterator protocol is slow before the optimizing compiler takes over, which on a
      // first load it has not).
      let codes;
      if (asType) {
        const from = ref.groups;
        codes = new Array(from.length);
        for (let g = 0; g < from.length; g += 2) {
          codes[g] = from[g];
          codes[g + 1] = from[g + 1] + 1;
        }
      } else {
        codes = new Array(2 * groupCount);
        for (let g = 0; g < 2 * groupCount; g += 2) {
          const l = colVarint(structure, 'truncated group'), repeat = colVarint(structure, 'truncated group');
          if (l >= layoutCount) fail('group names a layout past the table');
          codes[g] = l;
          codes[g + 1] = repeat;
        }
      }
      const rows = [];
      // Version 7: the k-th row of a definition is predicted by the k-th row of that definition
      // in the type's previous record. k counts in occurrences[] (valid where occurrenceRecord[]
      // is this record); a record's values per definition are a string, or an array when the
      // definition has several rows.
      const record = ++recordSerial;
      const seenBefore = (d) => (occurrenceRecord[d] === record ? occurrences[d] : 0);
      const noteRow = (d, o, v) => {
        occurrenceRecord[d] = record;
        occurrences[d] = o + 1;
        if (o === 0) {
          current.values.set(d, v);
        } else {
          const list = current.values.get(d);
          if (typeof list === 'string') current.values.set(d, [list, v]);
          else list.push(v);
        }
      };
      const predictedOf = (d, o) => {
        if (ref === undefined) return undefined;
        const p = ref.values.get(d);
        if (p === undefined) return undefined;
        if (typeof p === 'string') return o === 0 ? p : undefined;
        return o < p.length ? p[o] : undefined;
      };
      for (let g = 0; g < codes.length; g += 2) {
        const l = codes[g], repeat = codes[g + 1];
        const layout = layouts[l], known = groups[l];
        if (repeat > 0) {
          if (repeat - 1 >= known.length) fail('group repeat past the groups of its layout');
          const values = known[repeat - 1];
          for (let i = 0; i < values.length; i++) counted(values[i]);
          appendRows(layout, values, rows);
          if (version >= 3) for (let i = 0; i < values.length; i++) recordStrings.push(values[i]);
          if (byType) {
            current.groups.push(l, repeat - 1);
            for (let i = 0; i < layout.length; i++) noteRow(layout[i], seenBefore(layout[i]), values[i]);
          }
          continue;
        }
        if (byType) current.groups.push(l, known.length);
        const values = new Array(layout.length);
        for (let i = 0; i < layout.length; i++) {
          const d = layout[i];
          if (byType) {
            const o = seenBefore(d);
            values[i] = readString(columns[kFixedSections + d], true, predictedOf(d, o));
            noteRow(d, o, values[i]);
          } else {
            values[i] = readString(columns[kFixedSections + d], true, undefined);
          }
        }
        appendRows(layout, values, rows);
        known.push(values);
      }
      m.properties = rows;
    }
    if (byType) types.set(current.fields[4] !== undefined ? 'T' + current.fields[4] : 'N', current);
    return { mepack: m };
  };

  const gen = columns[S.generic];
  const generic = (depth, inTable) => {
    if (depth > kMaxDepth) fail('values nested deeper than 64 levels');
    const tag = colVarint(gen, 'truncated value');
    switch (tag) {
      case 9:
        if (!inTable) fail('absent marker outside a table');
        return kAbsentCell;
      case 0: return null;
      case 1: return false;
      case 2: return true;
      case 3: {
        const z = colVarint(gen, 'truncated integer');
        return z % 2 ? -(Math.floor(z / 2) + 1) : z / 2;
      }
      case 4: return colVarint(gen, 'truncated integer');
      case 5: {
        if (8 > gen.end - gen.pos) fail('truncated number');
        const v = new DataView(gen.b.buffer, gen.b.byteOffset + gen.pos, 8).getFloat64(0, true);
        gen.pos += 8;
        return v;
      }
      case 10: return readString(gen);
      case 6: {
        const n = colVarint(gen, 'array count past the end');
        if (n > gen.end - gen.pos) fail('array count past the end');
        const a = new Array(n);
        for (let i = 0; i < n; i++) a[i] = generic(depth + 1, false);
        return a;
      }
      case 7: {
        const n = colVarint(gen, 'object count past the end');
        if (n > (gen.end - gen.pos) / 2) fail('object count past the end');
        const o = {};
        for (let i = 0; i < n; i++) {
          const key = readString(gen);
          setOwn(o, key, generic(depth + 1, false));
        }
        return o;
      }
      case 8: {
        const rows = colVarint(gen, 'table size past the end'), keyCount = colVarint(gen, 'table size past the end');
        const left = gen.end - gen.pos;
        if (rows > left || keyCount > left || (keyCount && rows > left / keyCount)) fail('table size past the end');
        const keys = [];
        for (let i = 0; i < keyCount; i++) keys.push(readString(gen));
        const out = [];
        for (let i = 0; i < rows; i++) out.push({});
        for (const k of keys) {
          for (let i = 0; i < rows; i++) {
            const v = generic(depth + 1, true);
            if (v !== kAbsentCell) setOwn(out[i], k, v);
          }
        }
        return out;
      }
      default:
        fail(`unknown value tag ${tag}`);
    }
  };

  const records = new Array(recordCount);
  let target = 0;
  for (let i = 0; i < recordCount; i++) {
    target += colVarint(structure, 'bad record target');
    if (target > 0xffffffff) fail('bad record target');
    const kind = u8(structure, 'bad record target');
    let value;
    if (kind === 0) value = generic(0, false);
    else if (kind === 1) value = component();
    else fail(`unknown record kind ${kind}`);
    records[i] = { target, value };
  }
  for (let i = 0; i < columns.length; i++) {
    if (columns[i].pos !== columns[i].end) fail(`trailing bytes in section ${i}`);
  }
  if (version >= 8 && idBitsRead % 4 !== 0 && (idBitsByte & ((1 << (8 - 2 * (idBitsRead % 4))) - 1)) !== 0) {
    fail('GlobalId bits after the last GlobalId are not zero');
  }
  return records;
}
const kAbsentCell = {};

// ---- whole documents ----


// viewBytes(index) returns (a promise of) the Uint8Array of a bufferView.
// The property stream before compression: exactly byteLength + tailLength bytes (the stream, then
// the tail: MEPACK_nodes' node stream when it says "compression": "properties"). Once per
// extension object: the node stream and the records both read it. options.wasm: a MepackWasm
// (mepack_wasm.js) to decode an "lzma" stream with (the C++ decoder, faster than mepack_lzma.js;
// the same bytes or an error where that one refuses).
const unpacked = new WeakMap();
export function unpackDocumentProperties(json, viewBytes, dictionary, options = {}) {
  const ext = json.asset && json.asset.extensions && json.asset.extensions.MEPACK_properties;
  if (!ext || typeof ext !== 'object') return Promise.reject(new Error('MEPACK_properties: not an object'));
  if (ext.dictionary !== dictionary.id || ext.dictionaryHash !== dictionary.hash) {
    return Promise.reject(new Error(`MEPACK_properties: made with dictionary '${ext.dictionary}' (${ext.dictionaryHash}), ` +
      `but this decoder has '${dictionary.id}' (${dictionary.hash})`));
  }
  if (!unpacked.has(ext)) unpacked.set(ext, unpackProperties(ext, viewBytes, dictionary, options));
  return unpacked.get(ext);
}

async function unpackProperties(ext, viewBytes, dictionary, options) {
  const isIndex = (v) => Number.isSafeInteger(v) && v >= 0;
  if (!isIndex(ext.byteLength)) throw new Error('MEPACK_properties: missing or bad "byteLength"');
  const tail = ext.tailLength === undefined ? 0 : ext.tailLength;
  if (!isIndex(tail)) throw new Error('MEPACK_properties: missing or bad "tailLength"');
  if (ext.byteLength + tail > kMaxStreamBytes) throw new Error('MEPACK_properties: stream and tail above 1 GiB');
  const compressed = await viewBytes(ext.bufferView);
  const preset = ext.presetDictionary ? presetDictionaryBytes(dictionary) : null;
  // "compression": "lzma" (docs/extensions/MEPACK_properties.md): LZMA with the preset as window.
  let raw;
  const compression = ext.compression === undefined ? 'deflate' : ext.compression;
  if (compression === 'lzma' && options.wasm) {
    const wasm = await options.wasm.ready();
    raw = wasm.unlzmaPreset(compressed, ext.byteLength + tail, preset || new Uint8Array(0));
  } else if (compression === 'lzma') {
    try {
      raw = unlzma(compressed, ext.byteLength + tail, preset || new Uint8Array(0));
    } catch (e) {
      throw new Error(`MEPACK_properties: ${e.message.replace('MEPACK_mesh_compression: lzma block', 'lzma stream')}`);
    }
  } else if (compression === 'deflate') {
    raw = await inflateAsync(compressed, ext.byteLength + tail, preset);
  } else {
    throw new Error(`MEPACK_properties: unknown compression '${compression}'`);
  }
  return raw;
}
const kMaxStreamBytes = 1 << 30;

// Decodes the MEPACK_properties of a glTF JSON into node/asset extras, in place (options: as
// unpackDocumentProperties).
export async function decodeDocumentProperties(json, viewBytes, dictionary, options = {}) {
  const ext = json.asset && json.asset.extensions && json.asset.extensions.MEPACK_properties;
  if (!ext) return 0;
  const whole = await unpackDocumentProperties(json, viewBytes, dictionary, options);
  const raw = whole.length === ext.byteLength ? whole : whole.subarray(0, ext.byteLength);
  const records = decodePropertyRecords(raw, dictionary);
  const nodes = json.nodes || [];
  for (const { target, value } of records) {
    if (target === 0) json.asset.extras = value;
    else if (target - 1 < nodes.length) nodes[target - 1].extras = value;
    else throw new Error(`MEPACK_properties: record for node ${target - 1} of ${nodes.length}`);
  }
  // "nodeNames": "classId": an unnamed node whose record has mepack.class and mepack.id was
  // named "<class> <id>".
  if (ext.nodeNames === 'classId') {
    for (const { target, value } of records) {
      if (target === 0) continue;
      const m = value && typeof value === 'object' ? value.mepack : undefined;
      const node = nodes[target - 1];
      if (node.name === undefined && m && typeof m === 'object' && typeof m.class === 'string' && typeof m.id === 'string') {
        node.name = m.class + ' ' + m.id;
      }
    }
  } else if (ext.nodeNames !== undefined) {
    throw new Error('MEPACK_properties: unknown nodeNames rule');
  }
  delete json.asset.extensions.MEPACK_properties;
  return records.length;
}
