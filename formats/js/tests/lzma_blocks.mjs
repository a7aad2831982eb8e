// Decodes every <name>.lzma block in a folder (its declared size in <name>.size) with the
// JavaScript LZMA decoder and writes <name>.lzma.js.out: the decoded bytes, or "error: <message>".
// tests/lzma_stream_test.cpp compares the files with liblzma's decoding. With
// MEPACK_WASM_DECODER=<mepack_decoder.wasm> in the environment, the WebAssembly decoder's LZMA
// (formats/lzma_decoder.cpp) must give the same bytes or refuse the same blocks (exit status 1
// otherwise).
//   node formats/js/tests/lzma_blocks.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { unlzma } from '../mepack_lzma.js';
import { loadMepackWasm } from '../mepack_wasm.js';

const dir = process.argv[2];
const wasmPath = process.env.MEPACK_WASM_DECODER;
const wasm = wasmPath ? await loadMepackWasm({ bytes: readFileSync(wasmPath) }) : null;
let mismatches = 0;
for (const name of readdirSync(dir).filter((n) => n.endsWith('.lzma'))) {
  const bytes = new Uint8Array(readFileSync(`${dir}/${name}`));
  const size = Number(readFileSync(`${dir}/${name.slice(0, -5)}.size`, 'utf8'));
  let out;
  try {
    out = Buffer.from(unlzma(bytes, size));
  } catch (e) {
    out = Buffer.from(`error: ${e.message}`);
  }
  writeFileSync(`${dir}/${name}.js.out`, out);
  if (wasm) {
    let w;
    try {
      w = Buffer.from(wasm.unlzma(bytes, size));
    } catch (e) {
      w = Buffer.from(`error: ${e.message}`);
      await wasm.ready();
    }
    const jsError = out.subarray(0, 7).toString() === 'error: ', wasmError = w.subarray(0, 7).toString() === 'error: ';
    const trapped = wasmError && w.toString().includes('wasm decoder failed');  // a trap is a bug, not a refusal
    if (trapped || jsError !== wasmError || (!jsError && !out.equals(w))) {
      mismatches++;
      console.error(`${name}: JS ${jsError ? out.toString() : 'decodes'} / wasm ${wasmError ? w.toString() : 'decodes'}`);
    }
  }
}
process.exit(mismatches ? 1 : 0);
