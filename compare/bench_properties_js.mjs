#!/usr/bin/env node
// JavaScript restore time of MEPACK_properties (formats/js/mepack_properties.js) against
// JSON.parse of the same extras as text (what a client of a plain or Draco file pays), per file:
//   node compare/bench_properties_js.mjs [--wasm build/wasm/mepack_decoder.wasm] encoded.glb plain.glb [more pairs...]
// encoded.glb: `mepack optimize` (or any MEPACK_properties) output; plain.glb: `mepack decode`
// of it. CPU time of the process (process.cpuUsage), best of 25 runs each. Decompression is
// timed apart from the stream decode: "lzma" streams (the default since session 5) with the JS
// decoder (mepack_lzma.js) and, given --wasm, with the wasm decoder's preset entry (what the
// browser plugin uses when the .wasm loads); "deflate" streams with inflateAsync (node's zlib, as a
// browser's DecompressionStream; the pure-JS inflater with a preset dictionary).
import { readFileSync } from 'node:fs';
import { decodePropertyRecords, makeDictionary, presetDictionaryBytes } from '../formats/js/mepack_properties.js';
import { inflateAsync } from '../formats/js/mepack_inflate.js';
import { unlzma } from '../formats/js/mepack_lzma.js';
import { loadMepackWasm } from '../formats/js/mepack_wasm.js';
import * as dictionaryModule from '../formats/js/mepack_dictionary_v2.js';
import { readGlb, viewBytes } from '../formats/js/tests/glb.mjs';

const dictionary = makeDictionary(dictionaryModule.id, dictionaryModule.entries);
const args = process.argv.slice(2);
let wasm = null;
if (args[0] === '--wasm') {
  wasm = await loadMepackWasm({ bytes: readFileSync(args[1]) });
  args.splice(0, 2);
}
if (args.length < 2 || args.length % 2) {
  console.error('usage: bench_properties_js.mjs [--wasm mepack_decoder.wasm] encoded.glb plain.glb [...]');
  process.exit(2);
}
const best = async (f) => {
  let b = Infinity;
  for (let i = 0; i < 25; i++) {
    const c = process.cpuUsage();
    await f();
    const d = process.cpuUsage(c);
    b = Math.min(b, (d.user + d.system) / 1000);
  }
  return b;
};
console.log(`# command: node compare/bench_properties_js.mjs ${process.argv.slice(2).join(' ')}`);
console.log(`# node ${process.version}, CPU ms (process.cpuUsage), best of 25`);
console.log('| file | JSON bytes | JSON.parse ms | compression | stream bytes | JS decompress ms | wasm decompress ms | decode ms | JS total ms | with wasm ms |');
console.log('|---|---:|---:|---|---:|---:|---:|---:|---:|---:|');
for (let i = 0; i < args.length; i += 2) {
  const encoded = readGlb(args[i]), plain = readGlb(args[i + 1]);
  const ext = encoded.json.asset.extensions && encoded.json.asset.extensions.MEPACK_properties;
  if (!ext) throw new Error(`${args[i]}: no MEPACK_properties`);
  const z = viewBytes(encoded, ext.bufferView);
  const preset = ext.presetDictionary ? presetDictionaryBytes(dictionary) : null;
  const text = JSON.stringify([plain.json.asset.extras, ...(plain.json.nodes || []).map((n) => n.extras)]);
  const lzma = ext.compression === 'lzma';
  let raw;
  const jsMs = await best(async () => {
    raw = lzma ? unlzma(z, ext.byteLength, preset || new Uint8Array(0)) : await inflateAsync(z, ext.byteLength, preset);
  });
  const wasmMs = wasm && lzma ? await best(() => wasm.unlzmaPreset(z, ext.byteLength, preset || new Uint8Array(0))) : NaN;
  const decodeMs = await best(() => decodePropertyRecords(raw, dictionary));
  const parseMs = await best(() => JSON.parse(text));
  const name = args[i].split('/').pop().replace(/\.mepack\.glb$|\.glb$/, '');
  const f = (x) => (Number.isNaN(x) ? '-' : x.toFixed(2));
  console.log(`| ${name} | ${text.length} | ${f(parseMs)} | ${ext.compression || 'deflate'} | ${ext.byteLength} | ${f(jsMs)} | ${f(wasmMs)} | ${f(decodeMs)} | ${f(jsMs + decodeMs)} | ${f(wasmMs + decodeMs)} |`);
}
