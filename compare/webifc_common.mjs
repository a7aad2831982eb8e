// What the web-ifc scripts of compare/ share: loading web-ifc (npm, a second IFC engine), finding
// the IFC files to read, and walking each product's placed geometries the way our reader counts
// them (opening elements and spaces left out, as formats/ifc_reader does).
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
export const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const WebIFC = require(path.join(repo, 'node_modules/web-ifc/web-ifc-api-node.js'));

// Every *.ifc file under the given files or folders, sorted; ../shared/models (or
// $MEPACK_MODELS) when none is given.
export function listIfcFiles(inputs) {
  const roots = inputs.length > 0 ? inputs : [process.env.MEPACK_MODELS || path.join(repo, '../shared/models')];
  const walk = (p) => {
    if (!fs.existsSync(p)) return [];
    if (fs.statSync(p).isFile()) return [p];
    return fs.readdirSync(p, { withFileTypes: true })
      .flatMap((d) => walk(path.join(p, d.name)))
      .filter((f) => f.toLowerCase().endsWith('.ifc'))
      .sort();
  };
  return { roots, files: roots.flatMap(walk) };
}

export async function openWebIfc() {
  const api = new WebIFC.IfcAPI();
  await api.Init();
  // web-ifc logs an error for every representation it does not mesh (bounding boxes, 2D curves):
  // hundreds of lines per file that say nothing about the counts compared here.
  if (WebIFC.LogLevel && api.SetLogLevel) api.SetLogLevel(WebIFC.LogLevel.LOG_LEVEL_OFF);
  return api;
}

const kSkippedClasses = new Set(['IFCOPENINGELEMENT', 'IFCOPENINGSTANDARDCASE', 'IFCSPACE']);

// Calls visit(cls, geometries) once per product with geometry, where cls is the upper-case IFC
// class and geometries lists { id, triangles, transform } per placed geometry (id is web-ifc's
// geometryExpressID; transform its column-major 4x4). Triangle counts are read once per id.
export function forEachProductGeometry(api, file, visit) {
  const model = api.OpenModel(new Uint8Array(fs.readFileSync(file)), { COORDINATE_TO_ORIGIN: false });
  const triangleCache = new Map();
  api.StreamAllMeshes(model, (mesh) => {
    const cls = String(api.GetNameFromTypeCode(api.GetLineType(model, mesh.expressID))).toUpperCase();
    if (kSkippedClasses.has(cls)) return;
    const geometries = [];
    const n = mesh.geometries.size();
    for (let i = 0; i < n; ++i) {
      const placed = mesh.geometries.get(i);
      const id = placed.geometryExpressID;
      let triangles = triangleCache.get(id);
      if (triangles === undefined) {
        const g = api.GetGeometry(model, id);
        triangles = g.GetIndexDataSize() / 3;
        g.delete();
        triangleCache.set(id, triangles);
      }
      geometries.push({ id, triangles, transform: Array.from(placed.flatTransformation) });
    }
    visit(cls, geometries);
  });
  api.CloseModel(model);
}
