#!/usr/bin/env node
// Browser render test: headless Chromium (Debian's /usr/bin/chromium, software WebGL through
// SwiftShader) driven by playwright-core renders fixed views of real models before and after
// `mepack optimize` in the viewer (viewer/), saves the PNGs and fails when an optimized render
// differs from its original beyond the thresholds below. docs/normals.md shows the pictures.
//
//   node tests/browser/render_test.mjs --mepack build/mepack [--models ../shared/models]
//        [--out build/browser] [--docs docs/images]
//
// Exit codes: 0 pass, 1 fail, 77 skipped (no models folder, no chromium, or too few models the
// build can read), as ctest's SKIP_RETURN_CODE.
//
// The image difference is taken over the pixels that are foreground in either render (the mask):
// mean absolute difference (0..255, averaged over RGB), PSNR in dB, and the silhouette IoU.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, copyFileSync, writeFileSync, rmSync, statSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..', '..');

// Thresholds (docs/normals.md): an optimized render passes when, against the original under the
// same camera, its masked PSNR is at least kMinPsnr, its mean absolute difference at most
// kMaxMeanAbs and its silhouette IoU at least kMinIou. They leave room for what optimization
// changes on purpose: an IFC original without normals is drawn faceted (glTF's rule) and its
// optimized version smooth, which alone costs up to MAD 7 / 27 dB on the valve; simplification
// adds up to about MAD 7 more. Broken output (black or missing parts, another model) is far off:
// the control pair of two different models measures PSNR 7.5 dB, MAD 94, IoU 0.
export const kMinPsnr = 16.0;
export const kMaxMeanAbs = 20.0;
export const kMinIou = 0.95;
const kSkip = 77;
const kWidth = 480, kHeight = 360;

// Real models, small ones first; each renders from two fixed views.
const kModels = [
  { name: '2CylinderEngine', file: 'gltf-2cylinderengine/2CylinderEngine.gltf', curved: true },
  { name: 'AHUheating', file: 'eneff-bim/4.1_AHUheating_VDI6020.ifc' },
  { name: 'Wilfer-valve', file: 'bimserver-testfiles/PART02_Wilfer_200302_20070209_IFC.ifc', curved: true },
  { name: 'hvac-heating', file: 'bim2sim/hvac_heating.ifc' },
];
const kViews = ['iso', 'front'];

function parseArgs(argv) {
  const a = { mepack: path.join(root, 'build', 'mepack'), models: process.env.MEPACK_MODELS || path.resolve(root, '..', 'shared', 'models'), out: '', docs: '' };
  for (let i = 0; i < argv.length; ++i) {
    const key = argv[i].replace(/^--/, '');
    if (!(key in a) || i + 1 >= argv.length) {
      console.error('usage: render_test.mjs --mepack PATH [--models DIR] [--out DIR] [--docs DIR]');
      process.exit(2);
    }
    a[key] = argv[++i];
  }
  if (process.env.MEPACK_MODELS) a.models = process.env.MEPACK_MODELS;  // as the C++ tests
  return a;
}

function skip(message) {
  console.log(`render_test: SKIPPED: ${message}`);
  process.exit(kSkip);
}

function run(command, args) {
  return execFileSync(command, args, { stdio: ['ignore', 'pipe', 'pipe'], timeout: 120000 }).toString();
}

async function main() {
  const started = Date.now();
  const args = parseArgs(process.argv.slice(2));
  if (!existsSync(args.models)) skip(`models folder ${args.models} not found (set MEPACK_MODELS)`);
  if (!existsSync('/usr/bin/chromium')) skip('/usr/bin/chromium not installed (setup.sh installs it)');
  if (!existsSync(args.mepack)) skip(`mepack binary ${args.mepack} not built`);
  const { chromium } = await import('playwright-core');
  const { createStaticServer } = await import(path.join(root, 'viewer', 'serve.mjs'));

  const out = args.out ? path.resolve(args.out) : mkdtempSync(path.join(os.tmpdir(), 'mepack-render-'));
  const work = path.join(out, 'models');
  mkdirSync(work, { recursive: true });

  // 1. Originals (mepack convert) and optimized versions (mepack optimize), plus, for curved
  //    models, a faceted and a regenerated version for the Figure 12 pair.
  const prepared = [];
  for (const m of kModels) {
    const source = path.join(args.models, m.file);
    if (!existsSync(source)) {
      console.log(`render_test: ${m.file} absent, skipped`);
      continue;
    }
    const original = path.join(work, `${m.name}.glb`);
    const optimized = path.join(work, `${m.name}.opt.glb`);
    try {
      run(args.mepack, ['convert', '-i', source, '-o', original]);
    } catch (e) {
      console.log(`render_test: mepack convert cannot read ${m.file} in this build, skipped: ${String(e.stderr || e.message).trim().split('\n')[0]}`);
      continue;
    }
    run(args.mepack, ['optimize', '-i', original, '-o', optimized, '-r', path.join(work, `${m.name}.report.json`)]);
    const entry = { ...m, original, optimized };
    if (m.curved && !prepared.some((p) => p.faceted)) {
      // Figure 12: a simplified version (gltfpack -si, which keeps the source normals at the
      // vertices it keeps), then its normals replaced by face normals or regenerated.
      entry.simplified = path.join(work, `${m.name}.simplified.glb`);
      entry.faceted = path.join(work, `${m.name}.faceted.glb`);
      entry.regenerated = path.join(work, `${m.name}.kmeans.glb`);
      run('gltfpack', ['-i', original, '-o', entry.simplified, '-si', '0.35', '-noq']);
      run(args.mepack, ['optimize', '-i', entry.simplified, '-o', entry.faceted, '--normals', 'flat']);
      run(args.mepack, ['optimize', '-i', entry.simplified, '-o', entry.regenerated, '--normals', 'kmeans', '--normals-all']);
    }
    if (prepared.length === 0 && run(args.mepack, ['optimize', '-h']).includes('--codec')) {
      // Our extension explicitly (MEPACK_mesh_compression), when this build's optimize writes it.
      entry.mepack = path.join(work, `${m.name}.mepack.glb`);
      run(args.mepack, ['optimize', '-i', original, '-o', entry.mepack, '--codec', 'mepack']);
    }
    if (prepared.length === 0) {
      // The other encoders' outputs of the first model: the viewer must open them too.
      entry.meshopt = path.join(work, `${m.name}.meshopt.glb`);
      entry.draco = path.join(work, `${m.name}.draco.glb`);
      run('gltfpack', ['-i', original, '-o', entry.meshopt, '-cc']);
      run(process.execPath, [path.join(root, 'node_modules', '@gltf-transform', 'cli', 'bin', 'cli.js'), 'draco', original, entry.draco]);
    }
    prepared.push(entry);
  }
  if (prepared.length === 0) skip('no real model could be converted by this build');

  // 2. Render in one browser.
  const server = await createStaticServer({ port: 0, files: work });
  const profile = mkdtempSync(path.join(os.tmpdir(), 'mepack-chromium-'));
  const browser = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    viewport: { width: 2 * kWidth, height: kHeight },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  const failures = [];
  const results = [];
  const page = await browser.newPage();
  page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));

  // The first pair opens the page; later pairs load into the same page.
  let opened = false;
  async function renderPair(left, right, view, png, zoom = 1) {
    const t0 = Date.now();
    const leftUrl = `/files/${path.basename(left)}`, rightUrl = right ? `/files/${path.basename(right)}` : '';
    let ready;
    if (!opened) {
      await page.goto(`${server.url}/viewer/?test=1&w=${kWidth}&h=${kHeight}&view=${view}&zoom=${zoom}&left=${leftUrl}&right=${rightUrl}`);
      ready = await page.evaluate(() => window.viewer.ready);
      opened = true;
    } else {
      ready = await page.evaluate(([l, r, v, z]) => window.viewer.load(l, r, v, z), [leftUrl, rightUrl, view, zoom]);
    }
    if (!ready.ok) throw new Error(`viewer could not load ${leftUrl} and ${rightUrl}: ${ready.error}`);
    const t1 = Date.now();
    const metrics = await page.evaluate(() => window.viewer.compare());
    const stats = await page.evaluate(() => window.viewer.stats());
    const t2 = Date.now();
    await page.screenshot({ path: path.join(out, png), clip: { x: 0, y: 0, width: 2 * kWidth, height: kHeight } });
    if (process.env.MEPACK_RENDER_TIMING) console.log(`render_test: ${png}: load ${t1 - t0} ms, compare ${t2 - t1} ms, screenshot ${Date.now() - t2} ms`);
    return { metrics, stats };
  }
  const passes = (m) => m.psnr_db >= kMinPsnr && m.mean_abs_diff <= kMaxMeanAbs && m.silhouette_iou >= kMinIou;
  const fmt = (m) => `PSNR ${m.psnr_db.toFixed(1)} dB, MAD ${m.mean_abs_diff.toFixed(2)}, IoU ${m.silhouette_iou.toFixed(3)}, mask ${m.mask_pixels} px`;

  try {
    for (const m of prepared) {
      for (const view of kViews) {
        const png = `${m.name}-${view}.png`;
        const { metrics, stats } = await renderPair(m.original, m.optimized, view, png);
        if (metrics.foreground_original < 500) failures.push(`${m.name} ${view}: the original render is (nearly) empty`);
        const ok = passes(metrics);
        results.push({ model: m.name, view, png, metrics, stats, ok });
        console.log(`render_test: ${m.name} ${view}: original vs optimized: ${fmt(metrics)} ${ok ? 'ok' : 'FAIL'} ` +
          `(${stats[0].stored_triangles} -> ${stats[1].stored_triangles} triangles, ${stats[0].bytes} -> ${stats[1].bytes} bytes)`);
        if (!ok) failures.push(`${m.name} ${view}: optimized render differs beyond the thresholds: ${fmt(metrics)}`);
      }
    }

    // Control: the metric must reject a different model, else it proves nothing.
    if (prepared.length >= 2) {
      const { metrics } = await renderPair(prepared[0].original, prepared[1].original, 'iso', 'control-different-models.png');
      console.log(`render_test: control (two different models): ${fmt(metrics)}`);
      results.push({ model: 'control', view: 'iso', metrics, ok: !passes(metrics) });
      if (passes(metrics)) failures.push('control: two different models passed the thresholds; the metric is too lax');
    }

    // Draco (KHR_draco_mesh_compression) and meshopt (EXT_meshopt_compression) of the first model.
    const first = prepared[0];
    if (!first.mepack) console.log('render_test: this build of mepack optimize has no --codec: MEPACK output not rendered');
    for (const kind of ['mepack', 'draco', 'meshopt']) {
      if (!first[kind]) continue;
      const png = `${first.name}-${kind}.png`;
      const { metrics, stats } = await renderPair(first.original, first[kind], 'iso', png);
      const wanted = { mepack: 'MEPACK_mesh_compression', draco: 'KHR_draco_mesh_compression', meshopt: 'EXT_meshopt_compression' }[kind];
      const ok = passes(metrics) && stats[1].extensions.includes(wanted);
      results.push({ model: first.name, view: kind, png, metrics, stats, ok });
      console.log(`render_test: ${first.name} original vs ${kind} (${stats[1].extensions}): ${fmt(metrics)} ${ok ? 'ok' : 'FAIL'} (${stats[1].bytes} bytes)`);
      if (!ok) failures.push(`${first.name}: the ${kind} output does not render like the original: ${fmt(metrics)}`);
    }

    // Figure 12: a simplified model with face normals and with regenerated normals. Both are
    // compared with the same simplified geometry carrying the source's own normals (gltfpack keeps
    // them at the vertices it keeps), so that only the normals differ; regeneration must come closer.
    const curved = prepared.find((p) => p.faceted);
    if (curved) {
      const zoom = 1.6;
      const against = {};
      for (const kind of ['faceted', 'regenerated']) {
        const png = `${curved.name}-${kind}.png`;
        const { metrics } = await renderPair(curved.simplified, curved[kind], 'iso', png, zoom);
        against[kind] = metrics;
        results.push({ model: curved.name, view: kind, png, metrics });
        console.log(`render_test: ${curved.name} simplified, ${kind} vs source normals: ${fmt(metrics)}`);
      }
      const png = `${curved.name}-faceted-vs-regenerated.png`;
      await renderPair(curved.faceted, curved.regenerated, 'iso', png, zoom);
      results.push({ model: curved.name, view: 'faceted-vs-regenerated', png });
      const ok = against.regenerated.mean_abs_diff < against.faceted.mean_abs_diff;
      if (!ok) failures.push(`${curved.name}: regenerated normals are not closer to the source normals than face normals`);
    }
  } finally {
    await browser.close();
    await server.close();
    rmSync(profile, { recursive: true, force: true });
  }

  writeFileSync(path.join(out, 'render_results.json'), JSON.stringify({ thresholds: { kMinPsnr, kMaxMeanAbs, kMinIou }, results }, null, 2));
  if (args.docs) {
    mkdirSync(args.docs, { recursive: true });
    for (const r of results) if (r.png) copyFileSync(path.join(out, r.png), path.join(args.docs, r.png));
  }
  const seconds = ((Date.now() - started) / 1000).toFixed(1);
  console.log(`render_test: ${prepared.length} models, PNGs in ${out}, ${seconds} s`);
  if (prepared.length < 3) console.log(`render_test: note: only ${prepared.length} real models readable by this build (3 wanted)`);
  if (failures.length) {
    for (const f of failures) console.log(`render_test: FAIL: ${f}`);
    console.log(`${results.filter((r) => r.ok !== false).length} passed, ${failures.length} failed`);
    process.exit(1);
  }
  console.log(`${results.length} passed, 0 failed`);
}

main().catch((e) => {
  console.error(`render_test: error: ${e.stack || e}`);
  process.exit(1);
});
