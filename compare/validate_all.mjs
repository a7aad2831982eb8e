// Validates many glTF/GLB files with the Khronos glTF-Validator in one node process.
// Usage: node compare/validate_all.mjs list.json results.json
//   list.json: ["a.glb", "b.glb.gz", ...]  (.gz files are gunzipped first)
//   results.json: {"a.glb": {"errors": 0, "warnings": 2, "infos": 1, "messages": ["..."]}, ...}
// A file that cannot be read or parsed gets {"errors": -1, "messages": [reason]}.
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import validator from 'gltf-validator';

const [listPath, outPath] = process.argv.slice(2);
if (!listPath || !outPath) {
  console.error('usage: node compare/validate_all.mjs list.json results.json');
  process.exit(2);
}
const files = JSON.parse(fs.readFileSync(listPath, 'utf8'));
const results = {};
for (const file of files) {
  try {
    let bytes = fs.readFileSync(file);
    if (file.endsWith('.gz')) bytes = zlib.gunzipSync(bytes);
    const dir = path.dirname(file);
    const report = await validator.validateBytes(new Uint8Array(bytes), {
      uri: path.basename(file.replace(/\.gz$/, '')),
      maxIssues: 200,
      externalResourceFunction: (uri) =>
        new Promise((resolve, reject) => {
          fs.readFile(path.join(dir, decodeURIComponent(uri)), (err, data) => (err ? reject(err) : resolve(new Uint8Array(data))));
        }),
    });
    const messages = report.issues.messages
      .filter((m) => m.severity === 0)
      .slice(0, 5)
      .map((m) => `${m.code}: ${m.message}${m.pointer ? ' (' + m.pointer + ')' : ''}`);
    results[file] = {
      errors: report.issues.numErrors,
      warnings: report.issues.numWarnings,
      infos: report.issues.numInfos,
      messages,
    };
  } catch (e) {
    results[file] = { errors: -1, warnings: 0, infos: 0, messages: [String(e && e.message ? e.message : e)] };
  }
}
fs.writeFileSync(outPath, JSON.stringify(results, null, 1));
