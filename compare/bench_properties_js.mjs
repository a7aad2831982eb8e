#!/usr/bin/env node
// JavaScript restore time of MEPACK_properties (formats/js/mepack_properties.js) against
// JSON.parse of the same extras as text (what a client of a plain or Draco file pays), per file:
//   node compare/bench_properties_js.mjs encoded.glb plain.glb [more pairs...]
// encoded.glb: `mepack optimize` (or any MEPACK_properties) output; plain.glb: `mepack decode`
// of it. Best of 7 runs each; inflate is node's zlib through inflateAsync (as in a browser's
// DecompressionStream), timed apart from the stream decode.
import { decodePropertyRecords, makeDictionary, presetDictionaryBytes } from '../formats/js/mepack_properties.js';
import { inflateAsync } from '../formats/js/mepack_inflate.js';
import * as dictionaryModule from '../formats/js/mepack_dictionary_v2.js';
import { readGlb, viewBytes } from '../formats/js/tests/glb.mjs';

const dictionary = makeDictionary(dictionaryModule.id, dictionaryModule.entries);
const args = process.argv.slice(2);
if (args.length < 2 || args.length % 2) {
  console.error('usage: bench_properties_js.mjs encoded.glb plain.glb [...]');
  process.exit(2);
}
const best = async (f) => {
  let b = Infinity;
  for (let i = 0; i < 7; i++) {
    const t = performance.now();
    await f();
    b = Math.min(b, performance.now() - t);
  }
  return b;
};
console.log(`# command: node compare/bench_properties_js.mjs ${args.join(' ')}`);
console.log('| file | JSON bytes | JSON.parse ms | inflate ms | decode ms | inflate + decode ms |');
console.log('|---|---:|---:|---:|---:|---:|');
for (let i = 0; i < args.length; i += 2) {
  const encoded = readGlb(args[i]), plain = readGlb(args[i + 1]);
  const ext = encoded.json.asset.extensions && encoded.json.asset.extensions.MEPACK_properties;
  if (!ext) throw new Error(`${args[i]}: no MEPACK_properties`);
  const z = viewBytes(encoded, ext.bufferView);
  const preset = ext.presetDictionary ? presetDictionaryBytes(dictionary) : null;
  const text = JSON.stringify([plain.json.asset.extras, ...(plain.json.nodes || []).map((n) => n.extras)]);
  let raw;
  const inflateMs = await best(async () => { raw = await inflateAsync(z, ext.byteLength, preset); });
  const decodeMs = await best(() => decodePropertyRecords(raw, dictionary));
  const parseMs = await best(() => JSON.parse(text));
  const name = args[i].split('/').pop();
  console.log(`| ${name} | ${text.length} | ${parseMs.toFixed(2)} | ${inflateMs.toFixed(2)} | ${decodeMs.toFixed(2)} | ${(inflateMs + decodeMs).toFixed(2)} |`);
}
