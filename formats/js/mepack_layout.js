// The document-level tables of MEPACK's required mode (docs/extensions/MEPACK_nodes.md,
// docs/extensions/MEPACK_mesh_compression.md "Stream table"), turned back into plain glTF JSON:
//   - extensions.MEPACK_nodes: the nodes as columns -> json.nodes, json.scenes, json.scene;
//   - extensions.MEPACK_mesh_compression: the stream locations -> every primitive's extension
//     object gets bufferView, blockLength, byteOffset and byteLength, as in older files.
// expandDocumentLayout(json) does both in place and is idempotent; it runs before the mesh and
// property decoders (the property records refer to nodes). Untrusted input: every count, index
// and number is checked; errors are thrown as Error with a one-line message.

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
  if (table !== undefined) {
    if (!table || !Array.isArray(table.blocks) || !Array.isArray(table.streams)) {
      throw new Error('MEPACK_mesh_compression: stream table without "blocks" and "streams"');
    }
    let next = 0;
    for (const block of table.blocks) {
      if (!block || typeof block !== 'object') throw new Error('MEPACK_mesh_compression: a block is not an object');
      const { bufferView, streams: count } = block;
      if (!isIndex(bufferView) || !isIndex(count)) throw new Error('MEPACK_mesh_compression: missing or bad "bufferView" or "streams" in a block');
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
    if (next !== table.streams.length) throw new Error('MEPACK_mesh_compression: streams outside every block');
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
      if (k >= streams.length) throw new Error(`MEPACK_mesh_compression: stream ${k} not in the table`);
      primitive.extensions.MEPACK_mesh_compression = { ...streams[k] };
    }
  }
}

// Both tables; returns the mesh indices of the nodes made (null when there was no node table).
export function expandDocumentLayout(json) {
  const meshes = expandNodeTable(json);
  expandStreamTable(json);
  return meshes;
}
