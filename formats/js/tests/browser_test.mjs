#!/usr/bin/env node
// Browser test: headless Chromium (Debian's /usr/bin/chromium, driven by playwright-core) loads a
// MEPACK-compressed (or EXT_meshopt_compression, with three.js's own meshopt decoder) GLB with
// three.js GLTFLoader and our plugins (formats/js/), and the decoded
// geometry (hashes of every primitive's positions, normals and indices) and node extras must
// equal the C++ decoder's plain output.
// With MEPACK_WASM_DECODER=<mepack_decoder.wasm> in the environment (the test binary sets it when
// the WebAssembly decoder is built) the page loads the file twice: with the pure-JS decoder and
// with the wasm one, which the plugin finds at its default URL (next to formats/js/mepack_wasm.js);
// both must equal the C++ output, and the second must have used the wasm.
//   node formats/js/tests/browser_test.mjs encoded.glb plain-from-cpp.glb
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';
import { accessorValues, hashValues, jsonEqual, readGlb } from './glb.mjs';

const require = createRequire(import.meta.url);
const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../../..');  // repository root: formats/js and node_modules/three
const [encodedPath, plainPath] = process.argv.slice(2);
const wasmPath = process.env.MEPACK_WASM_DECODER;
const modes = wasmPath ? ['js', 'wasm'] : ['default'];

const page = `<!doctype html><html><head><script type="importmap">
{"imports": {"three": "/node_modules/three/build/three.module.js", "three/addons/": "/node_modules/three/examples/jsm/"}}
</script></head><body><script type="module">
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { registerMepack } from '/formats/js/MepackGLTFLoaderPlugin.js';
// Logical values of a (possibly interleaved or normalised) attribute, as three.js reads them.
function values(attr) {
  const out = [];
  const get = [attr.getX, attr.getY, attr.getZ, attr.getW];
  for (let i = 0; i < attr.count; i++) for (let k = 0; k < attr.itemSize; k++) out.push(get[k].call(attr, i));
  return out;
}
function hash(array, asFloat) {
  const buf = asFloat ? new Float32Array(array) : new Uint32Array(array);
  const bytes = new Uint8Array(buf.buffer);
  let h = 0x811c9dc5;
  for (let i = 0; i < bytes.length; i++) h = Math.imul(h ^ bytes[i], 0x01000193) >>> 0;
  return h.toString(16);
}
window.result = (async (mode) => {
  const loader = registerMepack(new GLTFLoader(), undefined, mode === 'js' ? { wasm: false } : {});
  loader.setMeshoptDecoder(MeshoptDecoder);  // EXT_meshopt_compression (the decoder three.js ships)
  const t0 = performance.now();
  const gltf = await loader.loadAsync('/model.glb');
  const ms = performance.now() - t0;
  const prims = [];
  const extras = {};
  gltf.scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if (!a) return;
    if (o.isMesh && a.meshes !== undefined) {
      const g = o.geometry;
      prims.push({ mesh: a.meshes, primitive: a.primitives || 0,
        position: hash(values(g.attributes.position), true),
        normal: g.attributes.normal ? hash(values(g.attributes.normal), true) : null,
        index: g.index ? hash(g.index.array, false) : null, count: g.attributes.position.count });
    }
  });
  // Every node object, scene or not, in index order (GLTFLoader caches them).
  const nodes = await gltf.parser.getDependencies('node');
  nodes.forEach((o, i) => { if (Object.keys(o.userData).length) extras[i] = o.userData; });
  return { ms, prims, extras, nodeCount: nodes.length, sceneRoots: gltf.scene.children.length, decoder: gltf.parser.mepackDecoder };
});
window.results = (async () => {
  const out = [];
  for (const mode of ${JSON.stringify(modes)}) out.push(await window.result(mode).catch((e) => ({ error: String(e && e.stack || e) })));
  return out;
})();
</script></body></html>`;

const types = { '.wasm': 'application/wasm', '.js': 'text/javascript', '.mjs': 'text/javascript', '.html': 'text/html', '.glb': 'model/gltf-binary' };
const server = http.createServer((req, res) => {
  const url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
  let file = null;
  if (url === '/') file = null;
  else if (url === '/model.glb') file = encodedPath;
  else if (url === '/formats/js/mepack_decoder.wasm' && wasmPath) file = wasmPath;
  else if (url.startsWith('/formats/js/') || url.startsWith('/node_modules/three/')) file = path.join(root, url);
  if (url === '/') {
    res.writeHead(200, { 'content-type': 'text/html' });
    return res.end(page);
  }
  if (!file || !fs.existsSync(file)) {
    res.writeHead(404);
    return res.end();
  }
  res.writeHead(200, { 'content-type': types[path.extname(file)] || 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const port = server.address().port;

const { chromium } = require('playwright-core');
const userDir = fs.mkdtempSync(path.join(os.tmpdir(), 'mepack-chromium-'));
// A fresh profile (--user-data-dir) each run, through playwright's persistent-context launch.
const browser = await chromium.launchPersistentContext(userDir, {
  executablePath: '/usr/bin/chromium',
  headless: true,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync'],
});
let exitCode = 1;
try {
  const tab = await browser.newPage();
  const consoleErrors = [];
  tab.on('pageerror', (e) => consoleErrors.push(String(e)));
  await tab.goto(`http://127.0.0.1:${port}/`);
  const results = await tab.evaluate(() => window.results);
  const plain = readGlb(plainPath);
  const failures = [];
  const summary = [];
  for (let r = 0; r < results.length; r++) {
    const result = results[r];
    if (result.error) throw new Error('page: ' + result.error + ' ' + consoleErrors.join(' '));
    const usesMesh = (readGlb(encodedPath).json.extensionsUsed || []).includes('MEPACK_mesh_compression');
    if (usesMesh && modes[r] === 'wasm' && result.decoder !== 'wasm') failures.push(`the plugin did not use the wasm decoder (${result.decoder})`);
    if (usesMesh && modes[r] === 'js' && result.decoder !== 'js') failures.push(`the plugin did not use the JS decoder (${result.decoder})`);
    for (const p of result.prims) {
      const prim = plain.json.meshes[p.mesh].primitives[p.primitive];
      const want = {
        position: hashValues(accessorValues(plain, prim.attributes.POSITION), true),
        normal: prim.attributes.NORMAL !== undefined ? hashValues(accessorValues(plain, prim.attributes.NORMAL), true) : null,
        index: prim.indices !== undefined ? hashValues(accessorValues(plain, prim.indices), false) : null,
      };
      for (const k of ['position', 'normal', 'index']) {
        if (want[k] !== p[k]) failures.push(`${modes[r]}: mesh ${p.mesh} primitive ${p.primitive} ${k}: ${p[k]} vs ${want[k]}`);
      }
    }
    // Every node is there (MEPACK_nodes builds them from its table), the scene's roots too.
    const plainNodes = (plain.json.nodes || []).length;
    if (result.nodeCount !== plainNodes) failures.push(`nodes: ${result.nodeCount} vs ${plainNodes}`);
    const plainRoots = plain.json.scenes && plain.json.scenes[plain.json.scene || 0].nodes ? plain.json.scenes[plain.json.scene || 0].nodes.length : 0;
    if (result.sceneRoots !== plainRoots) failures.push(`scene roots: ${result.sceneRoots} vs ${plainRoots}`);
    let nodesWithExtras = 0;
    for (let n = 0; n < (plain.json.nodes || []).length; n++) {
      const want = plain.json.nodes[n].extras;
      if (want === undefined) continue;
      nodesWithExtras++;
      // GLTFLoader copies a node's name into the userData of an InstancedMesh it builds.
      if (result.extras[n] && want.name === undefined) delete result.extras[n].name;
      if (!jsonEqual(result.extras[n], want)) failures.push(`node ${n}: userData ${JSON.stringify(result.extras[n])} differs from extras ${JSON.stringify(want)}`);
    }
    summary.push({ decoder: result.decoder, primitives: result.prims.length, nodesWithExtras, loadMs: Math.round(result.ms) });
    if (result.prims.length === 0) failures.push(`${modes[r]}: no primitives`);
  }
  console.log(JSON.stringify({ runs: summary, failures: failures.slice(0, 10) }));
  exitCode = failures.length ? 1 : 0;
} finally {
  await browser.close();
  server.close();
  fs.rmSync(userDir, { recursive: true, force: true });
}
process.exit(exitCode);
