#!/usr/bin/env node
// JavaScript decode time of the MEPACK_mesh_compression geometry (formats/js/mepack_decoder.js:
// block decompression + every stream) per file, best of 9 runs:
//   node compare/bench_codecs_js.mjs file.glb [more files...]
// Prints the block codec (zlib through node's native inflate as a browser's DecompressionStream,
// or lzma through formats/js/mepack_lzma.js), the block decompression time alone and the whole
// geometry decode.
import { decodeDocumentPrimitives, inflateSync, unlzma } from '../formats/js/mepack_decoder.js';
import { readGlb, viewBytes } from '../formats/js/tests/glb.mjs';

const files = process.argv.slice(2);
if (!files.length) {
  console.error('usage: bench_codecs_js.mjs file.glb [...]');
  process.exit(2);
}
const best = async (f) => {
  let b = Infinity;
  for (let i = 0; i < 9; i++) {
    const t = performance.now();
    await f();
    b = Math.min(b, performance.now() - t);
  }
  return b;
};
console.log(`# command: node compare/bench_codecs_js.mjs ${files.join(' ')}`);
console.log('| file | block codec | compressed bytes | block bytes | decompress ms | geometry decode ms (all) |');
console.log('|---|---|---:|---:|---:|---:|');
for (const file of files) {
  const doc = readGlb(file);
  const root = doc.json.extensions && doc.json.extensions.MEPACK_mesh_compression;
  const codec = root && root.compression === 'lzma' ? 'lzma' : 'zlib';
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
  const name = file.split('/').pop();
  console.log(`| ${name} | ${codec} | ${compressed} | ${raw} | ${decompressMs.toFixed(2)} | ${allMs.toFixed(2)} |`);
}
