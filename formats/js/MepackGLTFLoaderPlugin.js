// three.js GLTFLoader plugins for MEPACK_mesh_compression, MEPACK_properties and MEPACK_nodes
// (docs/extensions/). ES modules, no build step:
//
//   import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
//   import { registerMepack } from './formats/js/MepackGLTFLoaderPlugin.js';
//   const loader = new GLTFLoader();
//   registerMepack(loader);             // all three extensions, with the built-in dictionary v1
//   registerMepack(loader, undefined, { wasm: 'https://.../mepack_decoder.wasm' });
//
// Geometry is decoded by the WebAssembly build of the C++ decoder (mepack_wasm.js) when its
// .wasm loads: by default mepack_decoder.wasm next to mepack_wasm.js (copy build/wasm/'s there),
// else the URL given as options.wasm, or a MepackWasm / a promise of one; options.wasm = false
// keeps the pure-JS decoder. The same module also decodes the LZMA of the property stream and of
// the node stream (the JS LZMA decoder is 3x slower warm, far more on a first load). When the
// .wasm cannot be loaded, the pure-JS decoder runs (same
// results, slower), so the plugin works without a build step. parser.mepackDecoder says which
// ran ('wasm' or 'js').
//
// or one by one: loader.register((parser) => new MepackMeshCompressionExtension(parser)).
// Both work in beforeRoot(): they decode the streams and rewrite the parsed glTF JSON into plain
// glTF (new accessors whose bufferViews are served from the parser's cache), so the rest of
// GLTFLoader (materials, instancing, node hierarchy, userData from extras) runs unchanged.
import { decodeDocumentPrimitives } from './mepack_decoder.js';
import { expandDocumentLayout } from './mepack_layout.js';
import { decodeDocumentProperties, makeDictionary } from './mepack_properties.js';
import * as dictionaryModule from './mepack_dictionary_v2.js';
import { loadMepackWasm } from './mepack_wasm.js';

export const builtinDictionary = makeDictionary(dictionaryModule.id, dictionaryModule.entries);

function viewBytesOf(parser) {
  return (index) => {
    const views = parser.json.bufferViews || [];
    if (!Number.isInteger(index) || index < 0 || index >= views.length) {
      return Promise.reject(new Error(`MEPACK: bufferView ${index} out of range`));
    }
    return parser.getDependency('bufferView', index).then((buffer) => new Uint8Array(buffer));
  };
}

// Adds a bufferView whose bytes are served from the parser cache; returns its index.
function addCachedView(parser, typedArray) {
  const json = parser.json;
  json.bufferViews = json.bufferViews || [];
  const index = json.bufferViews.length;
  json.bufferViews.push({ buffer: 0, byteOffset: 0, byteLength: typedArray.byteLength });
  // The decoders' arrays are fresh and ours alone: serve their buffer without another copy.
  const whole = typedArray.byteOffset === 0 && typedArray.byteLength === typedArray.buffer.byteLength;
  const copy = whole ? typedArray.buffer : typedArray.slice().buffer;
  parser.cache.add('bufferView:' + index, Promise.resolve(copy));
  return index;
}

// The document-level tables (MEPACK_nodes, the stream table of MEPACK_mesh_compression) back into
// plain JSON, once per parser, before any decoder reads nodes or primitives. The nodes it makes
// were not there when GLTFLoader counted mesh references (_markDefs runs before beforeRoot), so
// they are counted here: a mesh used by several nodes is then cloned as usual.
// The plugins' beforeRoot calls run side by side (GLTFLoader starts them all, then waits for
// all); each awaits this one promise before it reads nodes or primitives.
// The node stream's LZMA goes through the wasm decoder too when it loads (options.wasm of the
// first plugin that asks); options.dictionary unpacks a node stream compressed after the property
// stream ("compression": "properties"; default: the built-in dictionary).
function expandLayout(parser, options = {}) {
  if (!parser.mepackLayout) {
    const expand = (wasm) => expandDocumentLayout(parser.json, viewBytesOf(parser), { wasm, dictionary: options.dictionary });
    parser.mepackLayout = wasmDecoder(options.wasm).then(expand).then((meshes) => {
      if (meshes && typeof parser._addNodeRef === 'function') {
        for (const mesh of meshes) parser._addNodeRef(parser.meshCache, mesh);
      }
    });
  }
  return parser.mepackLayout;
}

// options.dictionary unpacks a node stream compressed after the property stream ("compression":
// "properties"); the other plugins' beforeRoot may start the layout first, so registerMepack
// gives all three the same one.
export class MepackNodesExtension {
  constructor(parser, options = {}) {
    this.parser = parser;
    this.name = 'MEPACK_nodes';
    this.options = options;
  }

  beforeRoot() {
    return expandLayout(this.parser, this.options);
  }
}

// The wasm decoder per URL, loaded once per page; null when it cannot be loaded.
const wasmLoads = new Map();
function wasmDecoder(option) {
  if (option === false || option === null) return Promise.resolve(null);
  if (option !== undefined && typeof option !== 'string' && !(option instanceof URL)) return Promise.resolve(option);
  const key = option === undefined ? '' : String(option);
  if (!wasmLoads.has(key)) {
    wasmLoads.set(key, loadMepackWasm(option === undefined ? {} : { url: option }).catch(() => null));
  }
  return wasmLoads.get(key);
}

export class MepackMeshCompressionExtension {
  constructor(parser, options = {}) {
    this.parser = parser;
    this.name = 'MEPACK_mesh_compression';
    this.options = options;
  }

  async beforeRoot() {
    const parser = this.parser, json = parser.json;
    if (!(json.extensionsUsed || []).includes(this.name)) return;
    const [wasm] = await Promise.all([wasmDecoder(this.options.wasm), expandLayout(parser, this.options)]);
    parser.mepackDecoder = wasm ? 'wasm' : 'js';
    const decoded = await decodeDocumentPrimitives(json, viewBytesOf(parser), { wasm });
    for (const { primitive, geometry } of decoded) {
      const accessor = (data, type, count, componentType, extra = {}) => {
        json.accessors.push({ bufferView: addCachedView(parser, data), componentType, count, type, ...extra });
        return json.accessors.length - 1;
      };
      const n = geometry.vertexCount;
      const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
      for (let v = 0; v < n; v++) {
        for (let a = 0; a < 3; a++) {
          const x = geometry.positions[v * 3 + a];
          if (x < lo[a]) lo[a] = x;
          if (x > hi[a]) hi[a] = x;
        }
      }
      const attributes = { POSITION: accessor(geometry.positions, 'VEC3', n, 5126, { min: lo, max: hi }) };
      if (geometry.normals) attributes.NORMAL = accessor(geometry.normals, 'VEC3', n, 5126);
      if (geometry.uvs) attributes.TEXCOORD_0 = accessor(geometry.uvs, 'VEC2', n, 5126);
      if (geometry.colors) attributes.COLOR_0 = accessor(geometry.colors, 'VEC4', n, 5126);
      primitive.attributes = attributes;
      if (primitive.indices !== undefined) primitive.indices = accessor(geometry.indices, 'SCALAR', geometry.indices.length, 5125);
      delete primitive.extensions.MEPACK_mesh_compression;
    }
  }
}

export class MepackPropertiesExtension {
  constructor(parser, dictionary = builtinDictionary, options = {}) {
    this.parser = parser;
    this.name = 'MEPACK_properties';
    this.dictionary = dictionary;
    this.options = options;
  }

  async beforeRoot() {
    const json = this.parser.json;
    if (!(json.extensionsUsed || []).includes(this.name)) return;
    // The wasm decoder (when it loads) also decodes the stream's LZMA: about 3x faster than mepack_lzma.js warm.
    const [wasm] = await Promise.all([wasmDecoder(this.options.wasm), expandLayout(this.parser, { ...this.options, dictionary: this.dictionary })]);
    await decodeDocumentProperties(json, viewBytesOf(this.parser), this.dictionary, { wasm });
  }
}

// Registers the plugins on a GLTFLoader (MEPACK_nodes first: the others read its nodes).
// options.wasm: see the top of this file.
export function registerMepack(loader, dictionary = builtinDictionary, options = {}) {
  loader.register((parser) => new MepackNodesExtension(parser, { ...options, dictionary }));
  loader.register((parser) => new MepackMeshCompressionExtension(parser, { ...options, dictionary }));
  loader.register((parser) => new MepackPropertiesExtension(parser, dictionary, options));
  return loader;
}
