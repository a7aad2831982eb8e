// Cross-check of our IFC import (IFC++, `mepack inspect --json`) against a second IFC engine,
// web-ifc (npm). For every IFC file: products with geometry, drawn triangles (each product's
// placed geometries), and the distinct geometries web-ifc reports (distinct geometryExpressID
// values over all placed geometries: its measure of geometry shared through IfcMappedItem),
// with the differences listed by product class.
//
// Usage: node compare/webifc_crosscheck.mjs [--mepack build/mepack] [--json out.json] [--markdown]
//                                           [--check] [file.ifc | folder]...
//   default input: ../shared/models (or $MEPACK_MODELS), every *.ifc below it.
//   --check: exit 1 when a file disagrees by more than 10 % in products with geometry or 25 %
//            in triangles (the acceptance thresholds of issue 3).
// Opening elements and spaces are left out on the web-ifc side too, as our reader does.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { forEachProductGeometry, listIfcFiles, openWebIfc, repo } from './webifc_common.mjs';

const args = process.argv.slice(2);
let mepack = process.env.MEPACK_CLI || path.join(repo, 'build/mepack');
let jsonOut = null;
let markdown = false;
let check = false;
const inputs = [];
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--mepack') mepack = args[++i];
  else if (args[i] === '--json') jsonOut = args[++i];
  else if (args[i] === '--markdown') markdown = true;
  else if (args[i] === '--check') check = true;
  else inputs.push(args[i]);
}
const { roots, files } = listIfcFiles(inputs);
if (files.length === 0) {
  console.log(`webifc_crosscheck: no IFC files under ${roots.join(', ')}: skipped`);
  process.exit(0);
}

function webIfcCounts(api, file) {
  const t0 = process.hrtime.bigint();
  const byClass = {};
  const distinct = new Set();
  let products = 0;
  let triangles = 0;
  forEachProductGeometry(api, file, (cls, geometries) => {
    let tris = 0;
    for (const g of geometries) {
      distinct.add(g.id);
      tris += g.triangles;
    }
    if (tris === 0) return;
    products += 1;
    triangles += tris;
    const k = (byClass[cls] ??= { with_geometry: 0, triangles: 0 });
    k.with_geometry += 1;
    k.triangles += tris;
  });
  const seconds = Number(process.hrtime.bigint() - t0) / 1e9;
  return { products_with_geometry: products, triangles, distinct_geometries: distinct.size, by_class: byClass, seconds };
}

function mepackCounts(file) {
  const t0 = process.hrtime.bigint();
  const out = execFileSync(mepack, ['inspect', '-i', file, '--json'], { encoding: 'utf8', maxBuffer: 1 << 28 });
  const seconds = Number(process.hrtime.bigint() - t0) / 1e9;
  const j = JSON.parse(out);
  const byClass = {};
  let triangles = 0;
  for (const [cls, k] of Object.entries(j.class_geometry || {})) {
    if (!k.with_geometry) continue;
    byClass[cls.toUpperCase()] = { with_geometry: k.with_geometry, triangles: k.triangles };
    triangles += k.triangles;
  }
  return {
    products_with_geometry: j.components_with_geometry,
    triangles,
    distinct_meshes: j.unique_meshes ?? j.meshes ?? null,
    by_class: byClass,
    seconds,
  };
}

const relDiff = (a, b) => (Math.max(a, b) === 0 ? 0 : Math.abs(a - b) / Math.max(a, b));

const api = await openWebIfc();
const results = [];
for (const file of files) {
  const w = webIfcCounts(api, file);
  const m = mepackCounts(file);
  const classes = [...new Set([...Object.keys(w.by_class), ...Object.keys(m.by_class)])].sort();
  const differences = [];
  for (const cls of classes) {
    const a = m.by_class[cls] || { with_geometry: 0, triangles: 0 };
    const b = w.by_class[cls] || { with_geometry: 0, triangles: 0 };
    if (a.with_geometry !== b.with_geometry || relDiff(a.triangles, b.triangles) > 0.25) {
      differences.push({ class: cls, mepack: a, webifc: b });
    }
  }
  const productDiff = relDiff(m.products_with_geometry, w.products_with_geometry);
  const triangleDiff = relDiff(m.triangles, w.triangles);
  results.push({
    file: path.relative(process.cwd(), file),
    webifc: w,
    mepack: m,
    product_difference: productDiff,
    triangle_difference: triangleDiff,
    ok: productDiff <= 0.10 && triangleDiff <= 0.25,
    differences_by_class: differences,
  });
}

if (jsonOut) fs.writeFileSync(jsonOut, JSON.stringify(results, null, 2) + '\n');
if (markdown) {
  console.log('| file | products (mepack / web-ifc) | Δ | triangles (mepack / web-ifc) | Δ | distinct meshes (mepack) / geometries (web-ifc) | ok |');
  console.log('|---|---:|---:|---:|---:|---:|---|');
  for (const r of results) {
    console.log(`| ${path.basename(r.file)} | ${r.mepack.products_with_geometry} / ${r.webifc.products_with_geometry} | ` +
      `${(100 * r.product_difference).toFixed(1)} % | ${r.mepack.triangles} / ${r.webifc.triangles} | ` +
      `${(100 * r.triangle_difference).toFixed(1)} % | ${r.mepack.distinct_meshes} / ${r.webifc.distinct_geometries} | ${r.ok ? 'yes' : '**no**'} |`);
  }
  for (const r of results) {
    if (r.differences_by_class.length === 0) continue;
    console.log(`\n${path.basename(r.file)}: differences by class (products with geometry, triangles)`);
    for (const d of r.differences_by_class) {
      console.log(`- ${d.class}: mepack ${d.mepack.with_geometry} / ${d.mepack.triangles}, web-ifc ${d.webifc.with_geometry} / ${d.webifc.triangles}`);
    }
  }
} else if (!jsonOut) {
  console.log(JSON.stringify(results, null, 2));
}
const failed = results.filter((r) => !r.ok);
console.error(`webifc_crosscheck: ${results.length - failed.length} of ${results.length} files agree within 10 % products, 25 % triangles` +
  (failed.length ? `; disagree: ${failed.map((r) => path.basename(r.file)).join(', ')}` : ''));
process.exit(check && failed.length ? 1 : 0);
