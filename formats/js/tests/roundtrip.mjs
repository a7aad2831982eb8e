#!/usr/bin/env node
// JavaScript round trip: decodes a MEPACK-compressed GLB with formats/js/mepack_decoder.js and
// checks that every primitive's positions, normals and indices and every node's extras equal
// those of the C++ decoder's plain output; then checks that corrupted streams throw errors (and,
// with MEPACK_WASM_DECODER set, that the wasm decoder's LZMA for the node and property streams
// restores and refuses as the JS one does).
//   node formats/js/tests/roundtrip.mjs encoded.glb plain-from-cpp.glb
import { decodeDocumentPrimitives, decodeDocumentProperties, decodeMeshStream, decodePropertyRecords, inflateSync, makeDictionary, presetDictionaryBytes, unlzma } from '../mepack_decoder.js';
import * as dictionaryModule from '../mepack_dictionary_v2.js';
import { decodeNodeStream, expandDocumentLayout, expandNodeStream } from '../mepack_layout.js';
import { accessorValues, jsonEqual, readGlb, viewBytes } from './glb.mjs';
import { wasmFromEnvironment } from './decoder_agreement.mjs';

const [encodedPath, plainPath] = process.argv.slice(2);
const encoded = readGlb(encodedPath), plain = readGlb(plainPath);
const dictionary = makeDictionary(dictionaryModule.id, dictionaryModule.entries);
const failures = [];

const t0 = performance.now();
await expandDocumentLayout(encoded.json, (i) => viewBytes(encoded, i));  // the node and stream tables first (the records refer to nodes)
const records = await decodeDocumentProperties(encoded.json, (i) => viewBytes(encoded, i), dictionary);
const decoded = await decodeDocumentPrimitives(encoded.json, (i) => viewBytes(encoded, i));
const ms = performance.now() - t0;

// Primitives come in document order in both files.
let p = 0;
for (let m = 0; m < plain.json.meshes.length; m++) {
  for (let k = 0; k < plain.json.meshes[m].primitives.length; k++) {
    const prim = plain.json.meshes[m].primitives[k];
    const encodedPrim = encoded.json.meshes[m].primitives[k];
    const entry = decoded.find((d) => d.primitive === encodedPrim);
    if (!entry) continue;
    p++;
    const g = entry.geometry;
    const same = (name, a, b) => {
      if (a.length !== b.length) return failures.push(`mesh ${m} primitive ${k} ${name}: ${a.length} vs ${b.length} values`);
      for (let i = 0; i < a.length; i++) {
        if (a[i] !== b[i]) return failures.push(`mesh ${m} primitive ${k} ${name}[${i}]: ${a[i]} vs ${b[i]}`);
      }
    };
    same('POSITION', Array.from(g.positions), accessorValues(plain, prim.attributes.POSITION));
    if (g.normals) same('NORMAL', Array.from(g.normals), accessorValues(plain, prim.attributes.NORMAL));
    same('indices', Array.from(g.indices), accessorValues(plain, prim.indices));
  }
}
for (let n = 0; n < (plain.json.nodes || []).length; n++) {
  if (!jsonEqual(encoded.json.nodes[n].extras, plain.json.nodes[n].extras)) failures.push(`node ${n}: extras differ`);
  if (encoded.json.nodes[n].name !== plain.json.nodes[n].name) failures.push(`node ${n}: name ${encoded.json.nodes[n].name} vs ${plain.json.nodes[n].name}`);
  if (encoded.json.nodes[n].mesh !== plain.json.nodes[n].mesh) failures.push(`node ${n}: mesh differs`);
  if (!jsonEqual(encoded.json.nodes[n].matrix, plain.json.nodes[n].matrix)) failures.push(`node ${n}: matrix differs`);
}
if (!jsonEqual(encoded.json.scenes, plain.json.scenes)) failures.push('scenes differ');
for (let m = 0; m < plain.json.meshes.length; m++) {
  if (encoded.json.meshes[m].name !== plain.json.meshes[m].name) failures.push(`mesh ${m}: name ${encoded.json.meshes[m].name} vs ${plain.json.meshes[m].name}`);
}

// Hostile node and stream tables (MEPACK_nodes, the stream table of MEPACK_mesh_compression) throw.
// The JSON-table cases are applied to the node stream's table (expanded first) when the file has
// a node stream; the stream's own bytes are corrupted below.
{
  const rawDoc = readGlb(encodedPath);
  const raw = rawDoc.json;
  await expandNodeStream(raw, (i) => viewBytes(rawDoc, i));
  const cases = [];
  if (raw.extensions && raw.extensions.MEPACK_nodes) {
    cases.push((j) => { j.extensions.MEPACK_nodes.mesh[0] = 1e9; });
    cases.push((j) => { j.extensions.MEPACK_nodes.basisIndex.pop(); });
    cases.push((j) => { j.extensions.MEPACK_nodes.translation[1][0] = 'x'; });
    cases.push((j) => { j.extensions.MEPACK_nodes.count = -1; });
    cases.push((j) => { j.nodes = [{}]; });
    if (raw.extensions.MEPACK_nodes.meshName) {
      cases.push((j) => { j.extensions.MEPACK_nodes.meshName.push('x'); });
      cases.push((j) => { j.extensions.MEPACK_nodes.meshName[0] = 7; });
    }
    if (raw.extensions.MEPACK_nodes.meshes) {  // the mesh table
      cases.push((j) => { j.extensions.MEPACK_nodes.meshes[0][0].material = 1e6; });
      cases.push((j) => { j.extensions.MEPACK_nodes.meshes[0][0].vertices = 2 ** 32; });
      cases.push((j) => { j.extensions.MEPACK_nodes.meshes[0][0].indices = -1; });
      cases.push((j) => { j.extensions.MEPACK_nodes.meshes[0][0].texcoord = 1; });
      cases.push((j) => { j.extensions.MEPACK_nodes.meshes[0][0].extra = 1; });
      cases.push((j) => { j.extensions.MEPACK_nodes.meshes[0] = 5; });
      cases.push((j) => { j.accessors = [{}]; });
    }
  }
  if (raw.extensions && raw.extensions.MEPACK_mesh_compression && raw.extensions.MEPACK_mesh_compression.streams) {
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.streams.push(1); });
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.blocks[0].streams += 1; });
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.streams[0] = 2 ** 31; });
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.blocks[0].byteLength = 10; });
    cases.push((j) => { delete j.extensions.MEPACK_mesh_compression; });
  } else if (raw.extensions && raw.extensions.MEPACK_mesh_compression) {  // part-major blocks (session 8)
    cases.push((j) => { delete j.extensions.MEPACK_mesh_compression.blocks[0].byteLength; });
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.blocks[0].byteLength = 2 ** 31; });
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.blocks[0].byteLength = 'x'; });
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.blocks[0].streams = 2 ** 40; });
    cases.push((j) => { j.extensions.MEPACK_mesh_compression.streams = [10, 20]; });
    cases.push((j) => { delete j.extensions.MEPACK_mesh_compression; });
  }
  for (const [i, change] of cases.entries()) {
    const j = JSON.parse(JSON.stringify(raw));
    change(j);
    try {
      await expandDocumentLayout(j);
      failures.push(`hostile table ${i} did not throw`);
    } catch (e) {
      if (!(e instanceof Error) || !/^MEPACK_(nodes|mesh_compression): /.test(e.message)) failures.push(`hostile table ${i}: ${e}`);
    }
  }
}
if (!jsonEqual(encoded.json.asset.extras, plain.json.asset.extras)) failures.push('asset extras differ');

// Hostile node streams: truncated, bit-flipped or mislabelled streams throw one-line
// MEPACK_nodes errors (never a RangeError or TypeError, never a hang).
let nodeStreamTrials = 0;
{
  const doc = readGlb(encodedPath);
  const table = doc.json.extensions && doc.json.extensions.MEPACK_nodes;
  // "compression": "properties": the stream is the tail of the property stream.
  const joint = table && table.compression === 'properties';
  if (table && (table.bufferView !== undefined || joint)) {
    const propertyView = joint ? doc.json.asset.extensions.MEPACK_properties.bufferView : -1;
    const stored = viewBytes(doc, joint ? propertyView : table.bufferView);
    const expect = async (what, j, bytes) => {
      nodeStreamTrials++;
      try {
        await expandDocumentLayout(j, () => bytes);
        return true;
      } catch (e) {
        // A flipped stream index of the mesh table is found by the stream table's checks.
        if (!(e instanceof Error) || e instanceof RangeError || e instanceof TypeError || !/^MEPACK_(nodes|mesh_compression): /.test(e.message) || /\n/.test(e.message)) {
          failures.push(`node stream ${what}: unexpected ${e}`);
        }
        return false;
      }
    };
    const copy = () => JSON.parse(JSON.stringify(doc.json));
    const props = (j) => j.asset.extensions.MEPACK_properties;
    for (const [what, change] of joint ? [
      ['count + 1', (j) => { j.extensions.MEPACK_nodes.count += 1; }],
      ['tailLength + 1', (j) => { props(j).tailLength += 1; }],
      ['tailLength - 1', (j) => { props(j).tailLength -= 1; }],
      ['no tailLength', (j) => { delete props(j).tailLength; }],
      ['tailLength -1', (j) => { props(j).tailLength = -1; }],
      ['a bufferView too', (j) => { j.extensions.MEPACK_nodes.bufferView = propertyView; }],
      ['a byteLength too', (j) => { j.extensions.MEPACK_nodes.byteLength = props(j).tailLength; }],
      ['no MEPACK_properties', (j) => { delete j.asset.extensions.MEPACK_properties; }],
      ['another dictionary', (j) => { props(j).dictionaryHash = 'crc32:00000000'; }],
    ] : [
      ['count + 1', (j) => { j.extensions.MEPACK_nodes.count += 1; }],
      ['byteLength + 1', (j) => { j.extensions.MEPACK_nodes.byteLength += 1; }],
      ['unknown compression', (j) => { j.extensions.MEPACK_nodes.compression = 'brotli'; }],
      ['bufferView out of range', (j) => { j.extensions.MEPACK_nodes.bufferView = 1e6; }],
    ]) {
      const j = copy();
      change(j);
      if (await expect(what, j, stored)) failures.push(`node stream ${what} did not throw`);
    }
    // The decompressed stream, truncated and corrupted: every truncation throws; a flipped byte
    // throws or decodes to some table (then expandNodeTable checks it), never anything else.
    const j0 = copy();
    await expandNodeStream(j0, () => stored);
    const pe = joint ? doc.json.asset.extensions.MEPACK_properties : null;
    const unpacked = joint ? unlzma(stored, pe.byteLength + pe.tailLength, presetDictionaryBytes(dictionary)).subarray(pe.byteLength)
      : table.compression === 'lzma' ? unlzma(stored, table.byteLength)
      : table.compression === 'zlib' ? inflateSync(stored, table.byteLength) : stored;
    if (joint && pe.compression !== 'lzma') failures.push('a joint node stream test expects LZMA properties');
    let seed = 7;
    const rand = () => (seed = (Math.imul(seed, 1103515245) + 12345) >>> 0);
    for (let t = 0; t < 40; t++) {
      nodeStreamTrials++;
      const cut = rand() % unpacked.length;
      try {
        decodeNodeStream(unpacked.subarray(0, cut), table.count);
        failures.push(`node stream cut at ${cut} did not throw`);
      } catch (e) {
        if (!(e instanceof Error) || e instanceof RangeError || e instanceof TypeError || !/^MEPACK_nodes: /.test(e.message)) failures.push(`node stream cut ${cut}: unexpected ${e}`);
      }
      const bad = unpacked.slice();
      bad[rand() % bad.length] ^= 1 << (rand() % 8);
      const j = copy();
      j.extensions.MEPACK_nodes = { count: table.count, bufferView: table.bufferView, byteLength: bad.length };
      await expect(`flip ${t}`, j, bad);
    }
  }
}

// Hostile input: truncated and corrupted streams must throw, never hang or crash.
const fresh = readGlb(encodedPath);
await expandDocumentLayout(fresh.json, (i) => viewBytes(fresh, i));
const firstPrim = fresh.json.meshes.flatMap((m) => m.primitives).find((q) => q.extensions && q.extensions.MEPACK_mesh_compression);
let thrown = 0, trials = 0;
if (firstPrim) {
  const ext = firstPrim.extensions.MEPACK_mesh_compression;
  const z = viewBytes(fresh, ext.bufferView);
  // The block codec the document names (root MEPACK_mesh_compression "compression").
  const root = fresh.json.extensions && fresh.json.extensions.MEPACK_mesh_compression;
  const unblock = root && root.compression === 'lzma' ? unlzma : inflateSync;
  const block = unblock(z, ext.blockLength);
  const stream = block.subarray(ext.byteOffset, ext.byteOffset + ext.byteLength);
  let seed = 1;
  const rand = () => (seed = (Math.imul(seed, 1103515245) + 12345) >>> 0);
  for (let t = 0; t < 60; t++, trials++) {
    try {
      if (t % 3 === 0) unblock(z.subarray(0, rand() % z.length), ext.blockLength);
      else if (t % 3 === 1) {
        const bad = z.slice();
        bad[rand() % bad.length] ^= 1 << (rand() % 8);
        unblock(bad, ext.blockLength);
      } else {
        const bad = stream.slice(0, rand() % stream.length);
        decodeMeshStream(bad);
      }
    } catch (e) {
      if (!(e instanceof Error) || e instanceof RangeError) failures.push(`corruption ${t}: unexpected ${e}`);
      thrown++;
    }
  }
  try {
    unblock(z, Math.max(0, ext.blockLength - 1));
    failures.push('inflating past the declared size did not throw');
  } catch (e) { /* expected */ }
}
const propExt = fresh.json.asset.extensions && fresh.json.asset.extensions.MEPACK_properties;
if (propExt) {
  try {
    await decodeDocumentProperties(fresh.json, (i) => viewBytes(fresh, i), makeDictionary('other', ['a', 'b']));
    failures.push('a different dictionary did not throw');
  } catch (e) {
    if (!/dictionary/.test(e.message)) failures.push(`wrong dictionary message: ${e.message}`);
  }
}

// With MEPACK_WASM_DECODER: the node stream and the property stream through the wasm decoder's
// LZMA (what the plugin does when the .wasm loads) restore the same document as the JS decoder,
// and their compressed bytes truncated or bit-flipped fail (or decode) as with the JS decoder,
// with a one-line MEPACK_nodes / MEPACK_properties error.
const wasm = await wasmFromEnvironment();
let wasmTrials = 0;
if (wasm) {
  const outcomeOf = async (doc, bytesOf, withWasm) => {
    const j = JSON.parse(JSON.stringify(doc.json));
    try {
      await expandDocumentLayout(j, bytesOf, { wasm: withWasm ? wasm : null });
      await decodeDocumentProperties(j, bytesOf, dictionary, { wasm: withWasm ? wasm : null });
      return JSON.stringify([j.nodes, j.asset]);
    } catch (e) {
      if (withWasm) await wasm.ready();
      if (!(e instanceof Error) || /\n/.test(e.message) || !/^MEPACK_(nodes|properties|mesh_compression): /.test(e.message)) {
        failures.push(`${withWasm ? 'wasm' : 'JS'}: unexpected ${e}`);
      }
      return 'error';
    }
  };
  const doc = readGlb(encodedPath);
  const whole = (i) => viewBytes(doc, i);
  if ((await outcomeOf(doc, whole, true)) !== (await outcomeOf(doc, whole, false))) failures.push('wasm: the document differs from the JS decoder\'s');
  const targets = [];
  const nodes = doc.json.extensions && doc.json.extensions.MEPACK_nodes;
  if (nodes && nodes.compression === 'lzma') targets.push(nodes.bufferView);
  const props = doc.json.asset.extensions && doc.json.asset.extensions.MEPACK_properties;
  if (props && props.compression === 'lzma') targets.push(props.bufferView);
  let seed = 5;
  const rand = () => (seed = (Math.imul(seed, 1103515245) + 12345) >>> 0);
  for (const view of targets) {
    const stored = viewBytes(doc, view);
    for (let t = 0; t < 24; t++) {
      const bad = t % 2 ? stored.slice(0, rand() % stored.length) : stored.slice();
      if (t % 2 === 0) bad[rand() % bad.length] ^= 1 << (rand() % 8);
      const bytesOf = (i) => (i === view ? bad : viewBytes(doc, i));
      const [w, js] = [await outcomeOf(doc, bytesOf, true), await outcomeOf(doc, bytesOf, false)];
      if (w !== js) failures.push(`wasm: bufferView ${view} corruption ${t}: ${w === 'error' ? 'refused' : 'decoded'} where JS ${js === 'error' ? 'refused' : 'decoded'}`);
      wasmTrials++;
    }
  }
}

console.log(JSON.stringify({ primitives: p, records, decodeMs: Math.round(ms), nodeStreamTrials, corruptTrials: trials, corruptThrown: thrown, wasmTrials, failures: failures.slice(0, 10) }));
process.exit(failures.length || p === 0 ? 1 : 0);
