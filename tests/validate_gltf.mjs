#!/usr/bin/env node
// Validates a .gltf/.glb with the Khronos glTF-Validator (npm gltf-validator).
// Prints {"file", "numErrors", "numWarnings", "numInfos", "numHints", "messages": [first 20 errors/warnings]}
// as JSON on stdout; exits 1 when numErrors > 0, 2 when the file cannot be read or validated.
// External resources (.bin) are resolved relative to the file.
//   node tests/validate_gltf.mjs model.glb
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const validator = require('gltf-validator');

const file = process.argv[2];
if (!file) {
  console.error('usage: node tests/validate_gltf.mjs <file.gltf|file.glb>');
  process.exit(2);
}

try {
  const bytes = fs.readFileSync(file);
  const report = await validator.validateBytes(new Uint8Array(bytes), {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        const resolved = path.resolve(path.dirname(file), decodeURIComponent(uri));
        fs.readFile(resolved, (err, data) => (err ? reject(err.toString()) : resolve(new Uint8Array(data))));
      }),
  });
  const issues = report.issues;
  const messages = issues.messages
    .filter((m) => m.severity <= 1)
    .slice(0, 20)
    .map((m) => `${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer || ''}: ${m.message}`);
  console.log(JSON.stringify({
    file,
    numErrors: issues.numErrors,
    numWarnings: issues.numWarnings,
    numInfos: issues.numInfos,
    numHints: issues.numHints,
    messages,
  }, null, 2));
  process.exit(issues.numErrors > 0 ? 1 : 0);
} catch (error) {
  console.error(`validate_gltf: ${file}: ${error}`);
  process.exit(2);
}
