// Decodes every <name>.lzma stream in a folder (declared size in <name>.size) with the JavaScript
// LZMA decoder and the preset window in preset.bin, as MEPACK_properties "compression": "lzma"
// does, and writes <name>.lzma.js.out: the decoded bytes, or "error: <message>".
// tests/property_dictionary_test.cpp compares the files with liblzma's decoding.
//   node formats/js/tests/property_lzma.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { unlzma } from '../mepack_lzma.js';

const dir = process.argv[2];
const preset = new Uint8Array(readFileSync(`${dir}/preset.bin`));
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
}
