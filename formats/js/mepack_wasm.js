// The WebAssembly geometry decoder: the C++ decoder (formats/wasm/mepack_decoder_wasm.cpp, built
// by the CMake target mepack_decoder_wasm into build/wasm/mepack_decoder.wasm) behind the same
// results as formats/js/mepack_decoder.js's decodeMeshStream, bit for bit. Optional: the plugin
// (MepackGLTFLoaderPlugin.js) uses it when the .wasm loads and the pure-JS decoder otherwise.
//
//   import { loadMepackWasm } from './mepack_wasm.js';
//   const wasm = await loadMepackWasm();            // mepack_decoder.wasm next to this module
//   const wasm = await loadMepackWasm({ url });     // or { bytes } / { module }
//
// Untrusted input: the C++ decoder checks everything and returns its errors, which become Errors
// here ("MEPACK_mesh_compression: <reason>"). A trap (an allocation past the module's memory
// limit of 2 GiB, or a bug) also becomes an Error; the instance is then discarded and a fresh one
// made before the next document, so one bad file cannot poison the next.
const kMaxBlockBytes = 2 ** 30;
const kErrnoNoSys = 52;  // WASI ENOSYS: the module has no files; stdio calls (if any) go nowhere

function wasiStubs() {
  const nosys = () => kErrnoNoSys;
  return {
    wasi_snapshot_preview1: {
      fd_close: nosys,
      fd_seek: nosys,
      fd_write: nosys,
      proc_exit: (code) => {
        throw new Error(`MEPACK wasm decoder exited (${code})`);
      },
    },
  };
}

async function wasmModule({ url, bytes, module } = {}) {
  if (module) return module;
  if (bytes) return WebAssembly.compile(bytes);
  const where = url ? new URL(url, import.meta.url) : new URL('./mepack_decoder.wasm', import.meta.url);
  if (where.protocol === 'file:') {
    // node (tests, benchmarks): fetch() has no file: URLs there.
    const { readFile } = await import('node:fs/promises');
    return WebAssembly.compile(await readFile(where));
  }
  const response = await fetch(where);
  if (!response.ok) throw new Error(`MEPACK wasm decoder: ${where} answered ${response.status}`);
  if (WebAssembly.compileStreaming && (response.headers.get('content-type') || '').startsWith('application/wasm')) {
    return WebAssembly.compileStreaming(response);
  }
  return WebAssembly.compile(await response.arrayBuffer());
}

// An instance with its C++ globals constructed (_initialize: the WASI "reactor" start).
async function instantiate(module) {
  const instance = await WebAssembly.instantiate(module, wasiStubs());
  for (const name of ['memory', '_initialize', 'mp_alloc', 'mp_free', 'mp_error', 'mp_unlzma', 'mp_unlzma_preset', 'mp_decode_stream', 'mp_release']) {
    if (!(name in instance.exports)) throw new Error(`MEPACK wasm decoder: the module lacks ${name}`);
  }
  instance.exports._initialize();
  return instance;
}

// One instance of the module and the calls of formats/wasm/mepack_decoder_wasm.cpp.
export class MepackWasm {
  constructor(module, instance) {
    this.module = module;
    this.instance = instance;
    this.broken = false;
  }

  // A fresh instance when the last one trapped (async: browsers limit synchronous instantiation).
  async ready() {
    if (this.broken) {
      this.instance = await instantiate(this.module);
      this.broken = false;
    }
    return this;
  }

  // Runs fn(exports); a trap becomes an Error and retires the instance.
  call(what, fn) {
    if (this.broken) throw new Error('MEPACK_mesh_compression: wasm decoder used after a trap without ready()');
    try {
      return fn(this.instance.exports);
    } catch (e) {
      if (e instanceof WebAssembly.RuntimeError || e instanceof RangeError) {
        this.broken = true;
        throw new Error(`MEPACK_mesh_compression: wasm decoder failed in ${what} (${e.message}; out of memory or a decoder bug)`);
      }
      throw e;
    }
  }

  error(x) {
    const ptr = x.mp_error();
    const bytes = new Uint8Array(x.memory.buffer, ptr);
    const end = bytes.indexOf(0);
    return new TextDecoder().decode(bytes.subarray(0, end < 0 ? 0 : end));
  }

  alloc(x, size) {
    const ptr = x.mp_alloc(size);
    if (!ptr) throw new Error(`MEPACK_mesh_compression: wasm decoder out of memory (${size} bytes)`);
    return ptr;
  }

  // A block of decoded stream bytes inside the module's memory: from an "lzma" block...
  lzmaBlock(compressed, blockLength) {
    if (!Number.isInteger(blockLength) || blockLength < 0 || blockLength > kMaxBlockBytes) {
      throw new Error('MEPACK_mesh_compression: lzma block declares too many bytes');
    }
    return this.call('lzma', (x) => {
      const input = this.alloc(x, compressed.length);
      let out = 0;
      try {
        new Uint8Array(x.memory.buffer, input, compressed.length).set(compressed);
        out = this.alloc(x, blockLength);
        if (!x.mp_unlzma(input, compressed.length, out, blockLength)) {
          throw new Error(`MEPACK_mesh_compression: ${this.error(x)}`);
        }
      } catch (e) {
        if (out && !this.broken) x.mp_free(out);
        throw e;
      } finally {
        if (!this.broken) x.mp_free(input);
      }
      return new WasmBlock(this, out, blockLength);
    });
  }

  // ... or from bytes decoded elsewhere (deflate blocks: inflated in JS, then copied in).
  copyBlock(bytes) {
    return this.call('copy', (x) => {
      const ptr = this.alloc(x, bytes.length);
      new Uint8Array(x.memory.buffer, ptr, bytes.length).set(bytes);
      return new WasmBlock(this, ptr, bytes.length);
    });
  }

  // Decodes one stream at [ptr, ptr + length) of the module's memory: what decodeMeshStream
  // returns (typed arrays owned by JS).
  decodeAt(ptr, length) {
    return this.call('decode', (x) => {
      const r = x.mp_decode_stream(ptr, length);
      if (!r) throw new Error(`MEPACK_mesh_compression: ${this.error(x)}`);
      const buffer = x.memory.buffer;
      const f = new Uint32Array(buffer, r, 7);
      const vertexCount = f[0], indexCount = f[1];
      const floats = (at, width) => new Float32Array(buffer, at, vertexCount * width).slice();
      const out = { vertexCount, positions: floats(f[2], 3) };
      if (f[3]) out.normals = floats(f[3], 3);
      if (f[4]) out.uvs = floats(f[4], 2);
      if (f[5]) out.colors = floats(f[5], 4);
      out.indices = indexCount ? new Uint32Array(buffer, f[6], indexCount).slice() : new Uint32Array(0);
      x.mp_release();
      return out;
    });
  }

  // A MEPACK_properties "lzma" stream (formats/lzma_decoder.h, lzmaDecodeWithPresetInto): the
  // window starts with `preset`; returns the expectedSize decoded bytes as a JS Uint8Array. Errors
  // are the C++ decoder's ("MEPACK_properties: lzma stream ...").
  unlzmaPreset(compressed, expectedSize, preset) {
    if (!Number.isInteger(expectedSize) || expectedSize < 0 || expectedSize > kMaxBlockBytes) {
      throw new Error('MEPACK_properties: lzma stream declares too many bytes');
    }
    return this.call('properties lzma', (x) => {
      const input = this.alloc(x, compressed.length);
      let window = 0;
      try {
        new Uint8Array(x.memory.buffer, input, compressed.length).set(compressed);
        window = this.alloc(x, preset.length + expectedSize);
        new Uint8Array(x.memory.buffer, window, preset.length).set(preset);
        if (!x.mp_unlzma_preset(input, compressed.length, window, preset.length, expectedSize)) {
          throw new Error(`MEPACK_properties: ${this.error(x)}`);
        }
        return new Uint8Array(x.memory.buffer, window + preset.length, expectedSize).slice();
      } finally {
        if (!this.broken) {
          x.mp_free(input);
          if (window) x.mp_free(window);
        }
      }
    });
  }

  // One stream given as bytes (tests): copied in, decoded, freed.
  decodeMeshStream(bytes) {
    const block = this.copyBlock(bytes);
    try {
      return block.decodeStream(0, bytes.length);
    } finally {
      block.free();
    }
  }

  // A whole "lzma" block to JS bytes (the MEPACK_nodes stream; tests).
  unlzma(compressed, blockLength) {
    const block = this.lzmaBlock(compressed, blockLength);
    try {
      return this.call('copy out', (x) => new Uint8Array(x.memory.buffer, block.ptr, blockLength).slice());
    } finally {
      block.free();
    }
  }
}

export class WasmBlock {
  constructor(wasm, ptr, length) {
    this.wasm = wasm;
    this.instance = wasm.instance;
    this.ptr = ptr;
    this.length = length;
  }

  // A view of the block's bytes (valid until the module's memory grows: read it at once).
  bytes() {
    if (this.ptr === 0 || this.instance !== this.wasm.instance) throw new Error('MEPACK_mesh_compression: wasm block already freed');
    return new Uint8Array(this.instance.exports.memory.buffer, this.ptr, this.length);
  }

  decodeStream(offset, length) {
    if (this.ptr === 0 || this.instance !== this.wasm.instance) throw new Error('MEPACK_mesh_compression: wasm block already freed');
    if (!(offset >= 0 && length >= 0 && offset + length <= this.length)) {
      throw new Error('MEPACK_mesh_compression: stream past the end of its block');
    }
    return this.wasm.decodeAt(this.ptr + offset, length);
  }

  free() {
    if (this.ptr && this.instance === this.wasm.instance && !this.wasm.broken) this.instance.exports.mp_free(this.ptr);
    this.ptr = 0;
  }
}

// Compiles and instantiates the decoder. Options: url (default: mepack_decoder.wasm next to
// this module), bytes (the .wasm's bytes) or module (a compiled WebAssembly.Module).
export async function loadMepackWasm(options = {}) {
  const module = await wasmModule(options);
  return new MepackWasm(module, await instantiate(module));
}
