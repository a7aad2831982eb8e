#!/usr/bin/env node
// Writes the render tables of docs/normals.md from the browser render test's results, so that the
// document shows the numbers of a real run and nothing typed by hand.
//
//   node tests/browser/render_table.mjs [build/browser/render_results.json] [--update docs/normals.md]
//
// Without --update it prints the Markdown. With it, it replaces the text between the markers
// <!-- render-table:begin --> and <!-- render-table:end --> (and render-figure12:begin/end) in
// the given file.
import { readFileSync, writeFileSync } from 'node:fs';

const args = process.argv.slice(2);
let input = 'build/browser/render_results.json';
let update = '';
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--update' && i + 1 < args.length) update = args[++i];
  else input = args[i];
}
const data = JSON.parse(readFileSync(input, 'utf8'));
const results = data.results || [];

const num = (v, d) => (typeof v === 'number' && isFinite(v) ? v.toFixed(d) : 'n/a');
const grouped = (v) => (typeof v === 'number' && isFinite(v) ? Math.round(v).toLocaleString('en-US') : 'n/a');
const psnr = (m) => (m && m.psnr_db === Infinity ? 'inf' : num(m && m.psnr_db, 1));

function renderTable() {
  const t = data.thresholds || {};
  const lines = [];
  lines.push(`Thresholds of this run: PSNR >= ${t.kMinPsnr} dB, MAD <= ${t.kMaxMeanAbs}, IoU >= ${t.kMinIou}.`);
  lines.push('');
  lines.push('| model (views) | triangles original -> optimized | bytes original -> optimized | PSNR dB | MAD | IoU | pass |');
  lines.push('|---|---|---|---:|---:|---:|---|');
  // Original-vs-optimized rows, one line per model with its views side by side.
  const byModel = new Map();
  for (const r of results) {
    if (!r.stats || !r.metrics || ['mepack', 'draco', 'meshopt'].includes(r.view)) continue;
    if (!byModel.has(r.model)) byModel.set(r.model, []);
    byModel.get(r.model).push(r);
  }
  for (const [model, rows] of byModel) {
    const s = rows[0].stats;
    const join = (f) => rows.map(f).join(' / ');
    lines.push(`| ${model} (${join((r) => r.view)}) | ${grouped(s[0].stored_triangles)} -> ${grouped(s[1].stored_triangles)} | ` +
      `${grouped(s[0].bytes)} -> ${grouped(s[1].bytes)} | ${join((r) => psnr(r.metrics))} | ${join((r) => num(r.metrics.mean_abs_diff, 2))} | ` +
      `${join((r) => num(r.metrics.silhouette_iou, 3))} | ${rows.every((r) => r.ok) ? 'yes' : 'NO'} |`);
  }
  for (const r of results) {
    if (r.model !== 'control') continue;
    lines.push(`| control: two different models (must fail) | | | ${psnr(r.metrics)} | ${num(r.metrics.mean_abs_diff, 2)} | ` +
      `${num(r.metrics.silhouette_iou, 3)} | ${r.ok ? 'fails as it must' : 'NO: passed'} |`);
  }
  for (const r of results) {
    if (!['mepack', 'draco', 'meshopt'].includes(r.view) || !r.stats) continue;
    const s = r.stats;
    lines.push(`| ${r.model}, ${r.view} output (${s[1].extensions}) | ${grouped(s[0].stored_triangles)} -> ${grouped(s[1].stored_triangles)} | ` +
      `${grouped(s[0].bytes)} -> ${grouped(s[1].bytes)} | ${psnr(r.metrics)} | ${num(r.metrics.mean_abs_diff, 2)} | ` +
      `${num(r.metrics.silhouette_iou, 3)} | ${r.ok ? 'yes' : 'NO'} |`);
  }
  return lines.join('\n');
}

function figure12Table() {
  const lines = ['| simplified model vs its source normals | PSNR dB | MAD |', '|---|---:|---:|'];
  for (const kind of ['faceted', 'regenerated']) {
    const r = results.find((x) => x.view === kind && x.metrics);
    if (!r) continue;
    const label = kind === 'faceted' ? `${r.model}: face normals (faceted)` : `${r.model}: regenerated, kmeans beta 60`;
    lines.push(`| ${label} | ${psnr(r.metrics)} | ${num(r.metrics.mean_abs_diff, 2)} |`);
  }
  return lines.join('\n');
}

function replaceBetween(text, name, body) {
  const begin = `<!-- ${name}:begin -->`, end = `<!-- ${name}:end -->`;
  const a = text.indexOf(begin), b = text.indexOf(end);
  if (a < 0 || b < a) throw new Error(`${update}: markers ${begin} ... ${end} not found`);
  return text.slice(0, a + begin.length) + '\n' + body + '\n' + text.slice(b);
}

if (update) {
  let text = readFileSync(update, 'utf8');
  text = replaceBetween(text, 'render-table', renderTable());
  text = replaceBetween(text, 'render-figure12', figure12Table());
  writeFileSync(update, text);
  console.log(`render_table: updated ${update} from ${input}`);
} else {
  console.log(renderTable());
  console.log('');
  console.log(figure12Table());
}
