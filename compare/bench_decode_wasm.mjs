#!/usr/bin/env node
// Geometry decode of MEPACK files in node: the pure-JS decoder (formats/js/mepack_decoder.js)
// against the WebAssembly build of the C++ decoder (formats/js/mepack_wasm.js), both through
// decodeDocumentPrimitives (block decompression, every stream, the arrays handed to JS). CPU time
// (process.cpuUsage, milliseconds), best of N runs per decoder, the two decoders alternating run by
// run so that load on the shared machine hits both alike; the document tables are expanded
// outside the timing. The page of compare/bench_decode_browser.mjs measures wall time in Chromium,
// which on a loaded machine is far noisier.
//   node compare/bench_decode_wasm.mjs [--runs N] build/wasm/mepack_decoder.wasm file.glb [more files...]
import fs from 'node:fs';
import os from 'node:os';
import { decodeDocumentPrimitives } from '../formats/js/mepack_decoder.js';
import { expandDocumentLayout } from '../formats/js/mepack_layout.js';
import { loadMepackWasm } from '../formats/js/mepack_wasm.js';
import { readGlb, viewBytes } from '../formats/js/tests/glb.mjs';

const args = process.argv.slice(2);
let runs = 15;
if (args[0] === '--runs') {
  runs = Number(args[1]);
  args.splice(0, 2);
}
const [wasmPath, ...files] = args;
if (!wasmPath || !files.length || !(runs >= 1)) {
  console.error('usage: bench_decode_wasm.mjs [--runs N] mepack_decoder.wasm file.glb [...]');
  process.exit(2);
}
const wasm = await loadMepackWasm({ bytes: fs.readFileSync(wasmPath) });
console.log(`# command: node compare/bench_decode_wasm.mjs --runs ${runs} ${args.join(' ')}`);
console.log(`# node ${process.version}, load average ${os.loadavg().map((x) => x.toFixed(2)).join(' ')}, CPU ms (process.cpuUsage), best of ${runs}`);
console.log('| file | triangles | JS ms | wasm ms | JS / wasm |');
console.log('|---|---:|---:|---:|---:|');
for (const file of files) {
  const best = { js: Infinity, wasm: Infinity };
  let triangles = 0;
  for (let r = 0; r < runs + 1; r++) {  // run 0: warm-up (JIT, wasm tier-up), not counted
    for (const kind of ['js', 'wasm']) {
      const doc = readGlb(file);
      await expandDocumentLayout(doc.json, (i) => viewBytes(doc, i));
      const t = process.cpuUsage();
      const decoded = await decodeDocumentPrimitives(doc.json, (i) => viewBytes(doc, i), { wasm: kind === 'wasm' ? wasm : null });
      const d = process.cpuUsage(t);
      if (r > 0) best[kind] = Math.min(best[kind], (d.user + d.system) / 1000);
      triangles = decoded.reduce((s, x) => s + x.geometry.indices.length / 3, 0);
    }
  }
  const name = file.split('/').pop().replace(/\.mepack\.glb$|\.glb$/, '');
  console.log(`| ${name} | ${triangles} | ${best.js.toFixed(2)} | ${best.wasm.toFixed(2)} | ${(best.js / best.wasm).toFixed(1)} |`);
}
