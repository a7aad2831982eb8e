#!/usr/bin/env node
// Builds the fixed property dictionary of MEPACK_properties (the paper's section 4.3.1:
// "retrieving the list of all property names ... removing duplicate items and relative short
// names to form a fixed-dictionary that can be embedded into front-end script files").
//
// Training corpus: the IFC files and glTF/GLB files given on the command line. From IFC
// (STEP text) it takes property-set and quantity-set names, property and quantity names,
// label/text/identifier/enumeration values; from glTF it takes every string of node extras
// (the mepack writer's metadata, e.g. the generator's output). To these it adds the JSON keys and
// type names mepack writes (formats/gltf_metadata.h) and the IFC classes of building services.
// Strings seen fewer than --min-count times in the corpus or shorter than --min-length
// characters are dropped (a short literal costs no more than a token); duplicates are dropped;
// entries are sorted by frequency so that the commonest get one-byte tokens. --curated FILE adds a
// hand-made list (one entry a line, '#' comments; assets/dictionary/ifc-standard-names.txt: the
// IFC specification's set, property, quantity, enumeration and unit names) after the learned
// entries, each line once, without the count threshold (the length threshold still applies).
//
// Usage (the command that built mepack-properties-v1.txt is in its header):
//   node assets/dictionary/build_dictionary.mjs --id mepack-properties-v2 \
//     --out assets/dictionary/mepack-properties-v2.txt --js formats/js/mepack_dictionary_v2.js \
//     <training files...>
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';

const args = process.argv.slice(2);
let id = 'mepack-properties-v1', out = null, jsOut = null, minCount = 2, minLength = 3, maxEntries = 4096;
const files = [], curatedFiles = [];
for (let i = 0; i < args.length; i++) {
  const a = args[i];
  if (a === '--id') id = args[++i];
  else if (a === '--out') out = args[++i];
  else if (a === '--js') jsOut = args[++i];
  else if (a === '--min-count') minCount = Number(args[++i]);
  else if (a === '--min-length') minLength = Number(args[++i]);
  else if (a === '--max-entries') maxEntries = Number(args[++i]);
  else if (a === '--curated') curatedFiles.push(args[++i]);
  else files.push(a);
}
if (!out || files.length === 0) {
  console.error('usage: build_dictionary.mjs --id ID --out dict.txt [--js dict.js] files...');
  process.exit(2);
}

// Always-present strings: what mepack itself writes into node.extras.mepack.
const kFixed = [
  'mepack', 'id', 'class', 'predefinedType', 'objectType', 'typeName', 'storey', 'systems',
  'properties', 'set', 'name', 'value', 'unit', 'type', 'real', 'integer', 'boolean', 'string',
  'TRUE', 'FALSE', 'NOTDEFINED', 'USERDEFINED',
];
const kIfcClasses = [
  'IfcPipeSegment', 'IfcPipeFitting', 'IfcDuctSegment', 'IfcDuctFitting', 'IfcFlowSegment',
  'IfcFlowFitting', 'IfcFlowTerminal', 'IfcFlowController', 'IfcFlowMovingDevice',
  'IfcFlowStorageDevice', 'IfcFlowTreatmentDevice', 'IfcEnergyConversionDevice',
  'IfcDistributionElement', 'IfcDistributionFlowElement', 'IfcDistributionControlElement',
  'IfcDistributionPort', 'IfcValve', 'IfcPump', 'IfcBoiler', 'IfcTank', 'IfcSpaceHeater',
  'IfcAirTerminal', 'IfcAirTerminalBox', 'IfcDamper', 'IfcFan', 'IfcLightFixture', 'IfcLamp',
  'IfcOutlet', 'IfcSwitchingDevice', 'IfcCableSegment', 'IfcCableCarrierSegment',
  'IfcCableCarrierFitting', 'IfcCableFitting', 'IfcJunctionBox', 'IfcElectricAppliance',
  'IfcElectricDistributionBoard', 'IfcSanitaryTerminal', 'IfcWasteTerminal', 'IfcFireSuppressionTerminal',
  'IfcUnitaryEquipment', 'IfcHeatExchanger', 'IfcChiller', 'IfcCoil', 'IfcFilter', 'IfcSensor',
  'IfcController', 'IfcActuator', 'IfcAlarm', 'IfcBuildingElementProxy', 'IfcFurnishingElement',
  'IfcWall', 'IfcWallStandardCase', 'IfcSlab', 'IfcRoof', 'IfcDoor', 'IfcWindow', 'IfcBeam',
  'IfcColumn', 'IfcStair', 'IfcRailing', 'IfcCovering', 'IfcMember', 'IfcPlate', 'IfcSpace',
  'IfcOpeningElement', 'IfcFooting', 'IfcCurtainWall', 'IfcFlowMeter', 'IfcMedicalDevice',
];

// STEP string literal decoding: '' is a quote; \X2\hhhh...\X0\ UTF-16; \X\hh ISO 8859-1; \S\c.
function decodeStep(s) {
  s = s.replace(/''/g, "'");
  s = s.replace(/\\X2\\([0-9A-Fa-f]+)\\X0\\/g, (_, hex) => {
    let r = '';
    for (let i = 0; i + 4 <= hex.length; i += 4) r += String.fromCharCode(parseInt(hex.substr(i, 4), 16));
    return r;
  });
  s = s.replace(/\\X\\([0-9A-Fa-f]{2})/g, (_, hex) => String.fromCharCode(parseInt(hex, 16)));
  s = s.replace(/\\S\\(.)/g, (_, c) => String.fromCharCode(c.charCodeAt(0) + 128));
  return s;
}

const counts = new Map();
function count(s) {
  if (typeof s !== 'string' || s.length === 0 || /[\n\r]/.test(s)) return;
  counts.set(s, (counts.get(s) || 0) + 1);
}

const kStr = "'((?:[^']|'')*)'";
function scanIfc(text) {
  const patterns = [
    new RegExp(`IFCPROPERTYSET\\(\\s*'[^']*'\\s*,[^,]*,\\s*${kStr}`, 'g'),
    new RegExp(`IFCELEMENTQUANTITY\\(\\s*'[^']*'\\s*,[^,]*,\\s*${kStr}`, 'g'),
    new RegExp(`IFCPROPERTY[A-Z]*VALUE\\(\\s*${kStr}`, 'g'),
    new RegExp(`IFCQUANTITY[A-Z]+\\(\\s*${kStr}`, 'g'),
    new RegExp(`IFC(?:LABEL|TEXT|IDENTIFIER)\\(\\s*${kStr}\\s*\\)`, 'g'),
    new RegExp(`IFCBUILDINGSTOREY\\(\\s*'[^']*'\\s*,[^,]*,\\s*${kStr}`, 'g'),
    new RegExp(`IFC(?:SYSTEM|DISTRIBUTIONSYSTEM|DISTRIBUTIONCIRCUIT)\\(\\s*'[^']*'\\s*,[^,]*,\\s*${kStr}`, 'g'),
  ];
  for (const re of patterns) for (const m of text.matchAll(re)) count(decodeStep(m[1]));
}

function scanJson(value) {
  if (typeof value === 'string') count(value);
  else if (Array.isArray(value)) value.forEach(scanJson);
  else if (value && typeof value === 'object') {
    for (const [k, v] of Object.entries(value)) {
      count(k);
      scanJson(v);
    }
  }
}

function gltfJson(file) {
  const bytes = fs.readFileSync(file);
  if (file.endsWith('.glb')) {
    const jsonLength = bytes.readUInt32LE(12);
    return JSON.parse(bytes.subarray(20, 20 + jsonLength).toString('utf8'));
  }
  return JSON.parse(bytes.toString('utf8'));
}

for (const file of files) {
  if (/\.ifc$/i.test(file)) scanIfc(fs.readFileSync(file, 'latin1'));
  else if (/\.gl(b|tf)$/i.test(file)) {
    const doc = gltfJson(file);
    for (const node of doc.nodes || []) scanJson(node.extras);
    scanJson(doc.asset && doc.asset.extras);
  } else {
    console.error(`build_dictionary: ${file}: not .ifc, .gltf or .glb`);
    process.exit(1);
  }
}

const entries = [];
const seen = new Set();
function add(s) {
  if (!seen.has(s)) {
    seen.add(s);
    entries.push(s);
  }
}
// Most frequent first; ties by text for a stable file.
const learned = [...counts.entries()]
  .filter(([s, c]) => c >= minCount && [...s].length >= minLength && !s.startsWith('#'))
  .sort((a, b) => b[1] - a[1] || (a[0] < b[0] ? -1 : a[0] > b[0] ? 1 : 0));
for (const s of kFixed) add(s);
for (const [s] of learned) if (entries.length < maxEntries - kIfcClasses.length) add(s);
for (const file of curatedFiles) {
  for (const line of fs.readFileSync(file, 'utf8').split('\n')) {
    const s = line.replace(/\r$/, '');
    if (s.length === 0 || s.startsWith('#') || [...s].length < minLength) continue;
    if (entries.length < maxEntries - kIfcClasses.length) add(s);
  }
}
for (const s of kIfcClasses) add(s);

const body = entries.join('\n');
const crc = zlib.crc32 ? zlib.crc32(Buffer.from(body, 'utf8')) : null;
const command = 'node assets/dictionary/build_dictionary.mjs ' + process.argv.slice(2).map((a) =>
  a.includes('/') ? path.relative(process.cwd(), a) : a).join(' ');
const header = [
  `# mepack property dictionary (MEPACK_properties; docs/extensions/MEPACK_properties.md)`,
  `# id: ${id}`,
  `# entries: ${entries.length}`,
  `# built by: ${command}`,
  `# training files: ${files.map((f) => path.basename(f)).join(', ')}`,
  ...(curatedFiles.length ? [`# curated lists: ${curatedFiles.map((f) => path.basename(f)).join(', ')}`] : []),
  `# token 1 + i is entry i (the line's position among non-comment lines); the hash is crc32 of the`,
  `# entries joined by newlines` + (crc !== null ? ` (crc32:${(crc >>> 0).toString(16).padStart(8, '0')})` : ''),
];
fs.writeFileSync(out, header.join('\n') + '\n' + body + '\n');
if (jsOut) {
  fs.writeFileSync(jsOut, `// Generated by assets/dictionary/build_dictionary.mjs from ${path.basename(out)}; do not edit.\n` +
    `export const id = ${JSON.stringify(id)};\n` +
    `export const entries = ${JSON.stringify(entries)};\n`);
}
console.log(`${out}: ${entries.length} entries from ${files.length} files`);
