#!/usr/bin/env node
// JavaScript decode time of the MEPACK_mesh_compression geometry (formats/js/mepack_decoder.js:
// block decompression + every stream) per file in node, CPU time, best of N runs (default 9):
//   node compare/bench_codecs_js.mjs [--runs N] file.glb [more files...]
// Prints the block codec (zlib through node's native inflate as a browser's DecompressionStream,
// or lzma through formats/js/mepack_lzma.js), the block decompression time alone, the whole
// geometry decode, and the clustered-normal regeneration (flag bit 5) alone, timed by running
// regenerateClusteredNormals again on the streams' decoded positions (the decoder's own inputs).
// The document tables (MEPACK_nodes, stream table) are expanded once, outside the timing.
import os from 'node:os';
import { decodeDocumentPrimitives, inflateSync, regenerateClusteredNormals, unlzma } from '../formats/js/mepack_decoder.js';
import { expandDocumentLayout } from '../formats/js/mepack_layout.js';
import { readGlb, viewBytes } from '../formats/js/tests/glb.mjs';

const args = process.argv.slice(2);
let runs = 9;
if (args[0] === '--runs') {
  runs = Number(args[1]);
  args.splice(0, 2);
}
if (!args.length || !(runs >= 1)) {
  console.error('usage: bench_codecs_js.mjs [--runs N] file.glb [...]');
  process.exit(2);
}
// Best of `runs` of the process's CPU time (user + system, process.cpuUsage, milliseconds): on
// the shared machine a wall-clock best of N is rarely undisturbed; CPU time is (it includes
// node's GC helper threads).
const best = async (f) => {
  let b = Infinity;
  for (let i = 0; i < runs; i++) {
    const t = process.cpuUsage();
    await f();
    const d = process.cpuUsage(t);
    b = Math.min(b, (d.user + d.system) / 1000);
  }
  return b;
};
console.log(`# command: node compare/bench_codecs_js.mjs --runs ${runs} ${args.join(' ')}`);
console.log(`# node ${process.version}, load average ${os.loadavg().map((x) => x.toFixed(2)).join(' ')}, CPU ms (process.cpuUsage), best of ${runs}`);
console.log('| file | block codec | compressed bytes | block bytes | decompress ms | geometry decode ms (all) | of which clustered normals ms |');
console.log('|---|---|---:|---:|---:|---:|---:|');
for (const file of args) {
  const doc = readGlb(file);
  const root = doc.json.extensions && doc.json.extensions.MEPACK_mesh_compression;
  const codec = root && root.compression === 'lzma' ? 'lzma' : 'zlib';
  await expandDocumentLayout(doc.json, (i) => viewBytes(doc, i));
  const views = new Map();
  for (const mesh of doc.json.meshes || []) {
    for (const p of mesh.primitives || []) {
      const ext = p.extensions && p.extensions.MEPACK_mesh_compression;
      if (ext) views.set(ext.bufferView, ext.blockLength);
    }
  }
  let compressed = 0, raw = 0;
  for (const [view, length] of views) {
    compressed += viewBytes(doc, view).length;
    raw += length;
  }
  const decompressMs = await best(() => {
    for (const [view, length] of views) (codec === 'lzma' ? unlzma : inflateSync)(viewBytes(doc, view), length);
  });
  const allMs = await best(() => decodeDocumentPrimitives(doc.json, async (i) => viewBytes(doc, i)));
  // The regeneration's inputs, rebuilt from the decoded geometry: the decoder regenerates from
  // one vertex per position (the encoder welds), so welding the split vertices again by exact
  // position gives the same fans; the parameters are read from the stream header (version 3:
  // u8 method, u8 iterations, f64 cos beta at byte 44, docs/extensions/MEPACK_mesh_compression.md).
  const inputs = [];
  const blocks = new Map();
  for (const { primitive, geometry } of await decodeDocumentPrimitives(doc.json, async (i) => viewBytes(doc, i))) {
    const ext = primitive.extensions.MEPACK_mesh_compression;
    if (!blocks.has(ext.bufferView)) {
      blocks.set(ext.bufferView, (codec === 'lzma' ? unlzma : inflateSync)(viewBytes(doc, ext.bufferView), ext.blockLength));
    }
    const stream = blocks.get(ext.bufferView).subarray(ext.byteOffset, ext.byteOffset + ext.byteLength);
    if (stream[4] !== 3 || !(stream[5] & 32)) continue;
    const header = new DataView(stream.buffer, stream.byteOffset, stream.byteLength);
    const params = { method: stream[44], maxIterations: stream[45], cosBeta: header.getFloat64(46, true) };
    const ids = new Map(), positions = [], indices = new Uint32Array(geometry.indices.length);
    const p = geometry.positions;
    for (let c = 0; c < indices.length; c++) {
      const v = geometry.indices[c], key = `${p[v * 3]},${p[v * 3 + 1]},${p[v * 3 + 2]}`;
      let id = ids.get(key);
      if (id === undefined) {
        id = ids.size;
        ids.set(key, id);
        positions.push(p[v * 3], p[v * 3 + 1], p[v * 3 + 2]);
      }
      indices[c] = id;
    }
    inputs.push({ positions: new Float32Array(positions), indices, params });
  }
  let normalsMs = 0;
  if (inputs.length) {
    normalsMs = await best(() => {
      for (const { positions, indices, params } of inputs) regenerateClusteredNormals(positions, indices, params);
    });
  }
  const name = file.split('/').pop();
  console.log(`| ${name} | ${codec} | ${compressed} | ${raw} | ${decompressMs.toFixed(2)} | ${allMs.toFixed(2)} | ${inputs.length ? normalsMs.toFixed(2) : '-'} |`);
}
