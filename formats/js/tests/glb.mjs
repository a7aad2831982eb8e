// Test helpers: GLB parsing, accessor reading, and value hashes shared by the node and the
// browser tests.
import fs from 'node:fs';

export function readGlb(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (view.getUint32(0, true) !== 0x46546c67) throw new Error(`${file}: not a GLB`);
  const jsonLength = view.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
  let bin = new Uint8Array(0);
  const at = 20 + jsonLength;
  if (at + 8 <= bytes.length) bin = bytes.subarray(at + 8, at + 8 + view.getUint32(at, true));
  return { json, bin };
}

export function viewBytes(doc, index) {
  const v = doc.json.bufferViews[index];
  return doc.bin.subarray(v.byteOffset || 0, (v.byteOffset || 0) + v.byteLength);
}

const kSizes = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const kWidths = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 };

// Accessor values as a plain Array of numbers (the view's byteStride honoured; normalised
// integers mapped to floats as three.js's denormalize does).
export function accessorValues(doc, index) {
  const a = doc.json.accessors[index];
  const width = kWidths[a.type], size = kSizes[a.componentType];
  const view = doc.json.bufferViews[a.bufferView];
  const stride = view.byteStride || width * size;
  const bytes = viewBytes(doc, a.bufferView).subarray(a.byteOffset || 0);
  const Type = { 5120: Int8Array, 5121: Uint8Array, 5122: Int16Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array }[a.componentType];
  const out = new Array(a.count * width);
  for (let i = 0; i < a.count; i++) {
    const element = new Type(bytes.slice(i * stride, i * stride + width * size).buffer);
    for (let k = 0; k < width; k++) out[i * width + k] = element[k];
  }
  if (a.normalized) {
    const d = { 5120: 127, 5121: 255, 5122: 32767, 5123: 65535 }[a.componentType];
    const signed = a.componentType === 5120 || a.componentType === 5122;
    for (let i = 0; i < out.length; i++) out[i] = signed ? Math.max(out[i] / d, -1) : out[i] / d;
  }
  return out;
}

// FNV-1a over the float32 (or uint32 for integers) bit patterns of the values.
export function hashValues(values, asFloat) {
  const buf = asFloat ? new Float32Array(values) : new Uint32Array(values);
  const bytes = new Uint8Array(buf.buffer);
  let h = 0x811c9dc5;
  for (let i = 0; i < bytes.length; i++) h = Math.imul(h ^ bytes[i], 0x01000193) >>> 0;
  return h.toString(16);
}

// Deep equality of JSON values.
export function jsonEqual(a, b) {
  return JSON.stringify(sortKeys(a)) === JSON.stringify(sortKeys(b));
}
function sortKeys(v) {
  if (Array.isArray(v)) return v.map(sortKeys);
  if (v && typeof v === 'object') return Object.fromEntries(Object.keys(v).sort().map((k) => [k, sortKeys(v[k])]));
  return v;
}
