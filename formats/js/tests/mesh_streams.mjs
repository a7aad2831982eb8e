// Decodes every <name>.bin geometry stream in a folder with the JavaScript decoder and writes
// <name>.bin.js.out: the decoded positions, normals, uvs, colors (float32) and indices (uint32),
// little-endian, one after the other; or "error: <message>" when the decoder refuses the
// stream. tests/mesh_stream_codec_connectivity_test.cpp compares the files with the C++ decoder.
//   node formats/js/tests/mesh_streams.mjs <folder>
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { decodeMeshStream } from '../mepack_decoder.js';

const dir = process.argv[2];
const empty = new Float32Array(0);
for (const name of readdirSync(dir).filter((n) => n.endsWith('.bin'))) {
  const bytes = new Uint8Array(readFileSync(`${dir}/${name}`));
  let out;
  try {
    const g = decodeMeshStream(bytes);
    const parts = [g.positions, g.normals || empty, g.uvs || empty, g.colors || empty, Uint32Array.from(g.indices)];
    out = Buffer.concat(parts.map((p) => Buffer.from(p.buffer, p.byteOffset, p.byteLength)));
  } catch (e) {
    out = Buffer.from(`error: ${e.message}`);
  }
  writeFileSync(`${dir}/${name}.js.out`, out);
}
