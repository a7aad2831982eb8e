// The sharing an IFC file already has, as web-ifc (npm, a second IFC engine) sees it: the
// baseline of the instancing acceptance on real models (docs/similarity.md). For every IFC file:
//   distinct_geometries     distinct geometryExpressID over all placed geometries (per
//                           representation item, shared through IfcMappedItem), the number
//                           compare/webifc_crosscheck.mjs reports;
//   stored_triangles        triangles of those distinct geometries, each once;
//   distinct_product_shapes distinct per-product geometry sets (the items of a product with their
//                           placements relative to its first item): what one mesh per product,
//                           shared where the source shares it, would be; comparable to mepack's
//                           meshes, which hold a product's items together;
//   products                products with geometry (openings and spaces left out, as our reader).
//
// Usage: node compare/bench_instance_webifc.mjs [--json out.json] [file.ifc | folder]...
//   default input: ../shared/models (or $MEPACK_MODELS). build/bench_instance models --webifc
//   out.json reads the JSON and prints the ratios against it.
import fs from 'node:fs';
import path from 'node:path';
import { forEachProductGeometry, listIfcFiles, openWebIfc } from './webifc_common.mjs';

const args = process.argv.slice(2);
let jsonOut = null;
const inputs = [];
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--json') jsonOut = args[++i];
  else inputs.push(args[i]);
}
const { files } = listIfcFiles(inputs);

// Column-major 4x4: inverse of a rigid-or-affine matrix (general 4x4 inverse via cofactors of the 3x3).
function invertAffine(m) {
  const a = [m[0], m[4], m[8], m[1], m[5], m[9], m[2], m[6], m[10]];  // row-major 3x3
  const det = a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) + a[2] * (a[3] * a[7] - a[4] * a[6]);
  if (Math.abs(det) < 1e-30) return null;
  const inv = [
    (a[4] * a[8] - a[5] * a[7]) / det, (a[2] * a[7] - a[1] * a[8]) / det, (a[1] * a[5] - a[2] * a[4]) / det,
    (a[5] * a[6] - a[3] * a[8]) / det, (a[0] * a[8] - a[2] * a[6]) / det, (a[2] * a[3] - a[0] * a[5]) / det,
    (a[3] * a[7] - a[4] * a[6]) / det, (a[1] * a[6] - a[0] * a[7]) / det, (a[0] * a[4] - a[1] * a[3]) / det,
  ];
  const t = [m[12], m[13], m[14]];
  const it = [0, 1, 2].map((r) => -(inv[r * 3] * t[0] + inv[r * 3 + 1] * t[1] + inv[r * 3 + 2] * t[2]));
  return [inv[0], inv[3], inv[6], 0, inv[1], inv[4], inv[7], 0, inv[2], inv[5], inv[8], 0, it[0], it[1], it[2], 1];
}
function multiply(a, b) {  // column-major a * b
  const out = new Array(16).fill(0);
  for (let c = 0; c < 4; ++c)
    for (let r = 0; r < 4; ++r) for (let k = 0; k < 4; ++k) out[c * 4 + r] += a[k * 4 + r] * b[c * 4 + k];
  return out;
}

function counts(api, file) {
  const triangles = new Map();  // geometryExpressID -> triangles
  const shapes = new Set();
  let products = 0;
  forEachProductGeometry(api, file, (cls, geometries) => {
    const items = [];
    let first = null;
    let tris = 0;
    for (const { id, triangles: t, transform: m } of geometries) {
      triangles.set(id, t);
      tris += t;
      if (first === null) first = invertAffine(m);
      // The item's placement relative to the product's first item, to 0.1 mm and 1e-6.
      const rel = first ? multiply(first, m) : m;
      const key = rel.map((v, k) => (k >= 12 ? Math.round(v * 1e4) : Math.round(v * 1e6))).join(',');
      items.push(`${id}@${key}`);
    }
    if (tris === 0) return;
    products += 1;
    shapes.add(`${cls}|${items.sort().join(';')}`);
  });
  let stored = 0;
  for (const t of triangles.values()) stored += t;
  return { products, distinct_geometries: triangles.size, stored_triangles: stored, distinct_product_shapes: shapes.size };
}

const api = await openWebIfc();
const results = [];
for (const file of files) results.push({ file: path.basename(file), ...counts(api, file) });
if (jsonOut) fs.writeFileSync(jsonOut, JSON.stringify(results, null, 2) + '\n');
console.log('| file | products | distinct geometries | stored triangles | distinct product shapes |');
console.log('|---|---:|---:|---:|---:|');
for (const r of results)
  console.log(`| ${r.file} | ${r.products} | ${r.distinct_geometries} | ${r.stored_triangles} | ${r.distinct_product_shapes} |`);
console.log(`command: node compare/bench_instance_webifc.mjs ${args.join(' ')}`);
