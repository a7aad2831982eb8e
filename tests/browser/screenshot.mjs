#!/usr/bin/env node
// Screenshot of the viewer page for the docs: node tests/browser/screenshot.mjs FILES_DIR 'QUERY' out.png
// e.g. QUERY = '?left=/files/a.glb&right=/files/a.opt.glb&normals=1' (FILES_DIR is served at /files/).
import { chromium } from 'playwright-core';
import { mkdtempSync } from 'node:fs';
import os from 'node:os'; import path from 'node:path';
import { createStaticServer } from '../../viewer/serve.mjs';
const srv = await createStaticServer({ port: 0, files: process.argv[2] });
const ctx = await chromium.launchPersistentContext(mkdtempSync(path.join(os.tmpdir(),'mepack-chrome-')), {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1280, height: 720 },
  args: ['--headless','--no-sandbox','--disable-gpu','--disable-quic','--no-first-run','--disable-background-networking','--disable-component-update','--disable-sync','--use-angle=swiftshader','--enable-unsafe-swiftshader'],
});
const page = await ctx.newPage();
await page.goto(srv.url + '/viewer/' + process.argv[3]);
console.log(JSON.stringify(await page.evaluate(() => window.viewer.ready)));
await page.waitForTimeout(500);
await page.screenshot({ path: process.argv[4] });
await ctx.close(); await srv.close();
