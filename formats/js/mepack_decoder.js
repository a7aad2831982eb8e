// Decoders of the MEPACK_mesh_compression geometry stream and the MEPACK_properties token
// stream (docs/extensions/), mirroring formats/mesh_stream_codec.cpp and
// formats/property_dictionary.cpp. Untrusted input: every count is checked against the bytes
// left before anything proportional to it is allocated; every failure throws an Error whose
// message starts with the stream's name.
import { inflateAsync, inflateSync } from './mepack_inflate.js';

export { inflateAsync, inflateSync };

const kMaxPositionBits = 24;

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

// ---- normals (formats/normal_codec.cpp) ----

export const NormalCodec = { Spherical8: 0, Oct8: 1, Oct12: 2 };
export function normalCodecBits(codec) {
  return codec === NormalCodec.Oct12 ? 12 : 8;
}

function normalise(x, y, z, out, o) {
  const l = Math.sqrt(x * x + y * y + z * z);
  if (l > 0) {
    out[o] = x / l;
    out[o + 1] = y / l;
    out[o + 2] = z / l;
  } else {
    out[o] = 0;
    out[o + 1] = 1;
    out[o + 2] = 0;
  }
}

export function decodeNormal(codec, u, v, out, o) {
  if (codec === NormalCodec.Spherical8) {
    const lon = ((u & 255) / 255) * 2 * Math.PI - Math.PI;
    const lat = ((v & 255) / 255) * Math.PI;
    normalise(Math.sin(lat) * Math.cos(lon), Math.cos(lat), Math.sin(lat) * Math.sin(lon), out, o);
    return;
  }
  const bits = normalCodecBits(codec);
  const range = (1 << (bits - 1)) - 1, mask = (1 << bits) - 1;
  const su = Math.min(u & mask, 2 * range) - range, sv = Math.min(v & mask, 2 * range) - range;
  let px = su / range, pz = sv / range;
  const py = 1 - Math.abs(px) - Math.abs(pz);
  if (py < 0) {
    const ox = px, oz = pz;
    px = (1 - Math.abs(oz)) * (ox >= 0 ? 1 : -1);
    pz = (1 - Math.abs(ox)) * (oz >= 0 ? 1 : -1);
  }
  normalise(px, py, pz, out, o);
}

// ---- geometry stream (formats/mesh_stream_codec.cpp) ----

function readDeltaPlanes(r, count, bits) {
  const values = new Uint32Array(count);
  const planes = (bits + 7) >> 3;
  for (let p = 0; p < planes; p++) {
    const plane = r.take(count, 'truncated planes');
    const shift = 8 * p;
    for (let i = 0; i < count; i++) values[i] |= plane[i] << shift;
  }
  if (bits === 0) return values;
  const mask = bits >= 32 ? 0xffffffff : (1 << bits) - 1;
  let prev = 0;
  for (let i = 0; i < count; i++) {
    const code = values[i];
    const s = code & 1 ? -((code + 1) / 2) : code / 2;
    prev = (prev + s) & mask;
    values[i] = prev;
  }
  return values;
}

function readFloatPlanes(r, count, stride, channel, out) {
  const tmp = new Uint8Array(count * 4);
  for (let p = 0; p < 4; p++) {
    const plane = r.take(count, 'truncated attribute');
    for (let i = 0; i < count; i++) tmp[i * 4 + p] = plane[i];
  }
  const f = new Float32Array(tmp.buffer);
  for (let i = 0; i < count; i++) out[i * stride + channel] = f[i];
}

// Decodes one stream: {positions, normals?, uvs?, colors?, indices} as typed arrays.
export function decodeMeshStream(bytes) {
  const r = new Reader(bytes, 'mesh stream');
  const magic = r.take(4, 'bad magic (not MPKM)');
  if (String.fromCharCode(...magic) !== 'MPKM') r.fail('bad magic (not MPKM)');
  const version = r.u8();
  if (version !== 1) r.fail(`unsupported version ${version}`);
  const flags = r.u8(), codec = r.u8();
  r.u8();
  const vertexCount = r.u32('truncated header'), indexCount = r.u32('truncated header');
  if (flags & ~7) r.fail('unknown flags');
  if (codec > 2) r.fail('unknown normal codec');
  if (indexCount % 3) r.fail('index count is not a multiple of 3');
  const bits = [r.u8(), r.u8(), r.u8()];
  if (bits.some((b) => b > kMaxPositionBits)) r.fail('position bits above 24');
  r.u8();
  const lo = [r.f32('truncated header'), r.f32('truncated header'), r.f32('truncated header')];
  const step = [r.f32('truncated header'), r.f32('truncated header'), r.f32('truncated header')];
  const hasNormals = (flags & 1) !== 0, hasUvs = (flags & 2) !== 0, hasColors = (flags & 4) !== 0;
  let planes = bits.reduce((s, b) => s + ((b + 7) >> 3), 0);
  if (hasNormals) planes += 2 * ((normalCodecBits(codec) + 7) >> 3);
  if (hasUvs) planes += 8;
  if (hasColors) planes += 16;
  if (vertexCount * planes + 4 > r.remaining()) r.fail(`${vertexCount} vertices do not fit in the stream`);
  if (indexCount > r.remaining()) r.fail('index count past the end');

  const out = { vertexCount, positions: new Float32Array(vertexCount * 3) };
  for (let a = 0; a < 3; a++) {
    const q = readDeltaPlanes(r, vertexCount, bits[a]);
    for (let v = 0; v < vertexCount; v++) out.positions[v * 3 + a] = lo[a] + q[v] * step[a];
  }
  if (hasNormals) {
    const nb = normalCodecBits(codec);
    const us = readDeltaPlanes(r, vertexCount, nb), vs = readDeltaPlanes(r, vertexCount, nb);
    const n = new Float64Array(3);
    out.normals = new Float32Array(vertexCount * 3);
    for (let v = 0; v < vertexCount; v++) {
      decodeNormal(codec, us[v], vs[v], n, 0);
      out.normals[v * 3] = n[0];
      out.normals[v * 3 + 1] = n[1];
      out.normals[v * 3 + 2] = n[2];
    }
  }
  if (hasUvs) {
    out.uvs = new Float32Array(vertexCount * 2);
    for (let c = 0; c < 2; c++) readFloatPlanes(r, vertexCount, 2, c, out.uvs);
  }
  if (hasColors) {
    out.colors = new Float32Array(vertexCount * 4);
    for (let c = 0; c < 4; c++) readFloatPlanes(r, vertexCount, 4, c, out.colors);
  }
  const indexBytes = r.u32('index block length mismatch');
  if (indexBytes !== r.remaining()) r.fail('index block length mismatch');
  if (indexCount > indexBytes) r.fail('index count past the end');
  out.indices = new Uint32Array(indexCount);
  let next = 0;
  for (let i = 0; i < indexCount; i++) {
    const code = r.varint('truncated or overlong index code');
    const s = code % 2 ? -(Math.floor(code / 2) + 1) : code / 2;
    const idx = next - s;
    if (!(idx >= 0 && idx < vertexCount)) r.fail('index out of range');
    out.indices[i] = idx;
    if (idx + 1 > next) next = idx + 1;
  }
  if (r.remaining() !== 0) r.fail('trailing bytes after indices');
  return out;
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
  delete json.asset.extensions.MEPACK_properties;
  return records.length;
}

// Decodes every MEPACK_mesh_compression primitive of a glTF JSON; returns
// [{primitive, geometry}] where geometry is what decodeMeshStream returns, after checking that
// the primitive's accessors describe it. Blocks shared by several primitives are inflated once.
export async function decodeDocumentPrimitives(json, viewBytes) {
  const blocks = new Map();
  const results = [];
  for (const mesh of json.meshes || []) {
    for (const primitive of mesh.primitives || []) {
      const ext = primitive.extensions && primitive.extensions.MEPACK_mesh_compression;
      if (!ext) continue;
      for (const key of ['bufferView', 'blockLength', 'byteOffset', 'byteLength']) {
        if (!Number.isInteger(ext[key]) || ext[key] < 0) throw new Error(`MEPACK_mesh_compression: missing or bad "${key}"`);
      }
      let block = blocks.get(ext.bufferView);
      if (!block) {
        block = inflateAsync(await viewBytes(ext.bufferView), ext.blockLength);
        blocks.set(ext.bufferView, block);
      }
      const bytes = await block;
      if (bytes.length !== ext.blockLength) throw new Error('MEPACK_mesh_compression: primitives disagree on blockLength');
      if (ext.byteOffset > bytes.length || ext.byteLength > bytes.length - ext.byteOffset) {
        throw new Error('MEPACK_mesh_compression: stream past the end of its block');
      }
      const geometry = decodeMeshStream(bytes.subarray(ext.byteOffset, ext.byteOffset + ext.byteLength));
      const accessors = json.accessors || [];
      const check = (name, present, type) => {
        const index = primitive.attributes[name];
        if (!present) {
          if (index !== undefined) throw new Error(`MEPACK_mesh_compression: ${name} not in the stream`);
          return;
        }
        const acc = accessors[index];
        if (!acc || acc.count !== geometry.vertexCount || acc.type !== type || acc.componentType !== 5126) {
          throw new Error(`MEPACK_mesh_compression: accessor of ${name} does not match the stream`);
        }
      };
      check('POSITION', true, 'VEC3');
      check('NORMAL', !!geometry.normals, 'VEC3');
      check('TEXCOORD_0', !!geometry.uvs, 'VEC2');
      check('COLOR_0', !!geometry.colors, 'VEC4');
      for (const name of Object.keys(primitive.attributes)) {
        if (!['POSITION', 'NORMAL', 'TEXCOORD_0', 'COLOR_0'].includes(name)) {
          throw new Error(`MEPACK_mesh_compression: attribute ${name} cannot come from the stream`);
        }
      }
      if (primitive.indices !== undefined) {
        const acc = accessors[primitive.indices];
        if (!acc || acc.count !== geometry.indices.length) throw new Error('MEPACK_mesh_compression: index count does not match the stream');
      } else if (geometry.indices.length !== geometry.vertexCount) {
        throw new Error('MEPACK_mesh_compression: non-indexed primitive but the stream is indexed');
      }
      results.push({ primitive, geometry });
    }
  }
  return results;
}
