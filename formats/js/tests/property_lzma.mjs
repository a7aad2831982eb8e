// Decodes every <name>.lzma stream in a folder (declared size in <name>.size) with the JavaScript
// LZMA decoder and the preset window in preset.bin, as MEPACK_properties "compression": "lzma"
// does, and writes <name>.lzma.js.out: the decoded bytes, or "error: <message>".
// tests/property_dictionary_test.cpp compares the files with liblzma's decoding. With
// MEPACK_WASM_DECODER=<mepack_decoder.wasm> in the environment, the WebAssembly decoder's preset
// entry (mp_unlzma_preset, which the plugin uses for the properties) must give the same bytes or
// refuse the same streams (exit status 1 otherwise).
//   node formats/js/tests/property_lzma.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { unlzma } from '../mepack_lzma.js';
import { disagree, outcome, wasmFromEnvironment, wasmOutcome } from './decoder_agreement.mjs';

const dir = process.argv[2];
const preset = new Uint8Array(readFileSync(`${dir}/preset.bin`));
const wasm = await wasmFromEnvironment();
let mismatches = 0;
for (const name of readdirSync(dir).filter((n) => n.endsWith('.lzma'))) {
  const bytes = new Uint8Array(readFileSync(`${dir}/${name}`));
  const size = Number(readFileSync(`${dir}/${name.slice(0, -5)}.size`, 'utf8'));
  const out = outcome(() => Buffer.from(unlzma(bytes, size, preset)));
  writeFileSync(`${dir}/${name}.js.out`, out);
  if (wasm && disagree(name, out, await wasmOutcome(wasm, () => Buffer.from(wasm.unlzmaPreset(bytes, size, preset))))) mismatches++;
}
process.exit(mismatches ? 1 : 0);
