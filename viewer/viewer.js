// mepack viewer: an original and an optimized model side by side, one camera for both.
//
// URL parameters: left=URL, right=URL (glTF/GLB: plain, MEPACK_mesh_compression, Draco or meshopt),
// view=iso|front|side|top, wireframe=1, normals=1, flat=1, and test=1 (no toolbar or overlays,
// fixed canvas size w x h, drawing buffers kept so tests can read the pixels).
// window.viewer is the scripting interface the browser test uses (see the end of this file).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { VertexNormalsHelper } from 'three/addons/helpers/VertexNormalsHelper.js';

const params = new URLSearchParams(location.search);
const testMode = params.get('test') === '1';
if (testMode) document.body.classList.add('test');
const kBackground = new THREE.Color(0xe6e9ee);
const kMaxNormalHelperVertices = 400000;

// Our extension's decoder (formats/js/), when it is there: a GLTFLoader plugin.
let mepackModule = null;
let mepackError = '';
async function loadMepackModule() {
  for (const candidate of ['/formats/js/MepackGLTFLoaderPlugin.js']) {
    try {
      mepackModule = await import(candidate);
      return;
    } catch (e) {
      mepackError = String(e && e.message ? e.message : e);
    }
  }
}

const dracoLoader = new DRACOLoader();
dracoLoader.setDecoderPath('/node_modules/three/examples/jsm/libs/draco/gltf/');

function makeLoader() {
  const loader = new GLTFLoader();
  loader.setDRACOLoader(dracoLoader);
  loader.setMeshoptDecoder(MeshoptDecoder);
  if (mepackModule) {
    if (typeof mepackModule.registerMepack === 'function') mepackModule.registerMepack(loader);
  }
  return loader;
}

// Bytes of a glTF and the buffers it names (a .glb is one file).
async function fetchModel(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  const data = await response.arrayBuffer();
  let bytes = data.byteLength;
  const head = new Uint8Array(data, 0, Math.min(4, data.byteLength));
  const isGlb = head[0] === 0x67 && head[1] === 0x6c && head[2] === 0x54 && head[3] === 0x46;
  if (!isGlb) {
    try {
      const json = JSON.parse(new TextDecoder().decode(data));
      for (const b of json.buffers || []) {
        if (b.uri && !b.uri.startsWith('data:')) {
          const r = await fetch(new URL(b.uri, new URL(url, location.href)));
          if (r.ok) bytes += (await r.arrayBuffer()).byteLength;
        }
      }
    } catch {
      // not JSON: let the loader report it
    }
  }
  return { data, bytes };
}

function modelStats(root) {
  const geometries = new Set();
  let stored = 0, drawn = 0, vertices = 0, meshes = 0, instanced = 0;
  root.traverse((o) => {
    if (!o.isMesh || !o.geometry) return;
    const g = o.geometry;
    const triangles = (g.index ? g.index.count : g.attributes.position.count) / 3;
    const copies = o.isInstancedMesh ? o.count : 1;
    meshes += 1;
    if (o.isInstancedMesh) instanced += 1;
    drawn += triangles * copies;
    if (!geometries.has(g.uuid)) {
      geometries.add(g.uuid);
      stored += triangles;
      vertices += g.attributes.position.count;
    }
  });
  return { stored_triangles: stored, drawn_triangles: drawn, vertices, meshes, instanced_meshes: instanced };
}

class Pane {
  constructor(element, camera) {
    this.element = element;
    this.camera = camera;
    this.statsElement = element.querySelector('.stats');
    // Test mode clears to transparent, so that the alpha channel is an exact silhouette mask
    // (the page behind shows the same background colour).
    this.renderer = new THREE.WebGLRenderer({ antialias: !testMode, alpha: testMode, preserveDrawingBuffer: testMode });
    this.renderer.setPixelRatio(testMode ? 1 : window.devicePixelRatio);
    element.prepend(this.renderer.domElement);
    this.scene = new THREE.Scene();
    if (testMode) this.renderer.setClearColor(0x000000, 0);
    else this.scene.background = kBackground;

    // Soft sky light plus a key light from above the camera's left shoulder: enough contrast for
    // shading (and so normals) to show on white materials without clipping.
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404850, 0.7));
    this.headlight = new THREE.DirectionalLight(0xffffff, 1.7);
    this.scene.add(this.headlight, this.headlight.target);
    this.controls = new OrbitControls(camera, this.renderer.domElement);
    this.model = null;
    this.helpers = [];
    this.info = {};
  }

  resize(width, height) {
    this.renderer.setSize(width, height, !testMode ? true : true);
  }

  async load(url) {
    this.setNormals(false);
    if (this.model) this.scene.remove(this.model);
    this.model = null;
    this.info = { url };
    if (!url) return;
    const { data, bytes } = await fetchModel(url);
    const start = performance.now();
    const gltf = await makeLoader().parseAsync(data, new URL(url, location.href).href.replace(/[^/]*$/, ''));
    const decodeMs = performance.now() - start;
    this.model = gltf.scene;
    this.scene.add(this.model);
    const used = (gltf.parser.json.extensionsUsed || []).join(', ') || 'none';
    this.info = { url, bytes, decode_ms: decodeMs, extensions: used, ...modelStats(this.model) };
    this.materials = new Set();
    const neutral = new THREE.MeshStandardMaterial({ color: 0xb8bcc2, metalness: 0, roughness: 0.6 });
    this.model.traverse((o) => {
      if (!o.isMesh) return;
      // Primitives without a material get glTF's default, which is fully metallic and renders
      // black without an environment map: show them as neutral grey instead, as BIM viewers do.
      if (o.material && o.material.name === '' && o.material.metalness === 1 && !o.material.userData.gltfExtensions &&
          gltf.parser.json.materials === undefined) {
        o.material = neutral;
      }
      // glTF: a primitive without normals is drawn with flat normals.
      if (!o.geometry.attributes.normal) {
        o.material = o.material.clone();
        o.material.flatShading = true;
        o.material.userData.flatByDefault = true;
      }
      for (const m of [].concat(o.material)) this.materials.add(m);
    });
  }

  setWireframe(on) {
    for (const m of this.materials || []) m.wireframe = on;
  }

  setFlat(on) {
    for (const m of this.materials || []) {
      m.flatShading = on || !!m.userData.flatByDefault;
      m.needsUpdate = true;
    }
  }

  setNormals(on, size) {
    for (const h of this.helpers) {
      this.scene.remove(h);
      h.dispose();
    }
    this.helpers = [];
    if (!on || !this.model) return;
    if (this.info.vertices > kMaxNormalHelperVertices) return;
    this.model.updateMatrixWorld(true);
    this.model.traverse((o) => {
      if (o.isMesh && o.geometry.attributes.normal) {
        const h = new VertexNormalsHelper(o, size, 0x2060ff);
        this.helpers.push(h);
        this.scene.add(h);
      }
    });
  }

  render() {
    const offset = new THREE.Vector3(-0.35, 0.5, 0).applyQuaternion(this.camera.quaternion)
      .multiplyScalar(this.camera.position.distanceTo(this.controls.target));
    this.headlight.position.copy(this.camera.position).add(offset);
    this.headlight.target.position.copy(this.controls.target);
    this.renderer.render(this.scene, this.camera);
    // The model's own draw calls: counted while no normal helpers are shown.
    if (this.helpers.length === 0) this.info.draw_calls = this.renderer.info.render.calls;
  }

  showStats() {
    const i = this.info;
    if (!i.url) {
      this.statsElement.textContent = '';
      return;
    }
    const kb = (n) => (n / 1024).toFixed(1) + ' KiB';
    this.statsElement.textContent =
      `${i.url.split('/').pop()}\n` +
      `bytes        ${kb(i.bytes)}\n` +
      `decode       ${i.decode_ms.toFixed(1)} ms\n` +
      `triangles    ${i.stored_triangles.toLocaleString()} stored, ${i.drawn_triangles.toLocaleString()} drawn\n` +
      `vertices     ${i.vertices.toLocaleString()}\n` +
      `meshes       ${i.meshes} (${i.instanced_meshes} instanced)\n` +
      `draw calls   ${i.draw_calls}\n` +
      `extensions   ${i.extensions}`;
  }
}

const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 1000);
const panes = [new Pane(document.getElementById('left'), camera), new Pane(document.getElementById('right'), camera)];
let frameBox = new THREE.Box3();
let options = { wireframe: params.get('wireframe') === '1', normals: params.get('normals') === '1', flat: params.get('flat') === '1' };
let currentView = params.get('view') || 'iso';
let zoom = Number(params.get('zoom') || 1) || 1;  // > 1 moves the camera closer to the centre

// One camera, two controls: moving either view moves both.
for (const pane of panes) {
  pane.controls.addEventListener('change', () => {
    for (const other of panes) if (other !== pane) other.controls.target.copy(pane.controls.target);
    requestRender();
  });
}

function layout() {
  let width, height;
  if (testMode) {
    width = Number(params.get('w') || 480);
    height = Number(params.get('h') || 360);
    for (const p of panes) p.element.style.flex = `0 0 ${width}px`;
  } else {
    const rect = document.getElementById('panes').getBoundingClientRect();
    width = Math.max(1, Math.floor(rect.width / 2) - 1);
    height = Math.max(1, Math.floor(rect.height));
  }
  for (const p of panes) p.resize(width, height);
  camera.aspect = width / height;
  camera.updateProjectionMatrix();
}

const kViews = { iso: [1, 0.75, 1.25], front: [0, 0, 1], side: [1, 0, 0], top: [0, 1, 0.001] };

// Frames the box tightly: the camera distance at which every corner of the box is inside the
// view (with a small margin), looking at the box centre from the named direction.
function setView(name) {
  currentView = kViews[name] ? name : 'iso';
  if (frameBox.isEmpty()) return;
  const center = frameBox.getCenter(new THREE.Vector3());
  const forward = new THREE.Vector3(...kViews[currentView]).normalize();  // from centre to camera
  const up = Math.abs(forward.y) > 0.99 ? new THREE.Vector3(0, 0, -1) : new THREE.Vector3(0, 1, 0);
  const right = new THREE.Vector3().crossVectors(up, forward).normalize();
  const trueUp = new THREE.Vector3().crossVectors(forward, right);
  const tanV = Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2) * 0.94;
  const tanH = tanV * camera.aspect;
  let distance = 0, depth = 0;
  for (let i = 0; i < 8; ++i) {
    const c = new THREE.Vector3(i & 1 ? frameBox.max.x : frameBox.min.x, i & 2 ? frameBox.max.y : frameBox.min.y,
      i & 4 ? frameBox.max.z : frameBox.min.z).sub(center);
    const along = c.dot(forward);
    distance = Math.max(distance, along + Math.abs(c.dot(right)) / tanH, along + Math.abs(c.dot(trueUp)) / tanV);
    depth = Math.max(depth, c.length());
  }
  distance /= zoom;
  camera.up.copy(trueUp);
  camera.position.copy(center).addScaledVector(forward, distance);
  camera.near = Math.max(distance - depth, distance / 1000) * 0.5;
  camera.far = (distance + depth) * 2;
  camera.updateProjectionMatrix();
  camera.lookAt(center);
  for (const p of panes) {
    p.controls.target.copy(center);
    p.controls.update();
  }
  requestRender();
}

function applyOptions() {
  const size = frameBox.isEmpty() ? 0.05 : frameBox.getSize(new THREE.Vector3()).length() * 0.006;
  for (const p of panes) {
    p.setWireframe(options.wireframe);
    p.setFlat(options.flat);
    p.setNormals(options.normals, size);
  }
  requestRender();
}

let renderPending = false;
function renderNow() {
  renderPending = false;
  for (const p of panes) {
    p.render();
    if (!testMode) p.showStats();
  }
}
function requestRender() {
  if (renderPending || testMode) {
    if (testMode) renderNow();
    return;
  }
  renderPending = true;
  requestAnimationFrame(renderNow);
}

async function loadBoth(leftUrl, rightUrl) {
  const message = document.getElementById('message');
  message.textContent = 'loading…';
  await Promise.all([panes[0].load(leftUrl), panes[1].load(rightUrl)]);
  // Frame on the original, so that both panes show the same part of space.
  frameBox = new THREE.Box3();
  for (const p of panes) if (p.model) frameBox.union(new THREE.Box3().setFromObject(p.model));
  if (panes[0].model) frameBox = new THREE.Box3().setFromObject(panes[0].model);
  setView(currentView);
  renderNow();  // counts the models' own draw calls, before any helper is added
  applyOptions();
  renderNow();
  message.textContent = mepackModule ? '' : 'MEPACK_mesh_compression decoder (formats/js/) not available: such files will not load';
  if (!mepackModule) console.warn('MEPACK decoder: ' + mepackError);
}

// Pixel comparison of the two panes (test mode): over the pixels covered in either render (alpha
// > 0; uncovered pixels count as the background colour), the mean absolute difference (0..255,
// averaged over RGB), the PSNR (dB) and the intersection over union of the two silhouettes.
function compare() {
  const read = (canvas) => {
    const c = document.createElement('canvas');
    c.width = canvas.width;
    c.height = canvas.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(canvas, 0, 0);
    return ctx.getImageData(0, 0, c.width, c.height).data;
  };
  renderNow();
  const a = read(panes[0].renderer.domElement), b = read(panes[1].renderer.domElement);
  const hex = kBackground.getHex();
  const bg = [(hex >> 16) & 255, (hex >> 8) & 255, hex & 255];
  // Colour over the background, as the page shows it.
  const over = (d, i, c) => (d[i + c] * d[i + 3] + bg[c] * (255 - d[i + 3])) / 255;
  let mask = 0, inter = 0, fgA = 0, fgB = 0, sumAbs = 0, sumSq = 0;
  for (let i = 0; i < a.length && i < b.length; i += 4) {
    const fa = a[i + 3] > 0, fb = b[i + 3] > 0;
    fgA += fa;
    fgB += fb;
    if (fa && fb) inter += 1;
    if (!fa && !fb) continue;
    mask += 1;
    for (let c = 0; c < 3; ++c) {
      const d = over(a, i, c) - over(b, i, c);
      sumAbs += Math.abs(d);
      sumSq += d * d;
    }
  }
  const mse = mask ? sumSq / (mask * 3) : 0;
  return {
    pixels: a.length / 4,
    foreground_original: fgA,
    foreground_optimized: fgB,
    mask_pixels: mask,
    mean_abs_diff: mask ? sumAbs / (mask * 3) : 0,
    psnr_db: mse > 0 ? 10 * Math.log10((255 * 255) / mse) : 99,
    silhouette_iou: mask ? inter / mask : 1,
  };
}

// Toolbar.
const leftInput = document.getElementById('left-url'), rightInput = document.getElementById('right-url');
leftInput.value = params.get('left') || '';
rightInput.value = params.get('right') || '';
document.getElementById('load').onclick = () => {
  const q = new URLSearchParams(location.search);
  q.set('left', leftInput.value);
  q.set('right', rightInput.value);
  history.replaceState(null, '', '?' + q.toString());
  loadBoth(leftInput.value, rightInput.value).catch(showError);
};
for (const id of ['wireframe', 'normals', 'flat']) {
  const box = document.getElementById(id);
  box.checked = options[id];
  box.onchange = () => {
    options[id] = box.checked;
    applyOptions();
  };
}
const viewSelect = document.getElementById('view');
viewSelect.value = currentView;
viewSelect.onchange = () => setView(viewSelect.value);
window.addEventListener('resize', () => {
  layout();
  requestRender();
});

function showError(e) {
  document.getElementById('message').textContent = String(e && e.message ? e.message : e);
  console.error(e);
}

layout();
const ready = loadMepackModule()
  .then(() => loadBoth(params.get('left'), params.get('right')))
  .then(() => ({ ok: true }))
  .catch((e) => {
    showError(e);
    return { ok: false, error: String(e && e.message ? e.message : e) };
  });

window.viewer = {
  ready,
  // Loads another pair in the same page (keeps the WebGL contexts and their compiled shaders).
  load: (left, right, view, newZoom) => {
    if (view) currentView = view;
    zoom = Number(newZoom || 1) || 1;
    return loadBoth(left, right).then(() => ({ ok: true }), (e) => ({ ok: false, error: String(e && e.message ? e.message : e) }));
  },
  setView: (name) => setView(name),
  setOptions: (o) => {
    options = { ...options, ...o };
    applyOptions();
  },
  render: renderNow,
  stats: () => panes.map((p) => ({ ...p.info })),
  compare,
  mepackDecoder: () => !!mepackModule,
};
