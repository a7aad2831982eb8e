#!/usr/bin/env node
// A tiny static file server for the viewer, bound to 127.0.0.1 only.
//
//   node viewer/serve.mjs [--port 8080] [--files DIR]
//
// Serves the repository root at / (so /viewer/, /node_modules/three/ and /formats/js/ resolve,
// with no build step) and DIR (default: the current directory) at /files/. Then open
//   http://127.0.0.1:8080/viewer/?left=/files/model.glb&right=/files/model.mepack.glb
// Used by tests/browser/render_test.mjs through createStaticServer().
import { createServer } from 'node:http';
import { createReadStream, existsSync, promises as fs } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const kTypes = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json',
  '.wasm': 'application/wasm',
  '.glb': 'model/gltf-binary',
  '.gltf': 'model/gltf+json',
  '.bin': 'application/octet-stream',
  '.png': 'image/png',
  '.svg': 'image/svg+xml',
  '.txt': 'text/plain; charset=utf-8',
  '.md': 'text/plain; charset=utf-8',
};

export const repositoryRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');

// Maps a URL path to a file under root or files; null when it escapes them.
function resolvePath(urlPath, root, files) {
  let decoded;
  try {
    decoded = decodeURIComponent(urlPath.split('?')[0]);
  } catch {
    return null;
  }
  let base = root;
  if (decoded.startsWith('/files/')) {
    base = files;
    decoded = decoded.slice('/files'.length);
  }
  const full = path.resolve(base, '.' + path.posix.normalize(decoded));
  if (full !== base && !full.startsWith(base + path.sep)) return null;
  // The plugin looks for the WebAssembly decoder next to formats/js/mepack_wasm.js; unless one
  // was copied there, serve the build's (build/wasm/, CMake target mepack_decoder_wasm).
  if (base === root && decoded === '/formats/js/mepack_decoder.wasm' && !existsSync(full)) {
    const built = path.join(root, 'build', 'wasm', 'mepack_decoder.wasm');
    if (existsSync(built)) return built;
  }
  return full;
}

// Returns a started server (listening on 127.0.0.1:port; port 0 picks a free one) and its URL.
export async function createStaticServer({ port = 8080, root = repositoryRoot, files = process.cwd() } = {}) {
  root = path.resolve(root);
  files = path.resolve(files);
  const server = createServer(async (req, res) => {
    if (req.method !== 'GET' && req.method !== 'HEAD') {
      res.writeHead(405).end();
      return;
    }
    let file = resolvePath(req.url, root, files);
    if (!file) {
      res.writeHead(403).end('forbidden');
      return;
    }
    try {
      let stat = await fs.stat(file);
      if (stat.isDirectory()) {
        if (!req.url.split('?')[0].endsWith('/')) {
          res.writeHead(301, { Location: req.url.split('?')[0] + '/' + (req.url.includes('?') ? req.url.slice(req.url.indexOf('?')) : '') }).end();
          return;
        }
        file = path.join(file, 'index.html');
        stat = await fs.stat(file);
      }
      res.writeHead(200, {
        'Content-Type': kTypes[path.extname(file).toLowerCase()] || 'application/octet-stream',
        'Content-Length': stat.size,
        'Cache-Control': 'no-store',
      });
      if (req.method === 'HEAD') {
        res.end();
        return;
      }
      createReadStream(file).pipe(res);
    } catch {
      res.writeHead(404).end('not found');
    }
  });
  await new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(port, '127.0.0.1', resolve);
  });
  const url = `http://127.0.0.1:${server.address().port}`;
  return { server, url, close: () => new Promise((r) => server.close(r)) };
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const options = {};
  for (let i = 0; i < args.length; ++i) {
    if (args[i] === '--port') options.port = Number(args[++i]);
    else if (args[i] === '--files') options.files = args[++i];
    else if (args[i] === '--root') options.root = args[++i];
    else {
      console.error('usage: node viewer/serve.mjs [--port 8080] [--files DIR] [--root DIR]');
      process.exit(2);
    }
  }
  const { url } = await createStaticServer(options);
  console.log(`mepack viewer: ${url}/viewer/  (files under ${path.resolve(options.files || process.cwd())} at ${url}/files/)`);
  console.log(`example: ${url}/viewer/?left=/files/model.glb&right=/files/model.mepack.glb`);
}
