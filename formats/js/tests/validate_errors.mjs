#!/usr/bin/env node
// Prints {"numErrors", "numWarnings", "messages"} of the Khronos glTF-Validator for one file.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const validator = require('gltf-validator');
const file = process.argv[2];
const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
  uri: path.basename(file),
  externalResourceFunction: (uri) => Promise.resolve(new Uint8Array(fs.readFileSync(path.resolve(path.dirname(file), uri)))),
});
const messages = report.issues.messages.filter((m) => m.severity <= 1).slice(0, 10)
  .map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`);
console.log(JSON.stringify({ numErrors: report.issues.numErrors, numWarnings: report.issues.numWarnings, messages }));
