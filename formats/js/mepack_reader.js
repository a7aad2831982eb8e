// Bounds-checked little-endian reader of untrusted bytes, shared by the MEPACK_mesh_compression
// (mepack_decoder.js) and MEPACK_properties (mepack_properties.js) decoders: every read checks
// the bytes left first, and every failure throws an Error whose message starts with the stream's
// name (`what`).
export class Reader {
  constructor(bytes, what) {
    this.bytes = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.pos = 0;
    this.what = what;
  }
  fail(message) {
    throw new Error(`${this.what}: ${message}`);
  }
  remaining() {
    return this.bytes.length - this.pos;
  }
  need(n, message) {
    if (n > this.bytes.length - this.pos) this.fail(message);
  }
  u8(message = 'truncated') {
    this.need(1, message);
    return this.bytes[this.pos++];
  }
  u32(message = 'truncated') {
    this.need(4, message);
    const v = this.view.getUint32(this.pos, true);
    this.pos += 4;
    return v;
  }
  f32(message = 'truncated') {
    this.need(4, message);
    const v = this.view.getFloat32(this.pos, true);
    this.pos += 4;
    return v;
  }
  f64(message = 'truncated') {
    this.need(8, message);
    const v = this.view.getFloat64(this.pos, true);
    this.pos += 8;
    return v;
  }
  // Unsigned LEB128, at most 10 bytes; values above 2^53 lose precision (never valid here).
  varint(message = 'truncated') {
    let v = 0, scale = 1;
    for (let i = 0; i < 10; i++) {
      const b = this.u8(message);
      v += (b & 0x7f) * scale;
      if (!(b & 0x80)) return v;
      scale *= 128;
    }
    this.fail('overlong varint');
  }
  take(n, message = 'truncated') {
    this.need(n, message);
    const p = this.bytes.subarray(this.pos, this.pos + n);
    this.pos += n;
    return p;
  }
}
