// The document-level tables of MEPACK's required mode (docs/extensions/MEPACK_nodes.md,
// docs/extensions/MEPACK_mesh_compression.md "Stream table"), turned back into plain glTF JSON:
//   - extensions.MEPACK_nodes: the nodes as columns (JSON arrays, or the binary node stream in a
//     bufferView) -> json.nodes, json.scenes, json.scene;
//   - extensions.MEPACK_mesh_compression: the stream locations -> every primitive's extension
//     object gets bufferView, blockLength, byteOffset and byteLength, as in older files.
// await expandDocumentLayout(json, viewBytes) does both in place and is idempotent; it runs
// before the mesh and property decoders (the property records refer to nodes). viewBytes(i)
// gives the bytes of bufferView i (or a promise of them). Untrusted input: every count, index
// and number is checked; errors are thrown as Error with a one-line message.
import { inflateSync } from './mepack_inflate.js';
import { unlzma } from './mepack_lzma.js';
import { Reader } from './mepack_reader.js';
import { makeDictionary, unpackDocumentProperties } from './mepack_properties.js';
import * as dictionaryModule from './mepack_dictionary_v2.js';

// The built-in property dictionary, made when a node stream first needs it ("compression":
// "properties": the node stream is compressed after the property stream, with its preset).
let builtin = null;
function builtinDictionary() {
  if (!builtin) builtin = makeDictionary(dictionaryModule.id, dictionaryModule.entries);
  return builtin;
}

const kMaxInflatedBytes = 2 ** 30;

function isIndex(v) {
  return Number.isInteger(v) && v >= 0;
}

function removeUsed(json, name) {
  for (const key of ['extensionsUsed', 'extensionsRequired']) {
    if (!Array.isArray(json[key])) continue;
    json[key] = json[key].filter((n) => n !== name);
    if (json[key].length === 0) delete json[key];
  }
}

function takeRootExtension(json, name) {
  if (!json.extensions || typeof json.extensions !== 'object' || !(name in json.extensions)) return undefined;
  const table = json.extensions[name];
  delete json.extensions[name];
  if (Object.keys(json.extensions).length === 0) delete json.extensions;
  return table;
}

// Returns the mesh index of every node made (for GLTFLoader's reference counts), or null when the
// document has no node table.
export function expandNodeTable(json) {
  const table = takeRootExtension(json, 'MEPACK_nodes');
  if (table === undefined) return null;
  const fail = (message) => { throw new Error(`MEPACK_nodes: ${message}`); };
  if (!table || typeof table !== 'object' || Array.isArray(table)) fail('not an object');
  if (json.nodes !== undefined || json.scenes !== undefined) fail('the document has nodes or scenes as well');
  const n = table.count;
  if (!isIndex(n)) fail('missing or bad "count"');
  if (table.meshes !== undefined) expandMeshTable(json, table.meshes);
  const column = (v, size) => Array.isArray(v) && v.length === size;
  if (!column(table.mesh, n) || !column(table.basisIndex, n) || !column(table.translation, 3)) {
    fail(`"mesh", "basisIndex" or "translation" missing or not ${n} long`);
  }
  for (const axis of table.translation) if (!column(axis, n)) fail(`"translation" is not 3 arrays of ${n}`);
  if (table.name !== undefined && !column(table.name, n)) fail(`"name" is not ${n} long`);
  if (!Array.isArray(table.basis)) fail('"basis" missing');
  const finite = (v) => typeof v === 'number' && Number.isFinite(v);
  for (const b of table.basis) if (!Array.isArray(b) || b.length !== 9 || !b.every(finite)) fail('a basis is not 9 numbers');
  const meshCount = Array.isArray(json.meshes) ? json.meshes.length : 0;
  // "meshName" (the node stream's form carries it): the meshes' names.
  if (table.meshName !== undefined) {
    if (!column(table.meshName, meshCount)) fail(`"meshName" is not ${meshCount} long`);
    for (let k = 0; k < meshCount; k++) {
      const v = table.meshName[k];
      if (v === null) continue;
      const target = json.meshes[k];
      if (typeof v !== 'string' || !target || typeof target !== 'object' || Array.isArray(target) || target.name !== undefined) {
        fail(`mesh ${k}: name is not a string or the mesh has one`);
      }
      target.name = v;
    }
  }
  const identity = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const nodes = [], meshes = [];
  for (let i = 0; i < n; i++) {
    const node = {};
    const m = table.mesh[i];
    if (!Number.isInteger(m) || m < -1 || m >= meshCount) fail(`node ${i}: mesh out of range`);
    if (m >= 0) { node.mesh = m; meshes.push(m); }
    if (table.name !== undefined && table.name[i] !== null) {
      if (typeof table.name[i] !== 'string') fail(`node ${i}: name is not a string`);
      node.name = table.name[i];
    }
    const bi = table.basisIndex[i];
    if (!isIndex(bi) || bi >= table.basis.length) fail(`node ${i}: basisIndex out of range`);
    const b = table.basis[bi];
    const t = [table.translation[0][i], table.translation[1][i], table.translation[2][i]];
    if (!t.every(finite)) fail(`node ${i}: translation is not a number`);
    if (t.some((x) => x !== 0) || b.some((x, k) => x !== identity[k])) {
      node.matrix = [b[0], b[1], b[2], 0, b[3], b[4], b[5], 0, b[6], b[7], b[8], 0, t[0], t[1], t[2], 1];
    }
    nodes.push(node);
  }
  json.nodes = nodes;
  json.scenes = n ? [{ nodes: nodes.map((_, i) => i) }] : [{}];
  json.scene = 0;
  removeUsed(json, 'MEPACK_nodes');
  return meshes;
}

// ---- the mesh table (formats/mepack_extension_meshes.cpp) ----

const kCountLimit = 2 ** 32;  // a geometry stream holds fewer vertices and indices

// The "meshes" column back into json.meshes and json.accessors (accessors without data, as the
// encoder had them but without POSITION min/max, which the mesh decoder computes).
function expandMeshTable(json, column) {
  const fail = (message) => { throw new Error(`MEPACK_nodes: ${message}`); };
  if (!Array.isArray(column)) fail('"meshes" is not an array');
  if (json.meshes !== undefined || json.accessors !== undefined) fail('the document has meshes or accessors as well');
  const materials = Array.isArray(json.materials) ? json.materials.length : 0;
  const count = (v) => isIndex(v) && v < kCountLimit;
  const known = new Set(['vertices', 'indices', 'material', 'stream', 'texcoord', 'color']);
  const meshes = [], accessors = [];
  const accessor = (a) => { accessors.push(a); return accessors.length - 1; };
  // Primitives of one stream (a geometry stored once) share their accessors, as the encoder's do.
  const accessorsOf = new Map();  // stream and counts -> the primitive's attributes and indices
  let implicit = 0;  // the stream table's next stream (rows without "stream")
  column.forEach((rows, m) => {
    const where = `mesh ${m}`;
    if (!Array.isArray(rows)) fail(`${where} is not an array of primitives`);
    const primitives = [];
    for (const row of rows) {
      if (!row || typeof row !== 'object' || Array.isArray(row) || !Object.keys(row).every((k) => known.has(k)) || !count(row.vertices)) {
        fail(`${where}: a primitive without a vertex count below 2^32`);
      }
      for (const key of ['texcoord', 'color']) if (row[key] !== undefined && row[key] !== true) fail(`${where}: "${key}" is not true`);
      if (row.indices !== undefined && !count(row.indices)) fail(`${where}: index count not below 2^32`);
      if (row.material !== undefined && (!isIndex(row.material) || row.material >= materials)) fail(`${where}: material out of range`);
      if (row.stream !== undefined && !isIndex(row.stream)) fail(`${where}: "stream" is not an index`);
      const vertices = row.vertices;
      const stream = row.stream !== undefined ? row.stream : implicit++;
      const key = `${stream}|${vertices}|${row.indices !== undefined ? row.indices : '-'}|${row.texcoord ? 't' : ''}${row.color ? 'c' : ''}`;
      let members = accessorsOf.get(key);
      if (!members) {
        members = { attributes: { POSITION: accessor({ componentType: 5126, count: vertices, type: 'VEC3' }) } };
        if (row.texcoord) members.attributes.TEXCOORD_0 = accessor({ componentType: 5126, count: vertices, type: 'VEC2' });
        if (row.color) members.attributes.COLOR_0 = accessor({ componentType: 5126, count: vertices, type: 'VEC4' });
        if (row.indices !== undefined) members.indices = accessor({ componentType: vertices <= 65535 ? 5123 : 5125, count: row.indices, type: 'SCALAR' });
        accessorsOf.set(key, members);
      }
      const prim = { attributes: { ...members.attributes } };
      if (members.indices !== undefined) prim.indices = members.indices;
      if (row.material !== undefined) prim.material = row.material;
      prim.extensions = { MEPACK_mesh_compression: row.stream !== undefined ? { stream: row.stream } : {} };
      primitives.push(prim);
    }
    meshes.push({ primitives });
  });
  if (meshes.length) json.meshes = meshes;  // glTF: arrays have at least one item
  if (accessors.length) json.accessors = accessors;
}

// ---- the node stream (formats/mepack_extension_nodes.cpp) ----

const kNodeStreamVersion = 2;  // written by mepack; 1 and 2 are read
const kFlagNames = 1, kFlagMeshNames = 2, kFlagMeshTable = 4;
// A mesh table row's bits: which of the optional fields follow its vertex count.
const kRowIndices = 1, kRowTexcoord = 2, kRowColor = 4, kRowStream = 8, kRowMaterial = 16;
const kRowFields = [['indices', kRowIndices], ['stream', kRowStream], ['material', kRowMaterial]];
const kVarintLimit = 2 ** 53;  // every varint is below it (exact in a JavaScript number)
const kMaxExponent = 22;
// Literals, so each is the exact double (10^0 .. 10^22 are all exact).
const kPowersOfTen = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
  1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22];
const kMinNodeBytes = 8, kMinBasisBytes = 18, kMinStringBytes = 1;
const utf8 = new TextDecoder('utf-8', { fatal: true, ignoreBOM: true });

function unzigzag(z) {
  return z % 2 === 1 ? -(z - 1) / 2 - 1 : z / 2;
}

// The JSON table of a node stream (the same table the C++ decodeNodeStream gives).
export function decodeNodeStream(bytes, count) {
  const fail = (message) => { throw new Error(`MEPACK_nodes: node stream ${message}`); };
  const r = new Reader(bytes, 'MEPACK_nodes: node stream');
  const next = () => {
    const v = r.varint();
    if (v >= kVarintLimit) fail('has a value above 2^53 or an exponent beyond +-22');
    return v;
  };
  if (bytes.length < 1) fail('is empty');
  const version = r.u8();
  if (version !== 1 && version !== kNodeStreamVersion) fail(`version ${version} is not 1 or 2`);
  let n, bases, stringCount, flags;
  try {
    n = r.varint(); bases = r.varint(); stringCount = r.varint(); flags = r.varint();
  } catch (e) {
    fail('header truncated or a count above 2^53');
  }
  if (n >= kVarintLimit || bases >= kVarintLimit || stringCount >= kVarintLimit || flags >= kVarintLimit) {
    fail('header truncated or a count above 2^53');
  }
  if (n !== count) fail(`holds ${n} nodes, the table says ${count}`);
  if (flags > (kFlagNames | kFlagMeshNames | kFlagMeshTable)) fail('has unknown flags');
  const names = (flags & kFlagNames) !== 0, meshNames = (flags & kFlagMeshNames) !== 0;
  if (stringCount * kMinStringBytes + n * (kMinNodeBytes + (names ? 1 : 0)) + bases * kMinBasisBytes > r.remaining()) {
    fail('is shorter than its counts need');
  }
  const strings = [];
  let previousSuffix = 0;
  for (let s = 0; s < stringCount; s++) {
    const length = next();
    if (length > r.remaining()) fail(`string ${s} truncated`);
    const raw = r.take(length);
    try {
      strings.push(utf8.decode(raw));
    } catch (e) {
      fail(`string ${s} is not UTF-8`);
    }
    if (version >= 2) {
      // 0: no suffix; 1 + zigzag(d): the decimal of the previous suffix + d, in [0, 2^53).
      if (r.remaining() < 1) fail(`string ${s} truncated`);
      const z = next();
      if (z === 0) continue;
      const suffix = previousSuffix + unzigzag(z - 1);
      if (suffix < 0 || suffix >= kVarintLimit) fail(`string ${s}: suffix outside 0..2^53`);
      strings[s] += String(suffix);
      previousSuffix = suffix;
    }
  }
  // Version 2's name codes: 0 null, 1 the next string not used yet, k + 2 string k (version 1:
  // k + 1 string k).
  let nextNew = 0;
  const stringOf = (code, what) => {
    if (code === 0) return null;
    const k = version < 2 ? code - 1 : code === 1 ? nextNew++ : code - 2;
    if (k >= strings.length) fail(`${what}: name ${code} not in the string table`);
    return strings[k];
  };
  const table = { count: n };
  if (names) {
    const column = new Array(n);
    for (let i = 0; i < n; i++) column[i] = stringOf(next(), `node ${i}`);
    table.name = column;
  }
  if (meshNames) {
    const meshes = next();
    if (meshes > r.remaining()) fail('mesh name column longer than the stream');
    const column = new Array(meshes);
    for (let k = 0; k < meshes; k++) column[k] = stringOf(next(), `mesh ${k}`);
    table.meshName = column;
  }
  if (flags & kFlagMeshTable) {
    // Every mesh takes at least one byte and every row two: counts are checked against the bytes left.
    const meshes = next();
    if (meshes > r.remaining()) fail('mesh table longer than the stream');
    const column = new Array(meshes);
    for (let k = 0; k < meshes; k++) {
      const primitives = next();
      if (primitives > Math.floor(r.remaining() / 2)) fail(`mesh ${k} has more primitives than the stream holds`);
      const rows = new Array(primitives);
      for (let p = 0; p < primitives; p++) {
        const bits = next();
        if (bits >= 32) fail(`mesh ${k}: unknown primitive bits`);
        const row = { vertices: next() };
        for (const [key, bit] of kRowFields) if (bits & bit) row[key] = next();
        if (bits & kRowTexcoord) row.texcoord = true;
        if (bits & kRowColor) row.color = true;
        rows[p] = row;
      }
      column[k] = rows;
    }
    table.meshes = column;
  }
  const mesh = new Array(n), basisIndex = new Array(n);
  for (let i = 0; i < n; i++) mesh[i] = next() - 1;
  for (let i = 0; i < n; i++) basisIndex[i] = next();
  const number = () => {
    const code = next();
    let x;
    if (code === 0) {
      x = r.f64();
    } else {
      const e = unzigzag(code - 1);
      const m = unzigzag(next());
      if (e < -kMaxExponent || e > kMaxExponent) fail('has a value above 2^53 or an exponent beyond +-22');
      x = e < 0 ? m / kPowersOfTen[-e] : m * kPowersOfTen[e];
    }
    if (!Number.isFinite(x)) fail('has a number that is not finite');
    return x;
  };
  const basis = new Array(bases);
  for (let b = 0; b < bases; b++) {
    const v = new Array(9);
    for (let k = 0; k < 9; k++) v[k] = number();
    basis[b] = v;
  }
  const translation = [];
  for (let a = 0; a < 3; a++) {
    const axis = new Array(n);
    for (let i = 0; i < n; i++) axis[i] = number();
    translation.push(axis);
  }
  if (r.remaining() !== 0) fail(`has ${r.remaining()} bytes after its end`);
  Object.assign(table, { mesh, basisIndex, basis, translation });
  return table;
}

// MEPACK_nodes in its binary form ({count, bufferView, byteLength, compression?}) back into the
// JSON table, in place; a JSON table is left as it is. options.wasm: a MepackWasm (mepack_wasm.js)
// for "lzma" streams (the C++ decoder: the same bytes or an error where mepack_lzma.js refuses).
// With {count, compression: "properties"} the stream is the tail of MEPACK_properties' stream
// (its "tailLength" bytes after its "byteLength"), unpacked with options.dictionary (default: the
// built-in one).
export async function expandNodeStream(json, viewBytes, options = {}) {
  const table = json.extensions && typeof json.extensions === 'object' ? json.extensions.MEPACK_nodes : undefined;
  const fail = (message) => { throw new Error(`MEPACK_nodes: ${message}`); };
  if (table && typeof table === 'object' && !Array.isArray(table) && table.compression === 'properties') {
    if (table.bufferView !== undefined || table.byteLength !== undefined) fail('a node stream after the properties has no bufferView or byteLength');
    if (!isIndex(table.count)) fail('missing or bad "count"');
    const ext = json.asset && typeof json.asset === 'object' && json.asset.extensions && typeof json.asset.extensions === 'object'
      ? json.asset.extensions.MEPACK_properties : undefined;
    if (!ext || typeof ext !== 'object') fail('node stream after the properties, but no MEPACK_properties');
    if (ext.tailLength === undefined) fail('MEPACK_properties has no tailLength');
    if (!viewBytes) fail('the node stream needs the buffer (no viewBytes given)');
    let whole;
    try {
      whole = await unpackDocumentProperties(json, viewBytes, options.dictionary || builtinDictionary(), { wasm: options.wasm });
    } catch (e) {
      fail(e.message);
    }
    json.extensions.MEPACK_nodes = decodeNodeStream(whole.subarray(ext.byteLength), table.count);
    return;
  }
  if (!table || typeof table !== 'object' || Array.isArray(table) || table.bufferView === undefined) return;
  if (!isIndex(table.count)) fail('missing or bad "count"');
  if (!isIndex(table.byteLength)) fail('missing or bad "byteLength"');
  if (!isIndex(table.bufferView)) fail('bufferView is not an index');
  if (table.byteLength > kMaxInflatedBytes) fail('node stream above 1 GiB');
  const compression = table.compression === undefined ? 'none' : table.compression;
  if (compression !== 'none' && compression !== 'zlib' && compression !== 'lzma') fail('unknown compression');
  if (!viewBytes) fail('the node stream needs the buffer (no viewBytes given)');
  const views = Array.isArray(json.bufferViews) ? json.bufferViews : [];
  if (table.bufferView >= views.length) fail(`bufferView ${table.bufferView} out of range`);
  const stored = await viewBytes(table.bufferView);
  let bytes = stored;
  const wasm = compression === 'lzma' && options.wasm ? await options.wasm.ready() : null;
  try {
    if (wasm) bytes = wasm.unlzma(stored, table.byteLength);
    else if (compression === 'lzma') bytes = unlzma(stored, table.byteLength);
    else if (compression === 'zlib') bytes = inflateSync(stored, table.byteLength);
  } catch (e) {
    fail(e.message);
  }
  if (compression === 'none' && bytes.length !== table.byteLength) fail("byteLength is not the bufferView's length");
  json.extensions.MEPACK_nodes = decodeNodeStream(bytes, table.count);
}

// The table's members ("blocks", "streams") are taken out of the root object; its other members
// (the block "compression") stay for the mesh decoder.
function takeStreamTable(json) {
  const root = json.extensions && typeof json.extensions === 'object' ? json.extensions.MEPACK_mesh_compression : undefined;
  if (root === undefined) return undefined;
  if (!root || typeof root !== 'object' || Array.isArray(root)) throw new Error('MEPACK_mesh_compression: root object is not an object');
  if (!('blocks' in root) && !('streams' in root)) return undefined;
  const table = { blocks: root.blocks, streams: root.streams };
  delete root.blocks;
  delete root.streams;
  if (Object.keys(root).length === 0) takeRootExtension(json, 'MEPACK_mesh_compression');
  return table;
}

export function expandStreamTable(json) {
  const table = takeStreamTable(json);
  const streams = [];
  const partMajor = [];
  let partMajorStreams = 0, selfDelimited = false;
  if (table !== undefined) {
    // Without "streams" (session 8) every block states its length and its streams state theirs:
    // a primitive gets its stream's index in the block, found when the block is decoded.
    selfDelimited = table && table.streams === undefined;
    if (!table || !Array.isArray(table.blocks) || (!selfDelimited && !Array.isArray(table.streams))) {
      throw new Error('MEPACK_mesh_compression: stream table without "blocks" and "streams"');
    }
    let next = 0;
    for (const block of table.blocks) {
      if (!block || typeof block !== 'object') throw new Error('MEPACK_mesh_compression: a block is not an object');
      const { bufferView, streams: count } = block;
      if (!isIndex(bufferView) || !isIndex(count)) throw new Error('MEPACK_mesh_compression: missing or bad "bufferView" or "streams" in a block');
      if (selfDelimited) {
        if (block.byteLength === undefined) throw new Error('MEPACK_mesh_compression: a block without "byteLength" and no stream lengths');
        if (!isIndex(block.byteLength) || block.byteLength > kMaxInflatedBytes) throw new Error('MEPACK_mesh_compression: stream length bad or block above 1 GiB');
        if (count > block.byteLength) throw new Error('MEPACK_mesh_compression: more streams than bytes in a block');
        // Kept per block, not per stream, so that memory stays bounded by the JSON.
        partMajor.push({ bufferView, blockLength: block.byteLength, count, first: partMajorStreams });
        partMajorStreams += count;
        continue;
      }
      if (block.byteLength !== undefined) throw new Error('MEPACK_mesh_compression: a block length besides the stream lengths');
      if (count > table.streams.length - next) throw new Error('MEPACK_mesh_compression: blocks hold more streams than the table');
      let total = 0;
      for (let k = next; k < next + count; k++) {
        const length = table.streams[k];
        if (!isIndex(length) || length > kMaxInflatedBytes - total) throw new Error('MEPACK_mesh_compression: stream length bad or block above 1 GiB');
        total += length;
      }
      for (let k = next, offset = 0; k < next + count; k++) {
        streams.push({ bufferView, blockLength: total, byteOffset: offset, byteLength: table.streams[k] });
        offset += table.streams[k];
      }
      next += count;
    }
    if (!selfDelimited && next !== table.streams.length) throw new Error('MEPACK_mesh_compression: streams outside every block');
  }
  let implicit = 0;
  for (const mesh of json.meshes || []) {
    for (const primitive of (mesh && mesh.primitives) || []) {
      const ext = primitive && primitive.extensions && primitive.extensions.MEPACK_mesh_compression;
      if (ext === undefined) continue;
      if (!ext || typeof ext !== 'object') throw new Error('MEPACK_mesh_compression: extension is not an object');
      if (ext.bufferView !== undefined) continue;  // the location is in the primitive
      if (table === undefined) throw new Error('MEPACK_mesh_compression: primitive without a stream and no stream table');
      let k;
      if (ext.stream !== undefined) {
        if (!isIndex(ext.stream)) throw new Error('MEPACK_mesh_compression: missing or bad "stream"');
        k = ext.stream;
      } else {
        k = implicit++;
      }
      if (k >= (selfDelimited ? partMajorStreams : streams.length)) throw new Error(`MEPACK_mesh_compression: stream ${k} not in the table`);
      if (selfDelimited) {  // found in its part-major block when that is decoded (decodePrimitives)
        const b = partMajor.find((x) => k < x.first + x.count);
        primitive.extensions.MEPACK_mesh_compression = { bufferView: b.bufferView, blockLength: b.blockLength, blockStreams: b.count, blockStream: k - b.first };
        continue;
      }
      primitive.extensions.MEPACK_mesh_compression = { ...streams[k] };
    }
  }
}

// Both tables; resolves to the mesh indices of the nodes made (null when there was no node
// table). viewBytes is needed only for a node stream, options.dictionary (default: the built-in
// one) only for a node stream after the properties; options.wasm as for expandNodeStream.
export async function expandDocumentLayout(json, viewBytes, options = {}) {
  await expandNodeStream(json, viewBytes, options);
  const meshes = expandNodeTable(json);
  expandStreamTable(json);
  return meshes;
}
