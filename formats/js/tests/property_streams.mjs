// Decodes every <name>.mpkp property stream in a folder (before compression) with the JavaScript
// decoder and writes <name>.mpkp.js.json: the records as JSON ([{target, value}]), or a JSON
// string "error: <message>". tests/property_dictionary_test.cpp compares them with the C++ decoder.
//   node formats/js/tests/property_streams.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { decodePropertyRecords, makeDictionary } from '../mepack_properties.js';
import { id, entries } from '../mepack_dictionary_v2.js';

const dir = process.argv[2];
const dictionary = makeDictionary(id, entries);
for (const name of readdirSync(dir).filter((n) => n.endsWith('.mpkp'))) {
  const bytes = new Uint8Array(readFileSync(`${dir}/${name}`));
  let out;
  try {
    out = decodePropertyRecords(bytes, dictionary);
  } catch (e) {
    out = `error: ${e.message}`;
  }
  writeFileSync(`${dir}/${name}.js.json`, JSON.stringify(out));
}
