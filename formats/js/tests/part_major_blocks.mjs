// Puts every <name>.blk part-major geometry block of a folder back together with the JavaScript
// decoder (streamsOfPartMajorBlock) and writes <name>.blk.js.out: the streams back to back, then
// the [offset, length] of each as two little-endian uint32s; or "error: <message>". The stream
// count is the number after the last '-' of the name. tests/mesh_block_layout_test.cpp compares
// the files with the C++ decoder (formats/mesh_block_layout.cpp).
//   node formats/js/tests/part_major_blocks.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { streamsOfPartMajorBlock } from '../mepack_decoder.js';

const dir = process.argv[2];
let bad = 0;
for (const name of readdirSync(dir).filter((n) => n.endsWith('.blk'))) {
  const count = Number(name.slice(name.lastIndexOf('-') + 1, -4));
  const bytes = new Uint8Array(readFileSync(`${dir}/${name}`));
  let out;
  try {
    const { streams, locations } = streamsOfPartMajorBlock(bytes, count);
    const table = new Uint32Array(locations.flat());
    out = Buffer.concat([Buffer.from(streams), Buffer.from(table.buffer)]);
  } catch (e) {
    if (!(e instanceof Error) || !/^mesh (block|stream): /.test(e.message)) bad++;
    out = `error: ${e.message}`;
  }
  writeFileSync(`${dir}/${name}.js.out`, out);
}
process.exit(bad ? 1 : 0);
