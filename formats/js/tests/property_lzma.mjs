// Decodes every <name>.lzma stream in a folder (declared size in <name>.size) with the JavaScript
// LZMA decoder and the preset window in preset.bin, as MEPACK_properties "compression": "lzma"
// does, and writes <name>.lzma.js.out: the decoded bytes, or "error: <message>".
// tests/property_dictionary_test.cpp compares the files with liblzma's decoding. With
// MEPACK_WASM_DECODER=<mepack_decoder.wasm> in the environment, the WebAssembly decoder's preset
// entry (mp_unlzma_preset, which the plugin uses for properties) must give the same bytes or
// refuse the same streams (exit status 1 otherwise).
//   node formats/js/tests/property_lzma.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { unlzma } from '../mepack_lzma.js';
import { loadMepackWasm } from '../mepack_wasm.js';

const dir = process.argv[2];
const preset = new Uint8Array(readFileSync(`${dir}/preset.bin`));
const wasmPath = process.env.MEPACK_WASM_DECODER;
const wasm = wasmPath ? await loadMepackWasm({ bytes: readFileSync(wasmPath) }) : null;
let mismatches = 0;
for (const name of readdirSync(dir).filter((n) => n.endsWith('.lzma'))) {
  const bytes = new Uint8Array(readFileSync(`${dir}/${name}`));
  const size = Number(readFileSync(`${dir}/${name.slice(0, -5)}.size`, 'utf8'));
  let out;
  try {
    out = Buffer.from(unlzma(bytes, size, preset));
  } catch (e) {
    out = Buffer.from(`error: ${e.message}`);
  }
  writeFileSync(`${dir}/${name}.js.out`, out);
  if (wasm) {
    let w;
    try {
      w = Buffer.from(wasm.unlzmaPreset(bytes, size, preset));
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
if (wasm) console.error(`property_lzma: the wasm decoder checked too (${mismatches} mismatches)`);
process.exit(mismatches ? 1 : 0);
