#!/usr/bin/env node
// Decode-speed benchmark in the browser (issue 6, "our decoder must decode faster than Draco's"):
// headless Chromium (Debian's /usr/bin/chromium, driven by playwright-core, as
// formats/js/tests/browser_test.mjs) loads each model with three.js GLTFLoader
//   - ours: the default `mepack optimize` output with our plugins (formats/js/MepackGLTFLoaderPlugin.js),
//     with the pure-JS decoder ("ours JS") and, given --wasm build/wasm/mepack_decoder.wasm, with
//     the WebAssembly build of the C++ decoder (formats/js/mepack_wasm.js, "ours wasm"),
//   - Draco 7 / Draco 10: the same decoded document Draco-compressed (build/bench_decode --write-draco),
//   - peer: gltf-transform optimize --compress draco of the model,
// the last three with three.js's DRACOLoader (examples/jsm/libs/draco/gltf/, the wasm decoder, one
// worker: both sides decode on one thread). Two tables: the geometry decode alone (ours:
// decodeDocumentPrimitives, which the plugin runs; Draco: DRACOLoader.decodeGeometry of every
// Draco primitive, as GLTFLoader asks for it) and the whole GLTFLoader.parseAsync (parsing,
// decoding and building the three.js scene). Wall milliseconds on bytes already in memory, best
// of N runs after one warm-up run per file (which also compiles the Draco wasm). A third table
// gives the renderer process's CPU time per whole parse over N more runs (CDP Performance.getMetrics
// ProcessTime, all threads: Draco's worker counts): on the shared, loaded machine wall times of one
// build vary by 2x between runs, CPU times much less.
//
//   node compare/bench_decode_browser.mjs [--runs N] [--wasm build/wasm/mepack_decoder.wasm] DIR
//   (DIR holds <name>.mepack.glb, <name>.draco7.glb, <name>.draco10.glb and <name>.peer.glb:
//    compare/peer_check.sh build/mepack DIR, then build/bench_decode --dir DIR --write-draco)
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..');

const args = process.argv.slice(2);
let runs = 9, wasmPath = null;
while (args[0] === '--runs' || args[0] === '--wasm') {
  if (args[0] === '--runs') runs = Number(args[1]);
  else wasmPath = args[1];
  args.splice(0, 2);
}
if (wasmPath && !fs.existsSync(wasmPath)) {
  console.error(`bench_decode_browser: ${wasmPath} not found`);
  process.exit(2);
}
const dir = args[0];
if (!dir || !(runs >= 1) || !fs.existsSync(dir)) {
  console.error('usage: bench_decode_browser.mjs [--runs N] DIR');
  process.exit(2);
}
if (!fs.existsSync('/usr/bin/chromium')) {
  console.error('bench_decode_browser: /usr/bin/chromium not installed');
  process.exit(2);
}
const names = fs.readdirSync(dir).filter((n) => n.endsWith('.mepack.glb')).map((n) => n.slice(0, -'.mepack.glb'.length)).sort();
const kinds = [['ours', '.mepack.glb'], ['wasm', '.mepack.glb'], ['draco7', '.draco7.glb'], ['draco10', '.draco10.glb'], ['peer', '.peer.glb']];

const page = `<!doctype html><html><head><script type="importmap">
{"imports": {"three": "/node_modules/three/build/three.module.js", "three/addons/": "/node_modules/three/examples/jsm/"}}
</script></head><body><script type="module">
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { registerMepack } from '/formats/js/MepackGLTFLoaderPlugin.js';
import { decodeDocumentPrimitives } from '/formats/js/mepack_decoder.js';
import { expandDocumentLayout } from '/formats/js/mepack_layout.js';
import { loadMepackWasm } from '/formats/js/mepack_wasm.js';
const draco = new DRACOLoader();
draco.setDecoderPath('/node_modules/three/examples/jsm/libs/draco/gltf/');
draco.setDecoderConfig({ type: 'wasm' });
draco.setWorkerLimit(1);
const ours = registerMepack(new GLTFLoader(), undefined, { wasm: false });
// The wasm decoder, compiled and instantiated once per page (as a viewer would).
const wasm = ${wasmPath ? "await loadMepackWasm({ url: '/mepack_decoder.wasm' })" : 'null'};
const oursWasm = wasm ? registerMepack(new GLTFLoader(), undefined, { wasm }) : null;
const dracoLoader = new GLTFLoader();
dracoLoader.setDRACOLoader(draco);
const loaders = { ours, wasm: oursWasm, draco: dracoLoader };
window.bench = async (url, kind, runs) => {
  const bytes = await (await fetch(url)).arrayBuffer();
  const useDraco = kind === 'draco';
  const loader = loaders[kind];
  let triangles = 0;
  const once = async () => {
    const t = performance.now();
    const gltf = await loader.parseAsync(bytes.slice(0), '');
    const ms = performance.now() - t;
    triangles = 0;
    gltf.scene.traverse((o) => {
      if (o.isMesh) triangles += (o.geometry.index ? o.geometry.index.count : o.geometry.attributes.position.count) / 3;
    });
    return ms;
  };
  await once();  // warm-up: JIT, the Draco wasm and its worker
  let best = Infinity;
  for (let i = 0; i < runs; i++) best = Math.min(best, await once());
  return { ms: best, triangles };
};
// The CPU table: n more parses of one file, timed from outside by the renderer's CPU clock.
window.repeat = async (url, kind, n) => {
  const bytes = await (await fetch(url)).arrayBuffer();
  for (let i = 0; i < n; i++) await loaders[kind].parseAsync(bytes.slice(0), '');
};
// Geometry only: our decodeDocumentPrimitives (the plugin's decoder) after the document tables
// are expanded, or DRACOLoader.decodeGeometry of every KHR_draco_mesh_compression primitive with
// float attributes (as GLTFLoader asks for them), all primitives queued at once.
const kThreeNames = { POSITION: 'position', NORMAL: 'normal', TEXCOORD_0: 'uv', COLOR_0: 'color' };
window.geometryBench = async (url, kind, runs) => {
  const useDraco = kind === 'draco';
  const bytes = new Uint8Array(await (await fetch(url)).arrayBuffer());
  const dv = new DataView(bytes.buffer);
  const jsonLength = dv.getUint32(12, true);
  const jsonText = new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength));
  const binAt = 20 + jsonLength;
  const bin = bytes.subarray(binAt + 8, binAt + 8 + dv.getUint32(binAt, true));
  const view = (json, i) => {
    const v = json.bufferViews[i];
    return bin.subarray(v.byteOffset || 0, (v.byteOffset || 0) + v.byteLength);
  };
  const once = async () => {
    const json = JSON.parse(jsonText);
    if (!useDraco) {
      await expandDocumentLayout(json, (i) => view(json, i));
      const t = performance.now();
      await decodeDocumentPrimitives(json, async (i) => view(json, i), { wasm: kind === 'wasm' ? wasm : null });
      return performance.now() - t;
    }
    const inputs = [];
    for (const mesh of json.meshes || []) {
      for (const p of mesh.primitives || []) {
        const ext = p.extensions && p.extensions.KHR_draco_mesh_compression;
        if (!ext) continue;
        const attributeIDs = {}, attributeTypes = {};
        for (const [name, id] of Object.entries(ext.attributes)) {
          const three = kThreeNames[name] || name.toLowerCase();
          attributeIDs[three] = id;
          attributeTypes[three] = 'Float32Array';
        }
        inputs.push([view(json, ext.bufferView).slice().buffer, { attributeIDs, attributeTypes, useUniqueIDs: true, vertexColorSpace: 'srgb-linear' }]);
      }
    }
    const t = performance.now();
    await Promise.all(inputs.map(([buffer, config]) => draco.decodeGeometry(buffer, config)));
    return performance.now() - t;
  };
  await once();
  let best = Infinity;
  for (let i = 0; i < runs; i++) best = Math.min(best, await once());
  return { ms: best };
};
window.ready = true;
</script></body></html>`;

// The repository (three.js, formats/js/) and DIR (at /files/) through the viewer's static server;
// the page itself is served by playwright's request routing.
const { createStaticServer } = await import(path.join(root, 'viewer', 'serve.mjs'));
const server = await createStaticServer({ port: 0, files: dir });
const { chromium } = require('playwright-core');
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking', '--disable-sync'],
});
try {
  const tab = await browser.newPage();
  const errors = [];
  tab.on('pageerror', (e) => errors.push(String(e)));
  await tab.route(`${server.url}/bench.html`, (route) => route.fulfill({ body: page, contentType: 'text/html' }));
  if (wasmPath) {
    const wasmBytes = fs.readFileSync(wasmPath);
    await tab.route(`${server.url}/mepack_decoder.wasm`, (route) => route.fulfill({ body: wasmBytes, contentType: 'application/wasm' }));
  }
  const cdp = await tab.context().newCDPSession(tab);
  await cdp.send('Performance.enable');
  const processTime = async () => (await cdp.send('Performance.getMetrics')).metrics.find((m) => m.name === 'ProcessTime').value;
  await tab.goto(`${server.url}/bench.html`);
  await tab.waitForFunction(() => window.ready === true, null, { timeout: 60000 });
  console.log(`# command: node compare/bench_decode_browser.mjs --runs ${runs}${wasmPath ? ' --wasm ' + wasmPath : ''} ${dir}`);
  console.log(`# chromium ${browser.version()}, load average ${os.loadavg().map((x) => x.toFixed(2)).join(' ')}, best of ${runs}`);
  // "ours": the wasm decoder when given (else the JS one); the ratios are Draco's time over ours.
  const header = '| model | drawn triangles | ours JS ms | ours wasm ms | Draco 7 ms | Draco 10 ms | Draco 7 / ours | peer drawn triangles | peer ms | peer / ours |';
  const rule = '|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|';
  const geometryRows = [], loadRows = [], cpuRows = [];
  for (const name of names) {
    const r = {}, g = {}, c = {};
    for (const [kind, suffix] of kinds) {
      if (!fs.existsSync(path.join(dir, name + suffix))) continue;
      if (kind === 'wasm' && !wasmPath) continue;
      const args = [`/files/${name}${suffix}`, kind === 'ours' || kind === 'wasm' ? kind : 'draco', runs];
      g[kind] = await tab.evaluate(([url, useDraco, n]) => window.geometryBench(url, useDraco, n), args);
      r[kind] = await tab.evaluate(([url, useDraco, n]) => window.bench(url, useDraco, n), args);
      // CPU of the renderer process (all its threads: the page's and Draco's worker) per parse.
      // At least 400 ms of parses (ProcessTime moves in 10 ms steps).
      const n = Math.max(runs, Math.ceil(400 / Math.max(r[kind].ms, 0.1)));
      const before = await processTime();
      await tab.evaluate(([url, k, count]) => window.repeat(url, k, count), [args[0], args[1], n]);
      c[kind] = { ms: ((await processTime()) - before) * 1000 / n };
    }
    if (errors.length) throw new Error(errors.join(' '));
    const f = (x) => (x ? x.ms.toFixed(2) : '-');
    const ratio = (a, b) => (a && b ? (a.ms / b.ms).toFixed(2) : '-');
    const row = (x) => {
      const best = x.wasm || x.ours;
      return `| ${name} | ${r.ours ? r.ours.triangles : '-'} | ${f(x.ours)} | ${f(x.wasm)} | ${f(x.draco7)} | ${f(x.draco10)} | ${ratio(x.draco7, best)} | ${r.peer ? r.peer.triangles : '-'} | ${f(x.peer)} | ${ratio(x.peer, best)} |`;
    };
    geometryRows.push(row(g));
    loadRows.push(row(r));
    cpuRows.push(row(c));
    console.error(`bench_decode_browser: ${name} done`);
  }
  console.log('\nGeometry decode only (ours: decodeDocumentPrimitives; Draco: DRACOLoader.decodeGeometry, one worker):\n');
  console.log([header, rule, ...geometryRows].join('\n'));
  console.log('\nWhole GLTFLoader.parseAsync (decode plus the three.js scene; every node of ours and of Draco 7/10 is an object, the peer merges them):\n');
  console.log([header, rule, ...loadRows].join('\n'));
  console.log(`\nWhole GLTFLoader.parseAsync, CPU ms of the renderer process per parse (all its threads, Draco's worker included; Performance.getMetrics ProcessTime, in 10 ms steps, over at least ${runs} parses and 400 ms; the mean, not the best):\n`);
  console.log([header.replace(/ ms/g, ' CPU ms'), rule, ...cpuRows].join('\n'));
} finally {
  await browser.close();
  await server.close();
}
