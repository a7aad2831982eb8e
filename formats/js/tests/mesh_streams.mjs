// Decodes every <name>.bin geometry stream in a folder with the JavaScript decoder and writes
// <name>.bin.js.out: the decoded positions, normals, uvs, colors (float32) and indices (uint32),
// little-endian, one after the other; or "error: <message>" when the decoder refuses the
// stream. tests/mesh_stream_codec_connectivity_test.cpp compares the files with the C++ decoder.
// With MEPACK_WASM_DECODER=<mepack_decoder.wasm> in the environment (the test binary sets it when
// the WebAssembly decoder is built), every stream is also decoded by it and must give the same
// bytes, or an error where the JS decoder errs; the exit status is 1 otherwise.
//   node formats/js/tests/mesh_streams.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { decodeMeshStream } from '../mepack_decoder.js';
import { disagree, outcome, wasmFromEnvironment, wasmOutcome } from './decoder_agreement.mjs';

const dir = process.argv[2];
const wasm = await wasmFromEnvironment();
const empty = new Float32Array(0);
const flat = (g) => {
  const parts = [g.positions, g.normals || empty, g.uvs || empty, g.colors || empty, Uint32Array.from(g.indices)];
  return Buffer.concat(parts.map((p) => Buffer.from(p.buffer, p.byteOffset, p.byteLength)));
};
let mismatches = 0;
for (const name of readdirSync(dir).filter((n) => n.endsWith('.bin'))) {
  const bytes = new Uint8Array(readFileSync(`${dir}/${name}`));
  const out = outcome(() => flat(decodeMeshStream(bytes)));
  writeFileSync(`${dir}/${name}.js.out`, out);
  if (wasm && disagree(name, out, await wasmOutcome(wasm, () => flat(wasm.decodeMeshStream(bytes))))) mismatches++;
}
process.exit(mismatches ? 1 : 0);
