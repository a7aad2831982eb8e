// Decoder of the MEPACK_mesh_compression geometry stream (docs/extensions/), mirroring
// formats/mesh_stream_codec.cpp. The MEPACK_properties decoder lives in mepack_properties.js and
// is re-exported here, so importers of this module keep one entry point. Untrusted input: every
// count is checked against the bytes left before anything proportional to it is allocated;
// every failure throws an Error whose message starts with the stream's name.
import { inflateAsync, inflateSync } from './mepack_inflate.js';
import { Reader } from './mepack_reader.js';
import { RangeDecoder, V4, bitLength, lengthClass } from './mepack_range.js';
import { unlzma } from './mepack_lzma.js';

export { inflateAsync, inflateSync, unlzma };

const kMaxPositionBits = 24;

// The quantized positions of stream versions 2 and 3: per axis, (bits + 7) / 8 byte planes of
// vertexCount bytes each, low byte first.
function readPositionPlanes(r, vertexCount, bits) {
  const q = [];
  for (let a = 0; a < 3; a++) {
    const values = new Uint32Array(vertexCount);
    const np = (bits[a] + 7) >> 3;
    for (let p = 0; p < np; p++) {
      const plane = r.take(vertexCount, 'truncated positions');
      for (let i = 0; i < vertexCount; i++) values[i] |= plane[i] << (8 * p);
    }
    q.push(values);
  }
  return q;
}

// ---- normals (formats/normal_codec.cpp) ----

export const NormalCodec = { Spherical8: 0, Oct8: 1, Oct12: 2 };
export function normalCodecBits(codec) {
  return codec === NormalCodec.Oct12 ? 12 : 8;
}

function normalise(x, y, z, out, o) {
  const l = Math.sqrt(x * x + y * y + z * z);
  if (l > 0) {
    out[o] = x / l;
    out[o + 1] = y / l;
    out[o + 2] = z / l;
  } else {
    out[o] = 0;
    out[o + 1] = 1;
    out[o + 2] = 0;
  }
}

export function decodeNormal(codec, u, v, out, o) {
  if (codec === NormalCodec.Spherical8) {
    const lon = ((u & 255) / 255) * 2 * Math.PI - Math.PI;
    const lat = ((v & 255) / 255) * Math.PI;
    normalise(Math.sin(lat) * Math.cos(lon), Math.cos(lat), Math.sin(lat) * Math.sin(lon), out, o);
    return;
  }
  const bits = normalCodecBits(codec);
  const range = (1 << (bits - 1)) - 1, mask = (1 << bits) - 1;
  const su = Math.min(u & mask, 2 * range) - range, sv = Math.min(v & mask, 2 * range) - range;
  let px = su / range, pz = sv / range;
  const py = 1 - Math.abs(px) - Math.abs(pz);
  if (py < 0) {
    const ox = px, oz = pz;
    px = (1 - Math.abs(oz)) * (ox >= 0 ? 1 : -1);
    pz = (1 - Math.abs(ox)) * (oz >= 0 ? 1 : -1);
  }
  normalise(px, py, pz, out, o);
}

// ---- geometry stream (formats/mesh_stream_codec.cpp) ----

function readDeltaPlanes(r, count, bits) {
  const values = new Uint32Array(count);
  const planes = (bits + 7) >> 3;
  for (let p = 0; p < planes; p++) {
    const plane = r.take(count, 'truncated planes');
    const shift = 8 * p;
    for (let i = 0; i < count; i++) values[i] |= plane[i] << shift;
  }
  if (bits === 0) return values;
  const mask = bits >= 32 ? 0xffffffff : (1 << bits) - 1;
  let prev = 0;
  for (let i = 0; i < count; i++) {
    const code = values[i];
    const s = code & 1 ? -((code + 1) / 2) : code / 2;
    prev = (prev + s) & mask;
    values[i] = prev;
  }
  return values;
}

function readFloatPlanes(r, count, stride, channel, out) {
  const tmp = new Uint8Array(count * 4);
  for (let p = 0; p < 4; p++) {
    const plane = r.take(count, 'truncated attribute');
    for (let i = 0; i < count; i++) tmp[i * 4 + p] = plane[i];
  }
  const f = new Float32Array(tmp.buffer);
  for (let i = 0; i < count; i++) out[i * stride + channel] = f[i];
}

// The attributes after the positions (normals, uvs, colours), laid out alike in stream versions
// 1 and 2; codec is -1 when the stream has no normals.
// Unit normals from their two codes per vertex (decodeNormal), as a flat xyz array.
function normalsFromCodes(codec, us, vs, vertexCount) {
  const n = new Float64Array(3);
  const normals = new Float32Array(vertexCount * 3);
  for (let v = 0; v < vertexCount; v++) {
    decodeNormal(codec, us[v], vs[v], n, 0);
    normals[v * 3] = n[0];
    normals[v * 3 + 1] = n[1];
    normals[v * 3 + 2] = n[2];
  }
  return normals;
}

function readVertexAttributes(r, vertexCount, codec, hasUvs, hasColors, out, predicted = false) {
  if (codec >= 0) {
    const nb = normalCodecBits(codec);
    let us, vs;
    if (predicted) {
      // Version 3: residuals against the prediction from the decoded triangles.
      const np = (nb + 7) >> 3;
      r.need(2 * np * vertexCount, 'truncated normals');
      const pred = predictNormalCodes(out.positions, out.indices, nb);
      const readPlanes = () => {
        const values = new Uint32Array(vertexCount);
        for (let p = 0; p < np; p++) {
          const plane = r.take(vertexCount, 'truncated normals');
          for (let i = 0; i < vertexCount; i++) values[i] |= plane[i] << (8 * p);
        }
        return values;
      };
      us = readPlanes();
      vs = readPlanes();
      for (let i = 0; i < vertexCount; i++) {
        us[i] = unzigzagWrap(us[i], pred.u[i], nb);
        vs[i] = unzigzagWrap(vs[i], pred.v[i], nb);
      }
    } else {
      us = readDeltaPlanes(r, vertexCount, nb);
      vs = readDeltaPlanes(r, vertexCount, nb);
    }
    out.normals = normalsFromCodes(codec, us, vs, vertexCount);
  }
  if (hasUvs) {
    out.uvs = new Float32Array(vertexCount * 2);
    for (let c = 0; c < 2; c++) readFloatPlanes(r, vertexCount, 2, c, out.uvs);
  }
  if (hasColors) {
    out.colors = new Float32Array(vertexCount * 4);
    for (let c = 0; c < 4; c++) readFloatPlanes(r, vertexCount, 4, c, out.colors);
  }
}


// Version 1 streams (session 1 files): positions delta-coded along the vertex order, indices last.
function decodeMeshStreamV1(r) {
  const flags = r.u8(), codec = r.u8();
  r.u8();
  const vertexCount = r.u32('truncated header'), indexCount = r.u32('truncated header');
  if (flags & ~7) r.fail('unknown flags');
  if (codec > 2) r.fail('unknown normal codec');
  if (indexCount % 3) r.fail('index count is not a multiple of 3');
  const bits = [r.u8(), r.u8(), r.u8()];
  if (bits.some((b) => b > kMaxPositionBits)) r.fail('position bits above 24');
  r.u8();
  const lo = [r.f32('truncated header'), r.f32('truncated header'), r.f32('truncated header')];
  const step = [r.f32('truncated header'), r.f32('truncated header'), r.f32('truncated header')];
  const hasNormals = (flags & 1) !== 0, hasUvs = (flags & 2) !== 0, hasColors = (flags & 4) !== 0;
  let planes = bits.reduce((s, b) => s + ((b + 7) >> 3), 0);
  if (hasNormals) planes += 2 * ((normalCodecBits(codec) + 7) >> 3);
  if (hasUvs) planes += 8;
  if (hasColors) planes += 16;
  if (vertexCount * planes + 4 > r.remaining()) r.fail(`${vertexCount} vertices do not fit in the stream`);
  if (indexCount > r.remaining()) r.fail('index count past the end');
  if (planes === 0 && vertexCount > indexCount) r.fail('more vertices than indices');

  const out = { vertexCount, positions: new Float32Array(vertexCount * 3) };
  for (let a = 0; a < 3; a++) {
    const q = readDeltaPlanes(r, vertexCount, bits[a]);
    for (let v = 0; v < vertexCount; v++) out.positions[v * 3 + a] = lo[a] + q[v] * step[a];
  }
  readVertexAttributes(r, vertexCount, hasNormals ? codec : -1, hasUvs, hasColors, out);
  const indexBytes = r.u32('index block length mismatch');
  if (indexBytes !== r.remaining()) r.fail('index block length mismatch');
  if (indexCount > indexBytes) r.fail('index count past the end');
  out.indices = new Uint32Array(indexCount);
  let next = 0;
  for (let i = 0; i < indexCount; i++) {
    const code = r.varint('truncated or overlong index code');
    const s = code % 2 ? -(Math.floor(code / 2) + 1) : code / 2;
    const idx = next - s;
    if (!(idx >= 0 && idx < vertexCount)) r.fail('index out of range');
    out.indices[i] = idx;
    if (idx + 1 > next) next = idx + 1;
  }
  if (r.remaining() !== 0) r.fail('trailing bytes after indices');
  return out;
}

// ---- regenerated normals (formats/mesh_stream_codec_normals.cpp; same operations, same order) ----

function atanUnit(t) {
  const t2 = t * t;
  return t * (0.9998660 + t2 * (-0.3302995 + t2 * (0.1801410 + t2 * (-0.0851330 + t2 * 0.0208351))));
}

function angleOf(y, x) {
  const ax = x < 0 ? -x : x;
  if (y === 0 && ax === 0) return 0;
  const a = ax >= y ? atanUnit(y / ax) : 1.5707963267948966 - atanUnit(ax / y);
  return x < 0 ? 3.141592653589793 - a : a;
}

// Unit face normals (zero for a degenerate triangle) and the angle at every corner
// (formats/mesh_stream_codec_normals.cpp, facesAndCornerAngles).
function facesAndCornerAngles(positions, indices) {
  const unit = new Float64Array(indices.length), cornerAngle = new Float64Array(indices.length);
  facesAndCornerAnglesInto(positions, indices, unit, cornerAngle);
  return { unit, cornerAngle };
}

// The same into given arrays (at least 3 * triangles long; the degenerate triangles' entries are
// written as zeros).
function facesAndCornerAnglesInto(positions, indices, unit, cornerAngle) {
  const triangleCount = indices.length / 3;
  const P = positions;
  for (let t = 0; t < triangleCount; t++) {
    const i0 = indices[t * 3] * 3, i1 = indices[t * 3 + 1] * 3, i2 = indices[t * 3 + 2] * 3;
    const ax = P[i1] - P[i0], ay = P[i1 + 1] - P[i0 + 1], az = P[i1 + 2] - P[i0 + 2];
    const bx = P[i2] - P[i0], by = P[i2 + 1] - P[i0 + 1], bz = P[i2 + 2] - P[i0 + 2];
    const nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
    const len = Math.sqrt(nx * nx + ny * ny + nz * nz);
    if (len > 0) {
      unit[t * 3] = nx / len;
      unit[t * 3 + 1] = ny / len;
      unit[t * 3 + 2] = nz / len;
    } else {
      unit[t * 3] = unit[t * 3 + 1] = unit[t * 3 + 2] = 0;
    }
    // Corner 0's edges are a and b: its cross product is (nx, ny, nz) and its length len.
    cornerAngle[t * 3] = angleOf(len, ax * bx + ay * by + az * bz);
    cornerAngle[t * 3 + 1] = cornerAngleAt(P, i1, i2, i0);
    cornerAngle[t * 3 + 2] = cornerAngleAt(P, i2, i0, i1);
  }
}

// The angle at corner o of the triangle (o, e, f) (offsets into P), as the C++ loop over k.
function cornerAngleAt(P, o, e, f) {
  const ux = P[e] - P[o], uy = P[e + 1] - P[o + 1], uz = P[e + 2] - P[o + 2];
  const vx = P[f] - P[o], vy = P[f + 1] - P[o + 1], vz = P[f + 2] - P[o + 2];
  const cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
  return angleOf(Math.sqrt(cx * cx + cy * cy + cz * cz), ux * vx + uy * vy + uz * vz);
}

// Version 3 normal prediction (formats/mesh_stream_codec_normals.cpp, predictNormalCodes).
export function predictNormalCodes(positions, indices, bits) {
  const vertexCount = positions.length / 3;
  const { unit, cornerAngle } = facesAndCornerAngles(positions, indices);
  const sum = new Float64Array(vertexCount * 3);
  for (let c = 0; c < indices.length; c++) {
    const t = (c / 3) | 0, x = indices[c] * 3, w = cornerAngle[c];
    sum[x] += w * unit[t * 3];
    sum[x + 1] += w * unit[t * 3 + 1];
    sum[x + 2] += w * unit[t * 3 + 2];
  }
  const range = (1 << (bits - 1)) - 1;
  const u = new Uint32Array(vertexCount).fill(range), v = new Uint32Array(vertexCount).fill(range);
  for (let i = 0; i < vertexCount; i++) {
    const x = sum[i * 3], y = sum[i * 3 + 1], z = sum[i * 3 + 2];
    const l1 = Math.abs(x) + Math.abs(y) + Math.abs(z);
    if (!(l1 > 0)) continue;
    let px = x / l1, pz = z / l1;
    if (y < 0) {
      const ox = px, oz = pz;
      px = (1.0 - Math.abs(oz)) * (ox >= 0 ? 1 : -1);
      pz = (1.0 - Math.abs(ox)) * (oz >= 0 ? 1 : -1);
    }
    const cu = Math.max(-range, Math.min(range, Math.floor(px * range + 0.5)));
    const cv = Math.max(-range, Math.min(range, Math.floor(pz * range + 0.5)));
    u[i] = cu + range;
    v[i] = cv + range;
  }
  return { u, v };
}

export const kMaxRegenerationValence = 512;

// positions: Float32Array of welded positions; indices: Uint32Array. Returns the split geometry.
export function regenerateStreamNormals(positions, indices, creaseCos) {
  const vertexCount = positions.length / 3, triangleCount = indices.length / 3;
  const start = new Uint32Array(vertexCount + 1);
  for (let c = 0; c < indices.length; c++) start[indices[c] + 1]++;
  for (let v = 0; v < vertexCount; v++) {
    if (start[v + 1] > kMaxRegenerationValence) {
      throw new Error(`mesh stream: a position is used by ${start[v + 1]} corners, more than ${kMaxRegenerationValence} for regenerated normals`);
    }
    start[v + 1] += start[v];
  }
  const fan = new Uint32Array(indices.length);
  const fill = start.slice(0, vertexCount);
  for (let c = 0; c < indices.length; c++) fan[fill[indices[c]]++] = c;
  const { unit, cornerAngle } = facesAndCornerAngles(positions, indices);
  const P = positions;
  const threshold = creaseCos;
  const outIndices = new Uint32Array(indices.length);
  const outPositions = [], outNormals = [];
  const created = new Array(vertexCount);
  for (let c = 0; c < indices.length; c++) {
    const v = indices[c], t = (c / 3) | 0;
    const tx = unit[t * 3], ty = unit[t * 3 + 1], tz = unit[t * 3 + 2];
    let sx = 0, sy = 0, sz = 0;
    for (let i = start[v]; i < start[v + 1]; i++) {
      const corner = fan[i], u = (corner / 3) | 0;
      const dot = tx * unit[u * 3] + ty * unit[u * 3 + 1] + tz * unit[u * 3 + 2];
      if (u === t || dot >= threshold) {
        const w = cornerAngle[corner];
        sx += w * unit[u * 3];
        sy += w * unit[u * 3 + 1];
        sz += w * unit[u * 3 + 2];
      }
    }
    const len = Math.sqrt(sx * sx + sy * sy + sz * sz);
    let n0 = 0, n1 = 0, n2 = 1;
    if (len > 0) {
      n0 = Math.fround(sx / len);
      n1 = Math.fround(sy / len);
      n2 = Math.fround(sz / len);
    }
    let list = created[v];
    if (!list) list = created[v] = [];
    let id = -1;
    for (const k of list) {
      if (outNormals[k * 3] === n0 && outNormals[k * 3 + 1] === n1 && outNormals[k * 3 + 2] === n2) {
        id = k;
        break;
      }
    }
    if (id < 0) {
      id = outPositions.length / 3;
      list.push(id);
      outPositions.push(P[v * 3], P[v * 3 + 1], P[v * 3 + 2]);
      outNormals.push(n0, n1, n2);
    }
    outIndices[c] = id;
  }
  const n = outPositions.length / 3;
  return { vertexCount: n, positions: new Float32Array(outPositions), normals: new Float32Array(outNormals), indices: outIndices };
}

// ---- clustered normals (flag bit 5): the pipeline's fan clustering, ported operation for
// operation from pipeline/normals_kmeans.cpp, normals_onepass.cpp, normals_crease.cpp,
// regenerate_normals.cpp (clusterFanCos, fanClusterNormals) and
// formats/mesh_stream_codec_clustered_normals.cpp. Every decision compares dot products; the
// work counter counts what the C++ counts, so both stop a hostile stream at the same point. ----

export const kMaxKMeansDirections = 64;
export const kMaxCompleteLinkageDirections = 256;
export const kSameDirectionCos = 0.99999999995;
export const kMaxStreamKMeansIterations = 64;
export const kClusterWorkPerCorner = 1024;
export const kClusterWorkBase = 1 << 20;

// The fan and the clustering's working arrays live in one scratch object, sized for the largest
// fan the decoder accepts (kMaxRegenerationValence corners, so at most that many directions) and
// reused by every fan of every stream: no allocation per fan (session 6; the per-fan arrays of
// session 5 made 2CylinderEngine's regeneration allocation-bound). Vectors are (x, y, z) triples
// in Float64Arrays; every dot product keeps the C++ order a0*b0 + a1*b1 + a2*b2.
function makeFanScratch() {
  const n = kMaxRegenerationValence;
  return {
    count: 0,                                // corners in the current fan
    normals: new Float64Array(3 * n),        // unit face normal of each fan triangle
    weights: new Float64Array(n),            // corner angle, floored at 1e-12
    others: new Uint32Array(2 * n),          // the triangle's other two corners
    labels: new Int32Array(n),               // the clustering's result per fan triangle
    points: new Float64Array(3 * n),         // distinct directions
    pointWeights: new Float64Array(n),
    pointOf: new Int32Array(n),              // fan triangle -> its direction
    pointLabels: new Int32Array(n),          // direction -> cluster
    centres: new Float64Array(3 * kMaxKMeansDirections),
    nearest: new Float64Array(n),
    sums: new Float64Array(3 * n),
    clusterWeight: new Float64Array(n),
    renumber: new Int32Array(n),
    alive: new Uint8Array(n),
    head: new Int32Array(n), tail: new Int32Array(n), next: new Int32Array(n),  // leader clusters' member lists
    parent: new Uint32Array(n),
    spokes: new Float64Array(2 * n),
    similarity: null,                        // complete linkage, grown on first use
    directions: 0,                           // directions startFan found
  };
}
let fanScratch = null;

// Distinct directions (dot > kSameDirectionCos) with their summed weights; returns their count.
// One function for k-means, complete linkage and the leader clustering (the weights are unused
// by the last two), as pipeline/normals_directions.cpp in C++.
function distinctDirections(f, stats) {
  const N = f.normals, P = f.points, W = f.pointWeights, pointOf = f.pointOf;
  let n = 0, work = 0;
  for (let i = 0; i < f.count; i++) {
    const x = N[3 * i], y = N[3 * i + 1], z = N[3 * i + 2];
    let j = 0;
    for (; j < n; j++) {
      work++;
      if (P[3 * j] * x + P[3 * j + 1] * y + P[3 * j + 2] * z > kSameDirectionCos) break;
    }
    pointOf[i] = j;
    if (j === n) {
      P[3 * n] = x;
      P[3 * n + 1] = y;
      P[3 * n + 2] = z;
      W[n] = f.weights[i];
      n++;
    } else {
      W[j] += f.weights[i];
    }
  }
  stats.work += work;
  return n;
}

// One k-means run with k clusters over the n directions; the labels go to f.pointLabels.
function kMeans(f, n, k, maxIterations, stats) {
  const P = f.points, W = f.pointWeights, C = f.centres, nearest = f.nearest, labels = f.pointLabels, S = f.sums;
  let heaviest = 0;
  for (let i = 1; i < n; i++) if (W[i] > W[heaviest]) heaviest = i;
  C[0] = P[3 * heaviest];
  C[1] = P[3 * heaviest + 1];
  C[2] = P[3 * heaviest + 2];
  let centres = 1;
  for (let q = 0; q < n; q++) nearest[q] = 2.0;
  while (centres < k) {
    let far = 0, farDistance = -1;
    const lx = C[3 * centres - 3], ly = C[3 * centres - 2], lz = C[3 * centres - 1];
    for (let i = 0; i < n; i++) {
      const d = 1.0 - (P[3 * i] * lx + P[3 * i + 1] * ly + P[3 * i + 2] * lz);
      if (d < nearest[i]) nearest[i] = d;
      if (nearest[i] > farDistance) {
        farDistance = nearest[i];
        far = i;
      }
    }
    stats.work += n;
    C[3 * centres] = P[3 * far];
    C[3 * centres + 1] = P[3 * far + 1];
    C[3 * centres + 2] = P[3 * far + 2];
    centres++;
  }
  for (let q = 0; q < n; q++) labels[q] = -1;
  const iterations = Math.max(1, maxIterations);
  for (let iteration = 0; iteration < iterations; iteration++) {
    let changed = false;
    for (let i = 0; i < n; i++) {
      const x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2];
      let best = 0, bestDot = -2;
      for (let c = 0; c < k; c++) {
        const d = x * C[3 * c] + y * C[3 * c + 1] + z * C[3 * c + 2];
        if (d > bestDot) {
          bestDot = d;
          best = c;
        }
      }
      if (labels[i] !== best) {
        labels[i] = best;
        changed = true;
      }
    }
    stats.work += n * k;
    if (!changed) break;
    for (let q = 0; q < 3 * k; q++) S[q] = 0;
    for (let i = 0; i < n; i++) {
      const s = 3 * labels[i], w = W[i];
      S[s] = S[s] + P[3 * i] * w;
      S[s + 1] = S[s + 1] + P[3 * i + 1] * w;
      S[s + 2] = S[s + 2] + P[3 * i + 2] * w;
    }
    for (let c = 0; c < k; c++) {
      const sx = S[3 * c], sy = S[3 * c + 1], sz = S[3 * c + 2];
      const l = Math.sqrt(sx * sx + sy * sy + sz * sz);
      if (!(l > 0)) continue;  // normalized() is (0, 0, 0): the centre stays
      const inv = 1.0 / l, mx = sx * inv, my = sy * inv, mz = sz * inv;
      if (Math.sqrt(mx * mx + my * my + mz * mz) > 0) {
        C[3 * c] = mx;
        C[3 * c + 1] = my;
        C[3 * c + 2] = mz;
      }
    }
  }
}

function clustersNarrowerThan(f, n, cosBeta, stats) {
  const P = f.points, labels = f.pointLabels;
  stats.work += Math.floor((n * n) / 2);
  for (let i = 0; i < n; i++) {
    const x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2], li = labels[i];
    for (let j = i + 1; j < n; j++) {
      if (li === labels[j] && !(x * P[3 * j] + y * P[3 * j + 1] + z * P[3 * j + 2] > cosBeta)) return false;
    }
  }
  return true;
}

// f.labels from the cluster of each direction (f.pointLabels), numbered by first appearance.
function renumberFan(f, clusters) {
  const renumber = f.renumber, pointOf = f.pointOf, clusterOf = f.pointLabels, labels = f.labels;
  for (let q = 0; q < clusters; q++) renumber[q] = -1;
  let count = 0;
  for (let i = 0; i < f.count; i++) {
    const c = clusterOf[pointOf[i]];
    if (renumber[c] < 0) renumber[c] = count++;
    labels[i] = renumber[c];
  }
  return count;
}

// Greedy leader clustering of the n directions into f.pointLabels; a cluster's members are a
// linked list in joining order (head, next, tail).
function leaderClusters(f, n, cosBeta, stats) {
  const P = f.points, head = f.head, tail = f.tail, next = f.next, clusterOf = f.pointLabels;
  let clusters = 0, work = 0;
  for (let i = 0; i < n; i++) {
    const x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2];
    let chosen = -1;
    for (let c = 0; c < clusters && chosen < 0; c++) {
      let fits = true;
      for (let m = head[c]; m >= 0; m = next[m]) {
        work++;
        if (!(x * P[3 * m] + y * P[3 * m + 1] + z * P[3 * m + 2] > cosBeta)) {
          fits = false;
          break;
        }
      }
      if (fits) chosen = c;
    }
    next[i] = -1;
    if (chosen < 0) {
      chosen = clusters++;
      head[chosen] = i;
    } else {
      next[tail[chosen]] = i;
    }
    tail[chosen] = i;
    clusterOf[i] = chosen;
  }
  stats.work += work;
}

function clusterFanLeaderCos(f, cosBeta, stats) {
  const n = distinctDirections(f, stats);
  leaderClusters(f, n, cosBeta, stats);
  return renumberFan(f, n);
}

// Is every one of the n points a unit vector (as normals_kmeans.cpp, unitPoints)?
function unitPoints(P, n) {
  for (let i = 0; i < n; i++) {
    const x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2];
    if (!(Math.abs(x * x + y * y + z * z - 1.0) < 1e-9)) return false;
  }
  return true;
}

function clusterFanKMeansCos(f, cosBeta, maxIterations, stats) {
  const n = distinctDirections(f, stats);
  if (n > kMaxKMeansDirections) return clusterFanLeaderCos(f, cosBeta, stats);
  return kMeansFromDirections(f, n, cosBeta, maxIterations, 1, stats);
}

// clusterFanKMeansCos after its first step (pipeline/normals_directions.h,
// clusterFanKMeansFromDirections): the n directions are in f.points, f.pointWeights, f.pointOf,
// and the rounds before firstK were counted and failed.
function kMeansFromDirections(f, n, cosBeta, maxIterations, firstK, stats) {
  const labels = f.pointLabels;
  for (let q = 0; q < n; q++) labels[q] = 0;
  for (let k = firstK; k <= n; k++) {
    stats.kmeansRounds++;
    if (k > 1 && k === n && unitPoints(f.points, n)) {
      // Each direction its own cluster; the run's and the test's work counted without doing
      // them (pipeline/normals_kmeans.cpp explains why the outcome is known).
      stats.work += n * (k - 1) + (maxIterations >= 2 ? 2 : 1) * n * k + Math.floor((n * n) / 2);
      for (let i = 0; i < n; i++) labels[i] = i;
      break;
    }
    if (k > 1) kMeans(f, n, k, maxIterations, stats);  // k = 1: every label 0
    if (clustersNarrowerThan(f, n, cosBeta, stats)) break;
  }
  return renumberFan(f, n);
}

function clusterFanOnePassCos(f, cosBeta, stats) {
  const n = distinctDirections(f, stats);
  const clusterOf = f.pointLabels;
  if (n > kMaxCompleteLinkageDirections) {
    leaderClusters(f, n, cosBeta, stats);
  } else {
    if (!f.similarity || f.similarity.length < n * n) f.similarity = new Float64Array(Math.max(n * n, 64 * 64));
    const s = f.similarity, P = f.points, alive = f.alive;
    for (let i = 0; i < n; i++) {
      for (let j = i + 1; j < n; j++) {
        s[i * n + j] = s[j * n + i] = P[3 * i] * P[3 * j] + P[3 * i + 1] * P[3 * j + 1] + P[3 * i + 2] * P[3 * j + 2];
      }
    }
    stats.work += Math.floor((n * n) / 2);
    for (let q = 0; q < n; q++) alive[q] = 1;
    for (let i = 0; i < n; i++) clusterOf[i] = i;
    for (;;) {
      let best = -Infinity, bi = 0, bj = 0;
      for (let i = 0; i < n; i++) {
        if (!alive[i]) continue;
        for (let j = i + 1; j < n; j++) {
          if (alive[j] && s[i * n + j] > best) {
            best = s[i * n + j];
            bi = i;
            bj = j;
          }
        }
      }
      stats.work += Math.floor((n * n) / 2);
      if (!(best > cosBeta)) break;
      alive[bj] = 0;
      for (let k = 0; k < n; k++) {
        if (!alive[k] || k === bi) continue;
        const a = s[bi * n + k], b = s[bj * n + k];
        s[bi * n + k] = s[k * n + bi] = b < a ? b : a;
      }
      for (let i = 0; i < n; i++) if (clusterOf[i] === bj) clusterOf[i] = bi;
      stats.work += 2 * n;
    }
  }
  return renumberFan(f, n);
}

function findRoot(parent, i) {
  while (parent[i] !== i) i = parent[i] = parent[parent[i]];
  return i;
}

// Spokes (other corner, fan triangle) are sorted as one number, other * kMaxRegenerationValence +
// triangle (exact in a double: other < 2^32), which orders as the C++ pairs do.
function clusterFanCreaseCos(f, cosBeta, stats) {
  const n = f.count, N = f.normals, parent = f.parent, labels = f.labels;
  for (let i = 0; i < n; i++) parent[i] = i;
  const spokes = f.spokes.subarray(0, 2 * n);
  for (let i = 0; i < n; i++) {
    spokes[2 * i] = f.others[2 * i] * kMaxRegenerationValence + i;
    spokes[2 * i + 1] = f.others[2 * i + 1] * kMaxRegenerationValence + i;
  }
  spokes.sort();
  stats.work += spokes.length;
  const otherOf = (x) => Math.floor(spokes[x] / kMaxRegenerationValence);
  for (let a = 0; a < spokes.length;) {
    const o = otherOf(a);
    let b = a + 1;
    while (b < spokes.length && otherOf(b) === o) b++;
    stats.work += (b - a) * (b - a);
    for (let x = a; x < b; x++) {
      for (let y = x + 1; y < b; y++) {
        const i = spokes[x] % kMaxRegenerationValence, j = spokes[y] % kMaxRegenerationValence;
        if (i !== j && N[3 * i] * N[3 * j] + N[3 * i + 1] * N[3 * j + 1] + N[3 * i + 2] * N[3 * j + 2] > cosBeta) {
          const ri = findRoot(parent, i), rj = findRoot(parent, j);
          if (ri !== rj) parent[Math.max(ri, rj)] = Math.min(ri, rj);
        }
      }
    }
    a = b;
  }
  const renumber = f.renumber;
  for (let q = 0; q < n; q++) renumber[q] = -1;
  let count = 0;
  for (let i = 0; i < n; i++) {
    const r = findRoot(parent, i);
    if (renumber[r] < 0) renumber[r] = count++;
    labels[i] = renumber[r];
  }
  return count;
}

// Method codes of the stream: 0 kmeans, 1 onepass, 2 crease. Labels go to f.labels.
function clusterFanCos(method, f, cosBeta, maxIterations, stats) {
  if (method === 0) return clusterFanKMeansCos(f, cosBeta, maxIterations, stats);
  if (method === 2) return clusterFanCreaseCos(f, cosBeta, stats);
  return clusterFanOnePassCos(f, cosBeta, stats);
}

// Writes one normal per cluster to out at cluster `base` on; returns the heaviest cluster.
function fanClusterNormals(f, count, out, base) {
  const N = f.normals, W = f.weights, labels = f.labels, S = f.sums, weight = f.clusterWeight;
  for (let q = 0; q < 3 * count; q++) S[q] = 0;
  for (let q = 0; q < count; q++) weight[q] = 0;
  for (let i = 0; i < f.count; i++) {
    const s = 3 * labels[i], w = W[i];
    S[s] = S[s] + N[3 * i] * w;
    S[s + 1] = S[s + 1] + N[3 * i + 1] * w;
    S[s + 2] = S[s + 2] + N[3 * i + 2] * w;
    weight[labels[i]] += w;
  }
  let heaviest = 0;
  for (let c = 0; c < count; c++) {
    if (!writeNormalizedSum(out, base + c, S[3 * c], S[3 * c + 1], S[3 * c + 2])) {
      // Opposite normals cancelled: the heaviest member's own normal (zero for an empty cluster).
      let best = -1, member = -1;
      for (let i = 0; i < f.count; i++) {
        if (labels[i] === c && W[i] > best) {
          best = W[i];
          member = i;
        }
      }
      writeNormal(out, base + c, member < 0 ? null : N, 3 * member);
    }
    if (weight[c] > weight[heaviest]) heaviest = c;
  }
  return heaviest;
}

// Writes s / |s| as normal `at` of out and returns true, or returns false without writing when
// that is the zero vector (the C++ decoder's normalized() gives zero there too), so that the
// caller can fall back to a member's own normal.
function writeNormalizedSum(out, at, sx, sy, sz) {
  const l = Math.sqrt(sx * sx + sy * sy + sz * sz);
  let nx = 0, ny = 0, nz = 0;
  if (l > 0) {
    const inv = 1.0 / l;
    nx = sx * inv;
    ny = sy * inv;
    nz = sz * inv;
  }
  if (Math.sqrt(nx * nx + ny * ny + nz * nz) === 0) return false;
  out[3 * at] = nx;
  out[3 * at + 1] = ny;
  out[3 * at + 2] = nz;
  return true;
}

// Copies the normal at `from` of source to normal `at` of out; zero when source is null.
function writeNormal(out, at, source, from) {
  out[3 * at] = source ? source[from] : 0;
  out[3 * at + 1] = source ? source[from + 1] : 0;
  out[3 * at + 2] = source ? source[from + 2] : 0;
}

// How a fan starts (C++ startFan, formats/mesh_stream_codec_clustered_normals.cpp): its distinct
// directions (into f.points, f.pointWeights, f.pointOf) and k-means's k = 1 test without
// building the fan, with the operations and the work of the general path. Returns 0 (one
// cluster: its normal written at cluster `at`), 1 (the test failed, work counted: k-means goes
// on from k = 2) or 2 (nothing counted: the general clustering, for the one-pass method's second
// direction or more directions than k-means takes).
const kOneCluster = 0, kKMeansFromTwo = 1, kGeneral = 2;
function startFan(unit, cornerAngle, fanCorners, begin, end, kmeans, cosBeta, f, stats, out, at) {
  const P = f.points, W = f.pointWeights, pointOf = f.pointOf;
  let n = 0, work = 0;
  for (let i = begin; i < end; i++) {
    const corner = fanCorners[i], t = 3 * ((corner / 3) | 0), a = cornerAngle[corner], w = a > 1e-12 ? a : 1e-12;
    const x = unit[t], y = unit[t + 1], z = unit[t + 2];
    let j = 0;
    for (; j < n; j++) {
      work++;
      if (P[3 * j] * x + P[3 * j + 1] * y + P[3 * j + 2] * z > kSameDirectionCos) break;
    }
    pointOf[i - begin] = j;
    if (j < n) {
      W[j] += w;
      continue;
    }
    if (n > 0 && (!kmeans || n === kMaxKMeansDirections)) return kGeneral;
    P[3 * n] = x;
    P[3 * n + 1] = y;
    P[3 * n + 2] = z;
    W[n] = w;
    n++;
  }
  stats.work += work + Math.floor((n * n) / 2);
  if (kmeans) stats.kmeansRounds++;
  f.directions = n;
  for (let a = 0; a < n; a++) {
    const x = P[3 * a], y = P[3 * a + 1], z = P[3 * a + 2];
    for (let b = a + 1; b < n; b++) {
      if (!(x * P[3 * b] + y * P[3 * b + 1] + z * P[3 * b + 2] > cosBeta)) return kKMeansFromTwo;
    }
  }
  let sx = 0, sy = 0, sz = 0;
  for (let i = begin; i < end; i++) {
    const corner = fanCorners[i], t = 3 * ((corner / 3) | 0), a = cornerAngle[corner], w = a > 1e-12 ? a : 1e-12;
    sx = sx + unit[t] * w;
    sy = sy + unit[t + 1] * w;
    sz = sz + unit[t + 2] * w;
  }
  if (!writeNormalizedSum(out, at, sx, sy, sz)) {
    let best = -1, face = -1;
    for (let i = begin; i < end; i++) {
      const corner = fanCorners[i], t = 3 * ((corner / 3) | 0), a = cornerAngle[corner], w = a > 1e-12 ? a : 1e-12;
      if (w > best) {
        best = w;
        face = t;
      }
    }
    writeNormal(out, at, face < 0 ? null : unit, face);
  }
  return kOneCluster;
}

// Working arrays of regenerateClusteredNormals, kept between calls and grown when a stream needs
// more: a document has hundreds of small streams, and allocating (zero-filling) a dozen typed
// arrays for each was a tenth of the decode in garbage collection (session 7, node --cpu-prof).
// The decoder never runs two regenerations at once (no await inside), so one set serves all.
const regenScratch = {};
function scratchArray(name, Type, length) {
  let a = regenScratch[name];
  if (!a || a.length < length) a = regenScratch[name] = new Type(Math.max(length, 1024, a ? 2 * a.length : 0));
  return a;
}

export function regenerateClusteredNormals(positions, indices, params) {
  const vertexCount = positions.length / 3, triangleCount = indices.length / 3;
  const valence = scratchArray('valence', Uint32Array, vertexCount);
  valence.fill(0, 0, vertexCount);
  for (let c = 0; c < indices.length; c++) {
    if (++valence[indices[c]] > kMaxRegenerationValence) {
      throw new Error(`mesh stream: a position is used by more than ${kMaxRegenerationValence} corners, too many for regenerated normals`);
    }
  }
  const unit = scratchArray('unit', Float64Array, 3 * triangleCount);
  const cornerAngle = scratchArray('cornerAngle', Float64Array, indices.length);
  facesAndCornerAnglesInto(positions, indices, unit, cornerAngle);
  const degenerate = (t) => unit[t * 3] === 0 && unit[t * 3 + 1] === 0 && unit[t * 3 + 2] === 0;
  const start = scratchArray('start', Uint32Array, vertexCount + 1);
  start.fill(0, 0, vertexCount + 1);
  for (let t = 0; t < triangleCount; t++) {
    if (degenerate(t)) continue;
    for (let k = 0; k < 3; k++) start[indices[t * 3 + k] + 1]++;
  }
  for (let v = 0; v < vertexCount; v++) start[v + 1] += start[v];
  const fanCorners = scratchArray('fanCorners', Uint32Array, start[vertexCount]);
  const fill = scratchArray('fill', Uint32Array, vertexCount);
  fill.set(start.subarray(0, vertexCount));
  for (let t = 0; t < triangleCount; t++) {
    if (degenerate(t)) continue;
    for (let k = 0; k < 3; k++) fanCorners[fill[indices[t * 3 + k]]++] = t * 3 + k;
  }
  const workLimit = kClusterWorkBase + kClusterWorkPerCorner * indices.length;
  // At most one cluster per fan corner, plus the fallback (0, 0, 1).
  const clusterNormals = scratchArray('clusterNormals', Float64Array, 3 * (start[vertexCount] + 1));
  let clusterCount = 0;
  const cornerCluster = scratchArray('cornerCluster', Int32Array, indices.length);
  cornerCluster.fill(-1, 0, indices.length);
  const mainCluster = scratchArray('mainCluster', Int32Array, vertexCount);
  mainCluster.fill(-1, 0, vertexCount);
  const stats = { work: 0, kmeansRounds: 0 };
  const f = fanScratch || (fanScratch = makeFanScratch());
  const N = f.normals, W = f.weights, O = f.others, labels = f.labels;
  const crease = params.method === 2;
  for (let v = 0; v < vertexCount; v++) {
    const begin = start[v], end = start[v + 1];
    if (begin === end) continue;
    const fanStart = crease ? kGeneral : startFan(unit, cornerAngle, fanCorners, begin, end, params.method === 0,
                                                   params.cosBeta, f, stats, clusterNormals, clusterCount);
    if (fanStart === kOneCluster) {
      if (stats.work > workLimit) {
        throw new Error(`mesh stream: regenerating its normals would take more than ${workLimit} steps`);
      }
      mainCluster[v] = clusterCount;
      for (let i = begin; i < end; i++) cornerCluster[fanCorners[i]] = clusterCount;
      clusterCount++;
      continue;
    }
    f.count = end - begin;
    for (let i = begin; i < end; i++) {
      const corner = fanCorners[i], t = (corner / 3) | 0, k = corner - 3 * t, o = i - begin;
      N[3 * o] = unit[t * 3];
      N[3 * o + 1] = unit[t * 3 + 1];
      N[3 * o + 2] = unit[t * 3 + 2];
      const w = cornerAngle[corner];
      W[o] = w > 1e-12 ? w : 1e-12;
      if (crease) {  // only the crease method reads the other corners
        O[2 * o] = indices[t * 3 + ((k + 1) % 3)];
        O[2 * o + 1] = indices[t * 3 + ((k + 2) % 3)];
      }
    }
    const count = fanStart === kKMeansFromTwo
      ? kMeansFromDirections(f, f.directions, params.cosBeta, params.maxIterations, 2, stats)
      : clusterFanCos(params.method, f, params.cosBeta, params.maxIterations, stats);
    if (stats.work > workLimit) {
      throw new Error(`mesh stream: regenerating its normals would take more than ${workLimit} steps`);
    }
    const base = clusterCount;
    mainCluster[v] = base + fanClusterNormals(f, count, clusterNormals, base);
    clusterCount += count;
    for (let i = begin; i < end; i++) cornerCluster[fanCorners[i]] = base + labels[i - begin];
  }
  // Every cluster has a corner, so it makes one vertex; the fallback one per position using it.
  let vertices = clusterCount, fallback = -1;
  for (let c = 0; c < indices.length; c++) {
    if (cornerCluster[c] >= 0) continue;
    const v = indices[c];
    if (mainCluster[v] < 0) {
      if (fallback < 0) {
        fallback = clusterCount++;
        clusterNormals[3 * fallback] = 0;
        clusterNormals[3 * fallback + 1] = 0;
        clusterNormals[3 * fallback + 2] = 1;
      }
      mainCluster[v] = fallback;
      vertices++;
    }
    cornerCluster[c] = mainCluster[v];
  }
  // One output vertex per (position, cluster) in corner order. Every cluster but the fallback
  // belongs to one position, so its vertex is found by cluster; the fallback's by position.
  const clusterVertex = scratchArray('clusterVertex', Int32Array, clusterCount);
  clusterVertex.fill(-1, 0, clusterCount);
  let fallbackVertex = null;
  if (fallback >= 0) {
    fallbackVertex = scratchArray('fallbackVertex', Int32Array, vertexCount);
    fallbackVertex.fill(-1, 0, vertexCount);
  }
  const outIndices = new Uint32Array(indices.length);
  const outPositions = new Float32Array(3 * vertices), outNormals = new Float32Array(3 * vertices);
  const P = positions;
  let n = 0;
  for (let c = 0; c < indices.length; c++) {
    const v = indices[c], cluster = cornerCluster[c];
    const slot = cluster === fallback ? fallbackVertex : clusterVertex, key = cluster === fallback ? v : cluster;
    let id = slot[key];
    if (id < 0) {
      id = slot[key] = n++;
      outPositions[3 * id] = P[v * 3];
      outPositions[3 * id + 1] = P[v * 3 + 1];
      outPositions[3 * id + 2] = P[v * 3 + 2];
      outNormals[3 * id] = clusterNormals[3 * cluster];
      outNormals[3 * id + 1] = clusterNormals[3 * cluster + 1];
      outNormals[3 * id + 2] = clusterNormals[3 * cluster + 2];
    }
    outIndices[c] = id;
  }
  return { vertexCount: n, positions: outPositions, normals: outNormals, indices: outIndices };
}

// The clustered-normals parameters after the crease cosine's place: method u8, iterations u8,
// cos beta f64 (formats/mesh_stream_codec.cpp readClusteredParams).
// Version 6: codes 3 and 4 are the presets of readClusteredParams in formats/mesh_stream_codec.cpp
// (k-means, 32 iterations, cos 60 degrees; one-pass, 32, cos 0.1 degrees), the cosines as bits.
const kClusteredPresets = new Map([[3, [0, 32, 0x3fe00000, 0x00000001]], [4, [1, 32, 0x3feffffc, 0xce4c8e64]]]);
function readClusteredParams(r, presets = false) {
  const method = r.u8('truncated header');
  if (presets && kClusteredPresets.has(method)) {
    const [m, maxIterations, high, low] = kClusteredPresets.get(method);
    const view = new DataView(new ArrayBuffer(8));
    view.setUint32(0, high);
    view.setUint32(4, low);
    return { method: m, maxIterations, cosBeta: view.getFloat64(0) };
  }
  const maxIterations = r.u8('truncated header'), cosBeta = r.f64('truncated header');
  if (method > 2) r.fail('unknown normal regeneration method');
  if (maxIterations > kMaxStreamKMeansIterations) r.fail('more than 64 k-means iterations');
  if (!(cosBeta >= -1.0 && cosBeta <= 1.0)) r.fail('cos beta outside [-1, 1]');
  return { method, maxIterations, cosBeta };
}

const kMaxV2Vertices = 1 << 26;

function unzigzagWrap(code, previous, bits) {
  if (bits === 0) return 0;
  const mask = (1 << bits) - 1;  // bits <= 24
  const s = code & 1 ? -((code + 1) / 2) : code / 2;
  return (previous + s) & mask;
}

// ---- stream version 3 (formats/mesh_stream_codec_connectivity.cpp) ----

const kSymbolC = 0, kSymbolR = 1, kSymbolL = 2, kSymbolE = 3, kSymbolS = 4, kSymbolM = 5, kSymbolD = 6, kSymbolN = 7;
const kSymbolNCopy = 8, kSymbolCCopy = 9;
const kConnectivityWorkPerSymbol = 64, kConnectivityWorkSlack = 1 << 20;
const kDummyVertex = -1;

// Unsigned LEB128 of at most 5 bytes and a value below 2^32.
function varint32(bytes, state, message) {
  let v = 0, scale = 1;
  for (let i = 0; i < 5; i++) {
    if (state.pos >= bytes.length) break;
    const b = bytes[state.pos++];
    v += (b & 0x7f) * scale;
    if (!(b & 0x80)) {
      if (v > 0xffffffff) break;
      return v;
    }
    scale *= 128;
  }
  throw new Error(`mesh stream: ${message}`);
}
const unzigzag = (c) => (c % 2 ? -((c + 1) / 2) : c / 2);

// Returns {indices, kind, pa, pb, pc}: triangles and per-vertex position predictors.
// indexCount -1 (version 6): as many indices as the connectivity makes.
export function decodeConnectivity(symbols, operands, extras, extraTriangles, vertexCount, indexCount) {
  const fail = (m) => {
    throw new Error(`mesh stream: ${m}`);
  };
  const symbolCount = symbols.length;
  const knownIndexCount = indexCount >= 0;
  if (!knownIndexCount) indexCount = Math.min(0xfffffffc, 3 * (symbolCount + extraTriangles));
  if (extraTriangles * 3 > extras.length) fail('extra triangle count past the end');
  if (indexCount > 3 * symbolCount + 3 * extraTriangles) fail('index count exceeds what the connectivity can make');
  if (vertexCount > 3 * symbolCount + extras.length) fail('vertex count exceeds what the connectivity can make');
  const indices = new Uint32Array(indexCount);
  let ni = 0;
  const kind = new Uint8Array(vertexCount), pa = new Uint32Array(vertexCount), pb = new Uint32Array(vertexCount), pc = new Uint32Array(vertexCount);
  const maxNodes = 3 * symbolCount;
  const nv = new Int32Array(maxNodes), nnext = new Int32Array(maxNodes), nprev = new Int32Array(maxNodes), nfar = new Int32Array(maxNodes);
  let nodes = 0;
  const stack = [];
  let active = false, gate = 0, length = 0, made = 0;
  let budget = kConnectivityWorkPerSymbol * symbolCount + kConnectivityWorkSlack;
  const ops = { pos: 0 };
  const newVertex = (k, a, b, c) => {
    if (made >= vertexCount) fail('connectivity makes more vertices than the header says');
    kind[made] = k;
    pa[made] = a;
    pb[made] = b;
    pc[made] = c;
    return made++;
  };
  const newLast = () => (made > 0 ? newVertex(1, made - 1, 0, 0) : newVertex(0, 0, 0, 0));
  // An existing vertex d ids back (1 <= d <= made).
  const copyOf = () => {
    let d;
    try {
      d = varint32(operands, ops, 'vertex copy out of range or truncated');
    } catch (e) {
      d = 0;
    }
    if (d < 1 || d > made) fail('vertex copy out of range or truncated');
    return made - d;
  };
  const emit = (a, b, c) => {
    if (a < 0 || b < 0 || c < 0) return;  // a triangle of a filled border: not output
    if (ni + 3 > indexCount) fail('connectivity makes more indices than the header says');
    indices[ni++] = a;
    indices[ni++] = b;
    indices[ni++] = c;
  };
  const newNode = (v, far) => {
    nv[nodes] = v;
    nfar[nodes] = far;
    return nodes++;
  };
  for (let i = 0; i < symbolCount; i++) {
    const sym = symbols[i];
    if (sym === kSymbolN || sym === kSymbolNCopy) {
      if (active) fail('new component inside a loop');
      const mask = sym === kSymbolNCopy ? varint32(operands, ops, 'truncated connectivity operands') : 0;
      if (sym === kSymbolNCopy && (mask < 1 || mask > 7)) fail('bad copy mask');
      const x0 = mask & 1 ? copyOf() : newLast();
      const x1 = mask & 2 ? copyOf() : newLast();
      const x2 = mask & 4 ? copyOf() : newLast();
      emit(x0, x1, x2);
      const n0 = newNode(x0, x2), n1 = newNode(x1, x0), n2 = newNode(x2, x1);
      nnext[n0] = n1, nnext[n1] = n2, nnext[n2] = n0;
      nprev[n0] = n2, nprev[n1] = n0, nprev[n2] = n1;
      gate = n0;
      length = 3;
      active = true;
      continue;
    }
    if (!active) fail('connectivity symbol outside a loop');
    const A = gate, B = nnext[A];
    const a = nv[A], b = nv[B];
    if (sym === kSymbolC || sym === kSymbolD || sym === kSymbolCCopy) {
      let x = kDummyVertex;
      if (sym === kSymbolCCopy) {
        x = copyOf();
      } else if (sym === kSymbolC) {
        const f = nfar[A];
        if (a >= 0 && b >= 0 && f >= 0) x = newVertex(2, a, b, f);
        else if (a >= 0) x = newVertex(1, a, 0, 0);
        else if (b >= 0) x = newVertex(1, b, 0, 0);
        else x = newLast();
      }
      emit(b, a, x);
      const X = newNode(x, a);
      nnext[A] = X, nprev[X] = A, nnext[X] = B, nprev[B] = X;
      nfar[A] = b;
      gate = X;
      length++;
    } else if (sym === kSymbolL) {
      if (length < 4) fail('L on a loop of three');
      const P = nprev[A];
      emit(b, a, nv[P]);
      nnext[P] = B, nprev[B] = P;
      nfar[P] = a;
      gate = P;
      length--;
    } else if (sym === kSymbolR) {
      if (length < 4) fail('R on a loop of three');
      const N = nnext[B];
      emit(b, a, nv[N]);
      nnext[A] = N, nprev[N] = A;
      nfar[A] = b;
      length--;
    } else if (sym === kSymbolE) {
      if (length !== 3) fail('E on a loop longer than three');
      emit(b, a, nv[nprev[A]]);
      if (stack.length === 0) active = false;
      else [gate, length] = stack.pop();
    } else if (sym === kSymbolS || sym === kSymbolM) {
      let occ, pos = 0, erase = 0, merged = 0;
      if (sym === kSymbolS) {
        const off = unzigzag(varint32(operands, ops, 'truncated connectivity operands'));
        const k = Math.abs(off);
        if (k < 2 || k + 3 > length) fail('split offset outside the loop');
        if (k > budget) fail('connectivity offsets exceed the work bound');
        budget -= k;
        occ = off > 0 ? B : A;
        if (off > 0) for (let s = 0; s < k; s++) occ = nnext[occ];
        else for (let s = 0; s < k; s++) occ = nprev[occ];
        pos = off > 0 ? k : length - 1 - k;
      } else {
        const depth = varint32(operands, ops, 'truncated connectivity operands');
        const off = unzigzag(varint32(operands, ops, 'truncated connectivity operands'));
        if (depth >= stack.length) fail('merge with a loop not on the stack');
        erase = stack.length - 1 - depth;
        const k = Math.abs(off);
        if (k >= stack[erase][1]) fail('merge offset outside the loop');
        if (k > budget) fail('connectivity offsets exceed the work bound');
        budget -= k;
        occ = stack[erase][0];
        if (off >= 0) for (let s = 0; s < k; s++) occ = nnext[occ];
        else for (let s = 0; s < k; s++) occ = nprev[occ];
        merged = stack[erase][1];
      }
      const x = nv[occ];
      emit(b, a, x);
      const Y = nprev[occ];
      const X = newNode(x, a);
      nnext[A] = occ, nprev[occ] = A;
      nfar[A] = b;
      nnext[Y] = X, nprev[X] = Y, nnext[X] = B, nprev[B] = X;
      gate = X;
      if (sym === kSymbolS) {
        stack.push([A, length - pos]);
        length = pos + 1;
      } else {
        stack.splice(erase, 1);
        length = length + merged + 1;
      }
    } else {
      fail(`unknown connectivity symbol ${sym}`);
    }
  }
  if (active) fail('connectivity ends inside a loop');
  if (ops.pos !== operands.length) fail('trailing connectivity operands');
  const ex = { pos: 0 };
  for (let t = 0; t < extraTriangles; t++) {
    for (let k = 0; k < 3; k++) {
      const d = varint32(extras, ex, 'truncated extra triangles');
      if (d > made) fail('extra triangle index out of range');
      const idx = d === 0 ? newLast() : made - d;
      if (ni + 1 > indexCount) fail('connectivity makes more indices than the header says');
      indices[ni++] = idx;
    }
  }
  if (ex.pos !== extras.length) fail('trailing bytes after the extra triangles');
  if (made !== vertexCount) fail('connectivity makes fewer vertices than the header says');
  if (knownIndexCount && ni !== indexCount) fail('connectivity makes fewer indices than the header says');
  return { indices: knownIndexCount ? indices : indices.slice(0, ni), kind, pa, pb, pc };
}

// Flag 7 (formats/mesh_stream_codec.cpp, predictAxisMode): the prediction of a parallelogram
// vertex (kind 2) on an axis in mode m (4 bits): where a, b and c differ, m & 3 picks a + b - c
// (clamped to the axis range), a, b or c; where a == b != c, m >> 2 picks a + b - c, a or c.
function parallelogramPrediction(qx, a, b, c, top, mode) {
  if (mode !== 0) {
    const qa = qx[a], qb = qx[b], qc = qx[c];
    if (qa !== qb && qb !== qc && qa !== qc) {
      const g = mode & 3;
      if (g === 1) return qa;
      if (g === 2) return qb;
      if (g === 3) return qc;
    } else if (qa === qb && qb !== qc) {
      const e = mode >> 2;
      if (e === 1) return qa;
      if (e === 2) return qc;
    }
  }
  return Math.max(0, Math.min(top, qx[a] + qx[b] - qx[c]));
}

// Stream versions 3 and 4: undoes the prediction in traversal order (kind 1: the previous vertex,
// kind 2: the parallelogram a + b - c, clamped to the axis range, or the axis's flag-7 mode), in
// place in q, and dequantizes.
function predictedPositions(q, dc, vertexCount, bits, lo, step, modes = 0) {
  const { kind, pa, pb, pc } = dc;
  const positions = new Float32Array(vertexCount * 3);
  for (let x = 0; x < 3; x++) {
    const qx = q[x], bx = bits[x], top = bx ? (1 << bx) - 1 : 0, lx = lo[x], sx = step[x];
    const mode = (modes >> (4 * x)) & 15;
    for (let v = 0; v < vertexCount; v++) {
      const k = kind[v];
      let pred = 0;
      if (k === 1) pred = qx[pa[v]];
      else if (k === 2) pred = parallelogramPrediction(qx, pa[v], pb[v], pc[v], top, mode);
      const value = unzigzagWrap(qx[v], pred, bx);
      qx[v] = value;
      positions[v * 3 + x] = lx + value * sx;
    }
  }
  return positions;
}

// Flag 6 (formats/mesh_stream_codec_positions.cpp): per vertex the vertex whose position it
// copies, or -1. `count` pairs of varints (gap since the previous copy, zigzag(source - (previous
// source + 1))) must use up the bytes exactly.
function readPositionCopies(bytes, count, vertexCount) {
  if (count > vertexCount) throw new Error('mesh stream: more position copies than vertices');
  if (count * 2 > bytes.length) throw new Error('mesh stream: position copies past the end');
  const source = new Int32Array(vertexCount).fill(-1);
  const state = { pos: 0 };
  let v = 0, expected = 0;
  for (let i = 0; i < count; i++) {
    const gap = varint32(bytes, state, 'truncated or overlong position copy');
    const code = varint32(bytes, state, 'truncated or overlong position copy');
    v += gap;
    if (v >= vertexCount) throw new Error('mesh stream: position copy past the last vertex');
    const from = expected + unzigzag(code);
    if (from < 0 || from >= v) throw new Error('mesh stream: position copy of a vertex not yet decoded');
    source[v] = from;
    expected = from + 1;
    v++;
  }
  if (state.pos !== bytes.length) throw new Error('mesh stream: trailing bytes after the position copies');
  return source;
}

// Positions of a stream with copies: the planes hold the residuals of the vertices that are not
// copies; a copy takes its source's decoded codes.
function copiedPositions(r, copied, copyCount, dc, vertexCount, bits, lo, step, modes) {
  const sent = readPositionPlanes(r, vertexCount - copyCount, bits);
  const { kind, pa, pb, pc } = dc;
  const positions = new Float32Array(vertexCount * 3);
  for (let x = 0; x < 3; x++) {
    const sx = sent[x], qx = new Uint32Array(vertexCount), bx = bits[x], top = bx ? (1 << bx) - 1 : 0;
    const lx = lo[x], stx = step[x], mode = (modes >> (4 * x)) & 15;
    let j = 0;
    for (let v = 0; v < vertexCount; v++) {
      let value;
      if (copied[v] >= 0) {
        value = qx[copied[v]];
      } else {
        const k = kind[v];
        let pred = 0;
        if (k === 1) pred = qx[pa[v]];
        else if (k === 2) pred = parallelogramPrediction(qx, pa[v], pb[v], pc[v], top, mode);
        value = unzigzagWrap(sx[j++], pred, bx);
      }
      qx[v] = value;
      positions[v * 3 + x] = lx + value * stx;
    }
  }
  return positions;
}

function decodeMeshStreamV3(r, flags, codec, vertexCount, indexCount, bits, lo, step, regenerate, creaseCos, predictedNormals, clusteredParams, v5 = false) {
  // Version 5: the counts are varints (each below 2^32), the predictor modes a varint.
  const count = () => (v5 ? readCount(r, 'truncated connectivity header') : r.u32('truncated connectivity header'));
  const symbolCount = count(), operandBytes = count();
  const extraTriangles = count(), extraBytes = count();
  const copies = (flags & 64) !== 0;
  const copyCount = copies ? count() : 0;
  const copyBytes = copies ? count() : 0;
  let modes = 0;
  if (flags & 128 && v5) {
    modes = r.varint('truncated connectivity header');
    if (modes > 0xffff) r.fail('reserved position predictor mode bits set');
  } else if (flags & 128) {
    modes = r.u8('truncated connectivity header');
    modes |= r.u8('truncated connectivity header') << 8;
  }
  if (modes & 0xf000 || [0, 1, 2].some((x) => ((modes >> (4 * x + 2)) & 3) === 3)) {
    r.fail('reserved position predictor mode bits set');
  }
  if (copies && (copyCount === 0 || copyCount > vertexCount)) r.fail('position copy count outside 1..vertices');
  const connectivity = symbolCount + operandBytes + extraBytes + copyBytes;
  if (connectivity > r.remaining()) r.fail('connectivity past the end');
  const hasNormals = (flags & 1) !== 0, hasUvs = (flags & 2) !== 0, hasColors = (flags & 4) !== 0;
  const positionPlanes = bits.reduce((s, b) => s + ((b + 7) >> 3), 0);
  let planes = positionPlanes;
  if (hasNormals) planes += 2 * ((normalCodecBits(codec) + 7) >> 3);
  if (hasUvs) planes += 8;
  if (hasColors) planes += 16;
  if (vertexCount * planes - copyCount * positionPlanes !== r.remaining() - connectivity) {
    r.fail(`${vertexCount} vertices do not fit in the stream`);
  }
  if (vertexCount > kMaxV2Vertices) r.fail('more than 2^26 vertices');
  const symbols = r.take(symbolCount), operands = r.take(operandBytes), extras = r.take(extraBytes);
  const copyData = r.take(copyBytes);
  const dc = decodeConnectivity(symbols, operands, extras, extraTriangles, vertexCount, indexCount);
  let positions;
  if (copies) {
    const copied = readPositionCopies(copyData, copyCount, vertexCount);
    positions = copiedPositions(r, copied, copyCount, dc, vertexCount, bits, lo, step, modes);
  } else {
    positions = predictedPositions(readPositionPlanes(r, vertexCount, bits), dc, vertexCount, bits, lo, step, modes);
  }
  if (regenerate) return regenerateStreamNormals(positions, dc.indices, creaseCos);
  if (clusteredParams) return regenerateClusteredNormals(positions, dc.indices, clusteredParams);
  const out = { vertexCount, positions, indices: dc.indices };
  readVertexAttributes(r, vertexCount, hasNormals ? codec : -1, hasUvs, hasColors, out, predictedNormals);
  if (r.remaining() !== 0) r.fail('trailing bytes after the vertices');
  return out;
}

// ---- stream version 4: version 3's contents, range-coded (formats/mesh_stream_codec.cpp) ----

const kV4CountSlack = 4096, kV4CountPerByte = 64;

function decodeMeshStreamV4(r) {
  const flags = r.u8('truncated header'), codec = r.u8('truncated header');
  const vertexCount = r.varint('truncated header'), indexCount = r.varint('truncated header');
  const bits = [r.u8('truncated header'), r.u8('truncated header'), r.u8('truncated header')];
  const lo = [r.f32('truncated header'), r.f32('truncated header'), r.f32('truncated header')];
  const step = bits.map((b) => (b ? r.f32('truncated header') : 0));
  const regenerate = (flags & 8) !== 0;
  const creaseCos = regenerate ? r.f32('truncated header') : 0;
  const clusteredParams = flags & 32 ? readClusteredParams(r) : null;
  const symbolCount = r.varint('truncated header'), operandBytes = r.varint('truncated header');
  const extraTriangles = r.varint('truncated header'), extraBytes = r.varint('truncated header');
  const payloadBytes = r.varint('truncated header');
  if (flags & ~63) r.fail('unknown flags');
  if (flags & 32 && flags & 31) r.fail('clustered normals with other attributes');
  const hasNormals = (flags & 1) !== 0, hasUvs = (flags & 2) !== 0, hasColors = (flags & 4) !== 0;
  const predictedNormals = (flags & 16) !== 0;
  if (predictedNormals && (!hasNormals || codec === 0)) r.fail('predicted normals need octahedral normals');
  if (regenerate && flags & 7) r.fail('regenerated normals with other attributes');
  if (codec > 2) r.fail('unknown normal codec');
  if (bits.some((b) => b > kMaxPositionBits)) r.fail('position bits above 24');
  if (!Number.isFinite(creaseCos)) r.fail('crease cosine is not finite');
  if (payloadBytes !== r.remaining()) r.fail('payload length does not match the stream');
  const limit = kV4CountSlack + kV4CountPerByte * payloadBytes;
  if (vertexCount > limit || symbolCount > limit || operandBytes > limit || extraBytes > limit ||
      indexCount > 0xffffffff || extraTriangles > 0xffffffff) {
    r.fail('counts exceed what the payload can code');
  }
  if (vertexCount > kMaxV2Vertices) r.fail('more than 2^26 vertices');
  if (symbolCount > 4 * kMaxV2Vertices || operandBytes > 4 * kMaxV2Vertices || extraBytes > 4 * kMaxV2Vertices) {
    r.fail('more than 2^28 symbols or operand bytes');
  }
  if (indexCount % 3) r.fail('index count is not a multiple of 3');

  const rc = new RangeDecoder(r.take(payloadBytes), V4.size);
  const symbols = new Uint8Array(symbolCount), operands = new Uint8Array(operandBytes), extras = new Uint8Array(extraBytes);
  let previous = 10;
  for (let i = 0; i < symbolCount; i++) {
    const s = rc.tree(V4.symbols + previous * 16, 4);
    if (s > kSymbolCCopy) r.fail('unknown connectivity symbol');
    symbols[i] = s;
    previous = s;
  }
  for (let i = 0; i < operandBytes; i++) operands[i] = rc.tree(V4.operands, 8);
  for (let i = 0; i < extraBytes; i++) extras[i] = rc.tree(V4.extras, 8);
  const dc = decodeConnectivity(symbols, operands, extras, extraTriangles, vertexCount, indexCount);
  const { kind } = dc;
  const q = [new Uint32Array(vertexCount), new Uint32Array(vertexCount), new Uint32Array(vertexCount)];
  let prevLargest = 0;
  for (let v = 0; v < vertexCount; v++) {
    const group = V4.positions + (kind[v] === 2 ? 0 : 5) * 64;
    let largest = 0, context = lengthClass(prevLargest);
    for (let a = 0; a < 3; a++) {
      if (!bits[a]) continue;
      const value = rc.number(group + context * 64, bits[a]);
      if (value < 0) r.fail('position residual wider than its axis');
      q[a][v] = value;
      const n = bitLength(value);
      if (n > largest) largest = n;
      context = lengthClass(largest);
    }
    prevLargest = largest;
  }
  const positions = predictedPositions(q, dc, vertexCount, bits, lo, step);
  const finished = () => rc.allConsumed();
  if (regenerate) {
    if (!finished()) r.fail('payload length does not match its contents');
    return regenerateStreamNormals(positions, dc.indices, creaseCos);
  }
  if (clusteredParams) {
    if (!finished()) r.fail('payload length does not match its contents');
    return regenerateClusteredNormals(positions, dc.indices, clusteredParams);
  }
  const out = { vertexCount, positions, indices: dc.indices };
  if (hasNormals) {
    const nb = normalCodecBits(codec);
    const us = new Uint32Array(vertexCount), vs = new Uint32Array(vertexCount);
    let prevU = 0;
    for (let v = 0; v < vertexCount; v++) {
      const u = rc.number(V4.normals + lengthClass(prevU) * 64, nb);
      if (u < 0) r.fail('normal residual wider than its codec');
      const nu = bitLength(u);
      const w = rc.number(V4.normals + (5 + lengthClass(nu)) * 64, nb);
      if (w < 0) r.fail('normal residual wider than its codec');
      us[v] = u;
      vs[v] = w;
      prevU = nu;
    }
      if (predictedNormals) {
      const pred = predictNormalCodes(positions, dc.indices, nb);
      for (let v = 0; v < vertexCount; v++) {
        us[v] = unzigzagWrap(us[v], pred.u[v], nb);
        vs[v] = unzigzagWrap(vs[v], pred.v[v], nb);
      }
    } else {
      let pu = 0, pv = 0;
      for (let v = 0; v < vertexCount; v++) {
        pu = us[v] = unzigzagWrap(us[v], pu, nb);
        pv = vs[v] = unzigzagWrap(vs[v], pv, nb);
      }
    }
    out.normals = normalsFromCodes(codec, us, vs, vertexCount);
  }
  for (const [present, stride, name] of [[hasUvs, 2, 'uvs'], [hasColors, 4, 'colors']]) {
    if (!present) continue;
    const words = new Uint32Array(vertexCount * stride);
    for (let k = 0; k < stride; k++) {
      for (let p = 0; p < 4; p++) {
        for (let v = 0; v < vertexCount; v++) words[v * stride + k] |= rc.tree(V4.floats + p * 256, 8) << (8 * p);
      }
        }
    out[name] = new Float32Array(words.buffer);
  }
  if (!finished()) r.fail('payload length does not match its contents');
  return out;
}

// ---- stream version 5: version 3 with a compact header (formats/mesh_stream_codec_decimal.cpp) ----
const kPow10 = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15];
const kMaxGridVarint = 2 ** 53 - 1;

// A count of version 5: a varint below 2^32.
function readCount(r, message) {
  const n = r.varint(message);
  if (n > 0xffffffff) r.fail('count above 2^32');
  return n;
}

// The decimal grid of version 5: per axis zigzag(k) * 16 + d for the lower bound k / 10^d; with
// bits, the extent k * 16 + d and (2^bits - 1) - intervals. Fills lo and step (doubles).
// Version 6: a centred axis has no lower bound; it is minus half the extent.
function readDecimalAxes(r, bits, lo, step, centered = [false, false, false]) {
  for (let a = 0; a < 3; a++) {
    if (!centered[a]) {
      const loCode = r.varint('truncated position grid');
      if (loCode > kMaxGridVarint) r.fail('position grid value above 2^53');
      const z = Math.floor(loCode / 16);
      lo[a] = (z % 2 ? -(z + 1) / 2 : z / 2) / kPow10[loCode % 16];
    }
    step[a] = 0;
    if (bits[a]) {
      const extentCode = r.varint('truncated position grid'), gap = r.varint('truncated position grid');
      if (extentCode > kMaxGridVarint) r.fail('position grid value above 2^53');
      const top = 2 ** bits[a] - 1;
      if (gap >= top) r.fail('position grid with no interval');
      const extent = Math.floor(extentCode / 16) / kPow10[extentCode % 16];
      if (centered[a]) lo[a] = -(extent * 0.5);
      step[a] = extent / (top - gap);
    }
  }
}

// The parts of the version 5 or 6 stream whose header starts at bytes[offset] as the header
// states them (formats/mesh_stream_codec.cpp meshStreamParts): [header, symbols, operands, extra
// bytes, copy bytes, vertex data] lengths, for part-major blocks (formats/mesh_block_layout.h).
export function meshStreamParts(bytes, offset) {
  const r = new Reader(bytes.subarray(offset), 'mesh stream');
  const magic = r.take(4, 'bad magic (not MPKM)');
  if (String.fromCharCode(...magic) !== 'MPKM') r.fail('bad magic (not MPKM)');
  const version = r.u8('truncated header');
  if (version !== 5 && version !== 6) r.fail(`version ${version} in a block without stream lengths`);
  const flags = r.u8('truncated header'), codec = r.u8('truncated header');
  const vertexCount = r.varint('truncated header');
  if (version === 5) r.varint('truncated header');
  if (codec > 2) r.fail('unknown normal codec');
  if (vertexCount > kMaxV2Vertices) r.fail('more than 2^26 vertices');
  const bitBytes = [r.u8('truncated header'), r.u8('truncated header'), r.u8('truncated header')];
  const v6 = version === 6;
  const bits = v6 ? bitBytes.map((b) => b & 0x1f) : bitBytes;
  if (bits.some((b) => b > kMaxPositionBits)) r.fail('position bits above 24');
  if (v6 && bitBytes.some((b) => b & 0x60)) r.fail('reserved position bits set');
  const centered = bitBytes.map((b) => v6 && (b & 0x80) !== 0);
  if (centered.some((c, a) => c && !bits[a])) r.fail('centred axis without bits');
  readDecimalAxes(r, bits, [0, 0, 0], [0, 0, 0], centered);
  if (flags & 8) r.f32('truncated header');
  if (flags & 32) readClusteredParams(r, v6);
  const m = 'truncated connectivity header';
  const counts = [0, 0, 0, 0, 0, 0];  // S, O, X, B, K, C
  for (let k = 0; k < (flags & 64 ? 6 : 4); k++) counts[k] = r.varint(m);
  if (flags & 128) r.varint(m);
  if (counts.some((n) => n > 0xffffffff)) r.fail('count above 2^32');
  if (counts[4] > vertexCount) r.fail('position copy count outside 1..vertices');
  const positionPlanes = bits.reduce((s, b) => s + ((b + 7) >> 3), 0);
  let otherPlanes = 0;
  if (flags & 1) otherPlanes += 2 * ((normalCodecBits(codec) + 7) >> 3);
  if (flags & 2) otherPlanes += 8;
  if (flags & 4) otherPlanes += 16;
  return [r.pos, counts[0], counts[1], counts[3], counts[5], (vertexCount - counts[4]) * positionPlanes + vertexCount * otherPlanes];
}

// A part-major block of `count` streams (every header, then every stream's symbols, operands,
// extra bytes and copy bytes, then each one's vertex data) put back together: {streams, locations}
// with the streams back to back and [offset, length] of each (formats/mesh_block_layout.cpp).
export function streamsOfPartMajorBlock(bytes, count) {
  const size = bytes.length;
  if (count > size) throw new Error('mesh block: more streams than bytes');
  const parts = [];
  const region = [0, 0, 0, 0, 0, 0];
  for (let s = 0; s < count; s++) {
    let p;
    try {
      p = meshStreamParts(bytes, region[0]);
    } catch (e) {
      throw new Error(`${e.message} (stream ${s} of its block)`);
    }
    parts.push(p);
    for (let k = 0; k < 6; k++) {
      region[k] += p[k];
      if (region[k] > size) throw new Error("mesh block: the streams' parts do not fill their block");
    }
  }
  if (region.reduce((a, b) => a + b, 0) !== size) throw new Error("mesh block: the streams' parts do not fill their block");
  const cursor = [0];
  for (let k = 1; k < 6; k++) cursor.push(cursor[k - 1] + region[k - 1]);
  const streams = new Uint8Array(size), locations = [];
  let at = 0;
  for (const p of parts) {
    const start = at;
    for (let k = 0; k < 6; k++) {
      streams.set(bytes.subarray(cursor[k], cursor[k] + p[k]), at);
      cursor[k] += p[k];
      at += p[k];
    }
    locations.push([start, at - start]);
  }
  return { streams, locations };
}

// Decodes one stream: {vertexCount, positions, normals?, uvs?, colors?, indices} as typed arrays.
export function decodeMeshStream(bytes) {
  const r = new Reader(bytes, 'mesh stream');
  const magic = r.take(4, 'bad magic (not MPKM)');
  if (String.fromCharCode(...magic) !== 'MPKM') r.fail('bad magic (not MPKM)');
  const version = r.u8();
  if (version === 1) return decodeMeshStreamV1(r);
  if (version === 4) return decodeMeshStreamV4(r);
  if (version !== 2 && version !== 3 && version !== 5 && version !== 6) r.fail(`unsupported version ${version}`);
  // Version 6: version 5 without the index count (-1: the connectivity's), centred axes, presets.
  const v6 = version === 6;
  const v5 = version === 5 || v6;
  const flags = r.u8(), codec = r.u8();
  if (!v5) r.u8();
  const vertexCount = v5 ? readCount(r, 'truncated header') : r.u32('truncated header');
  const indexCount = v6 ? -1 : v5 ? readCount(r, 'truncated header') : r.u32('truncated header');
  if (flags & ~(version !== 2 ? 63 | 64 | 128 : 47)) r.fail('unknown flags');
  if (flags & 32 && flags & 31) r.fail('clustered normals with other attributes');
  const predictedNormals = (flags & 16) !== 0;
  if (predictedNormals && (!(flags & 1) || codec === 0)) r.fail('predicted normals need octahedral normals');
  const regenerate = (flags & 8) !== 0;
  if (regenerate && flags & 7) r.fail('regenerated normals with other attributes');
  if (codec > 2) r.fail('unknown normal codec');
  if (!v6 && indexCount % 3) r.fail('index count is not a multiple of 3');
  const bitBytes = [r.u8('truncated header'), r.u8('truncated header'), r.u8('truncated header')];
  const bits = v6 ? bitBytes.map((b) => b & 0x1f) : bitBytes;
  const centered = bitBytes.map((b) => v6 && (b & 0x80) !== 0);
  if (bits.some((b) => b > kMaxPositionBits)) r.fail('position bits above 24');
  if (v6 && bitBytes.some((b) => b & 0x60)) r.fail('reserved position bits set');
  if (centered.some((c, a) => c && !bits[a])) r.fail('centred axis without bits');
  const lo = [0, 0, 0], step = [0, 0, 0];
  if (v5) {
    readDecimalAxes(r, bits, lo, step, centered);
  } else {
    r.u8('truncated header');
    for (let a = 0; a < 3; a++) lo[a] = r.f32('truncated header');
    for (let a = 0; a < 3; a++) step[a] = r.f32('truncated header');
  }
  const creaseCos = regenerate ? r.f32('truncated header') : 0;
  if (!Number.isFinite(creaseCos)) r.fail('crease cosine is not finite');
  const clusteredParams = flags & 32 ? readClusteredParams(r, v6) : null;
  if (version !== 2) {
    return decodeMeshStreamV3(r, flags, codec, vertexCount, indexCount, bits, lo, step, regenerate, creaseCos, predictedNormals,
                              clusteredParams, v5);
  }
  const indexBytes = r.u32('index block past the end');
  if (indexBytes > r.remaining()) r.fail('index block past the end');
  if (indexCount > indexBytes) r.fail('index count past the end');
  const hasNormals = (flags & 1) !== 0, hasUvs = (flags & 2) !== 0, hasColors = (flags & 4) !== 0;
  let planes = bits.reduce((s, b) => s + ((b + 7) >> 3), 0);
  if (hasNormals) planes += 2 * ((normalCodecBits(codec) + 7) >> 3);
  if (hasUvs) planes += 8;
  if (hasColors) planes += 16;
  if (vertexCount * planes !== r.remaining() - indexBytes) r.fail(`${vertexCount} vertices do not fit in the stream`);
  if (planes === 0 && vertexCount > indexCount) r.fail('more vertices than indices');
  if (vertexCount > kMaxV2Vertices) r.fail('more than 2^26 vertices');

  const indices = new Uint32Array(indexCount);
  {
    const ir = new Reader(r.take(indexBytes), 'mesh stream');
    let next = 0;
    for (let i = 0; i < indexCount; i++) {
      const code = ir.varint('truncated or overlong index code');
      const s = code % 2 ? -(Math.floor(code / 2) + 1) : code / 2;
      const idx = next - s;
      if (!(idx >= 0 && idx < vertexCount)) ir.fail('index out of range');
      indices[i] = idx;
      if (idx + 1 > next) next = idx + 1;
    }
    if (ir.remaining() !== 0) ir.fail('trailing bytes after indices');
  }
  const q = readPositionPlanes(r, vertexCount, bits);
  // Prediction traversal (formats/mesh_stream_codec.cpp, traversePrediction).
  const seen = new Uint8Array(vertexCount);
  const far = new Map();
  const key = (a, b) => (a < b ? a * vertexCount + b : b * vertexCount + a);
  let haveLast = false, last = 0;
  const top = bits.map((b) => (b ? (1 << b) - 1 : 0));
  const visit = (v, kind, a, b, c) => {
    for (let x = 0; x < 3; x++) {
      const qx = q[x];
      let pred = 0;
      if (kind === 1) pred = qx[a];
      else if (kind === 2) pred = Math.max(0, Math.min(top[x], qx[a] + qx[b] - qx[c]));
      qx[v] = unzigzagWrap(qx[v], pred, bits[x]);
    }
  };
  for (let t = 0; t + 2 < indexCount; t += 3) {
    for (let k = 0; k < 3; k++) {
      const v = indices[t + k];
      if (seen[v]) continue;
      const a = indices[t + ((k + 1) % 3)], b = indices[t + ((k + 2) % 3)];
      const c = seen[a] && seen[b] ? far.get(key(a, b)) : undefined;
      if (c !== undefined) visit(v, 2, a, b, c);
      else if (seen[a]) visit(v, 1, a);
      else if (seen[b]) visit(v, 1, b);
      else if (haveLast) visit(v, 1, last);
      else visit(v, 0);
      seen[v] = 1;
      haveLast = true;
      last = v;
    }
    for (let k = 0; k < 3; k++) {
      const e = key(indices[t + k], indices[t + ((k + 1) % 3)]);
      if (!far.has(e)) far.set(e, indices[t + ((k + 2) % 3)]);
    }
  }
  for (let v = 0; v < vertexCount; v++) {
    if (seen[v]) continue;
    if (haveLast) visit(v, 1, last);
    else visit(v, 0);
    haveLast = true;
    last = v;
  }
  const positions = new Float32Array(vertexCount * 3);
  for (let a = 0; a < 3; a++) {
    for (let v = 0; v < vertexCount; v++) positions[v * 3 + a] = lo[a] + q[a][v] * step[a];
  }
  if (regenerate) return regenerateStreamNormals(positions, indices, creaseCos);
  if (clusteredParams) return regenerateClusteredNormals(positions, indices, clusteredParams);
  const out = { vertexCount, positions, indices };
  readVertexAttributes(r, vertexCount, hasNormals ? codec : -1, hasUvs, hasColors, out);
  if (r.remaining() !== 0) r.fail('trailing bytes after the vertices');
  return out;
}

// ---- properties: formats/js/mepack_properties.js (re-exported here, the public API stays) ----

export { crc32, makeDictionary, presetDictionaryBytes, decodePropertyRecords, decodeDocumentProperties } from './mepack_properties.js';

// ---- whole documents ----

// Decodes every MEPACK_mesh_compression primitive of a glTF JSON; returns
// [{primitive, geometry}] where geometry is what decodeMeshStream returns, after checking that
// the primitive's accessors describe it. Blocks shared by several primitives are inflated once.
// options.wasm: a MepackWasm (mepack_wasm.js) that decodes the lzma blocks and the streams
// instead (the same results); deflate blocks are still inflated here and copied into it.
export async function decodeDocumentPrimitives(json, viewBytes, options = {}) {
  const wasm = options.wasm ? await options.wasm.ready() : null;
  const blocks = new Map();
  try {
    return await decodePrimitives(json, viewBytes, wasm, blocks);
  } finally {
    if (wasm) for (const block of blocks.values()) block.then((b) => b.free(), () => {});
  }
}

async function decodePrimitives(json, viewBytes, wasm, blocks) {
  // The root's MEPACK_mesh_compression object names the block compression: "lzma", else zlib.
  const root = json.extensions && json.extensions.MEPACK_mesh_compression;
  const compression = root && root.compression !== undefined ? root.compression : 'zlib';
  if (compression !== 'zlib' && compression !== 'lzma') throw new Error('MEPACK_mesh_compression: unknown block compression');
  const results = [];
  const walked = new Map();  // bufferView -> {locations, bytes} of a part-major block's streams
  for (const mesh of json.meshes || []) {
    for (const primitive of mesh.primitives || []) {
      const ext = primitive.extensions && primitive.extensions.MEPACK_mesh_compression;
      if (!ext) continue;
      const inBlock = ext.blockStream !== undefined;
      for (const key of ['bufferView', 'blockLength', ...(inBlock ? ['blockStreams', 'blockStream'] : ['byteOffset', 'byteLength'])]) {
        if (!Number.isInteger(ext[key]) || ext[key] < 0) throw new Error(`MEPACK_mesh_compression: missing or bad "${key}"`);
      }
      let block = blocks.get(ext.bufferView);
      if (!block) {
        const compressed = await viewBytes(ext.bufferView);
        if (wasm) {
          block = compression === 'lzma' ? Promise.resolve().then(() => wasm.lzmaBlock(compressed, ext.blockLength))
                                         : inflateAsync(compressed, ext.blockLength).then((b) => wasm.copyBlock(b));
        } else {
          block = compression === 'lzma' ? Promise.resolve().then(() => unlzma(compressed, ext.blockLength))
                                         : inflateAsync(compressed, ext.blockLength);
        }
        blocks.set(ext.bufferView, block);
      }
      const bytes = await block;
      if (bytes.length !== ext.blockLength) throw new Error('MEPACK_mesh_compression: primitives disagree on blockLength');
      let byteOffset = ext.byteOffset, byteLength = ext.byteLength, streamBytes = bytes;
      if (inBlock) {
        // A part-major block (formats/mesh_block_layout.h): its streams put back together once
        // (for the wasm decoder in a block of its own, freed with the others).
        let walk = walked.get(ext.bufferView);
        if (!walk) {
          let parts;
          try {
            parts = streamsOfPartMajorBlock(wasm ? bytes.bytes() : bytes, ext.blockStreams);
          } catch (e) {
            throw new Error(`MEPACK_mesh_compression: ${e.message}`);
          }
          walk = { locations: parts.locations, bytes: parts.streams };
          if (wasm) {
            const copy = Promise.resolve().then(() => wasm.copyBlock(parts.streams));
            blocks.set(`parts ${ext.bufferView}`, copy);
            walk.bytes = await copy;
          }
          walked.set(ext.bufferView, walk);
        }
        if (ext.blockStream >= walk.locations.length || walk.locations.length !== ext.blockStreams) {
          throw new Error('MEPACK_mesh_compression: blocks disagree on their streams');
        }
        [byteOffset, byteLength] = walk.locations[ext.blockStream];
        streamBytes = walk.bytes;
      }
      if (byteOffset > streamBytes.length || byteLength > streamBytes.length - byteOffset) {
        throw new Error('MEPACK_mesh_compression: stream past the end of its block');
      }
      const geometry = wasm ? streamBytes.decodeStream(byteOffset, byteLength)
                            : decodeMeshStream(streamBytes.subarray(byteOffset, byteOffset + byteLength));
      const accessors = json.accessors || [];
      const check = (name, present, type) => {
        const index = primitive.attributes[name];
        if (!present) {
          if (index !== undefined) throw new Error(`MEPACK_mesh_compression: ${name} not in the stream`);
          return;
        }
        if (name === 'NORMAL' && index === undefined) return;  // required mode: the decoder adds NORMAL
        const acc = accessors[index];
        if (!acc || acc.count !== geometry.vertexCount || acc.type !== type || acc.componentType !== 5126) {
          throw new Error(`MEPACK_mesh_compression: accessor of ${name} does not match the stream`);
        }
      };
      check('POSITION', true, 'VEC3');
      check('NORMAL', !!geometry.normals, 'VEC3');
      check('TEXCOORD_0', !!geometry.uvs, 'VEC2');
      check('COLOR_0', !!geometry.colors, 'VEC4');
      for (const name of Object.keys(primitive.attributes)) {
        if (!['POSITION', 'NORMAL', 'TEXCOORD_0', 'COLOR_0'].includes(name)) {
          throw new Error(`MEPACK_mesh_compression: attribute ${name} cannot come from the stream`);
        }
      }
      if (primitive.indices !== undefined) {
        const acc = accessors[primitive.indices];
        if (!acc || acc.count !== geometry.indices.length) throw new Error('MEPACK_mesh_compression: index count does not match the stream');
      } else if (geometry.indices.length !== geometry.vertexCount) {
        throw new Error('MEPACK_mesh_compression: non-indexed primitive but the stream is indexed');
      }
      results.push({ primitive, geometry });
    }
  }
  return results;
}
