#!/usr/bin/env node
// The WebAssembly decoder (formats/js/mepack_wasm.js) on whole documents: every primitive's
// positions, normals, uvs, colours and indices must equal, bit for bit, the pure-JS decoder's
// and the C++ decoder's plain output (`mepack decode`); then corrupted blocks and streams must
// throw an Error through the wasm (never hang or crash), and the decoder must still work after.
// The first file is also decoded with its LZMA blocks re-packed as zlib blocks (the deflate path:
// inflated in JS, then copied into the wasm).
//   node formats/js/tests/wasm_documents.mjs mepack_decoder.wasm encoded.glb plain-from-cpp.glb [...pairs]
import { readFileSync } from 'node:fs';
import { deflateSync } from 'node:zlib';
import { decodeDocumentPrimitives, decodeMeshStream, inflateSync, unlzma } from '../mepack_decoder.js';
import { expandDocumentLayout } from '../mepack_layout.js';
import { loadMepackWasm } from '../mepack_wasm.js';
import { accessorValues, readGlb, viewBytes } from './glb.mjs';

const [wasmPath, ...files] = process.argv.slice(2);
const wasm = await loadMepackWasm({ bytes: readFileSync(wasmPath) });
const failures = [];
const bits = (a) => (a ? new Uint32Array(a.buffer, a.byteOffset, a.length) : null);
function sameBits(what, a, b) {
  if (!a || !b) {
    if (a || b) failures.push(`${what}: present in one decoder only`);
    return;
  }
  if (a.length !== b.length) return failures.push(`${what}: ${a.length} vs ${b.length} values`);
  const x = bits(Float32Array.from(a)), y = bits(Float32Array.from(b));
  for (let i = 0; i < x.length; i++) if (x[i] !== y[i]) return failures.push(`${what}[${i}]: ${a[i]} vs ${b[i]}`);
}

// zlib: the document's LZMA geometry blocks re-packed as zlib blocks first.
async function decodedWith(path, options, zlib = false) {
  const doc = readGlb(path);
  await expandDocumentLayout(doc.json, (i) => viewBytes(doc, i));
  const replaced = new Map();
  if (zlib) {
    const root = doc.json.extensions && doc.json.extensions.MEPACK_mesh_compression;
    if (!root || root.compression !== 'lzma') return null;
    for (const mesh of doc.json.meshes) {
      for (const primitive of mesh.primitives) {
        const ext = primitive.extensions && primitive.extensions.MEPACK_mesh_compression;
        if (ext && !replaced.has(ext.bufferView)) {
          replaced.set(ext.bufferView, new Uint8Array(deflateSync(unlzma(viewBytes(doc, ext.bufferView), ext.blockLength))));
        }
      }
    }
    root.compression = 'zlib';
  }
  const bytesOf = (i) => replaced.get(i) || viewBytes(doc, i);
  const decoded = await decodeDocumentPrimitives(doc.json, bytesOf, options);
  return { doc, decoded };
}

let primitives = 0, zlibPrimitives = 0;
for (let f = 0; f + 1 < files.length; f += 2) {
  const [encodedPath, plainPath] = [files[f], files[f + 1]];
  const js = await decodedWith(encodedPath, {});
  const ws = await decodedWith(encodedPath, { wasm });
  if (f === 0) {
    const wz = await decodedWith(encodedPath, { wasm }, true);
    if (wz) {
      for (let i = 0; i < wz.decoded.length; i++) {
        for (const key of ['positions', 'normals', 'uvs', 'colors']) sameBits(`zlib blocks primitive ${i} ${key}`, ws.decoded[i].geometry[key], wz.decoded[i].geometry[key]);
        zlibPrimitives++;
      }
    }
  }
  const plain = readGlb(plainPath);
  if (js.decoded.length !== ws.decoded.length || js.decoded.length === 0) {
    failures.push(`${encodedPath}: ${js.decoded.length} primitives in JS, ${ws.decoded.length} in wasm`);
    continue;
  }
  for (let i = 0; i < js.decoded.length; i++) {
    const a = js.decoded[i].geometry, b = ws.decoded[i].geometry;
    const what = `${encodedPath} primitive ${i}`;
    if (a.vertexCount !== b.vertexCount) failures.push(`${what}: vertex count ${a.vertexCount} vs ${b.vertexCount}`);
    for (const key of ['positions', 'normals', 'uvs', 'colors']) sameBits(`${what} ${key} (JS vs wasm)`, a[key], b[key]);
    const ia = Array.from(a.indices), ib = Array.from(b.indices);
    if (ia.length !== ib.length || ia.some((v, k) => v !== ib[k])) failures.push(`${what}: indices differ (JS vs wasm)`);
    // The C++ decoder's plain output: primitives in document order.
    const m = ws.doc.json.meshes.indexOf(ws.doc.json.meshes.find((mesh) => mesh.primitives.includes(ws.decoded[i].primitive)));
    const k = ws.doc.json.meshes[m].primitives.indexOf(ws.decoded[i].primitive);
    const prim = plain.json.meshes[m].primitives[k];
    sameBits(`${what} POSITION (wasm vs C++)`, b.positions, accessorValues(plain, prim.attributes.POSITION));
    if (prim.attributes.NORMAL !== undefined) sameBits(`${what} NORMAL (wasm vs C++)`, b.normals, accessorValues(plain, prim.attributes.NORMAL));
    if (prim.indices !== undefined) {
      const want = accessorValues(plain, prim.indices);
      if (want.length !== ib.length || want.some((v, q) => v !== ib[q])) failures.push(`${what}: indices differ (wasm vs C++)`);
    }
    primitives++;
  }
}

// Hostile input through the wasm: corrupted copies of the first file's blocks and streams. Each
// must decode as the JS decoder does (the same verdict, the same geometry) or throw an Error.
let hostile = 0, refused = 0;
{
  const doc = readGlb(files[0]);
  await expandDocumentLayout(doc.json, (i) => viewBytes(doc, i));
  const root = doc.json.extensions && doc.json.extensions.MEPACK_mesh_compression;
  const lzma = root && root.compression === 'lzma';
  const seen = new Set();
  let seed = 12345;
  const random = () => (seed = (Math.imul(seed, 1103515245) + 12345) >>> 0) / 2 ** 32;
  for (const mesh of doc.json.meshes) {
    for (const primitive of mesh.primitives) {
      const ext = primitive.extensions && primitive.extensions.MEPACK_mesh_compression;
      if (!ext || seen.has(ext.bufferView) || seen.size >= 3) continue;
      seen.add(ext.bufferView);
      const compressed = viewBytes(doc, ext.bufferView);
      const block = lzma ? unlzma(compressed, ext.blockLength) : inflateSync(compressed, ext.blockLength);
      const stream = block.subarray(ext.byteOffset, ext.byteOffset + ext.byteLength);
      const trials = [];
      for (let t = 0; t < 40; t++) {
        const bad = stream.slice();
        for (let n = 0; n < 1 + (t % 3); n++) bad[Math.floor(random() * bad.length)] = Math.floor(random() * 256);
        trials.push(bad);
      }
      for (let cut = 0; cut < stream.length; cut += 1 + Math.floor(stream.length / 13)) trials.push(stream.slice(0, cut));
      for (const bad of trials) {
        hostile++;
        let jsResult = null, wasmResult = null;
        try {
          jsResult = decodeMeshStream(bad);
        } catch (e) {
          jsResult = e;
        }
        try {
          wasmResult = wasm.decodeMeshStream(bad);
        } catch (e) {
          wasmResult = e;
          if (!(e instanceof Error) || !e.message.startsWith('MEPACK_mesh_compression: ')) failures.push(`unclear wasm error: ${e}`);
        }
        await wasm.ready();
        if ((jsResult instanceof Error) !== (wasmResult instanceof Error)) {
          failures.push(`corrupted stream: JS ${jsResult instanceof Error ? jsResult.message : 'decodes'}, wasm ${wasmResult instanceof Error ? wasmResult.message : 'decodes'}`);
        } else if (wasmResult instanceof Error) {
          refused++;
        } else {
          for (const key of ['positions', 'normals', 'uvs', 'colors']) sameBits(`corrupted stream ${key}`, jsResult[key], wasmResult[key]);
        }
      }
      if (lzma) {
        for (let t = 0; t < 20; t++) {
          const bad = compressed.slice();
          bad[1 + Math.floor(random() * (bad.length - 1))] = Math.floor(random() * 256);
          const cut = t % 4 === 0 ? bad.subarray(0, Math.floor(random() * bad.length)) : bad;
          hostile++;
          let jsOk = true, wasmOk = true;
          try {
            unlzma(cut, ext.blockLength);
          } catch (e) {
            jsOk = false;
          }
          try {
            wasm.unlzma(cut, ext.blockLength);
          } catch (e) {
            wasmOk = false;
          }
          if (jsOk !== wasmOk) failures.push(`corrupted lzma block: JS ${jsOk ? 'decodes' : 'refuses'}, wasm ${wasmOk ? 'decodes' : 'refuses'}`);
          if (!wasmOk) refused++;
        }
      }
    }
  }
  // A block that declares more than the module may hold: an Error, and the decoder still works.
  try {
    wasm.lzmaBlock(new Uint8Array([93, 0, 0, 0, 0, 0]), 2 ** 30 + 1);
    failures.push('a 1 GiB + 1 lzma block was accepted');
  } catch (e) {
    refused++;
  }
}
// A trap (here: a stream address past the module's memory) becomes an Error naming the wasm
// decoder, and ready() replaces the retired instance.
try {
  wasm.decodeAt(0xfffffff0, 64);
  failures.push('a stream past the memory decoded');
} catch (e) {
  if (!String(e.message).includes('wasm decoder failed')) failures.push(`a trap gave an unclear error: ${e.message}`);
  if (!wasm.broken) failures.push('the instance was not retired after a trap');
}
await wasm.ready();
// Still decodes after all that.
const again = await decodedWith(files[0], { wasm });
if (again.decoded.length === 0) failures.push('the wasm decoder no longer decodes');

console.log(JSON.stringify({ primitives, zlibPrimitives, hostile, refused, failures: failures.slice(0, 10) }));
process.exit(failures.length || primitives === 0 ? 1 : 0);
