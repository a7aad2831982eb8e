#!/usr/bin/env node
// Renders pairs of models in the viewer and prints the image difference, for experiments and docs:
//   node tests/browser/compare_pairs.mjs DIR ZOOM a.glb:b.glb [c.glb:d.glb ...]
// (files relative to DIR; each pair's PNG is written to DIR/<b>-vs.png).
import { chromium } from 'playwright-core';
import { mkdtempSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createStaticServer } from '../../viewer/serve.mjs';

const [dir, zoom, ...pairs] = process.argv.slice(2);
const server = await createStaticServer({ port: 0, files: dir });
const profile = mkdtempSync(path.join(os.tmpdir(), 'mepack-chromium-'));
const browser = await chromium.launchPersistentContext(profile, {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 960, height: 360 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const page = await browser.newPage();
await page.goto(`${server.url}/viewer/?test=1&w=480&h=360&zoom=${zoom}`);
await page.evaluate(() => window.viewer.ready);
for (const pair of pairs) {
  const [a, b] = pair.split(':');
  const ok = await page.evaluate(([l, r, z]) => window.viewer.load('/files/' + l, '/files/' + r, 'iso', z), [a, b, zoom]);
  const m = await page.evaluate(() => window.viewer.compare());
  console.log(`${pair}: ${ok.ok ? '' : ok.error} PSNR ${m.psnr_db.toFixed(1)} dB, MAD ${m.mean_abs_diff.toFixed(2)}, IoU ${m.silhouette_iou.toFixed(3)}`);
  await page.screenshot({ path: path.join(dir, b.replace(/\.glb$/, '') + '-vs.png') });
}
await browser.close();
await server.close();
rmSync(profile, { recursive: true, force: true });
