#!/usr/bin/env node
// Decodes MEPACK_nodes node streams (formats/js/mepack_layout.js decodeNodeStream) and prints one
// JSON line per file: {"ok": true, "table": ...} with every number as the hex of its 64 bits, or
// {"ok": false, "error": message, "clean": whether it was a one-line MEPACK_nodes Error}. The C++
// test (tests/mepack_extension_test.cpp) compares these lines with its own decoder's results.
//   node formats/js/tests/node_stream.mjs count stream1.bin [stream2.bin ...]
import fs from 'node:fs';
import { decodeNodeStream } from '../mepack_layout.js';

const [count, ...files] = process.argv.slice(2);
const bits = (x) => {
  const view = new DataView(new ArrayBuffer(8));
  view.setFloat64(0, x, true);
  return view.getBigUint64(0, true).toString(16);
};
for (const file of files) {
  try {
    const t = decodeNodeStream(new Uint8Array(fs.readFileSync(file)), Number(count));
    const table = { mesh: t.mesh, basisIndex: t.basisIndex, name: t.name === undefined ? null : t.name,
      meshName: t.meshName === undefined ? null : t.meshName, meshes: t.meshes === undefined ? null : t.meshes,
      basis: t.basis.map((b) => b.map(bits)), translation: t.translation.map((a) => a.map(bits)) };
    console.log(JSON.stringify({ ok: true, table }));
  } catch (e) {
    const clean = e instanceof Error && !(e instanceof RangeError) && !(e instanceof TypeError) &&
      /^MEPACK_nodes: /.test(e.message) && !/\n/.test(e.message);
    console.log(JSON.stringify({ ok: false, error: String(e && e.message), clean }));
  }
}
