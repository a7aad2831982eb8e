#!/usr/bin/env node
// How the property stream's decode speeds up call after call in Chromium (V8 compiles JS in tiers:
// a page that decodes one file runs the interpreter's code, a benchmark's best of 21 runs the
// optimised code). Per file, in a fresh page: the main-thread CPU time of the 1st to 4th call and
// then the mean of each of 8 batches of 20 calls of
//   - columns: decodePropertyRecords (formats/js/mepack_properties.js) on the decompressed stream,
//   - JS LZMA: unlzma (formats/js/mepack_lzma.js) with the preset window,
//   - wasm LZMA: MepackWasm.unlzmaPreset (the C++ decoder in build/wasm/mepack_decoder.wasm).
// CPU time is CDP Performance.getMetrics ThreadTime (the page's main thread), so the machine's
// load matters less than for wall time.
//   node compare/bench_properties_browser.mjs build/wasm/mepack_decoder.wasm DIR/<name>.mepack.glb ...  (one DIR)
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const [wasmPath, ...files] = process.argv.slice(2);
if (!wasmPath || !files.length || !fs.existsSync('/usr/bin/chromium')) {
  console.error('usage: bench_properties_browser.mjs mepack_decoder.wasm file.mepack.glb ... (needs /usr/bin/chromium)');
  process.exit(2);
}
const page = `<!doctype html><html><body><script type="module">
import { builtinDictionary } from '/formats/js/MepackGLTFLoaderPlugin.js';
import { decodePropertyRecords, presetDictionaryBytes } from '/formats/js/mepack_properties.js';
import { unlzma } from '/formats/js/mepack_lzma.js';
import { loadMepackWasm } from '/formats/js/mepack_wasm.js';
const wasm = await loadMepackWasm({ url: '/mepack_decoder.wasm' });
window.load = async (url) => {
  const bytes = new Uint8Array(await (await fetch(url)).arrayBuffer());
  const dv = new DataView(bytes.buffer);
  const jsonLength = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
  const binAt = 20 + jsonLength;
  const bin = bytes.subarray(binAt + 8, binAt + 8 + dv.getUint32(binAt, true));
  const ext = json.asset.extensions && json.asset.extensions.MEPACK_properties;
  if (!ext || ext.compression !== 'lzma') return false;
  const v = json.bufferViews[ext.bufferView];
  const z = bin.subarray(v.byteOffset || 0, (v.byteOffset || 0) + v.byteLength);
  const preset = ext.presetDictionary ? presetDictionaryBytes(builtinDictionary) : new Uint8Array(0);
  const raw = wasm.unlzmaPreset(z, ext.byteLength, preset);
  window.calls = {
    columns: (n) => { for (let i = 0; i < n; i++) decodePropertyRecords(raw, builtinDictionary); },
    js: (n) => { for (let i = 0; i < n; i++) unlzma(z, ext.byteLength, preset); },
    wasm: (n) => { for (let i = 0; i < n; i++) wasm.unlzmaPreset(z, ext.byteLength, preset); },
  };
  return true;
};
window.ready = true;
</script></body></html>`;

const { createStaticServer } = await import(path.join(root, 'viewer', 'serve.mjs'));
// The files' folder at /files/ (all files given must be in one folder).
const server = await createStaticServer({ port: 0, files: path.dirname(path.resolve(files[0])) });
const { chromium } = require('playwright-core');
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: ['--no-sandbox', '--disable-gpu'] });
try {
  console.log(`# command: node compare/bench_properties_browser.mjs ${process.argv.slice(2).join(' ')}`);
  console.log(`# chromium ${browser.version()}, load average ${os.loadavg().map((x) => x.toFixed(2)).join(' ')}; main-thread CPU ms per call`);
  console.log('| file | decoder | call 1 | call 2 | call 3 | call 4 | calls 5-24 | 25-44 | 45-64 | 65-84 | 85-104 | 105-124 | 125-144 | 145-164 |');
  console.log('|---|---|' + '---:|'.repeat(12));
  for (const file of files) {
    // A fresh context (its own renderer) per file: nothing compiled yet.
    const context = await browser.newContext();
    const tab = await context.newPage();
    const wasmBytes = fs.readFileSync(wasmPath);
    await tab.route(`${server.url}/bench.html`, (route) => route.fulfill({ body: page, contentType: 'text/html' }));
    await tab.route(`${server.url}/mepack_decoder.wasm`, (route) => route.fulfill({ body: wasmBytes, contentType: 'application/wasm' }));
    const cdp = await context.newCDPSession(tab);
    await cdp.send('Performance.enable', { timeDomain: 'threadTicks' });
    const threadTime = async () => (await cdp.send('Performance.getMetrics')).metrics.find((m) => m.name === 'ThreadTime').value;
    await tab.goto(`${server.url}/bench.html`);
    await tab.waitForFunction(() => window.ready === true, null, { timeout: 60000 });
    if (!(await tab.evaluate((url) => window.load(url), '/files/' + path.basename(file)))) {
      console.error(`bench_properties_browser: ${file}: no lzma property stream`);
      await context.close();
      continue;
    }
    for (const decoder of ['columns', 'js', 'wasm']) {
      const cells = [];
      for (let b = 0; b < 12; b++) {
        const n = b < 4 ? 1 : 20;
        const t = await threadTime();
        await tab.evaluate(([d, k]) => window.calls[d](k), [decoder, n]);
        cells.push((((await threadTime()) - t) * 1000 / n).toFixed(2));
      }
      const label = { columns: 'columns (JS)', js: 'JS LZMA', wasm: 'wasm LZMA' }[decoder];
      console.log(`| ${path.basename(file, '.mepack.glb')} | ${label} | ${cells.join(' | ')} |`);
    }
    await context.close();
  }
} finally {
  await browser.close();
  await server.close();
}
