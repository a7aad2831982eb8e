// Decoder of the MEPACK_properties stream (docs/extensions/MEPACK_properties.md), mirroring
// formats/property_dictionary.cpp: the dictionary helpers, the record decoder and the document
// step that turns the stream back into node/asset extras. Split out of mepack_decoder.js (which
// re-exports everything here) so the mesh and the property decoders evolve independently.
// Untrusted input: every count is checked against the bytes left before anything proportional to
// it is allocated; every failure throws an Error whose message starts with the stream's name.
import { inflateAsync } from './mepack_inflate.js';
class Reader {
  constructor(bytes, what) {
    this.bytes = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.pos = 0;
    this.what = what;
  }
  fail(message) {
    throw new Error(`${this.what}: ${message}`);
  }
  remaining() {
    return this.bytes.length - this.pos;
  }
  need(n, message) {
    if (n > this.bytes.length - this.pos) this.fail(message);
  }
  u8(message = 'truncated') {
    this.need(1, message);
    return this.bytes[this.pos++];
  }
  u32(message = 'truncated') {
    this.need(4, message);
    const v = this.view.getUint32(this.pos, true);
    this.pos += 4;
    return v;
  }
  f32(message = 'truncated') {
    this.need(4, message);
    const v = this.view.getFloat32(this.pos, true);
    this.pos += 4;
    return v;
  }
  f64(message = 'truncated') {
    this.need(8, message);
    const v = this.view.getFloat64(this.pos, true);
    this.pos += 8;
    return v;
  }
  // Unsigned LEB128, at most 10 bytes; values above 2^53 lose precision (never valid here).
  varint(message = 'truncated') {
    let v = 0, scale = 1;
    for (let i = 0; i < 10; i++) {
      const b = this.u8(message);
      v += (b & 0x7f) * scale;
      if (!(b & 0x80)) return v;
      scale *= 128;
    }
    this.fail('overlong varint');
  }
  take(n, message = 'truncated') {
    this.need(n, message);
    const p = this.bytes.subarray(this.pos, this.pos + n);
    this.pos += n;
    return p;
  }
}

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

// A dictionary object from its id and entries (formats/js/mepack_dictionary_v1.js).
export function makeDictionary(id, entries) {
  const text = new TextEncoder().encode(entries.join('\n'));
  const hash = 'crc32:' + crc32(text).toString(16).padStart(8, '0');
  return { id, entries, hash };
}

// The zlib preset dictionary of a dictionary (most frequent entries last, at most 32 KiB).
export function presetDictionaryBytes(dictionary) {
  let text = '';
  for (let i = dictionary.entries.length - 1; i >= 0; i--) text += dictionary.entries[i] + '\n';
  const bytes = new TextEncoder().encode(text);
  return bytes.length > 32768 ? bytes.subarray(bytes.length - 32768) : bytes;
}

const kMaxDepth = 64;
// An own property even for keys like "__proto__" (as JSON.parse does).
function setOwn(o, key, value) {
  Object.defineProperty(o, key, { value, enumerable: true, writable: true, configurable: true });
}
const kMaxDecodedStringBytes = 256 << 20;

// Decodes the token stream: [{target, value}] (target 0 the asset, k + 1 node k).
export function decodePropertyRecords(bytes, dictionary) {
  const r = new Reader(bytes, 'property stream');
  const magic = r.take(4, 'bad magic (not MPKP)');
  if (String.fromCharCode(...magic) !== 'MPKP') r.fail('bad magic (not MPKP)');
  const version = r.u8();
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

// ---- whole documents ----


// Decodes the MEPACK_properties of a glTF JSON into node/asset extras, in place.
// viewBytes(index) returns (a promise of) the Uint8Array of a bufferView.
export async function decodeDocumentProperties(json, viewBytes, dictionary) {
  const ext = json.asset && json.asset.extensions && json.asset.extensions.MEPACK_properties;
  if (!ext) return 0;
  if (ext.dictionary !== dictionary.id || ext.dictionaryHash !== dictionary.hash) {
    throw new Error(`MEPACK_properties: made with dictionary '${ext.dictionary}' (${ext.dictionaryHash}), ` +
      `but this decoder has '${dictionary.id}' (${dictionary.hash})`);
  }
  const compressed = await viewBytes(ext.bufferView);
  const preset = ext.presetDictionary ? presetDictionaryBytes(dictionary) : null;
  const raw = await inflateAsync(compressed, ext.byteLength, preset);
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
